#include "run_lock.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>

#include "core/errors.hpp"

namespace gravifix {

namespace fs = std::filesystem;

namespace {

constexpr const char* kLockPrefix = ".gravifix-lock.tmp.";

std::string lock_path(const fs::path& folder, long pid) { return (folder / (kLockPrefix + std::to_string(pid))).string(); }

// RunLocks of this process per lock file: the file goes with the last one.
std::mutex g_holders_lock;
std::map<std::string, int> g_holders;

// The pid a temporary's name carries: "<x>.tmp.<pid>" or "<x>.gravifix-run.<pid>.<n>".
std::optional<long> owner_pid(const std::string& name) {
  auto digits = [](const std::string& s) {
    return !s.empty() && s.size() < 10 && s.find_first_not_of("0123456789") == std::string::npos;
  };
  if (const auto t = name.rfind(".tmp."); t != std::string::npos && t > 0 && digits(name.substr(t + 5)))
    return std::stol(name.substr(t + 5));
  const std::string run = ".gravifix-run.";
  if (const auto r = name.rfind(run); r != std::string::npos) {
    const std::string rest = name.substr(r + run.size());
    const auto dot = rest.find('.');
    if (dot != std::string::npos && digits(rest.substr(0, dot)) && digits(rest.substr(dot + 1)))
      return std::stol(rest.substr(0, dot));
  }
  return std::nullopt;
}

enum class Owner { alive, gone_with_lock, gone_without_lock };

// Whether the process `pid` that made temporaries in `folder` is gone: its lock file can be locked
// exclusively (a living run holds it shared), or there is none and no process has that pid.
Owner owner_state(const fs::path& folder, long pid) {
  const std::string lock = lock_path(folder, pid);
  const int fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH ? Owner::gone_without_lock : Owner::alive;
  const bool free = ::flock(fd, LOCK_EX | LOCK_NB) == 0;
  ::close(fd);
  return free ? Owner::gone_with_lock : Owner::alive;
}

}  // namespace

RunLock::RunLock(const std::string& folder) {
  const fs::path dir = folder.empty() ? fs::path(".") : fs::path(folder);
  path_ = lock_path(dir, ::getpid());
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IoError(dir.string() + ": cannot create the run's lock file: " + std::strerror(errno));
  if (::flock(fd_, LOCK_SH) != 0) {
    const int e = errno;
    ::close(fd_);
    throw IoError(path_ + ": cannot lock the run's lock file: " + std::strerror(e));
  }
  std::lock_guard<std::mutex> hold(g_holders_lock);
  ++g_holders[path_];
}

RunLock::~RunLock() {
  std::lock_guard<std::mutex> hold(g_holders_lock);
  if (--g_holders[path_] == 0) {
    g_holders.erase(path_);
    ::unlink(path_.c_str());
  }
  ::close(fd_);
}

std::vector<std::string> reclaim_dead_temporaries(const std::string& folder) {
  const fs::path dir = folder.empty() ? fs::path(".") : fs::path(folder);
  std::map<long, Owner> owners;  // per pid, decided once
  std::vector<std::string> removed, locks;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const std::optional<long> pid = owner_pid(name);
    if (!pid || *pid == ::getpid()) continue;
    auto it = owners.find(*pid);
    if (it == owners.end()) it = owners.emplace(*pid, owner_state(dir, *pid)).first;
    if (it->second == Owner::alive) continue;
    // "*.tmp.<pid>" could be another program's (a --temp-dir of /tmp): only with a gravifix lock
    // of that pid beside it. A chunk folder's name is gravifix's own.
    const bool chunk_folder = name.find(".gravifix-run.") != std::string::npos;
    if (!chunk_folder && it->second != Owner::gone_with_lock) continue;
    if (name.rfind(kLockPrefix, 0) == 0) {
      locks.push_back(name);  // last: the lock says the rest is free until they are gone
      continue;
    }
    std::error_code rm;
    fs::remove_all(e.path(), rm);
    if (!rm) removed.push_back(name);
  }
  for (const std::string& l : locks) {
    std::error_code rm;
    if (fs::remove(dir / l, rm)) removed.push_back(l);
  }
  return removed;
}

}  // namespace gravifix
