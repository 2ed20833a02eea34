// The report of a run and of a batch, through the gravifix binary: what is written, that it is
// self-contained, repeatable, and that bad input is refused naming the file. (The pages in a real
// browser: ctest `browser`, tests/browser/.)
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <set>
#include <string>

#include <unistd.h>

#include "report/png_file.hpp"
#include "gravifix_process.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

// `gravifix ARGS`; its stderr into `err`.
int run_gravifix(const std::string& args, std::string* err = nullptr) {
  const gftest::GravifixRun r = gftest::run_gravifix_line(args);
  if (err) *err = r.err;
  return r.exit_code;
}

// Every src="..." of the page.
std::set<std::string> image_sources(const std::string& html) {
  std::set<std::string> s;
  const std::regex src("<img src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it) s.insert((*it)[1]);
  return s;
}

bool has_temporary(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("run --report writes a self-contained page with every picture, repeatable by report", "[report][cli]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("scan.ply"), out = tmp.file("out");
  REQUIRE(run_gravifix("sample " + in + " --faces 30000") == 0);
  REQUIRE(run_gravifix("run " + in + " --out " + out + " --targets 5000 --min-vertices 1000 --quiet --report "
                   "--report-size 320x240") == 0);
  const std::string html = gftest::read_bytes(out + "/scan_report.html");
  REQUIRE(!html.empty());
  // Three views each of the input, the clean mesh, the level and its heat map.
  const std::set<std::string> pics = image_sources(html);
  CHECK(pics.size() == 12);
  for (const std::string& p : pics) {
    INFO(p);
    REQUIRE(p.rfind("report/", 0) == 0);
    const gravifix::report::Image img = gravifix::report::read_png(out + "/" + p);
    CHECK(img.width == 320);
    CHECK(img.height == 240);
  }
  CHECK(fs::is_regular_file(out + "/report/scan_thumb.png"));
  CHECK(fs::is_regular_file(out + "/report/scan_views.json"));
  // Nothing from outside: no address, no outside script or style sheet.
  CHECK(html.find("http://") == std::string::npos);
  CHECK(html.find("https://") == std::string::npos);
  CHECK(html.find("<script") == std::string::npos);
  CHECK(html.find("<link") == std::string::npos);
  // The status string decoded: one row per field, the sample's defects among them.
  CHECK(html.find("<td><code>nme</code></td><td>4</td><td>0</td>") != std::string::npos);
  CHECK(html.find("<td><code>l5k</code></td>") != std::string::npos);
  CHECK(html.find("<svg") != std::string::npos);  // timings
  // The sample's defects are found and its native holes' rims drawn (counts of faces / edges).
  CHECK(std::regex_search(html, std::regex("non-manifold \\([1-9][0-9,]* faces\\)")));
  CHECK(std::regex_search(html, std::regex("self-intersecting \\([1-9][0-9,]* faces\\)")));
  CHECK(std::regex_search(html, std::regex("degenerate \\([1-9][0-9,]* faces")));
  CHECK(std::regex_search(html, std::regex("native hole rims \\([1-9][0-9,]* boundary edges\\)")));
  CHECK(std::regex_search(html, std::regex("faces made by hole filling \\([1-9]")));
  CHECK(!has_temporary(out));
  // `report` afterwards, from the files: the same pictures, byte for byte.
  const std::string first = gftest::read_bytes(out + "/report/scan_error_5K_front.png");
  fs::remove_all(out + "/report");
  REQUIRE(run_gravifix("report " + out + "/scan.log.jsonl --input " + in + " --report-size 320x240") == 0);
  CHECK((gftest::read_bytes(out + "/report/scan_error_5K_front.png") == first));
  CHECK(gftest::read_bytes(out + "/scan_report.html") == html);
  // Without the input, the page says so and draws the rest.
  fs::remove(in);
  REQUIRE(run_gravifix("report " + out + "/scan.log.jsonl --report-size 320x240") == 0);
  const std::string without = gftest::read_bytes(out + "/scan_report.html");
  CHECK(image_sources(without).size() == 9);
  CHECK(without.find("is not there any more") != std::string::npos);
}

TEST_CASE("report refuses a missing or damaged log and a missing mesh, naming the file", "[report][cli]") {
  gftest::TempDir tmp;
  std::string err;
  CHECK(run_gravifix("report " + tmp.file("none.log.jsonl"), &err) == 2);
  CHECK(err.find("none.log.jsonl") != std::string::npos);
  gftest::write_bytes(tmp.file("bad.log.jsonl"), "{\"routine\": \"map\", \"seconds\": 1}\nnot json\n");
  CHECK(run_gravifix("report " + tmp.file("bad.log.jsonl"), &err) == 2);
  CHECK(err.find("bad.log.jsonl:2") != std::string::npos);
  gftest::write_bytes(tmp.file("cut.log.jsonl"), "{\"routine\": \"map\", \"seconds\": 1}\n");
  CHECK(run_gravifix("report " + tmp.file("cut.log.jsonl"), &err) == 2);
  CHECK(err.find("last line") != std::string::npos);
  gftest::write_bytes(tmp.file("x.log.jsonl"), "{\"routine\": \"run\", \"seconds\": 1, \"status\": \"GFX1\"}\n");
  CHECK(run_gravifix("report " + tmp.file("x.log.jsonl"), &err) == 2);
  CHECK(err.find("x_clean.ply") != std::string::npos);
  CHECK(!fs::exists(tmp.file("x_report.html")));
  CHECK(run_gravifix("report " + tmp.file("x.log.jsonl") + " --report-size 12x9", &err) == 1);
}

TEST_CASE("batch --report writes OUT/report.html with a row, thumbnail and link per model", "[report][cli][batch]") {
  gftest::TempDir tmp;
  const std::string in = tmp.file("in"), out = tmp.file("out");
  fs::create_directories(in + "/sub");
  REQUIRE(run_gravifix("sample " + in + "/sub/one.ply --faces 8000") == 0);
  gftest::write_bytes(in + "/broken.ply", "ply\nformat ascii 1.0\nelement vertex 2\n");
  CHECK(run_gravifix("batch " + in + " --out " + out + " --report --quiet --targets 2000 --min-vertices 500") == 4);
  const std::string html = gftest::read_bytes(out + "/report.html");
  REQUIRE(!html.empty());
  CHECK(html.find("href=\"sub/one/one_report.html\"") != std::string::npos);
  CHECK(html.find("src=\"sub/one/report/one_thumb.png\"") != std::string::npos);
  CHECK(fs::is_regular_file(out + "/sub/one/one_report.html"));
  CHECK(fs::is_regular_file(out + "/sub/one/report/one_thumb.png"));
  CHECK(html.find("data-outcome=\"failed\"") != std::string::npos);  // broken.ply's row
  CHECK(html.find("unreadable") != std::string::npos);
  CHECK(html.find("http://") == std::string::npos);
  CHECK(html.find("<script src") == std::string::npos);
  CHECK(!has_temporary(out));
}
