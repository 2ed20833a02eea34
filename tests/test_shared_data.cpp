// The switch that makes a missing real scan a failure (shared_data.hpp): checked both ways.
#include <cstdlib>
#include <string>

#include <catch2/catch.hpp>

#include "shared_data.hpp"

namespace {

// Sets GRAVIFIX_REQUIRE_SHARED_DATA for the scope, then puts the caller's value back (also when
// a FAIL unwinds through it).
class RequireShared {
 public:
  explicit RequireShared(const char* value) {
    if (const char* v = std::getenv("GRAVIFIX_REQUIRE_SHARED_DATA")) old_ = v, had_ = true;
    if (value) ::setenv("GRAVIFIX_REQUIRE_SHARED_DATA", value, 1);
    else ::unsetenv("GRAVIFIX_REQUIRE_SHARED_DATA");
  }
  ~RequireShared() {
    if (had_) ::setenv("GRAVIFIX_REQUIRE_SHARED_DATA", old_.c_str(), 1);
    else ::unsetenv("GRAVIFIX_REQUIRE_SHARED_DATA");
  }

 private:
  std::string old_;
  bool had_ = false;
};

const char* kMissing = "/nonexistent/gravifix/shared/data/scan.ply";

}  // namespace

TEST_CASE("shared data: without the switch a missing scan skips its test", "[reliability]") {
  const RequireShared off(nullptr);
  CHECK_FALSE(gftest::shared_data_required());
  CHECK_FALSE(gftest::shared_present(kMissing));
  const RequireShared zero("0");
  CHECK_FALSE(gftest::shared_data_required());
}

// [!shouldfail]: this test case passes only when the check inside fails it.
TEST_CASE("shared data: with GRAVIFIX_REQUIRE_SHARED_DATA=1 a missing scan fails its test",
          "[reliability][!shouldfail]") {
  const RequireShared on("1");
  REQUIRE(gftest::shared_data_required());
  gftest::shared_present(kMissing);  // FAILs here
}
