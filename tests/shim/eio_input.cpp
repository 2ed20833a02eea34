// Preloaded into a `gravifix` child by tests/test_reliability.cpp: the input file's pages from
// byte GRAVIFIX_TEST_EIO_FROM on fail to read, as a disk's unreadable sectors do. Every input is
// read through a mapping (stream/mapped_file.cpp), and a page the kernel cannot read is a SIGBUS
// at the faulting address (the same signal as a page past the end of a shrunk file); so after
// the real mmap of GRAVIFIX_TEST_EIO_PATH, the pages from that offset on are replaced by a shared
// mapping of an empty memfd, whose every access is such a SIGBUS. Files are matched by device
// and inode, so the path may be spelled in any way. read() and pread() of the file past the
// offset fail with EIO too, for any reader that does not map.
#include <dlfcn.h>
#include <errno.h>
#include <stdint.h>
#include <cstdlib>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

extern "C" {

namespace {

int is_target(int fd, off_t* from) {
  const char* path = getenv("GRAVIFIX_TEST_EIO_PATH");
  const char* at = getenv("GRAVIFIX_TEST_EIO_FROM");
  struct stat a, b;
  if (!path || !at || fd < 0 || fstat(fd, &a) != 0 || stat(path, &b) != 0) return 0;
  if (a.st_dev != b.st_dev || a.st_ino != b.st_ino) return 0;
  *from = static_cast<off_t>(std::strtoll(at, nullptr, 10));
  return 1;
}

typedef void* (*mmap_fn)(void*, size_t, int, int, int, off_t);

void* fail_from(void* p, size_t length, off_t offset, off_t from) {
  if (p == MAP_FAILED) return p;
  const long page = sysconf(_SC_PAGESIZE);
  off_t start = from > offset ? from - offset : 0;
  start = (start + page - 1) / page * page;
  if ((size_t)start >= length) return p;
  const int empty = memfd_create("gravifix-eio", MFD_CLOEXEC);
  if (empty < 0) return p;
  mmap_fn real = reinterpret_cast<mmap_fn>(dlsym(RTLD_NEXT, "mmap"));
  real(static_cast<char*>(p) + start, length - (size_t)start, PROT_READ, MAP_SHARED | MAP_FIXED, empty, 0);
  close(empty);
  return p;
}

}  // namespace

void* mmap(void* addr, size_t length, int prot, int flags, int fd, off_t offset) {
  mmap_fn real = reinterpret_cast<mmap_fn>(dlsym(RTLD_NEXT, "mmap"));
  void* p = real(addr, length, prot, flags, fd, offset);
  off_t from;
  return is_target(fd, &from) ? fail_from(p, length, offset, from) : p;
}

void* mmap64(void* addr, size_t length, int prot, int flags, int fd, off_t offset) {
  return mmap(addr, length, prot, flags, fd, offset);
}

typedef ssize_t (*pread_fn)(int, void*, size_t, off_t);

ssize_t pread(int fd, void* buf, size_t count, off_t offset) {
  pread_fn real = reinterpret_cast<pread_fn>(dlsym(RTLD_NEXT, "pread"));
  off_t from;
  if (is_target(fd, &from) && offset + (off_t)count > from) {
    if (offset >= from) {
      errno = EIO;
      return -1;
    }
    count = (size_t)(from - offset);
  }
  return real(fd, buf, count, offset);
}

ssize_t pread64(int fd, void* buf, size_t count, off_t offset) { return pread(fd, buf, count, offset); }

typedef ssize_t (*read_fn)(int, void*, size_t);

ssize_t read(int fd, void* buf, size_t count) {
  read_fn real = reinterpret_cast<read_fn>(dlsym(RTLD_NEXT, "read"));
  off_t from;
  if (is_target(fd, &from)) {
    const off_t at = lseek(fd, 0, SEEK_CUR);
    if (at >= 0 && at + (off_t)count > from) {
      if (at >= from) {
        errno = EIO;
        return -1;
      }
      count = (size_t)(from - at);
    }
  }
  return real(fd, buf, count);
}

}  // extern "C"
