#pragma once
// Append-only record files, one per cluster, in a temporary folder that is removed with the store
// (also when a stage throws). Records are buffered per cluster and appended in order, so a
// cluster's file lists its records in the order they were added: deterministic.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace gravifix {

class TempFolder {
 public:
  /// Creates a fresh folder under `parent` (or the system temp folder when empty).
  TempFolder(const std::string& parent, const std::string& prefix);
  ~TempFolder();
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Removes every live TempFolder; called from the Ctrl-C handler of the CLI so an interrupted run
/// leaves no chunk files behind.
void remove_all_temp_folders() noexcept;

class ChunkStore {
 public:
  /// `name` distinguishes stores sharing a folder; `buffer_bytes` is per cluster.
  ChunkStore(const std::string& folder, const std::string& name, uint32_t clusters, std::size_t buffer_bytes);
  ~ChunkStore();
  ChunkStore(const ChunkStore&) = delete;
  ChunkStore& operator=(const ChunkStore&) = delete;

  void append(uint32_t cluster, const void* data, std::size_t bytes);
  /// Writes every buffer out and frees them; call before reading.
  void flush();
  /// Everything appended to `cluster`, in order.
  std::vector<char> read(uint32_t cluster) const;
  /// The same into `out` (resized; its capacity is kept for the next read).
  void read_into(uint32_t cluster, std::vector<char>& out) const;
  /// Deletes a cluster's file once it has been read.
  void remove(uint32_t cluster);
  uint32_t clusters() const { return static_cast<uint32_t>(buffers_.size()); }
  uint64_t bytes_written() const { return written_; }

 private:
  std::string file(uint32_t cluster) const;
  void flush(uint32_t cluster);
  std::string folder_, name_;
  std::size_t buffer_bytes_;
  std::vector<std::vector<char>> buffers_;
  std::vector<uint8_t> on_disk_;  // per cluster: its file was written (so it must be there to read)
  std::atomic<uint64_t> written_{0};
};

/// A cluster's records as the array of `T` they were appended as.
template <class T>
std::vector<T> read_records(const ChunkStore& store, uint32_t cluster) {
  const std::vector<char> b = store.read(cluster);
  std::vector<T> out(b.size() / sizeof(T));
  if (!out.empty()) std::memcpy(out.data(), b.data(), out.size() * sizeof(T));
  return out;
}

/// fn(c, the records of cluster c) for clusters 0 .. clusters - 1 in order, one buffer reused.
template <class T, class Fn>
void for_each_cluster_records(const ChunkStore& store, uint32_t clusters, Fn&& fn) {
  std::vector<char> bytes;
  std::vector<T> records;
  for (uint32_t c = 0; c < clusters; ++c) {
    store.read_into(c, bytes);
    records.resize(bytes.size() / sizeof(T));
    if (!records.empty()) std::memcpy(records.data(), bytes.data(), records.size() * sizeof(T));
    fn(c, static_cast<const std::vector<T>&>(records));
  }
}

}  // namespace gravifix
