// gravifix: turns raw 3D scans of archaeological fragments into analysis-ready meshes.
#include <csignal>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "help_text.hpp"
#include "core/errors.hpp"

int main(int argc, char** argv) {
  using namespace gravifix;
  using namespace gravifix::cli;
  if (argc < 2) {
    std::cerr << usage_text();
    return kUsage;
  }
  // Past a file-size limit (ulimit -f) a write raises SIGXFSZ, which ends the process where it
  // stands; ignored, the write fails with EFBIG instead and the error is reported like a full disk
  // (exit 2, temporaries removed, finished outputs untouched).
  std::signal(SIGXFSZ, SIG_IGN);
  const std::string cmd = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  if (cmd == "--version" || cmd == "version") {
    std::cout << version_text();
    return kOk;
  }
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    if (args.empty()) {
      std::cout << usage_text();
      return kOk;
    }
    const std::string text = command_help(args[0]);
    if (text.empty()) {
      std::cerr << "gravifix: help: unknown command \"" << args[0] << "\"\n" << usage_text();
      return kUsage;
    }
    std::cout << text;
    return kOk;
  }
  // `gravifix COMMAND --help` anywhere among the arguments: that command's help, nothing run.
  for (const std::string& a : args)
    if ((a == "--help" || a == "-h") && !command_help(cmd).empty()) {
      std::cout << command_help(cmd);
      return kOk;
    }
  try {
    if (cmd == "diagnose") return diagnose_command(args);
    if (cmd == "sample") return sample_command(args);
    if (cmd == "clean") return clean_command(args);
    if (cmd == "compare") return compare_command(args);
    if (cmd == "simplify") return simplify_command(args);
    if (cmd == "run") return run_command(args);
    if (cmd == "batch") return batch_command(args);
    if (cmd == "merge") return merge_command(args);
    if (cmd == "report") return report_command(args);
    std::cerr << "gravifix: unknown command \"" << cmd << "\"\n" << usage_text();
    return kUsage;
  } catch (const gravifix::InputError& e) {
    std::cerr << "gravifix: error: " << e.what() << "\n";
    return kInputError;
  } catch (const std::invalid_argument& e) {
    std::cerr << "gravifix: " << e.what() << "\n";
    return kUsage;
  } catch (const std::exception& e) {
    std::cerr << "gravifix: internal error: " << e.what() << "\n";
    return kInternal;
  }
}
