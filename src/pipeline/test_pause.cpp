#include "test_pause.hpp"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace gravifix {

void pause_if_asked(const std::string& stage) {
  const char* at = std::getenv("GRAVIFIX_TEST_PAUSE_AT");
  const char* file = std::getenv("GRAVIFIX_TEST_PAUSE_FILE");
  if (!at || !file || stage != at) return;
  const std::string go = file;
  std::ofstream(go + ".paused") << ::getpid() << "\n";
  std::error_code ec;
  for (int i = 0; i < 12000 && !std::filesystem::exists(go, ec); ++i) ::usleep(10000);
}

}  // namespace gravifix
