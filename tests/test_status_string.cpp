// The status string of a clean run: its values against an independent diagnosis of the input and
// the output, the round trip through parse_status_string, and the parser's refusals.
#include <catch2/catch.hpp>

#include <cstdint>
#include <string>
#include <typeinfo>
#include <utility>
#include <vector>

#include "mesh/clean.hpp"
#include "mesh/diagnose.hpp"
#include "sample/scan_sample.hpp"
#include "mesh/self_intersections.hpp"
#include "mesh/status_string.hpp"

using Catch::Matchers::Contains;
using gravifix::parse_status_string;
using gravifix::StatusParseError;
using gravifix::StatusString;

namespace {

using Pair = std::pair<uint64_t, uint64_t>;

const char* const kKeys[] = {"v",  "f",    "shells", "loops", "nme",    "nmv",     "deg",  "dupv",
                             "dupf", "si", "flip",   "native", "filled", "dropped", "iter", "result"};

gravifix::IndexedMesh sample_with_defects() {
  gravifix::ScanSampleOptions o;
  o.rows = 40;
  o.cols = 80;
  o.holes = 3;
  o.defects = true;
  o.seed = 2;
  return gravifix::make_scan_sample(o);
}

/// A well-formed status string, with one field's text replaced by `field` (key=value, or empty
/// to drop the field).
std::string with_field(const std::string& key, const std::string& field) {
  std::string s = "GFX1";
  for (const char* k : kKeys) {
    std::string item = std::string(k) + "=" +
                       (std::string(k) == "native" ? "10/10"
                        : std::string(k) == "result" ? "clean"
                        : std::string(k) == "filled" || std::string(k) == "dropped" || std::string(k) == "iter"
                            ? "1"
                            : "2>1");
    if (key == k) item = field;
    if (!item.empty()) s += ";" + item;
  }
  return s;
}

void check_rejected(const std::string& text, const std::string& mention) {
  INFO("status string: " << text);
  try {
    (void)parse_status_string(text);
    FAIL_CHECK("accepted a malformed status string");
  } catch (const StatusParseError& e) {
    CHECK_THAT(e.what(), Contains(mention));
  } catch (const std::exception& e) {
    FAIL_CHECK("threw " << typeid(e).name() << " instead of StatusParseError: " << e.what());
  }
}

}  // namespace

TEST_CASE("status: the clean status of the sample matches an independent diagnosis", "[status]") {
  const gravifix::IndexedMesh in = sample_with_defects();
  const gravifix::CleanResult r = gravifix::clean_mesh(in);
  const StatusString s = gravifix::clean_status(r.log);
  INFO("status " << s.str());
  REQUIRE(s.fields.size() == std::size(kKeys));
  for (std::size_t k = 0; k < s.fields.size(); ++k) CHECK(s.fields[k].key == kKeys[k]);

  // The counts come from the log ...
  const auto& i = r.log.input;
  const auto& o = r.log.output;
  CHECK(s.before_after("v") == Pair{i.vertices, o.vertices});
  CHECK(s.before_after("f") == Pair{i.faces, o.faces});
  CHECK(s.before_after("shells") == Pair{i.shells, o.shells});
  CHECK(s.before_after("loops") == Pair{i.boundary_loops, o.boundary_loops});
  CHECK(s.before_after("nme") == Pair{i.nonmanifold_edges, o.nonmanifold_edges});
  CHECK(s.before_after("nmv") == Pair{i.nonmanifold_vertices, o.nonmanifold_vertices});
  CHECK(s.before_after("deg") == Pair{i.degenerate_faces, o.degenerate_faces});
  CHECK(s.before_after("dupv") == Pair{i.duplicate_vertices, o.duplicate_vertices});
  CHECK(s.before_after("dupf") == Pair{i.duplicate_faces, o.duplicate_faces});
  CHECK(s.before_after("si") == Pair{r.log.input_intersecting_pairs, r.log.output_intersecting_pairs});
  CHECK(s.before_after("flip") == Pair{i.inconsistent_edges, o.inconsistent_edges});

  // ... and the log's counts are the truth about the two meshes.
  const gravifix::MeshDiagnosis di = gravifix::diagnose_mesh(in);
  const gravifix::MeshDiagnosis dout = gravifix::diagnose_mesh(r.mesh);
  const uint64_t si_in = gravifix::find_self_intersections(in).pairs.size();
  const uint64_t si_out = gravifix::find_self_intersections(r.mesh).pairs.size();
  CHECK(s.before_after("v") == Pair{di.vertices, dout.vertices});
  CHECK(s.before_after("f") == Pair{di.faces, dout.faces});
  CHECK(s.before_after("shells") == Pair{di.shells, dout.shells});
  CHECK(s.before_after("loops") == Pair{di.boundary_loops, dout.boundary_loops});
  CHECK(s.before_after("nme") == Pair{di.nonmanifold_edges, dout.nonmanifold_edges});
  CHECK(s.before_after("deg") == Pair{di.degenerate_faces, dout.degenerate_faces});
  CHECK(s.before_after("dupv") == Pair{di.duplicate_vertices, dout.duplicate_vertices});
  CHECK(s.before_after("dupf") == Pair{di.duplicate_faces, dout.duplicate_faces});
  CHECK(s.before_after("si") == Pair{si_in, si_out});
  CHECK(s.before_after("flip") == Pair{di.inconsistent_edges, dout.inconsistent_edges});

  // What scan_sample.hpp documents about its defects: an 8-triangle floating island (a second
  // shell), a fin (a non-manifold edge), a zero-area and a repeated-index face, a reversed
  // duplicate, a crack of duplicated vertices, a piercing triangle; and 3 native holes.
  CHECK(s.before_after("shells") == Pair{2, 1});
  CHECK(s.before_after("nme").first >= 1);
  CHECK(s.before_after("deg").first >= 2);
  CHECK(s.before_after("dupf").first >= 1);
  CHECK(s.before_after("dupv").first >= 1);
  CHECK(s.before_after("si").first >= 1);
  CHECK(s.before_after("loops").second == 3);
  for (const char* k : {"nme", "nmv", "deg", "dupv", "dupf", "si", "flip"}) {
    INFO("field " << k);
    CHECK(s.before_after(k).second == 0);
  }
  CHECK(s.get("native") == std::to_string(r.log.native_boundary_edges) + "/" + std::to_string(r.log.native_boundary_edges));
  CHECK(s.get("filled") == std::to_string(r.log.created_holes_filled));
  CHECK(s.get("dropped") == std::to_string(r.log.removed_components.size()));
  CHECK(s.get("dropped") != "0");  // the island
  CHECK(s.get("iter") == std::to_string(r.log.iterations.size()));
  CHECK(s.get("result") == (r.log.success ? "clean" : "partial"));
  CHECK(s.get("result") == "clean");
  CHECK_THROWS_AS(s.get("no_such_field"), std::out_of_range);
  CHECK_THROWS_AS(s.before_after("native"), std::invalid_argument);
}

TEST_CASE("status: clean_status(log).str() round-trips through the parser", "[status]") {
  const gravifix::CleanResult r = gravifix::clean_mesh(sample_with_defects());
  const StatusString s = gravifix::clean_status(r.log);
  const std::string text = s.str();
  INFO(text);
  CHECK(text.rfind("GFX1;v=", 0) == 0);
  CHECK(text.find(' ') == std::string::npos);
  CHECK(text.find('\n') == std::string::npos);
  const StatusString p = parse_status_string(text);
  CHECK(p.version == "GFX1");
  REQUIRE(p.fields.size() == s.fields.size());
  for (std::size_t k = 0; k < p.fields.size(); ++k) {
    CHECK(p.fields[k].key == s.fields[k].key);
    CHECK(p.fields[k].value == s.fields[k].value);
  }
  CHECK(p.str() == text);
  CHECK(p.before_after("f") == s.before_after("f"));

  // A partial run (no loop iterations: the intersections stay) round-trips too.
  gravifix::CleanOptions none;
  none.max_iterations = 0;
  const gravifix::CleanResult partial = gravifix::clean_mesh(sample_with_defects(), none);
  const std::string ptext = gravifix::clean_status(partial.log).str();
  INFO(ptext);
  CHECK_FALSE(partial.log.success);
  const StatusString pp = parse_status_string(ptext);
  CHECK(pp.get("result") == "partial");
  CHECK(pp.get("iter") == "0");
  CHECK(pp.str() == ptext);
}

TEST_CASE("status: the examples of docs/status-string.md parse", "[status]") {
  for (const std::string text :
       {"GFX1;v=35947>34834;f=69451>69451;shells=1>1;loops=5>5;nme=0>0;nmv=0>0;deg=0>0;dupv=0>0;dupf=0>0;si=0>0;"
        "flip=0>0;native=223/223;filled=0;dropped=0;iter=1;result=clean",
        "GFX1;v=30306>30287;f=60510>60492;shells=2>1;loops=7>3;nme=4>0;nmv=1>0;deg=2>0;dupv=4>0;dupf=1>0;si=45>0;"
        "flip=0>0;native=84/84;filled=1;dropped=2;iter=2;result=clean"}) {
    INFO(text);
    const StatusString p = parse_status_string(text);
    CHECK(p.str() == text);
    CHECK(p.get("result") == "clean");
    CHECK(p.before_after("si").second == 0);
  }
  CHECK(parse_status_string("GFX1;v=35947>34834;f=69451>69451;shells=1>1;loops=5>5;nme=0>0;nmv=0>0;deg=0>0;dupv=0>0;"
                            "dupf=0>0;si=0>0;flip=0>0;native=223/223;filled=0;dropped=0;iter=1;result=clean")
            .before_after("v") == Pair{35947, 34834});
}

TEST_CASE("status: later fields after the clean fields are accepted", "[status]") {
  const std::string text = with_field("", "") + ";simplify=50000>20000";
  const StatusString p = parse_status_string(text);
  CHECK(p.fields.size() == std::size(kKeys) + 1);
  CHECK(p.before_after("simplify") == Pair{50000, 20000});
  CHECK(p.str() == text);
}

TEST_CASE("status: the parser rejects malformed strings, naming the column or field", "[status]") {
  const std::string good = with_field("", "");
  REQUIRE_NOTHROW(parse_status_string(good));

  SECTION("wrong version") {
    check_rejected("GFX2" + good.substr(4), "column 1");
    check_rejected("gfx1" + good.substr(4), "GFX1");
    check_rejected("", "column");
    check_rejected("GFX1", "column");
  }
  SECTION("missing field") {
    check_rejected(with_field("nmv", ""), "nmv");   // a field in the middle: the order check names it
    check_rejected(with_field("result", ""), "16");  // the last one: ends after 15 fields, 16 expected
  }
  SECTION("duplicate key") {
    // The duplicate "v" starts right after the first field: "GFX1;v=2>1;" is 11 characters.
    check_rejected("GFX1;v=2>1;v=2>1" + good.substr(std::string("GFX1;v=2>1").size()), "column 12");
    check_rejected(good + ";shells=1>1", "shells");
  }
  SECTION("bad character") {
    // Column of the bad character: "GFX1;v=2>1;f=2" is 14 characters, the space is the 15th.
    std::string t = good;
    const std::size_t f = t.find(";f=") + 3;
    t.insert(f + 1, " ");
    check_rejected(t, "column 15");
    check_rejected(with_field("v", "V=2>1"), "column 6");  // upper-case key
    check_rejected(with_field("shells", "shells=2>1#"), "column");
    check_rejected(with_field("native", "native=10\\10"), "column");
    check_rejected(good + ";", "column");  // an empty item at the end
    check_rejected(with_field("deg", "deg="), "deg");  // an empty value
    check_rejected(with_field("deg", "=2>1"), "column");  // an empty key
  }
  SECTION("non-numeric count") {
    // KNOWN FAILING (src/mesh/status_string.cpp): parse_status_string checks the counts with
    // StatusString::before_after, whose parse_count throws a plain std::invalid_argument, not a
    // StatusParseError; kept as the issue states it (the parser's errors are StatusParseError).
    // Letters are value characters, so these get past the character check: the count check must
    // still refuse them with a StatusParseError naming the field.
    check_rejected(with_field("f", "f=a>1"), "f");
    check_rejected(with_field("shells", "shells=2>x"), "shells");
    check_rejected(with_field("si", "si=3"), "si");             // not IN>OUT
    check_rejected(with_field("dupv", "dupv=1.5>1"), "dupv");
    check_rejected(with_field("v", "v=99999999999999999999999>1"), "v");  // does not fit 64 bits
    check_rejected(with_field("loops", "loops=->1"), "loops");
  }
  SECTION("bad result word") { check_rejected(with_field("result", "result=maybe"), "result"); }
  SECTION("fields out of order") { check_rejected(with_field("v", "x=2>1"), "field 1"); }
}

TEST_CASE("status: simplification level fields follow the clean fields and parse back", "[status]") {
  const auto f = gravifix::level_status_field("100K", 100000, 199874, 0.00245276, false);
  CHECK(f.key == "l100k");
  CHECK(f.value == "100000/199874/0.0025");
  CHECK(gravifix::level_status_field("50K", 5, 6, 1.5, true).value == "5/6/1.5000/r");
  const std::string clean =
      "GFX1;v=35947>34834;f=69451>69451;shells=1>1;loops=5>5;nme=0>0;nmv=0>0;deg=0>0;dupv=0>0;dupf=0>0;"
      "si=0>0;flip=0>0;native=223/223;filled=0;dropped=0;iter=1;result=clean";
  const auto s = gravifix::parse_status_string(clean + ";" + f.key + "=" + f.value);
  CHECK(s.get("l100k") == "100000/199874/0.0025");
  CHECK(s.before_after("v") == std::pair<uint64_t, uint64_t>{35947, 34834});
}
