#pragma once
// The clean log, for people (text) and machines (JSON): every stage's counts and times, every
// iteration, the verification, and the status string.
#include <string>

#include "clean.hpp"

namespace gravifix {

std::string clean_log_text(const std::string& input_path, const CleanLog& log);
std::string clean_log_json(const std::string& input_path, const CleanLog& log);

}  // namespace gravifix
