#pragma once
// Read-only memory mapping of a whole file (Boost.Interprocess). The file is never copied into a
// buffer: the kernel pages it in on demand, so a 27M-triangle scan costs address space, not RSS
// beyond what is being read.
#include <cstddef>
#include <memory>
#include <string>

namespace gravifix {

class MappedFile {
 public:
  /// Maps `path` read-only. Throws IoError naming the path when it cannot be opened or mapped.
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  const char* data() const { return data_; }
  std::size_t size() const { return size_; }
  const std::string& path() const { return path_; }

  /// Throws InputChangedError naming the file when a read of the mapping faulted (the file
  /// shrank, or the disk returned a read error: see input_watch.hpp) or when the file's size,
  /// modification time or inode differ from when it was mapped.
  void check_unchanged() const;

  /// Hint that [offset, offset+length) will be read front to back soon (madvise), and map the
  /// pages that are already in the page cache in one call instead of one fault per 4 KB page.
  void advise_sequential(std::size_t offset, std::size_t length) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  std::string path_;
  struct Identity {
    unsigned long long device = 0, inode = 0, bytes = 0;
    long long mtime_s = 0, mtime_ns = 0;
    bool operator==(const Identity&) const = default;
  };
  Identity identity_;
  int watch_ = -1;  // input_watch slot of the mapping, -1 when not watched
};

/// Whether a MappedFile of `path` destroyed since the last call (for that path) had a read fault:
/// for a caller whose mapping went with the exception its garbage caused.
bool take_read_fault(const std::string& path);
/// Device, inode, size and modification time of `path` as text ("" when it cannot be stat'ed):
/// equal before and after means unchanged.
std::string file_identity(const std::string& path);

/// Runs fn() reading `f` (a MappedFile or anything with its check_unchanged), then checks that `f`
/// did not change meanwhile: the InputChangedError of a change replaces whatever error its zero
/// pages made fn throw (a "truncated body", a bad index).
template <class Source, class Fn>
auto read_checked(const Source& f, Fn&& fn) {
  try {
    auto out = fn();
    f.check_unchanged();
    return out;
  } catch (...) {
    f.check_unchanged();
    throw;
  }
}

}  // namespace gravifix
