#pragma once
// One child process of the batch (`gravifix diagnose` or `gravifix run` on one model), started with
// fork + exec so that a crash, an abort or an out-of-memory kill is that model's failure and not the
// batch's. The child gets its own process group, so a Ctrl-C at the terminal reaches only the batch,
// which then stops its children itself; and the kernel kills it when the batch dies
// (PR_SET_PDEATHSIG), so a batch killed with SIGKILL leaves no orphan writing into OUT_DIR.
#include <sys/types.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace gravifix::batch {

struct ChildSpec {
  std::vector<std::string> argv;  // argv[0]: path of the program
  std::string cwd;                // the child's working folder
  bool capture_stdout = false;    // otherwise stdout goes to /dev/null
  std::string stderr_copy;        // when set, everything the child writes on stderr also goes here
};

/// How a child ended.
struct ChildEnd {
  int exit_code = -1;      // when it exited
  int signal = 0;          // when a signal ended it (also SIGKILL after a timeout)
  bool timed_out = false;  // the batch killed it at its time limit
  double seconds = 0;
  bool exited() const { return signal == 0 && !timed_out; }
  /// "exit code 2", "killed by SIGSEGV (Segmentation fault)", "timed out after 30 s".
  std::string describe(double time_limit_seconds) const;
};

/// A started child. Its pipes are non-blocking; the owner polls them and calls `drain`.
class Child {
 public:
  /// Forks and execs `spec`. Throws IoError when the program cannot be started (fork/pipe failed);
  /// an exec failure shows as exit code 127 with the reason on the child's stderr.
  explicit Child(const ChildSpec& spec);
  ~Child();  // a child still running is killed and reaped
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  int stdout_fd() const { return out_fd_; }
  int stderr_fd() const { return err_fd_; }
  /// Reads what is waiting on the pipes; each complete stderr line goes to `on_line` (without the
  /// line end). A pipe at end of file is closed.
  void drain(const std::function<void(const std::string&)>& on_line);
  const std::string& stdout_text() const { return out_; }
  /// The last lines the child wrote on stderr (at most 64 KiB), for its failure reason.
  const std::string& stderr_tail() const { return err_tail_; }
  double seconds() const;
  /// SIGKILL to the child's process group.
  void kill_now();
  /// Reaps the child if it has ended (waits when `block`); true when `end` is set.
  bool reap(ChildEnd& end, bool block);
  bool timed_out = false;

 private:
  pid_t pid_ = -1;
  int out_fd_ = -1, err_fd_ = -1, copy_fd_ = -1;
  std::string out_, err_tail_, partial_line_;
  std::chrono::steady_clock::time_point started_;
  bool reaped_ = false;
};

/// Turns SIGINT, SIGTERM and SIGHUP (those not ignored) into a flag and a readable pipe (for poll)
/// while it lives, so the batch can stop its children and remove their half-written work before it
/// exits.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  static int signal_received();  // 0 while none
  static int wake_fd();          // readable once a signal arrived
};

}  // namespace gravifix::batch
