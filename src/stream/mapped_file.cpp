#include "mapped_file.hpp"

#include <sys/mman.h>
#include <sys/stat.h>

#include <boost/interprocess/file_mapping.hpp>
#include <boost/interprocess/mapped_region.hpp>
#include <filesystem>
#include <mutex>
#include <set>
#include <system_error>

#include "core/errors.hpp"
#include "input_watch.hpp"

namespace gravifix {

namespace bip = boost::interprocess;

namespace {

bool identify(const std::string& path, unsigned long long& device, unsigned long long& inode, unsigned long long& bytes,
              long long& mtime_s, long long& mtime_ns) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return false;
  device = st.st_dev, inode = st.st_ino, bytes = static_cast<unsigned long long>(st.st_size);
  mtime_s = st.st_mtim.tv_sec, mtime_ns = st.st_mtim.tv_nsec;
  return true;
}

}  // namespace

struct MappedFile::Impl {
  bip::file_mapping mapping;
  bip::mapped_region region;
};

MappedFile::MappedFile(const std::string& path) : path_(path) {
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw IoError(path + ": cannot open: no such file");
  if (std::filesystem::is_directory(status)) throw IoError(path + ": cannot open: is a directory");
  auto bytes = std::filesystem::file_size(path, ec);
  if (ec) throw IoError(path + ": cannot read its size: " + ec.message());
  size_ = static_cast<std::size_t>(bytes);
  Identity& id = identity_;
  if (!identify(path, id.device, id.inode, id.bytes, id.mtime_s, id.mtime_ns))
    throw IoError(path + ": cannot read its size");
  size_ = static_cast<std::size_t>(id.bytes);
  if (size_ == 0) return;  // mapping an empty file is an error in mmap; nothing to read anyway
  try {
    impl_ = std::make_unique<Impl>();
    impl_->mapping = bip::file_mapping(path.c_str(), bip::read_only);
    impl_->region = bip::mapped_region(impl_->mapping, bip::read_only);
    data_ = static_cast<const char*>(impl_->region.get_address());
    size_ = impl_->region.get_size();
    watch_ = watch_mapping(data_, size_);
  } catch (const bip::interprocess_exception& e) {
    throw IoError(path + ": cannot map the file: " + e.what());
  }
}

namespace {

std::mutex g_faults_lock;
std::set<std::string> g_faulted;  // paths of destroyed mappings that faulted, until taken

}  // namespace

MappedFile::~MappedFile() {
  if (mapping_faulted(watch_)) {
    std::lock_guard<std::mutex> lock(g_faults_lock);
    g_faulted.insert(path_);
  }
  unwatch_mapping(watch_);
}

bool take_read_fault(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_faults_lock);
  return g_faulted.erase(path) > 0;
}

std::string file_identity(const std::string& path) {
  unsigned long long device = 0, inode = 0, bytes = 0;
  long long s = 0, ns = 0;
  if (!identify(path, device, inode, bytes, s, ns)) return "";
  return std::to_string(device) + ":" + std::to_string(inode) + ":" + std::to_string(bytes) + ":" + std::to_string(s) +
         "." + std::to_string(ns);
}

void MappedFile::check_unchanged() const {
  if (mapping_faulted(watch_))
    throw InputChangedError(path_, "a read of it failed: it was truncated or the disk returned a read error");
  Identity now;
  if (!identify(path_, now.device, now.inode, now.bytes, now.mtime_s, now.mtime_ns))
    throw InputChangedError(path_, "it is no longer there");
  if (now.bytes != identity_.bytes)
    throw InputChangedError(path_, std::to_string(identity_.bytes) + " bytes when opened, " + std::to_string(now.bytes) + " now");
  if (!(now == identity_)) throw InputChangedError(path_, "it was modified or replaced");
}

void MappedFile::advise_sequential(std::size_t offset, std::size_t length) const {
  if (!data_ || offset >= size_) return;
  // madvise needs a page-aligned start.
  const std::size_t page = bip::mapped_region::get_page_size();
  std::size_t start = offset / page * page;
  std::size_t end = std::min(size_, offset + length);
  // Two calls: madvise advice values are alternatives, not flags.
  ::madvise(const_cast<char*>(data_) + start, end - start, MADV_SEQUENTIAL);
  ::madvise(const_cast<char*>(data_) + start, end - start, MADV_WILLNEED);
#ifndef MADV_POPULATE_READ
#define MADV_POPULATE_READ 22  // Linux 5.14; older kernels answer EINVAL, which is harmless here
#endif
  ::madvise(const_cast<char*>(data_) + start, end - start, MADV_POPULATE_READ);
}

}  // namespace gravifix
