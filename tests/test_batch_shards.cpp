// `gravifix batch --plan`, `--max-memory` and `merge`'s missing and unfinished shards, run as
// processes (GRAVIFIX_BINARY) on small generated collections. The split itself is tested in
// test_batch_plan.cpp, the Slurm scripts in tests/slurm/.
#include <catch2/catch.hpp>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "sample/scan_sample.hpp"
#include "stream/ply_writer.hpp"
#include "gravifix_process.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;

namespace {

namespace fs = std::filesystem;

using Ran = gftest::GravifixRun;
using gftest::run_gravifix;

void put_sample(const fs::path& to, uint64_t faces) {
  fs::create_directories(to.parent_path());
  gravifix::ScanSampleOptions o = gravifix::scan_sample_options_for_faces(faces);
  o.defects = false;
  gravifix::write_ply(to.string(), gravifix::make_scan_sample(o));
}

// Three samples of different sizes, one nested, and an empty file (its header cannot be read).
void small_collection(const fs::path& in) {
  put_sample(in / "a2k.ply", 2000);
  put_sample(in / "b8k.ply", 8000);
  put_sample(in / "sub" / "c4k.ply", 4000);
  gftest::write_bytes((in / "empty.ply").string(), "");
}

const std::vector<std::string> kOptions = {"--targets", "500", "--min-vertices", "500", "--no-timings",
                                           "--memory-budget", "512M", "--jobs", "1", "--quiet"};

Ran batch_shard(const std::string& in, const std::string& out, const std::string& shard) {
  std::vector<std::string> args = {"batch", in, "--out", out, "--shard", shard};
  args.insert(args.end(), kOptions.begin(), kOptions.end());
  return run_gravifix(args);
}

// The plan's line of `path`, split into its columns.
std::vector<std::string> plan_line(const std::string& out, const std::string& path) {
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::vector<std::string> cols;
    for (std::string w; words >> w;) cols.push_back(w);
    if (!cols.empty() && cols[0] == path) return cols;
  }
  FAIL("no plan line for " << path << " in:\n" << out);
  return {};
}

}  // namespace

TEST_CASE("batch --plan: header counts, peaks, shards and the suggestion, and nothing written", "[batch_shards]") {
  gftest::TempDir dir;
  const fs::path in = dir.path() / "in";
  small_collection(in);
  const Ran plan = run_gravifix({"batch", "--plan", in.string(), "--memory-budget", "512M", "--shard", "0/2"});
  INFO(plan.out << plan.err);
  REQUIRE(plan.exit_code == 0);
  const std::vector<std::string> b = plan_line(plan.out, "b8k.ply");
  REQUIRE(b.size() >= 6);
  CHECK(std::stoull(b[1]) > 7000);  // faces from the header
  CHECK(std::stoull(b[1]) < 9000);
  CHECK(b[3] == "256");  // a run reserves at least 256 MiB, and these need no more
  CHECK(plan_line(plan.out, "empty.ply")[5] == "0");
  const std::vector<std::string> e = plan_line(plan.out, "empty.ply");
  CHECK(e[1] == "?");
  CHECK(e[3] == "32");  // nothing to run: its diagnosis, 32 MiB + 4 x 0 bytes
  // The biggest model goes to shard 0 first; the next two (about 5K and 4.6K faces) balance it in
  // shard 1, and the empty file (the fixed cost alone) joins shard 0.
  CHECK(b[5] == "0");
  CHECK(plan_line(plan.out, "sub/c4k.ply")[5] == "1");
  CHECK(plan_line(plan.out, "a2k.ply")[5] == "1");
  CHECK_THAT(plan.out, Contains("4 models"));
  CHECK_THAT(plan.out, Contains("suggested: sbatch --array=0-1 (2 tasks"));
  CHECK_THAT(plan.out, Contains("--mem=320M"));  // the largest peak, a run's 256 MiB, plus the batch's 64
  CHECK(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()) == 1);  // only IN

  // An allocation too small: every model is over the budget it leaves, and the exit code says so.
  const Ran small = run_gravifix({"batch", "--plan", in.string(), "--max-memory", "100M"});
  CHECK(small.exit_code == 4);
  CHECK_THAT(small.out, Contains("over the budget"));
  CHECK_THAT(small.out, Contains("memory budget 36 MiB (--max-memory 100 MiB"));
}

TEST_CASE("batch --max-memory: a budget or a model the allocation cannot hold is refused before any work",
          "[batch_shards]") {
  gftest::TempDir dir;
  const fs::path in = dir.path() / "in";
  small_collection(in);
  const std::string out = dir.file("out");
  const Ran over = run_gravifix({"batch", in.string(), "--out", out, "--memory-budget", "1G", "--max-memory", "1G"});
  CHECK(over.exit_code == 1);
  CHECK_THAT(over.err, Contains("--memory-budget 1024 MiB and the batch process's 64 MiB are more than --max-memory 1024 MiB"));
  CHECK_THAT(over.err, Contains("nothing was done"));
  CHECK(!fs::exists(out));  // refused while parsing: not even the folder

  const Ran tight = run_gravifix({"batch", in.string(), "--out", out, "--max-memory", "100M", "--shard", "1/2"});
  CHECK(tight.exit_code == 1);
  CHECK_THAT(tight.err, Contains("2 models need more than the 36 MiB budget that --max-memory 100 MiB"));
  CHECK_THAT(tight.err, Contains("a2k.ply"));
  CHECK_THAT(tight.err, Contains("sub/c4k.ply"));
  CHECK_THAT(tight.err, Contains("nothing was done"));
  CHECK(fs::is_empty(out));  // no model folder, no work folder, no plan, no summary

  // Enough: the budget follows the allocation, and the shard runs.
  const Ran enough = run_gravifix({"batch", in.string(), "--out", out, "--max-memory", "400M", "--shard", "1/2",
                               "--targets", "500", "--min-vertices", "500", "--quiet"});
  INFO(enough.err);
  CHECK(enough.exit_code == 0);
  CHECK(fs::exists(out + "/summary.shard-1-of-2.csv"));
}

TEST_CASE("merge: names missing, unfinished and stale shards (exit 5) and writes nothing", "[batch_shards]") {
  gftest::TempDir dir;
  const fs::path in = dir.path() / "in";
  small_collection(in);
  const std::string out = dir.file("out");
  CHECK(batch_shard(in.string(), out, "0/2").exit_code == 4);  // it has the empty file
  CHECK(batch_shard(in.string(), out, "1/2").exit_code == 0);
  for (const char* plan : {"/summary.shard-0-of-2.plan", "/summary.shard-1-of-2.plan"}) {
    const std::string text = gftest::read_bytes(out + plan);
    CHECK(text.starts_with("fingerprint "));
  }
  const Ran whole = run_gravifix({"merge", out});
  INFO(whole.err);
  CHECK(whole.exit_code == 0);
  fs::remove(out + "/summary.csv");
  fs::remove(out + "/summary.json");

  // Shard 1 started (its plan) but wrote no summary: a killed task.
  fs::rename(out + "/summary.shard-1-of-2.csv", dir.file("kept.csv"));
  const Ran killed = run_gravifix({"merge", out});
  CHECK(killed.exit_code == 5);
  CHECK_THAT(killed.err, Contains("shard 1/2 is incomplete: it started"));
  CHECK(!fs::exists(out + "/summary.csv"));

  // No plan either: it never ran here.
  fs::rename(out + "/summary.shard-1-of-2.plan", dir.file("kept.plan"));
  const Ran missing = run_gravifix({"merge", out});
  CHECK(missing.exit_code == 5);
  CHECK_THAT(missing.err, Contains("missing shard summaries: 1/2"));
  CHECK(!fs::exists(out + "/summary.csv"));

  // A new model after shard 0 ran: shard 1 of the new split does not match shard 0's plan.
  put_sample(in / "d3k.ply", 3000);
  CHECK(batch_shard(in.string(), out, "1/2").exit_code >= 0);
  const Ran stale = run_gravifix({"merge", out});
  INFO(stale.err);
  CHECK(stale.exit_code == 5);
  CHECK_THAT(stale.err, Contains("the shards split different collections"));
  CHECK(!fs::exists(out + "/summary.csv"));
  // Shard 0 again: the same collection on both sides, and the merge is whole.
  CHECK(batch_shard(in.string(), out, "0/2").exit_code >= 0);
  const Ran fixed = run_gravifix({"merge", out});
  INFO(fixed.err);
  CHECK(fixed.exit_code == 0);
  CHECK(fs::exists(out + "/summary.csv"));
}
