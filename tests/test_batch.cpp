// `gravifix batch` and `gravifix merge`, run as processes (GRAVIFIX_BINARY) on a collection built in
// a temporary folder: real scans from ../shared/data (generated stand-ins when it is absent), a
// point cloud, a mesh of 12 shells, a corrupt file, an empty file, an ascii scan and nested folders.
// Checked: every row's outcome and reason, the totals, a rerun that does nothing, a batch killed
// midway and resumed (outputs identical to an uninterrupted batch), crashes and time-outs of
// children, and two shards run at once by GNU parallel and merged (equal to one unsharded run).
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

// The rows are read back by the same parser (gravifix_batch) that `batch` and `merge` use.
#include "batch/csv.hpp"
#include "batch/row.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/status_string.hpp"
#include "stream/ply_writer.hpp"
#include "shared_data.hpp"
#include "gravifix_process.hpp"
#include "test_util.hpp"

using Catch::Matchers::Contains;
using gravifix::batch::BatchRow;

extern char** environ;

namespace {

namespace fs = std::filesystem;

// Small models and one cheap level, so the whole file stays fast; --no-timings so tables of two
// batches compare byte for byte.
const std::vector<std::string> kBatchOptions = {"--targets", "1000", "--min-vertices", "1000", "--no-timings",
                                                "--memory-budget", "1G"};

using Finished = gftest::GravifixRun;
using gftest::exit_code_of;
using gftest::start_gravifix;

Finished batch(const std::string& in, const std::string& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"batch", in, "--out", out};
  args.insert(args.end(), kBatchOptions.begin(), kBatchOptions.end());
  args.insert(args.end(), extra.begin(), extra.end());
  return gftest::run_gravifix(args);
}

/// A mesh of `n` separate tetrahedra: `n` shells, nothing else wrong.
gravifix::IndexedMesh tetrahedra(int n) {
  gravifix::IndexedMesh m;
  for (int k = 0; k < n; ++k) {
    const double x = 3.0 * k;
    m.positions.insert(m.positions.end(), {x, 0, 0, x + 1, 0, 0, x, 1, 0, x, 0, 1});
    const uint32_t b = uint32_t(4 * k);
    m.triangles.insert(m.triangles.end(), {b, b + 2, b + 1, b, b + 1, b + 3, b, b + 3, b + 2, b + 1, b + 2, b + 3});
  }
  return m;
}

bool have_shared_data() { return gftest::shared_folder_present(); }

/// The real scan `shared` when ../shared/data exists, else a generated sample of about `faces` (so
/// the tests that compare two batches still run; the row-by-row expectations need the real ones).
void put_scan(const fs::path& to, const std::string& shared, uint64_t faces) {
  fs::create_directories(to.parent_path());
  if (have_shared_data()) {
    fs::copy_file(gftest::shared_file(shared), to);
    return;
  }
  WARN("shared data absent: " << to.filename() << " is a generated sample");
  gravifix::ScanSampleOptions o = gravifix::scan_sample_options_for_faces(faces);
  o.defects = false;
  gravifix::write_ply(to.string(), gravifix::make_scan_sample(o));
}

void build_collection(const fs::path& in) {
  put_scan(in / "gargo.ply", "3dhop/gargo.ply", 50000);
  put_scan(in / "many_small_holes.ply", "meshlab_sample/many_small_holes.ply", 3500);
  put_scan(in / "ascii" / "laurana500.ply", "meshlab_sample/laurana500.ply", 500);
  put_scan(in / "nested" / "deeper" / "screwdriver.ply", "meshlab_sample/screwdriver.ply", 13000);
  gravifix::ScanSampleOptions sample = gravifix::scan_sample_options_for_faces(60000);  // with its defects
  gravifix::write_ply((in / "nested" / "sample60k.ply").string(), gravifix::make_scan_sample(sample));
  fs::copy_file(gftest::data_file("point_cloud.ply"), in / "point_cloud.ply");
  gravifix::write_ply((in / "twelve_shells.ply").string(), tetrahedra(12));
  const std::string whole = gftest::read_bytes((in / "gargo.ply").string());
  gftest::write_bytes((in / "corrupt.ply").string(), whole.substr(0, whole.size() / 3));
  gftest::write_bytes((in / "empty.ply").string(), "");
}

std::map<std::string, BatchRow> rows_by_path(const std::string& csv_file) {
  std::map<std::string, BatchRow> rows;
  for (auto& r : gravifix::batch::parse_rows_csv(gftest::read_bytes(csv_file), csv_file)) rows[r.path] = r;
  return rows;
}

/// The row of `path` has this outcome and cause, and its reason contains `reason_part`.
void check_row(const std::map<std::string, BatchRow>& rows, const std::string& path, const std::string& outcome,
               const std::string& cause, const std::string& reason_part = "") {
  INFO(path);
  REQUIRE(rows.count(path));
  const BatchRow& r = rows.at(path);
  CHECK(r.outcome == outcome);
  CHECK(r.cause == cause);
  CHECK_THAT(r.reason, Contains(reason_part));
}

/// "  needed cleaning    3" lines of the totals block on stdout.
std::map<std::string, uint64_t> totals_of(const std::string& out) {
  std::map<std::string, uint64_t> totals;
  std::size_t at = out.find("totals:\n");
  REQUIRE(at != std::string::npos);
  std::istringstream lines(out.substr(at + 8));
  for (std::string line; std::getline(lines, line);) {
    const std::size_t last_space = line.find_last_of(' ');
    std::string label = line.substr(0, last_space);
    label.erase(0, label.find_first_not_of(' '));
    label.erase(label.find_last_not_of(' ') + 1);
    totals[label] = std::stoull(line.substr(last_space + 1));
  }
  return totals;
}

/// Every file and folder under `root`, relative, sorted (hidden ones too).
std::vector<std::string> tree(const fs::path& root) {
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(root)) names.push_back(fs::relative(e.path(), root).string());
  std::sort(names.begin(), names.end());
  return names;
}

/// Files whose bytes differ from run to run by design: logs with times, the captured progress, and
/// the records (which keep the durations).
bool varies_by_design(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.ends_with(".log") || name.ends_with(".log.jsonl") || name.ends_with(".stderr") ||
         name == ".batch-row.csv" || name.ends_with(".lock");
}

/// The uninterrupted batch every other test compares with, made once.
struct Reference {
  gftest::TempDir dir;
  std::string in = dir.file("in"), out = dir.file("out");
  Finished run;
  Reference() {
    build_collection(in);
    const auto t0 = std::chrono::steady_clock::now();
    run = batch(in, out, {"--jobs", "2"});
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  double seconds = 0;
};

const Reference& reference() {
  static Reference r;
  return r;
}

void check_same_outputs(const std::string& a, const std::string& b) {
  REQUIRE(tree(a) == tree(b));
  for (const auto& rel : tree(a)) {
    const fs::path pa = fs::path(a) / rel, pb = fs::path(b) / rel;
    if (!fs::is_regular_file(pa)) continue;
    INFO(rel);
    if (varies_by_design(pa)) {
      if (pa.filename() == ".batch-row.csv")  // the same row, apart from durations
        CHECK(gravifix::batch::rows_csv(gravifix::batch::parse_rows_csv(gftest::read_bytes(pa), rel), {false, true}) ==
              gravifix::batch::rows_csv(gravifix::batch::parse_rows_csv(gftest::read_bytes(pb), rel), {false, true}));
      continue;
    }
    CHECK(gftest::read_bytes(pa.string()) == gftest::read_bytes(pb.string()));
  }
}

/// Starts a batch of one child at a time over `in` (stdout is dropped, stderr goes to `err`) and
/// returns once its stderr shows `marker`.
pid_t start_batch_until(const std::string& in, const std::string& out, const std::string& err,
                        const std::string& marker) {
  std::vector<std::string> args = {"batch", in, "--out", out, "--jobs", "1"};
  args.insert(args.end(), kBatchOptions.begin(), kBatchOptions.end());
  const pid_t pid = start_gravifix(args, "/dev/null", err);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (gftest::read_bytes(err).find(marker) == std::string::npos) {
    REQUIRE(std::chrono::steady_clock::now() < deadline);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return pid;
}

/// Processes whose command line mentions `text` (children left behind would show here).
std::vector<std::string> processes_mentioning(const std::string& text) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos || name == std::to_string(getpid())) continue;
    std::string cmdline;
    try {
      cmdline = gftest::read_bytes((e.path() / "cmdline").string());
    } catch (const std::exception&) {
      continue;
    }
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find(text) != std::string::npos) found.push_back(name + ": " + cmdline);
  }
  return found;
}

}  // namespace

TEST_CASE("batch: every model gets its row, outcome and reason; the totals; the model folders", "[batch]") {
  const Reference& ref = reference();
  INFO("stdout:\n" << ref.run.out << "\nstderr:\n" << ref.run.err);
  CHECK(ref.run.exit_code == 4);  // the corrupt and the empty file failed; the others went on
  WARN("uninterrupted batch over the test collection: " << ref.seconds << " s");
  if (!have_shared_data()) return;  // the row-by-row checks need the real scans

  const auto rows = rows_by_path(ref.out + "/summary.csv");
  std::vector<std::string> paths;
  for (const auto& [p, r] : rows) paths.push_back(p);
  CHECK(paths == std::vector<std::string>{"ascii/laurana500.ply", "corrupt.ply", "empty.ply", "gargo.ply",
                                          "many_small_holes.ply", "nested/deeper/screwdriver.ply",
                                          "nested/sample60k.ply", "point_cloud.ply", "twelve_shells.ply"});
  for (const char* done : {"ascii/laurana500.ply", "gargo.ply", "many_small_holes.ply",
                           "nested/deeper/screwdriver.ply", "nested/sample60k.ply"}) {
    check_row(rows, done, "done", "");
    const BatchRow& r = rows.at(done);
    const gravifix::StatusString s = gravifix::parse_status_string(r.status);
    CHECK(s.get("result") == "clean");
    CHECK(r.input_hash.size() == 16);
    // The model's folder holds the run's outputs, its captured stderr and the record.
    const fs::path folder = fs::path(ref.out) / fs::path(done).replace_extension();
    const std::string stem = fs::path(done).stem().string();
    for (const std::string file : {"_clean.ply", ".log", ".log.jsonl", ".status", ".stderr"})
      CHECK(fs::is_regular_file(folder / (stem + file)));
    CHECK(fs::is_regular_file(folder / ".batch-row.csv"));
    CHECK(gftest::read_bytes((folder / (stem + ".status")).string()) == r.status + "\n");
  }
  CHECK(rows.at("ascii/laurana500.ply").encoding == "ascii");
  CHECK(rows.at("nested/deeper/screwdriver.ply").encoding == "binary_big_endian");
  CHECK(rows.at("nested/sample60k.ply").needs_cleaning == "yes");
  CHECK(gravifix::parse_status_string(rows.at("nested/sample60k.ply").status).before_after("shells") ==
        std::pair<uint64_t, uint64_t>{2, 1});
  CHECK(fs::is_regular_file(fs::path(ref.out) / "gargo" / "gargo_1K.ply"));

  check_row(rows, "point_cloud.ply", "skipped", "point_cloud", "point cloud");
  check_row(rows, "twelve_shells.ply", "skipped", "too_many_shells", "12 shells (identical coordinates welded), more than 10");
  check_row(rows, "corrupt.ply", "failed", "unreadable", "corrupt.ply: byte");  // the reader's message
  CHECK_THAT(rows.at("corrupt.ply").reason, Contains("shorter"));
  check_row(rows, "empty.ply", "failed", "unreadable", "empty.ply: header line 1: empty file");
  // A skipped or unreadable model's folder holds its record only.
  CHECK(tree(fs::path(ref.out) / "twelve_shells") == std::vector<std::string>{".batch-row.csv"});

  const auto totals = totals_of(ref.run.out);
  CHECK(totals.at("models") == 9);
  CHECK(totals.at("done") == 5);
  CHECK(totals.at("skipped") == 2);
  CHECK(totals.at("failed") == 2);
  CHECK(totals.at("unreadable") == 2);
  CHECK(totals.at("point clouds") == 1);
  CHECK(totals.at("too many shells") == 1);
  CHECK(totals.at("usable") == 5);
  CHECK(totals.at("needed cleaning") == 3);  // many_small_holes (nmV), laurana500 (unreferenced), sample
  CHECK(totals.at("fixed") == 3);
  CHECK(totals.at("simplified") == 4);  // laurana500 is under --min-vertices
  const std::string json = gftest::read_bytes(ref.out + "/summary.json");
  CHECK_THAT(json, Contains("\"totals\": {\"models\": 9, \"done\": 5"));
  CHECK_THAT(json, Contains("\"path\": \"nested/sample60k.ply\""));
  // --no-timings: no column varies from run to run.
  CHECK_THAT(gftest::read_bytes(ref.out + "/summary.csv"), !Contains("seconds"));
  // Nothing half-written, no staging folders left.
  for (const auto& name : tree(ref.out)) CHECK_THAT(name, !Contains(".tmp"));
  CHECK(tree(fs::path(ref.out) / ".batch-work") == std::vector<std::string>{"all.lock"});
}

TEST_CASE("batch: a triangle soup (every face with its own corners) is one surface, not skipped", "[batch]") {
  // An STL converted to PLY: 600 faces, 1800 vertices, 600 shells as written, 1 once welded.
  gravifix::ScanSampleOptions o;
  o.rows = 10, o.cols = 30, o.defects = false;
  const gravifix::IndexedMesh m = gravifix::make_scan_sample(o);
  gravifix::IndexedMesh soup;
  for (uint32_t v : m.triangles) {
    soup.positions.insert(soup.positions.end(), &m.positions[3 * std::size_t(v)], &m.positions[3 * std::size_t(v)] + 3);
    soup.triangles.push_back(static_cast<uint32_t>(soup.triangles.size()));
  }
  REQUIRE(soup.face_count() > 10);
  gftest::TempDir dir;
  fs::create_directories(dir.file("in"));
  gravifix::write_ply(dir.file("in") + "/soup.ply", soup);
  const Finished run = batch(dir.file("in"), dir.file("out"));
  INFO("stderr:\n" << run.err);
  const auto rows = rows_by_path(dir.file("out") + "/summary.csv");
  check_row(rows, "soup.ply", "done", "");
  CHECK(rows.at("soup.ply").shells == std::to_string(soup.face_count()));
  // run counts the input after welding (docs/run.md): one shell in, one out, clean.
  const gravifix::StatusString st = gravifix::parse_status_string(rows.at("soup.ply").status);
  CHECK(st.before_after("shells") == std::pair<uint64_t, uint64_t>{1, 1});
  CHECK(st.get("result") == "clean");
  // A rerun decides its skip rules again from the records: they keep the welded count (the rerun
  // counted 600 shells, skipped the soup as too_many_shells and removed its outputs).
  const Finished again = batch(dir.file("in"), dir.file("out"));
  INFO("rerun stderr:\n" << again.err);
  const auto rerun = rows_by_path(dir.file("out") + "/summary.csv");
  check_row(rerun, "soup.ply", "done", "");
  CHECK(rerun.at("soup.ply").status == rows.at("soup.ply").status);
  CHECK(fs::exists(dir.file("out") + "/soup/soup_clean.ply"));
  // A record from an older build has no welded count: its rerun keeps the model too.
  const std::string record = dir.file("out") + "/soup/.batch-row.csv";
  std::vector<gravifix::batch::CsvRecord> cells = gravifix::batch::parse_csv(gftest::read_bytes(record), record);
  REQUIRE(cells.size() == 2);
  const auto col = std::find(cells[0].begin(), cells[0].end(), "welded_shells");
  REQUIRE(col != cells[0].end());
  const auto at = col - cells[0].begin();
  std::string legacy;
  for (auto& row : cells) {
    row.erase(row.begin() + at);
    legacy += gravifix::batch::csv_line(row);
  }
  gftest::write_bytes(record, legacy);
  const Finished third = batch(dir.file("in"), dir.file("out"));
  INFO("third run stderr:\n" << third.err);
  check_row(rows_by_path(dir.file("out") + "/summary.csv"), "soup.ply", "done", "");
  CHECK(fs::exists(dir.file("out") + "/soup/soup_clean.ply"));
}

TEST_CASE("batch: a rerun does no work and says so; a changed input is redone, a copied one is not", "[batch]") {
  const Reference& ref = reference();
  gftest::TempDir dir;
  const std::string in = dir.file("in"), out = dir.file("out");
  fs::copy(ref.in, in, fs::copy_options::recursive);  // new modification times: the hashes decide
  fs::copy(ref.out, out, fs::copy_options::recursive);
  const auto clean_time = fs::last_write_time(out + "/gargo/gargo_clean.ply");

  const auto t0 = std::chrono::steady_clock::now();
  const Finished again = batch(in, out);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WARN("rerun with nothing to do (hashing every input): " << seconds << " s");
  INFO("stderr:\n" << again.err);
  CHECK_THAT(again.err, Contains("nothing to do"));
  CHECK_THAT(again.err, !Contains("diagnosing"));
  CHECK(gftest::read_bytes(out + "/summary.csv") == gftest::read_bytes(ref.out + "/summary.csv"));
  CHECK(fs::last_write_time(out + "/gargo/gargo_clean.ply") == clean_time);

  // A smaller budget that every model's reservation (at least 256 MiB) now reaches: a run's clusters
  // follow its budget, so every done model is run again; a larger one changes nothing.
  CHECK_THAT(batch(in, out, {"--memory-budget", "2G"}).err, Contains("nothing to do"));
  const Finished smaller = batch(in, out, {"--memory-budget", "200M"});
  CHECK_THAT(smaller.err, Contains("diagnosing 5 of 9 models"));
  CHECK(rows_by_path(out + "/summary.csv").at("gargo.ply").run_memory == 200u << 20);
  batch(in, out);  // back to the reference's budget: done again with 256 MiB each

  // A skip rule changed: decided again from the records' diagnoses, nothing is diagnosed again and
  // only the model no longer skipped is run; restored, it is skipped again and its outputs go.
  const auto gargo_time = fs::last_write_time(out + "/gargo/gargo_clean.ply");
  const Finished more_shells = batch(in, out, {"--max-shells", "20"});
  INFO("stderr with --max-shells 20:\n" << more_shells.err);
  CHECK_THAT(more_shells.err, !Contains("diagnosing") && Contains("running 1 model\n"));
  check_row(rows_by_path(out + "/summary.csv"), "twelve_shells.ply", "done", "");
  CHECK(fs::exists(out + "/twelve_shells/twelve_shells_clean.ply"));
  CHECK(fs::last_write_time(out + "/gargo/gargo_clean.ply") == gargo_time);
  CHECK_THAT(batch(in, out).err, !Contains("diagnosing") && !Contains("running"));
  CHECK(gftest::read_bytes(out + "/summary.csv") == gftest::read_bytes(ref.out + "/summary.csv"));
  CHECK(tree(out + "/twelve_shells") == std::vector<std::string>{".batch-row.csv"});

  // Another scan under gargo's name: only that model is diagnosed and run again.
  fs::copy_file(in + "/many_small_holes.ply", in + "/gargo.ply", fs::copy_options::overwrite_existing);
  const Finished changed = batch(in, out);
  INFO("stderr:\n" << changed.err);
  CHECK_THAT(changed.err, Contains("diagnosing 1 of 9 models"));
  const auto rows = rows_by_path(out + "/summary.csv");
  CHECK(rows.at("gargo.ply").outcome == "done");
  CHECK(rows.at("gargo.ply").input_hash == rows.at("many_small_holes.ply").input_hash);
  CHECK(rows.at("gargo.ply").status == rows.at("many_small_holes.ply").status);
}

TEST_CASE("batch: killed midway with SIGKILL, the rerun finishes the rest; outputs equal an uninterrupted run",
          "[batch]") {
  const Reference& ref = reference();
  gftest::TempDir dir;
  const std::string out = dir.file("out"), err = dir.file("stderr");
  // The first model is done: kill the batch while the next one runs.
  const pid_t pid = start_batch_until(ref.in, out, err, ": done (");
  REQUIRE(kill(pid, SIGKILL) == 0);
  CHECK(gftest::end_code_of(pid) == 128 + SIGKILL);
  INFO("stderr of the killed batch:\n" << gftest::read_bytes(err));
  REQUIRE_FALSE(fs::exists(out + "/summary.csv"));  // it did not get to the end
  // Its children died with it (PR_SET_PDEATHSIG): nothing goes on writing into OUT_DIR.
  for (int i = 0; i < 200 && !processes_mentioning(out).empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  CHECK(processes_mentioning(out).empty());

  const Finished resumed = batch(ref.in, out, {"--jobs", "1"});
  INFO("stderr of the rerun:\n" << resumed.err);
  CHECK(resumed.exit_code == 4);
  CHECK_THAT(resumed.err, !Contains("diagnosing 9 of 9"));  // the first model was not redone
  check_same_outputs(ref.out, out);
}

TEST_CASE("batch: Ctrl-C (SIGINT) stops the children, removes their work and exits 130", "[batch]") {
  const Reference& ref = reference();
  gftest::TempDir dir;
  const std::string out = dir.file("out"), err = dir.file("stderr");
  const pid_t pid = start_batch_until(ref.in, out, err, "gravifix batch: running");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // a run child is busy now
  REQUIRE(kill(pid, SIGINT) == 0);
  CHECK(exit_code_of(pid) == 130);
  INFO("stderr:\n" << gftest::read_bytes(err));
  CHECK_THAT(gftest::read_bytes(err), Contains("stopped by SIGINT"));
  CHECK(processes_mentioning(out).empty());  // reaped before the batch exited
  CHECK(tree(out + "/.batch-work") == std::vector<std::string>{"all.lock"});
  CHECK_FALSE(fs::exists(out + "/summary.csv"));
  for (const auto& name : tree(out)) CHECK_THAT(name, !Contains(".tmp"));
}

TEST_CASE("batch: a child that crashes, hangs past the time limit or fails is that model's failure only",
          "[batch]") {
  gftest::TempDir dir;
  const std::string in = dir.file("in"), out = dir.file("out"), fake = dir.file("gravifix-fake");
  fs::create_directories(in);
  for (const char* name : {"abort.ply", "crash.ply", "hang.ply", "ok.ply", "partial.ply"})
    fs::copy_file(gftest::data_file("tetrahedron.ply"), fs::path(in) / name);
  // Stands in for gravifix: misbehaves in `run` on the chosen models, else runs the real one.
  gftest::write_bytes(fake, std::string("#!/bin/sh\n") +
                                "case \"$1 $2\" in\n"
                                "  'run crash.ply') kill -SEGV $$ ;;\n"
                                "  'run hang.ply') exec sleep 60 ;;\n"
                                "  'run abort.ply') echo 'gravifix: internal error: it broke' >&2; exit 3 ;;\n"
                                "  'run partial.ply') '" GRAVIFIX_BINARY "' \"$@\"; exit 4 ;;\n"
                                "esac\n"
                                "exec '" GRAVIFIX_BINARY "' \"$@\"\n");
  fs::permissions(fake, fs::perms::owner_all);
  const auto t0 = std::chrono::steady_clock::now();
  const Finished f = batch(in, out, {"--gravifix", fake, "--time-limit", "1.5", "--jobs", "2"});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO("stdout:\n" << f.out << "\nstderr:\n" << f.err);
  CHECK(f.exit_code == 4);
  CHECK(seconds < 10);  // the hanging child was killed at its limit, not waited for
  const auto rows = rows_by_path(out + "/summary.csv");
  check_row(rows, "ok.ply", "done", "");
  check_row(rows, "partial.ply", "done", "partial", "a check still fails");
  check_row(rows, "crash.ply", "failed", "crashed", "run killed by SIGSEGV");
  check_row(rows, "hang.ply", "failed", "timeout", "run timed out after 1.5 s");
  check_row(rows, "abort.ply", "failed", "run_error", "run exit code 3: internal error: it broke");
  CHECK_THAT(gftest::read_bytes(out + "/abort/abort.stderr"), Contains("it broke"));
  CHECK_FALSE(fs::exists(out + "/crash/.batch-row.csv"));  // failed runs leave no record: retried

  // With the real gravifix the failed ones are retried, the settled ones are not.
  const Finished retry = batch(in, out);
  INFO("stderr of the retry:\n" << retry.err);
  CHECK(retry.exit_code == 0);
  CHECK_THAT(retry.err, Contains("diagnosing 3 of 5 models"));
  for (const auto& [path, row] : rows_by_path(out + "/summary.csv")) CHECK(row.outcome == "done");
}

TEST_CASE("batch: two shards at once under GNU parallel, merged, equal one unsharded batch", "[batch]") {
  const Reference& ref = reference();
  REQUIRE(std::system("command -v parallel >/dev/null") == 0);  // Debian package `parallel` (install-deps.sh)
  gftest::TempDir dir;
  const std::string out = dir.file("out");
  std::string options;
  for (const auto& o : kBatchOptions) options += " " + o;
  // The command line of docs/scale-out.md: one shard per job, all writing into one OUT_DIR.
  const std::string cmd = "parallel --will-cite --halt never '" GRAVIFIX_BINARY "' batch '" + ref.in + "' --out '" + out +
                          "' --shard {}/2 --jobs 1" + options + " --quiet ::: 0 1 >'" + dir.file("parallel.out") +
                          "' 2>&1";
  const int status = std::system(cmd.c_str());
  INFO("parallel:\n" << gftest::read_bytes(dir.file("parallel.out")));
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) >= 1);  // a shard with the corrupt or empty file exits 4: parallel counts it
  CHECK(fs::exists(out + "/summary.shard-0-of-2.csv"));
  CHECK(fs::exists(out + "/summary.shard-1-of-2.csv"));
  const std::size_t shard0 = rows_by_path(out + "/summary.shard-0-of-2.csv").size();
  CHECK(shard0 > 0);
  CHECK(shard0 < 9);

  const Finished merged = gftest::run_gravifix({"merge", out});
  INFO("merge stdout:\n" << merged.out << "\nstderr:\n" << merged.err);
  CHECK(merged.exit_code == 0);
  CHECK(gftest::read_bytes(out + "/summary.csv") == gftest::read_bytes(ref.out + "/summary.csv"));
  CHECK(gftest::read_bytes(out + "/summary.json") == gftest::read_bytes(ref.out + "/summary.json"));
  CHECK(totals_of(merged.out) == totals_of(ref.run.out));

  // A shard missing is an error that names it.
  gftest::TempDir half;
  fs::copy_file(out + "/summary.shard-0-of-2.csv", half.file("summary.shard-0-of-2.csv"));
  const Finished incomplete = gftest::run_gravifix({"merge", half.path().string()});
  CHECK(incomplete.exit_code == 5);
  CHECK_THAT(incomplete.err, Contains("missing shard summaries: 1/2"));
}

TEST_CASE("batch: bad command lines exit 1, a missing folder 2", "[batch]") {
  gftest::TempDir dir;
  CHECK(gftest::run_gravifix({"batch"}).exit_code == 1);
  CHECK(gftest::run_gravifix({"batch", dir.path().string()}).exit_code == 1);  // no --out
  CHECK(gftest::run_gravifix({"batch", dir.path().string(), "--out", dir.file("o"), "--shard", "2/2"}).exit_code == 1);
  CHECK(gftest::run_gravifix({"batch", dir.path().string(), "--out", dir.file("o"), "--jobs", "many"}).exit_code == 1);
  const Finished missing = gftest::run_gravifix({"batch", dir.file("nowhere"), "--out", dir.file("o")});
  CHECK(missing.exit_code == 2);
  CHECK_THAT(missing.err, Contains("nowhere"));
  CHECK(gftest::run_gravifix({"merge"}).exit_code == 1);
}
