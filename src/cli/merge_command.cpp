// `gravifix merge [--out DIR] [--no-timings] OUT_DIR...`: the summaries of a sharded batch joined
// into one (batch/merge.hpp).
#include <iostream>
#include <stdexcept>

#include "args.hpp"
#include "batch/merge.hpp"
#include "commands.hpp"

namespace gravifix::cli {

int merge_command(const std::vector<std::string>& args) {
  std::string out;
  bool timings = true;
  const std::vector<std::string> dirs =
      Args("merge").text({"--out", "-o"}, out).flag("--no-timings", timings, false).parse(args);
  if (dirs.empty())
    throw std::invalid_argument("merge: give the batch output folder(s) holding shard summaries");
  return batch::merge_summaries({dirs.begin(), dirs.end()}, out, timings, std::cout, std::cerr);
}

}  // namespace gravifix::cli
