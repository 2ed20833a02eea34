#pragma once
// The real scans in ../shared/data are the only tests on real data, and their terms keep them out
// of the repository, so a machine may not have them. A test that needs one calls shared_present:
// on a developer's machine without the folder it returns false after a WARN (the test returns
// early); with GRAVIFIX_REQUIRE_SHARED_DATA=1 in the environment (set by .ci/run) the absence is a
// failure, so a CI run without the data cannot pass as if it had checked them.
#include <cstdlib>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

namespace gftest {

inline bool shared_data_required() {
  const char* v = std::getenv("GRAVIFIX_REQUIRE_SHARED_DATA");
  return v && *v && std::string(v) != "0";
}

/// True when `path` (a file or folder of ../shared/data) exists; otherwise FAILs the test when the
/// data is required, else WARNs and returns false.
inline bool shared_present(const std::string& path) {
  if (std::filesystem::exists(path)) return true;
  if (shared_data_required()) FAIL(path << " is missing and GRAVIFIX_REQUIRE_SHARED_DATA is set");
  WARN(path << " is missing: this real-scan test is skipped (GRAVIFIX_REQUIRE_SHARED_DATA=1 makes it fail)");
  return false;
}

/// The shared data folder as a whole (its README.md marks it).
inline bool shared_folder_present() { return shared_present(std::string(GRAVIFIX_SHARED_DATA) + "/README.md"); }

}  // namespace gftest
