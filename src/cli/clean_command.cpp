#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "args.hpp"
#include "commands.hpp"
#include "mesh/clean_file.hpp"
#include "mesh/status_string.hpp"
#include "core/memory.hpp"

namespace gravifix::cli {

namespace fs = std::filesystem;

namespace {

std::string default_output(const std::string& input, const std::string& suffix) {
  fs::path p(input);
  return (p.parent_path() / (p.stem().string() + suffix + ".ply")).string();
}

}  // namespace

int clean_command(const std::vector<std::string>& args) {
  std::string output, log_json;
  CleanOptions opt;
  bool quiet = false, recompute = false;
  const std::string input = Args("clean")
                                .text({"-o", "--output"}, output)
                                .text("--log-json", log_json)
                                .count("--max-iterations", opt.max_iterations, 0, 1000)
                                .flag("--quiet", quiet)
                                .flag("--recompute-normals", recompute)
                                .parse_one(args, "clean: one input file at a time (use batch for folders)");
  if (input.empty()) throw std::invalid_argument("clean: give the PLY file to clean");
  if (output.empty()) output = default_output(input, "_clean");

  keep_freed_heap_memory();  // in core: reuse freed arrays (stream/heap_policy.hpp)
  const CleanFileResult r = clean_file(input, output, opt, log_json, recompute);
  if (!quiet) std::cout << r.log_text;
  else std::cout << clean_status(r.log).str() << "\n";
  if (!r.log.success) {
    std::cerr << "gravifix: warning: " << input << ": the result did not pass every check; wrote the best result to "
              << output << " (see the log for what remains)\n";
    return kNotClean;
  }
  return kOk;
}

}  // namespace gravifix::cli
