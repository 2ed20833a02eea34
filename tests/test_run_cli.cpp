// `gravifix run` as a process: what it writes, its exit codes, and what an interrupted run leaves
// behind (nothing temporary: no chunk folder, no "*.tmp.<pid>" output).
#include <catch2/catch.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "sample/scan_sample.hpp"
#include "mesh/status_string.hpp"
#include "stream/ply_writer.hpp"
#include "gravifix_process.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

std::set<std::string> listing(const std::string& dir) {
  std::set<std::string> s;
  for (const auto& e : fs::directory_iterator(dir)) s.insert(e.path().filename().string());
  return s;
}

// Starts `gravifix ARGS...` with stdout and stderr to /dev/null.
pid_t spawn(const std::vector<std::string>& args) { return gftest::start_gravifix(args, "/dev/null", "/dev/null"); }

using gftest::exit_code_of;

}  // namespace

TEST_CASE("cli run: writes the clean mesh, the levels, the log, the JSON lines and the status", "[cli][run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out");
  fs::create_directories(out);
  gravifix::write_ply(in, gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(60000)));
  CHECK(exit_code_of(spawn({"run", in, "--out", out, "--targets", "20000,10000", "--min-vertices", "1000", "--quiet"})) == 0);
  CHECK(listing(out) == std::set<std::string>{"scan.log", "scan.log.jsonl", "scan.status", "scan_clean.ply",
                                              "scan_20K.ply", "scan_10K.ply"});
  const std::string status = gftest::read_bytes(out + "/scan.status");
  const gravifix::StatusString s = gravifix::parse_status_string(status.substr(0, status.size() - 1));
  CHECK(s.get("result") == "clean");
  CHECK(s.get("l20k").substr(0, 6) == "20000/");
  // Every JSON line names its routine.
  const std::string jl = gftest::read_bytes(out + "/scan.log.jsonl");
  CHECK(jl.find("\"routine\": \"partition\"") != std::string::npos);
  CHECK(jl.find("\"routine\": \"cluster\"") != std::string::npos);
  CHECK(jl.find("\"routine\": \"level 10K\"") != std::string::npos);
  // JSON lines: every line is one object.
  std::istringstream lines(jl);
  for (std::string line; std::getline(lines, line);) {
    CHECK(line.front() == '{');
    CHECK(line.back() == '}');
  }
}

TEST_CASE("cli run: a point cloud exits 2 and writes nothing", "[cli][run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("points.ply"), out = tmp.file("out");
  fs::create_directories(out);
  gravifix::IndexedMesh m = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(20000));
  m.triangles.clear();
  gravifix::write_ply(in, m);
  CHECK(exit_code_of(spawn({"run", in, "--out", out})) == 2);
  CHECK(fs::is_empty(out));
}

TEST_CASE("cli run: faces but no usable triangle exit 2 and write nothing", "[cli][run]") {
  // Every face has 2 corners: `clean` refuses it, `run` wrote a 0-face clean mesh and exited 4.
  gftest::TempDir tmp;
  const std::string in = tmp.file("short.ply"), out = tmp.file("out");
  fs::create_directories(out);
  const gravifix::IndexedMesh m = gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(2000));
  std::vector<std::vector<double>> faces;
  for (std::size_t f = 0; f < m.face_count(); ++f) faces.push_back({double(m.triangles[3 * f]), double(m.triangles[3 * f + 1])});
  gftest::write_bytes(in, gftest::make_ply(gftest::simple_mesh_elements(m.positions, faces)));
  CHECK(exit_code_of(spawn({"run", in, "--out", out, "--quiet"})) == 2);
  CHECK(exit_code_of(spawn({"run", in, "--out", out, "--quiet", "--cluster-faces", "100"})) == 2);
  CHECK(fs::is_empty(out));
}

TEST_CASE("cli run: Ctrl-C leaves no temporary file and no half-written output", "[cli][run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out");
  fs::create_directories(out);
  gravifix::write_ply(in, gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(600000)));
  int interrupted = 0;
  for (int delay_ms : {150, 600, 1500}) {
    INFO("interrupted after " << delay_ms << " ms");
    const pid_t pid = spawn({"run", in, "--out", out, "--cluster-faces", "50000", "--targets", "100000"});
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    kill(pid, SIGINT);
    const int code = exit_code_of(pid);
    CHECK((code == 130 || code == 0));  // 0: it finished before the signal
    interrupted += code == 130;
    for (const std::string& f : listing(out)) {
      CHECK(f.find(".tmp.") == std::string::npos);
      CHECK(f.find("gravifix-run") == std::string::npos);
    }
    fs::remove_all(out);
    fs::create_directories(out);
  }
  CHECK(interrupted > 0);
}

TEST_CASE("cli run and simplify: a missing --out folder is made; a missing input makes none", "[cli][run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply");
  gravifix::write_ply(in, gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(20000)));
  const std::string out = tmp.file("new/deeper");
  CHECK(exit_code_of(spawn({"run", in, "--out", out, "--targets", "5000", "--min-vertices", "1000", "--quiet"})) == 0);
  CHECK(fs::is_regular_file(out + "/scan_clean.ply"));
  const std::string levels = tmp.file("levels");
  CHECK(exit_code_of(spawn({"simplify", out + "/scan_clean.ply", "--targets", "5000", "--min-vertices", "1000", "--out", levels})) == 0);
  CHECK(fs::is_regular_file(levels + "/scan_5K.ply"));
  CHECK(exit_code_of(spawn({"run", tmp.file("absent.ply"), "--out", tmp.file("not_made")})) == 2);
  CHECK_FALSE(fs::exists(tmp.file("not_made")));
  CHECK(exit_code_of(spawn({"simplify", tmp.file("absent.ply"), "--out", tmp.file("not_made_either")})) == 2);
  CHECK_FALSE(fs::exists(tmp.file("not_made_either")));
}

TEST_CASE("cli: negative or malformed counts are a bad command line (exit 1), not wrapped", "[cli][run]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply");
  gravifix::write_ply(in, gravifix::make_scan_sample(gravifix::scan_sample_options_for_faces(2000)));
  const std::string out = tmp.file("out");
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"run", in, "--out", out, "--threads", "-1"},  // std::stoul wrapped it to 2^64-1: bad_alloc
           {"run", in, "--out", out, "--cluster-faces", "-1"},
           {"run", in, "--out", out, "--max-iterations", "-1"},
           {"run", in, "--out", out, "--targets", "5000,"},
           {"simplify", in, "--out", out, "--targets", "-5"},
           {"simplify", in, "--out", out, "--min-vertices", "1e3"},
           {"clean", in, "-o", tmp.file("c.ply"), "--max-iterations", "-1"},
           {"sample", tmp.file("s.ply"), "--faces", "-3"}}) {
    INFO(args[0] << " " << args[args.size() - 2] << " " << args.back());
    CHECK(exit_code_of(spawn(args)) == 1);
  }
  CHECK_FALSE(fs::exists(out));
  CHECK_FALSE(fs::exists(tmp.file("c.ply")));
}
