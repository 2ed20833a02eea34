#pragma once
// The text of `gravifix --help`, `gravifix help COMMAND` and `gravifix --version`. The man page is
// generated from the first two (help2man), so they are the one source of the command summary.
#include <string>

namespace gravifix::cli {

/// The overview: every command with its main options (`gravifix --help`).
const std::string& usage_text();
/// One command's options and exit codes, or empty when `command` is not a command.
std::string command_help(const std::string& command);
/// Version, git revision and the versions of Embree, TBB and Boost this binary was built with.
std::string version_text();

}  // namespace gravifix::cli
