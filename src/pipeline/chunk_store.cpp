#include "chunk_store.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>

#include "core/errors.hpp"

namespace gravifix {

namespace fs = std::filesystem;

namespace {

std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}
std::set<std::string>& registry() {
  static std::set<std::string> r;
  return r;
}
bool& closing() {  // set by remove_all_temp_folders: no new folder after it
  static bool c = false;
  return c;
}

}  // namespace

TempFolder::TempFolder(const std::string& parent, const std::string& prefix) {
  static std::atomic<uint32_t> serial{0};
  const fs::path base = parent.empty() ? fs::temp_directory_path() : fs::path(parent);
  path_ = (base / (prefix + "." + std::to_string(::getpid()) + "." + std::to_string(serial++))).string();
  std::error_code ec;
  // Created and registered under the lock, so an interrupt's cleanup sees every folder or none
  // is made after it.
  std::lock_guard<std::mutex> lock(registry_mutex());
  if (closing()) throw IoError(path_ + ": not created: the process is being interrupted");
  fs::remove_all(path_, ec);
  if (!fs::create_directories(path_, ec) || ec)
    throw IoError(path_ + ": cannot create the temporary folder: " + ec.message());
  registry().insert(path_);
}

TempFolder::~TempFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
  std::lock_guard<std::mutex> lock(registry_mutex());
  registry().erase(path_);
}

void remove_all_temp_folders() noexcept {
  // Called by the CLI's interrupt thread while the run's threads go on writing: a removal can
  // lose the race with a file created meanwhile (the folder is then not empty), so it is retried.
  std::lock_guard<std::mutex> lock(registry_mutex());
  closing() = true;
  for (const std::string& p : registry())
    for (int attempt = 0; attempt < 200; ++attempt) {
      std::error_code ec;
      fs::remove_all(p, ec);
      if (!fs::exists(p, ec)) break;
      ::usleep(5000);
    }
}

ChunkStore::ChunkStore(const std::string& folder, const std::string& name, uint32_t clusters, std::size_t buffer_bytes)
    : folder_(folder), name_(name), buffer_bytes_(buffer_bytes), buffers_(clusters), on_disk_(clusters, 0) {}

ChunkStore::~ChunkStore() {
  for (uint32_t c = 0; c < clusters(); ++c) {
    std::error_code ec;
    fs::remove(file(c), ec);
  }
}

std::string ChunkStore::file(uint32_t cluster) const {
  return (fs::path(folder_) / (name_ + "." + std::to_string(cluster))).string();
}

void ChunkStore::append(uint32_t cluster, const void* data, std::size_t bytes) {
  std::vector<char>& b = buffers_[cluster];
  const char* p = static_cast<const char*>(data);
  b.insert(b.end(), p, p + bytes);
  if (b.size() >= buffer_bytes_) flush(cluster);
}

void ChunkStore::flush(uint32_t cluster) {
  std::vector<char>& b = buffers_[cluster];
  if (b.empty()) return;
  const std::string f = file(cluster);
  std::FILE* out = std::fopen(f.c_str(), "ab");
  if (!out) throw IoError(f + ": cannot open a chunk file for writing: " + std::strerror(errno));
  const bool ok = std::fwrite(b.data(), 1, b.size(), out) == b.size();
  const int write_errno = errno;
  const bool closed = std::fclose(out) == 0;
  if (!ok || !closed)
    throw IoError(f + ": cannot write a chunk file: " + std::strerror(ok ? errno : write_errno));
  written_ += b.size();
  on_disk_[cluster] = 1;
  b.clear();
  if (b.capacity() > 2 * buffer_bytes_) b.shrink_to_fit();
}

void ChunkStore::flush() {
  // The buffers go too: after a full flush the stage that filled them is over, and a few hundred
  // clusters' buffers are tens of MB.
  for (uint32_t c = 0; c < clusters(); ++c) flush(c), std::vector<char>().swap(buffers_[c]);
}

std::vector<char> ChunkStore::read(uint32_t cluster) const {
  std::vector<char> out;
  read_into(cluster, out);
  return out;
}

void ChunkStore::read_into(uint32_t cluster, std::vector<char>& out) const {
  out.clear();
  const std::string f = file(cluster);
  std::FILE* in = std::fopen(f.c_str(), "rb");
  if (!in && !on_disk_[cluster]) return;  // nothing was appended
  // Written, and gone: the folder was removed under the run (or the disk failed).
  if (!in) throw IoError(f + ": a chunk file of this run is gone: " + std::strerror(errno));
  std::fseek(in, 0, SEEK_END);
  const long size = std::ftell(in);
  std::fseek(in, 0, SEEK_SET);
  out.resize(static_cast<std::size_t>(size));
  const bool ok = std::fread(out.data(), 1, out.size(), in) == out.size();
  std::fclose(in);
  if (!ok) throw IoError(f + ": cannot read a chunk file back");
}

void ChunkStore::remove(uint32_t cluster) {
  on_disk_[cluster] = 0;
  std::error_code ec;
  fs::remove(file(cluster), ec);
}

}  // namespace gravifix
