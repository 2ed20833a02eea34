#include "batch/child.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "core/errors.hpp"

namespace gravifix::batch {

namespace {

constexpr std::size_t kStderrTailBytes = 64 << 10;

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// Writes a message from the forked child before exec; only async-signal-safe calls from here on.
void child_fail(const char* what, const char* name) {
  const char* reason = std::strerror(errno);
  for (const char* part : {"gravifix batch: cannot ", what, " ", name, ": ", reason, "\n"})
    if (::write(STDERR_FILENO, part, std::strlen(part)) < 0) break;
  _exit(127);
}

}  // namespace

std::string ChildEnd::describe(double time_limit_seconds) const {
  char text[160];
  if (timed_out) {
    std::snprintf(text, sizeof text, "timed out after %g s (the time limit)", time_limit_seconds);
  } else if (signal) {
    const char* abbrev = sigabbrev_np(signal);
    std::snprintf(text, sizeof text, "killed by SIG%s (%s)", abbrev ? abbrev : "?", strsignal(signal));
  } else {
    std::snprintf(text, sizeof text, "exit code %d", exit_code);
  }
  return text;
}

Child::Child(const ChildSpec& spec) : started_(std::chrono::steady_clock::now()) {
  std::vector<char*> argv;
  for (const auto& a : spec.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int out_pipe[2] = {-1, -1}, err_pipe[2] = {-1, -1};
  const int devnull = ::open("/dev/null", O_RDWR | O_CLOEXEC);
  if (devnull < 0 || ::pipe2(err_pipe, O_CLOEXEC) != 0 || (spec.capture_stdout && ::pipe2(out_pipe, O_CLOEXEC) != 0))
    throw IoError(std::string("batch: cannot make the pipes for a child: ") + std::strerror(errno));
  if (!spec.stderr_copy.empty()) {
    copy_fd_ = ::open(spec.stderr_copy.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (copy_fd_ < 0) throw IoError(spec.stderr_copy + ": cannot create: " + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) throw IoError(std::string("batch: cannot fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) _exit(127);  // the batch died before prctl took effect
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::dup2(devnull, STDIN_FILENO);
    ::dup2(spec.capture_stdout ? out_pipe[1] : devnull, STDOUT_FILENO);
    ::dup2(err_pipe[1], STDERR_FILENO);
    if (!spec.cwd.empty() && ::chdir(spec.cwd.c_str()) != 0) child_fail("enter", spec.cwd.c_str());
    ::execv(argv[0], argv.data());
    child_fail("run", argv[0]);
  }
  ::setpgid(pid_, pid_);  // also here, so kill_now works even before the child ran setpgid
  ::close(devnull);
  close_fd(out_pipe[1]);
  close_fd(err_pipe[1]);
  out_fd_ = out_pipe[0];
  err_fd_ = err_pipe[0];
  for (int fd : {out_fd_, err_fd_})
    if (fd >= 0) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
}

Child::~Child() {
  if (!reaped_) {
    kill_now();
    ChildEnd ignored;
    reap(ignored, true);
  }
  close_fd(out_fd_);
  close_fd(err_fd_);
  close_fd(copy_fd_);
}

void Child::drain(const std::function<void(const std::string&)>& on_line) {
  char buffer[16384];
  for (int* fd : {&out_fd_, &err_fd_}) {
    while (*fd >= 0) {
      const ssize_t got = ::read(*fd, buffer, sizeof buffer);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) break;  // EAGAIN: nothing more for now
      if (got == 0) {
        close_fd(*fd);
        break;
      }
      if (fd == &out_fd_) {
        out_.append(buffer, std::size_t(got));
        continue;
      }
      if (copy_fd_ >= 0 && ::write(copy_fd_, buffer, std::size_t(got)) != got) close_fd(copy_fd_);
      err_tail_.append(buffer, std::size_t(got));
      if (err_tail_.size() > kStderrTailBytes) err_tail_.erase(0, err_tail_.size() - kStderrTailBytes / 2);
      partial_line_.append(buffer, std::size_t(got));
      std::size_t start = 0;
      for (std::size_t nl; (nl = partial_line_.find_first_of("\r\n", start)) != std::string::npos; start = nl + 1)
        if (nl > start) on_line(partial_line_.substr(start, nl - start));
      partial_line_.erase(0, start);
    }
  }
}

double Child::seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
}

void Child::kill_now() {
  if (!reaped_ && pid_ > 0) ::kill(-pid_, SIGKILL);
}

bool Child::reap(ChildEnd& end, bool block) {
  if (reaped_) return false;
  int status = 0;
  pid_t got;
  do got = ::waitpid(pid_, &status, block ? 0 : WNOHANG);
  while (got < 0 && errno == EINTR);
  if (got != pid_) return false;
  reaped_ = true;
  end = ChildEnd();
  end.seconds = seconds();
  end.timed_out = timed_out;
  if (WIFEXITED(status)) end.exit_code = WEXITSTATUS(status);
  else if (WIFSIGNALED(status)) end.signal = WTERMSIG(status);
  return true;
}

// ---- interrupts ---------------------------------------------------------------------------------

namespace {

std::atomic<int> g_signal{0};
int g_wake[2] = {-1, -1};
struct sigaction g_previous[3];
constexpr int kSignals[3] = {SIGINT, SIGTERM, SIGHUP};

void on_signal(int sig) {
  g_signal.store(sig);
  const char byte = 1;
  [[maybe_unused]] const ssize_t woke = ::write(g_wake[1], &byte, 1);  // if full, the flag is enough
}

}  // namespace

InterruptGuard::InterruptGuard() {
  if (::pipe2(g_wake, O_CLOEXEC | O_NONBLOCK) != 0)
    throw IoError(std::string("batch: cannot make a pipe: ") + std::strerror(errno));
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (int i = 0; i < 3; ++i) {
    ::sigaction(kSignals[i], nullptr, &g_previous[i]);
    // An ignored signal stays ignored: under nohup a hangup, in a background job a Ctrl-C, must not
    // stop the batch.
    if (g_previous[i].sa_handler != SIG_IGN) ::sigaction(kSignals[i], &sa, nullptr);
  }
}

InterruptGuard::~InterruptGuard() {
  for (int i = 0; i < 3; ++i) ::sigaction(kSignals[i], &g_previous[i], nullptr);
  close_fd(g_wake[0]);
  close_fd(g_wake[1]);
}

int InterruptGuard::signal_received() { return g_signal.load(); }
int InterruptGuard::wake_fd() { return g_wake[0]; }

}  // namespace gravifix::batch
