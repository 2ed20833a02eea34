// What a run does when the world changes under it: the input truncated while it is read, a
// file-size limit, a read-only or vanished output folder. Each case runs `gravifix` as a child
// process (the failures are signals, limits and file systems: a process's business) and checks
// the exit code, the message, what is left on disk, and the child's CPU time and peak memory.
// docs/reliability.md lists every case with the test that checks it.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/statvfs.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/vertex_extent.hpp"
#include "core/errors.hpp"
#include "stream/mapped_file.hpp"
#include "stream/ply_reader.hpp"
#include "stream/ply_writer.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

struct Child {
  pid_t pid = -1;
  std::string err_path;  // the child's stderr
};

struct Finished {
  bool exited = false;
  int code = -1;    // exit code when exited
  int signal = 0;   // the signal that ended it otherwise
  double cpu_seconds = 0;
  uint64_t peak_rss_bytes = 0;
  std::string err;
};

struct ChildSetup {
  std::map<std::string, std::string> env;
  rlim_t file_size_limit = RLIM_INFINITY;  // RLIMIT_FSIZE, bytes
  bool unprivileged = false;               // run as nobody when the tests run as root
};

// Starts `gravifix ARGS...`, stdout to /dev/null, stderr to `err_path`.
Child spawn(const std::vector<std::string>& args, const std::string& err_path, const ChildSetup& setup = {}) {
  std::fflush(stdout);
  std::fflush(stderr);
  Child c;
  c.err_path = err_path;
  c.pid = fork();
  if (c.pid == 0) {
    for (const auto& [k, v] : setup.env) ::setenv(k.c_str(), v.c_str(), 1);
    if (setup.file_size_limit != RLIM_INFINITY) {
      rlimit l{setup.file_size_limit, setup.file_size_limit};
      ::setrlimit(RLIMIT_FSIZE, &l);
    }
    // Root writes into any folder: a read-only folder is read-only to everyone else.
    if (setup.unprivileged && ::geteuid() == 0 && (::setgid(65534) != 0 || ::setuid(65534) != 0)) _exit(126);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(GRAVIFIX_BINARY));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (!std::freopen("/dev/null", "w", stdout) || !std::freopen(err_path.c_str(), "w", stderr)) _exit(125);
    execv(GRAVIFIX_BINARY, argv.data());
    _exit(127);
  }
  return c;
}

Finished wait_for(const Child& c) {
  int status = 0;
  rusage u{};
  REQUIRE(wait4(c.pid, &status, 0, &u) == c.pid);
  Finished f;
  f.exited = WIFEXITED(status);
  if (f.exited) f.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) f.signal = WTERMSIG(status);
  f.cpu_seconds = double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  f.peak_rss_bytes = uint64_t(u.ru_maxrss) * 1024;
  f.err = gftest::read_bytes(c.err_path);
  return f;
}

// Waits (up to 60 s) for a paused run's "<go>.paused" marker (pipeline/test_pause.hpp).
void wait_paused(const std::string& go) {
  for (int i = 0; i < 6000 && !fs::exists(go + ".paused"); ++i) ::usleep(10000);
  REQUIRE(fs::exists(go + ".paused"));
}

std::set<std::string> listing(const std::string& dir) {
  std::set<std::string> s;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) s.insert(e.path().filename().string());
  return s;
}

// The scan sample at about `faces` faces, written with float coordinates (little endian).
void write_sample(const std::string& path, uint64_t faces) {
  gravifix::write_ply(path, gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(faces)));
}

// Bounds for every bad-input case here: a failure is found and reported, not worked around at
// length. CPU time (all threads), not wall time: a loaded machine stretches only the latter.
// Defaults for inputs of at most 20K faces, scaled for a Debug or sanitizer build.
void check_bounded(const Finished& f, double cpu_seconds = 5, uint64_t mib = 300) {
  INFO("child: " << f.cpu_seconds << " CPU s, peak " << f.peak_rss_bytes / (1 << 20) << " MiB");
  CHECK(f.cpu_seconds < cpu_seconds * gftest::kBuildSlowdown);
  CHECK(f.peak_rss_bytes < ((mib * gftest::kBuildBloat) << 20));
}

}  // namespace

TEST_CASE("reliability: a mapping read past its file's new end reads zeros and reports the change", "[reliability]") {
  gftest::TempDir tmp;
  const std::string path = tmp.file("shrinks.bin");
  gftest::write_bytes(path, std::string(64 * 4096, 'x'));
  gravifix::MappedFile f(path);
  REQUIRE(f.size() == 64 * 4096);
  CHECK_NOTHROW(f.check_unchanged());
  fs::resize_file(path, 4096);
  // Without the watch this read is a SIGBUS that ends the test binary.
  CHECK(f.data()[40 * 4096] == '\0');
  CHECK(f.data()[100] == 'x');  // the page still in the file is the file's
  CHECK_THROWS_AS(f.check_unchanged(), gravifix::InputChangedError);
  try {
    f.check_unchanged();
  } catch (const gravifix::InputChangedError& e) {
    CHECK_THAT(e.what(), Catch::Contains(path) && Catch::Contains("the input changed while it was being read"));
  }
}

TEST_CASE("reliability: a file modified or replaced after it was mapped is reported as changed", "[reliability]") {
  gftest::TempDir tmp;
  const std::string path = tmp.file("replaced.bin");
  gftest::write_bytes(path, std::string(8192, 'x'));
  gravifix::MappedFile f(path);
  gftest::write_bytes(tmp.file("new.bin"), std::string(8192, 'y'));
  fs::rename(tmp.file("new.bin"), path);  // same size, another inode
  CHECK_THROWS_AS(f.check_unchanged(), gravifix::InputChangedError);
}

TEST_CASE("reliability: run on an input truncated under it stops with exit 2, naming the file, leaving nothing",
          "[reliability]") {
  // Paused after the partition (at the clusters, which read vertices from the mapping) or after
  // the clusters (at the stitch, which reads them again to write the clean mesh).
  const std::string stage = GENERATE(as<std::string>{}, "clusters", "band and stitch");
  INFO("truncated at the start of " << stage);
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out"), go = tmp.file("go");
  write_sample(in, 20000);
  const uint64_t bytes = fs::file_size(in);
  const Child c = spawn({"run", in, "--out", out, "--cluster-faces", "3000", "--targets", "5000", "--min-vertices", "100",
                         "--quiet"},
                        tmp.file("err.txt"), {{{"GRAVIFIX_TEST_PAUSE_AT", stage}, {"GRAVIFIX_TEST_PAUSE_FILE", go}}});
  wait_paused(go);
  fs::resize_file(in, bytes / 3);  // the vertex records past the first third are gone
  gftest::write_bytes(go, "");
  const Finished f = wait_for(c);
  INFO("stderr: " << f.err);
  CHECK(f.exited);
  CHECK(f.signal == 0);
  CHECK(f.code == 2);
  CHECK_THAT(f.err, Catch::Contains(in) && Catch::Contains("the input changed while it was being read"));
  INFO("left: " << Catch::Detail::stringify(listing(out)));
  CHECK(listing(out).empty());  // no chunk folder, no temporary, no output made from a changed input
  check_bounded(f);
}

TEST_CASE("reliability: a file-size limit (EFBIG) stops run with exit 2, removes its temporaries, keeps the old output",
          "[reliability]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out");
  write_sample(in, 20000);
  // A good earlier result in the output folder.
  const Finished first = wait_for(spawn({"run", in, "--out", out, "--targets", "5000", "--min-vertices", "100", "--quiet"},
                                        tmp.file("err0.txt")));
  REQUIRE(first.code == 0);
  const std::string good = gftest::read_bytes(out + "/scan_clean.ply");
  const std::set<std::string> before = listing(out);
  // Smaller than the clean mesh: its write fails (SIGXFSZ would end the process; it is ignored).
  ChildSetup limit;
  limit.file_size_limit = good.size() / 2;
  const Finished f = wait_for(spawn({"run", in, "--out", out, "--targets", "5000", "--min-vertices", "100", "--quiet"},
                                    tmp.file("err.txt"), limit));
  INFO("stderr: " << f.err);
  CHECK(f.signal == 0);
  CHECK(f.code == 2);
  // The first write past the limit names its file: a chunk file or an output.
  CHECK_THAT(f.err, Catch::Contains(out + "/") && Catch::Contains("File too large"));
  CHECK(listing(out) == before);  // no temporary left, nothing new
  CHECK(gftest::read_bytes(out + "/scan_clean.ply") == good);
  check_bounded(f);
}

TEST_CASE("reliability: a read-only output folder is refused with exit 2 and left as it was", "[reliability]") {
  gftest::TempDir tmp;
  fs::permissions(tmp.path(), fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                                  fs::perms::others_read | fs::perms::others_exec);
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out");
  write_sample(in, 5000);
  fs::permissions(in, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read);
  fs::create_directories(out);
  gftest::write_bytes(out + "/scan_clean.ply", "an earlier result");
  fs::permissions(out, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read | fs::perms::group_exec |
                           fs::perms::others_read | fs::perms::others_exec);
  const std::string err = tmp.file("err.txt");
  gftest::write_bytes(err, "");
  fs::permissions(err, fs::perms::all);  // the unprivileged child writes its stderr there
  ChildSetup nobody;
  nobody.unprivileged = true;
  const Finished f = wait_for(spawn({"run", in, "--out", out, "--quiet"}, err, nobody));
  fs::permissions(out, fs::perms::owner_all);
  INFO("stderr: " << f.err);
  CHECK(f.code == 2);
  CHECK_THAT(f.err, Catch::Contains(out) && Catch::Contains("Permission denied"));
  CHECK(listing(out) == std::set<std::string>{"scan_clean.ply"});
  CHECK(gftest::read_bytes(out + "/scan_clean.ply") == "an earlier result");
  check_bounded(f);
}

TEST_CASE("reliability: the output folder removed during a run stops it with exit 2, recreating nothing",
          "[reliability]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out"), go = tmp.file("go");
  write_sample(in, 20000);
  const Child c = spawn({"run", in, "--out", out, "--cluster-faces", "3000", "--targets", "5000", "--min-vertices", "100",
                         "--quiet"},
                        tmp.file("err.txt"), {{{"GRAVIFIX_TEST_PAUSE_AT", "band and stitch"}, {"GRAVIFIX_TEST_PAUSE_FILE", go}}});
  wait_paused(go);
  fs::remove_all(out);  // with the chunk folder in it
  gftest::write_bytes(go, "");
  const Finished f = wait_for(c);
  INFO("stderr: " << f.err);
  CHECK(f.signal == 0);
  CHECK(f.code == 2);
  CHECK_THAT(f.err, Catch::Contains(out));
  CHECK_FALSE(fs::exists(out));
  check_bounded(f);
}

namespace {

const std::vector<std::string> kRunArgs = {"--cluster-faces", "2000", "--targets", "3000", "--min-vertices", "100", "--quiet"};

std::vector<std::string> run_args(const std::string& in, const std::string& out) {
  std::vector<std::string> a = {"run", in, "--out", out};
  a.insert(a.end(), kRunArgs.begin(), kRunArgs.end());
  return a;
}

// The outputs whose bytes a rerun must reproduce (the logs hold times).
std::map<std::string, std::string> outputs(const std::string& dir) {
  std::map<std::string, std::string> m;
  for (const std::string& n : listing(dir))
    if (n.ends_with(".ply") || n.ends_with(".status")) m[n] = gftest::read_bytes(dir + "/" + n);
  return m;
}

bool has_temporary(const std::string& dir) {
  for (const std::string& n : listing(dir))
    if (n.find(".tmp.") != std::string::npos || n.find(".gravifix-run.") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("reliability: a run killed with SIGKILL at each stage, then rerun, gives the uninterrupted outputs and no temporary",
          "[reliability]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), ref = tmp.file("ref");
  write_sample(in, 8000);
  REQUIRE(wait_for(spawn(run_args(in, ref), tmp.file("err_ref.txt"))).code == 0);
  const auto expected = outputs(ref);
  REQUIRE(expected.size() == 3);  // clean mesh, one level, status
  const std::set<std::string> expected_names = listing(ref);
  for (const std::string stage : {"partition", "clusters", "band and stitch", "verify", "simplify", "measure error"}) {
    INFO("killed at the start of " << stage);
    const std::string out = tmp.file("out " + stage), go = tmp.file("go " + stage);
    const Child c = spawn(run_args(in, out), tmp.file("err.txt"),
                          {{{"GRAVIFIX_TEST_PAUSE_AT", stage}, {"GRAVIFIX_TEST_PAUSE_FILE", go}}});
    wait_paused(go);
    ::kill(c.pid, SIGKILL);
    const Finished killed = wait_for(c);
    REQUIRE(killed.signal == SIGKILL);
    CHECK(has_temporary(out));  // what this is about: the dead run left its chunk folder
    const Finished again = wait_for(spawn(run_args(in, out), tmp.file("err2.txt")));
    INFO("stderr: " << again.err);
    CHECK(again.code == 0);
    CHECK(listing(out) == expected_names);
    CHECK(outputs(out) == expected);
    CHECK(gftest::read_bytes(out + "/scan.log").find("temporaries of runs that are gone") != std::string::npos);
  }
}

TEST_CASE("reliability: a run leaves the temporaries of a living run in the same folder alone", "[reliability]") {
  gftest::TempDir tmp;
  const std::string a = tmp.file("a.ply"), b = tmp.file("b.ply"), out = tmp.file("out"), go = tmp.file("go");
  write_sample(a, 8000);
  write_sample(b, 4000);
  const Child first = spawn(run_args(a, out), tmp.file("err_a.txt"),
                            {{{"GRAVIFIX_TEST_PAUSE_AT", "band and stitch"}, {"GRAVIFIX_TEST_PAUSE_FILE", go}}});
  wait_paused(go);
  REQUIRE(has_temporary(out));
  const Finished second = wait_for(spawn(run_args(b, out), tmp.file("err_b.txt")));
  CHECK(second.code == 0);
  const auto names = listing(out);
  CHECK(std::any_of(names.begin(), names.end(), [](const std::string& n) { return n.starts_with(".a.gravifix-run."); }));
  gftest::write_bytes(go, "");
  const Finished f = wait_for(first);
  INFO("stderr: " << f.err);
  CHECK(f.code == 0);
  CHECK_FALSE(has_temporary(out));
  CHECK(listing(out).count("a_clean.ply") == 1);
  CHECK(listing(out).count("b_clean.ply") == 1);
}

namespace {

// The scan sample (about `faces` faces, colours, float or double coordinates) with a header that
// declares its vertex properties in another order: the records are then read `shift` colour bytes
// off, as a file whose header does not match its data is. Made with the project's own writer.
std::string misread_sample(const std::string& path, uint64_t faces, bool double_precision, int shift) {
  gravifix::IndexedMesh m = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(faces));
  m.double_precision = double_precision;
  gravifix::write_ply(path, m);
  std::string bytes = gftest::read_bytes(path);
  const std::string t = double_precision ? "double" : "float";
  const std::string xyz = "property " + t + " x\nproperty " + t + " y\nproperty " + t + " z\n";
  const char* colour[4] = {"property uchar red\n", "property uchar green\n", "property uchar blue\n",
                           "property uchar alpha\n"};
  std::string declared = xyz, moved;
  for (int k = 0; k < 4; ++k) declared += colour[k];
  for (int k = 0; k < shift; ++k) moved += colour[k];
  moved += xyz;
  for (int k = shift; k < 4; ++k) moved += colour[k];
  const auto at = bytes.find(declared);
  REQUIRE(at != std::string::npos);
  bytes.replace(at, declared.size(), moved);
  gftest::write_bytes(path, bytes);
  return path;
}

// `n` triangles whose boxes all overlap and most of which cross each other (a triangle soup:
// within the robust extent, so not a misread), written as a PLY.
std::string soup_file(const std::string& path, uint32_t n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  gravifix::IndexedMesh m;
  for (uint32_t i = 0; i < n; ++i) {
    m.positions.insert(m.positions.end(), {-1.0, -1.0 + u(rng) * 0.1, u(rng), 1.0, 1.0 + u(rng) * 0.1, u(rng),
                                           u(rng), u(rng), 1.0});
    m.triangles.insert(m.triangles.end(), {3 * i, 3 * i + 1, 3 * i + 2});
  }
  gravifix::write_ply(path, m);
  return path;
}

}  // namespace

TEST_CASE("reliability: the robust extent: a scanner's rim outlier is far but no misread; a flat scan is one scan",
          "[reliability]") {
  gravifix::IndexedMesh m;
  for (int j = 0; j <= 20; ++j)
    for (int i = 0; i <= 20; ++i) m.positions.insert(m.positions.end(), {double(i), double(j), 0.0});
  gravifix::VertexExtent e = gravifix::measure_vertex_extent(m);
  CHECK(e.finite == 441);
  CHECK(e.far == 0);  // z is flat: its box takes the spread of x and y
  m.positions[0] = 1e10;
  e = gravifix::measure_vertex_extent(m);
  CHECK(e.far == 1);
  CHECK_FALSE(e.misread());
  for (int v = 0; v < 40; ++v) m.positions[3 * v + 2] = (v % 2 ? 1 : -1) * std::pow(10.0, 5 + v % 30);
  e = gravifix::measure_vertex_extent(m);
  CHECK(e.far == 40);
  CHECK(e.misread());
  CHECK_THAT(gravifix::misread_message("s.ply", e), Catch::Contains("s.ply: 40 of 441 vertices") &&
                                                         Catch::Contains("probably misread"));
}

TEST_CASE("reliability: vertex records read off their layout are reported by diagnose and refused by clean and run, in "
          "bounded time and memory",
          "[reliability]") {
  // 4.6K faces read one byte off took `clean` 13 s and 450 MB before, and `diagnose
  // --intersections` 9.6 s to count 1.77M pairs (float, shift 1).
  const bool double_precision = GENERATE(false, true);
  const int shift = GENERATE(1, 2, 3);
  INFO((double_precision ? "double" : "float") << " coordinates read " << shift << " bytes off");
  gftest::TempDir tmp;
  const std::string in = misread_sample(tmp.file("off.ply"), 4600, double_precision, shift);
  const Finished d = wait_for(spawn({"diagnose", "--intersections", "--json", in}, tmp.file("err_d.txt")));
  CHECK(d.code == 0);  // the file is read: what it holds is reported
  check_bounded(d, 2, 200);
  const Finished c = wait_for(spawn({"clean", in, "-o", tmp.file("c.ply"), "--quiet"}, tmp.file("err_c.txt")));
  INFO("clean: " << c.err);
  CHECK(c.code == 2);
  CHECK_THAT(c.err, Catch::Contains(in) && Catch::Contains("vertex records were probably misread"));
  CHECK_FALSE(fs::exists(tmp.file("c.ply")));
  check_bounded(c, 2, 200);
  const Finished r = wait_for(spawn({"run", in, "--out", tmp.file("out"), "--quiet"}, tmp.file("err_r.txt")));
  INFO("run: " << r.err);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains(in) && Catch::Contains("vertex records were probably misread"));
  CHECK(listing(tmp.file("out")).empty());
  check_bounded(r, 2, 200);
}

TEST_CASE("reliability: diagnose --json says which file's vertex records are probably misread, and skips its "
          "intersection count",
          "[reliability]") {
  gftest::TempDir tmp;
  const std::string in = misread_sample(tmp.file("off.ply"), 4600, false, 1);
  const std::string out = tmp.file("d.json");
  REQUIRE(std::system((std::string(GRAVIFIX_BINARY) + " diagnose --intersections --json " + in + " > " + out).c_str()) == 0);
  const std::string j = gftest::read_bytes(out);
  CHECK_THAT(j, Catch::Contains("\"vertex_records_misread\": true"));
  CHECK_THAT(j, Catch::Contains("\"far_vertices\": "));
  CHECK_THAT(j, !Catch::Contains("\"intersection_candidates\""));  // not searched
}

TEST_CASE("reliability: a few vertices decoded far out (fewer than a misread) are cleaned in bounded time and memory",
          "[reliability]") {
  // 16 vertices at 1e5..1e38 in a 5.4K-face sample: they once scaled the intersection search's
  // float boxes so that the scan itself was below a float step (every pair a candidate): 4.4 s
  // in `diagnose --intersections`, 3.6 s and 465 MB in `clean`, 10.6 s in `run`.
  gftest::TempDir tmp;
  gravifix::IndexedMesh m = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(5400));
  const std::size_t nv = m.vertex_count();
  for (std::size_t i = 0; i < 16; ++i) {
    const std::size_t v = (i * 2654435761u) % nv;
    for (int k = 0; k < 3; ++k) m.positions[3 * v + k] = ((i + k) % 2 ? -1.0 : 1.0) * std::pow(10.0, 5 + (7 * i + 11 * k) % 34);
  }
  const std::string in = tmp.file("far.ply");
  gravifix::write_ply(in, m);
  REQUIRE_FALSE(gravifix::measure_vertex_extent(gravifix::read_ply(in).mesh).misread());
  const Finished d = wait_for(spawn({"diagnose", "--intersections", in}, tmp.file("err_d.txt")));
  CHECK(d.code == 0);
  check_bounded(d, 2, 200);
  const Finished c = wait_for(spawn({"clean", in, "-o", tmp.file("c.ply"), "--quiet"}, tmp.file("err_c.txt")));
  INFO("clean: " << c.err);
  CHECK(c.code == 0);
  check_bounded(c, 2, 200);
  const Finished r = wait_for(spawn({"run", in, "--out", tmp.file("out"), "--quiet"}, tmp.file("err_r.txt")));
  INFO("run: " << r.err);
  CHECK(r.code == 0);
  check_bounded(r, 2, 200);
}

TEST_CASE("reliability: a soup of 4,000 crossing triangles: diagnose stops its count at the cap, clean and run refuse it, "
          "in bounded time and memory",
          "[reliability]") {
  // All 8M pairs of boxes overlap and millions of pairs cross: the exact count is quadratic
  // (before the cap: 4,540 such faces took `diagnose --intersections` 21.5 s).
  gftest::TempDir tmp;
  const std::string in = soup_file(tmp.file("soup.ply"), 4000);
  REQUIRE_FALSE(gravifix::measure_vertex_extent(gravifix::read_ply(in).mesh).misread());
  const uint64_t cap = gravifix::intersection_candidate_cap(4000);
  const std::string json = tmp.file("d.json");
  const Finished d = wait_for(spawn({"diagnose", "--intersections", "--json", in}, tmp.file("err_d.txt")));
  CHECK(d.code == 0);
  check_bounded(d, 2, 200);
  REQUIRE(std::system((std::string(GRAVIFIX_BINARY) + " diagnose --intersections --json " + in + " > " + json).c_str()) == 0);
  const std::string j = gftest::read_bytes(json);
  CHECK_THAT(j, Catch::Contains("\"intersecting_pairs\": null"));
  CHECK_THAT(j, Catch::Contains("\"intersections_capped\": true"));
  CHECK_THAT(j, Catch::Contains("\"intersection_candidate_cap\": " + std::to_string(cap)));
  CHECK_THAT(j, Catch::Contains("\"needs_cleaning\": true"));
  const std::string csv = tmp.file("d.csv");
  REQUIRE(std::system((std::string(GRAVIFIX_BINARY) + " diagnose --intersections --csv " + in + " > " + csv).c_str()) == 0);
  CHECK_THAT(gftest::read_bytes(csv), Catch::Contains(",capped,") &&
                                          Catch::Contains("more than " + std::to_string(cap) + " face pairs overlap"));
  const Finished c = wait_for(spawn({"clean", in, "-o", tmp.file("c.ply"), "--quiet"}, tmp.file("err_c.txt")));
  INFO("clean: " << c.err);
  CHECK(c.code == 2);
  CHECK_THAT(c.err, Catch::Contains(in) && Catch::Contains("triangle soup"));
  CHECK_FALSE(fs::exists(tmp.file("c.ply")));
  check_bounded(c, 2, 200);
  const Finished r = wait_for(spawn({"run", in, "--out", tmp.file("out"), "--quiet"}, tmp.file("err_r.txt")));
  INFO("run: " << r.err);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains(in) && Catch::Contains("triangle soup"));
  CHECK(listing(tmp.file("out")).empty());
  check_bounded(r, 2, 200);
}

namespace {

// A tmpfs of `mib` MiB mounted at `dir` for the test's lifetime (the tests run as root in CI;
// elsewhere the test fails saying why, it does not skip).
struct SmallDisk {
  std::string dir;
  SmallDisk(const std::string& d, int mib) : dir(d) {
    fs::create_directories(dir);
    const std::string opts = "size=" + std::to_string(mib) + "m";
    const int rc = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, opts.c_str());
    INFO("mounting a " << mib << " MiB tmpfs at " << dir << " needs root (CAP_SYS_ADMIN): " << std::strerror(errno));
    REQUIRE(rc == 0);
  }
  ~SmallDisk() { ::umount2(dir.c_str(), MNT_DETACH); }
  uint64_t free_bytes() const {
    struct statvfs v {};
    ::statvfs(dir.c_str(), &v);
    return uint64_t(v.f_bavail) * v.f_frsize;
  }
  // Leaves about `left` bytes free (one more filler file each time).
  void fill_leaving(uint64_t left) {
    const uint64_t n = free_bytes() > left ? free_bytes() - left : 0;
    gftest::write_bytes(dir + "/filler" + std::to_string(fillers++), std::string(n, 'f'));
  }
  int fillers = 0;
};

std::map<std::string, std::string> file_contents(const std::string& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) m[e.path().string()] = gftest::read_bytes(e.path().string());
  return m;
}

}  // namespace

TEST_CASE("reliability: a full disk (ENOSPC) stops run and clean with exit 2, naming the file, removing their "
          "temporaries, keeping the old output",
          "[reliability]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), go = tmp.file("go");
  write_sample(in, 20000);
  SmallDisk disk(tmp.file("disk"), 32);
  const std::string out = disk.dir + "/out";
  const std::vector<std::string> run = {"run", in, "--out", out, "--cluster-faces", "3000", "--targets", "5000",
                                        "--min-vertices", "100", "--quiet"};
  REQUIRE(wait_for(spawn(run, tmp.file("err0.txt"))).code == 0);
  const std::string clean_out = out + "/cleaned.ply";
  REQUIRE(wait_for(spawn({"clean", in, "-o", clean_out, "--quiet"}, tmp.file("err1.txt"))).code == 0);
  const auto before = file_contents(out);
  // The disk filled while the run is paused before the stitch: its chunk files are written, the
  // stitch's and the outputs' writes fail.
  const Child paused = spawn(run, tmp.file("err.txt"), {{{"GRAVIFIX_TEST_PAUSE_AT", "band and stitch"}, {"GRAVIFIX_TEST_PAUSE_FILE", go}}});
  wait_paused(go);
  disk.fill_leaving(0);
  gftest::write_bytes(go, "");
  const Finished f = wait_for(paused);
  INFO("run: " << f.err);
  CHECK(f.signal == 0);
  CHECK(f.code == 2);
  CHECK_THAT(f.err, Catch::Contains(out + "/") && Catch::Contains("No space left on device"));
  CHECK(file_contents(out) == before);  // the old outputs byte for byte, no temporary, nothing new
  check_bounded(f);
  // clean into the full disk (the failed run's temporaries, removed, had left room).
  disk.fill_leaving(0);
  const Finished c = wait_for(spawn({"clean", in, "-o", clean_out, "--quiet"}, tmp.file("err_c.txt")));
  INFO("clean: " << c.err);
  CHECK(c.code == 2);
  CHECK_THAT(c.err, Catch::Contains(clean_out) && Catch::Contains("No space left on device"));
  CHECK(file_contents(out) == before);
  check_bounded(c);
  // A run that starts on the full disk is refused before it writes anything, by its estimate.
  const Finished e = wait_for(spawn(run, tmp.file("err_e.txt")));
  INFO("run on the full disk: " << e.err);
  CHECK(e.code == 2);
  CHECK_THAT(e.err, Catch::Contains(out + " has 0") && Catch::Contains("MiB free"));
  CHECK(file_contents(out) == before);
  check_bounded(e);
}

TEST_CASE("reliability: an input whose pages fail to read (EIO) stops run and clean with exit 2, naming it, "
          "leaving nothing and the old output",
          "[reliability]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out");
  write_sample(in, 20000);
  const std::vector<std::string> run = {"run", in, "--out", out, "--targets", "5000", "--min-vertices", "100", "--quiet"};
  REQUIRE(wait_for(spawn(run, tmp.file("err0.txt"))).code == 0);
  const auto before = file_contents(out);
  // Every page of the input from its middle on is unreadable (tests/shim/eio_input.cpp).
  // In a sanitized build the shim comes before the sanitizer's runtime, which AddressSanitizer
  // refuses unless told (the shim itself is never instrumented).
  const char* asan = std::getenv("ASAN_OPTIONS");
  ChildSetup eio;
  eio.env = {{"LD_PRELOAD", GRAVIFIX_EIO_SHIM},
             {"GRAVIFIX_TEST_EIO_PATH", in},
             {"GRAVIFIX_TEST_EIO_FROM", std::to_string(fs::file_size(in) / 2)},
             {"ASAN_OPTIONS", std::string(asan ? asan : "") + (asan && *asan ? ":" : "") + "verify_asan_link_order=0"}};
  const Finished f = wait_for(spawn(run, tmp.file("err.txt"), eio));
  INFO("run: " << f.err);
  CHECK(f.signal == 0);
  CHECK(f.code == 2);
  CHECK_THAT(f.err, Catch::Contains(in + ": the input changed while it was being read") &&
                        Catch::Contains("the disk returned a read error"));
  CHECK(file_contents(out) == before);
  check_bounded(f);
  const Finished c = wait_for(spawn({"clean", in, "-o", tmp.file("c.ply"), "--quiet"}, tmp.file("err_c.txt"), eio));
  INFO("clean: " << c.err);
  CHECK(c.signal == 0);
  CHECK(c.code == 2);
  CHECK_THAT(c.err, Catch::Contains(in + ": the input changed while it was being read"));
  for (const std::string& name : listing(tmp.path().string())) CHECK(name.rfind("c.ply", 0) == std::string::npos);
  check_bounded(c);
  // Without the shim the same input reads as before: the failure was the reads', not the file's.
  CHECK(wait_for(spawn({"clean", in, "-o", tmp.file("c.ply"), "--quiet"}, tmp.file("err_ok.txt"))).code == 0);
}

