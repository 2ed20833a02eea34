#pragma once
// A hook for the reliability tests (tests/test_reliability.cpp): a run that stops at a named stage
// until told to go on, so a test can truncate the input, fill the disk or kill the process at a
// known point. Off unless the environment asks for it.
#include <string>

namespace gravifix {

/// When GRAVIFIX_TEST_PAUSE_AT equals `stage`, creates "$GRAVIFIX_TEST_PAUSE_FILE.paused" and
/// waits (up to 120 s) until $GRAVIFIX_TEST_PAUSE_FILE exists. Nothing otherwise.
void pause_if_asked(const std::string& stage);

}  // namespace gravifix
