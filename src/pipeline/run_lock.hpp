#pragma once
// Temporaries of runs that died. A run makes a chunk folder ".SCAN.gravifix-run.<pid>.<n>" and
// writes every output as "<path>.tmp.<pid>" first; a process killed with SIGKILL (or by the OOM
// killer, or a power cut) leaves them for good, a gigabyte per 27M-face scan. So each run holds a
// lock file in every folder where it makes temporaries, and a later run reclaims what belongs to
// a process whose lock is free: flock(2) locks go with their process, whatever killed it.
#include <string>
#include <vector>

namespace gravifix {

/// Creates "<folder>/.gravifix-lock.tmp.<pid>" and holds a shared flock on it until destroyed
/// (then removes it, once no other RunLock of this process holds that folder). Throws IoError
/// naming the folder when the file cannot be made (a missing or read-only folder).
class RunLock {
 public:
  explicit RunLock(const std::string& folder);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

/// Removes from `folder` (not below it) the temporaries of processes that are gone: chunk folders
/// "*.gravifix-run.<pid>.<n>" whose pid's lock file is free or, without a lock file, whose pid is
/// no living process; files "*.tmp.<pid>" only beside a free lock file of that pid (without one
/// they may be another program's). Never what a living run holds. Returns the names removed, for
/// the log. Errors are ignored (what cannot be removed stays, as before).
std::vector<std::string> reclaim_dead_temporaries(const std::string& folder);

}  // namespace gravifix
