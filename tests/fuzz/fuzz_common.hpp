#pragma once
// Shared by the libFuzzer harnesses: the fuzz bytes as a file (the readers take paths; the file
// lives in /dev/shm when there is one, so a run of a million inputs does not wear a disk).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

namespace gffuzz {

inline std::string scratch_dir() {
  static const std::string dir = [] {
    std::error_code ec;
    const std::string base = std::filesystem::is_directory("/dev/shm", ec) ? "/dev/shm" : "/tmp";
    const std::string d = base + "/gravifix-fuzz." + std::to_string(::getpid());
    std::filesystem::create_directories(d, ec);
    return d;
  }();
  return dir;
}

/// Writes the input to "<scratch>/<name>" and returns its path.
inline std::string as_file(const uint8_t* data, std::size_t size, const char* name) {
  const std::string path = scratch_dir() + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) __builtin_trap();
  if (size && std::fwrite(data, 1, size, f) != size) __builtin_trap();
  std::fclose(f);
  return path;
}

}  // namespace gffuzz
