#pragma once
// The gravifix binary as a child process, as the CLI tests run it: no shell (arguments are passed
// as they are), stdout and stderr captured in files outside the working folder, so a test that
// lists that folder sees only what gravifix wrote.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <sstream>
#include <string>
#include <vector>

#include "test_util.hpp"

extern char** environ;

namespace gftest {

struct GravifixRun {
  int exit_code = -1;
  std::string out, err;
};

/// Starts `gravifix args...` in `cwd` (empty: this process's folder), stdout and stderr into the
/// named files.
inline pid_t start_gravifix(const std::vector<std::string>& args, const std::string& out,
                            const std::string& err, const std::string& cwd = {}) {
  std::vector<std::string> argv = {GRAVIFIX_BINARY};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (!cwd.empty()) posix_spawn_file_actions_addchdir_np(&actions, cwd.c_str());
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, cargv[0], &actions, nullptr, cargv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE(rc == 0);
  return pid;
}

/// Waits for the child: its exit code, or 128 + the signal that ended it (for a test that kills it).
inline int end_code_of(pid_t pid) {
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/// Waits for the child, which must exit by itself (a signal's end fails the test), and returns
/// its exit code: a command that handles a signal exits with 128 + N of its own accord.
inline int exit_code_of(pid_t pid) {
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  return WEXITSTATUS(status);
}

/// Runs `gravifix args...` in `cwd` to its end.
inline GravifixRun run_gravifix(const std::vector<std::string>& args, const std::string& cwd = {}) {
  TempDir scratch;
  GravifixRun r;
  r.exit_code = exit_code_of(start_gravifix(args, scratch.file("out"), scratch.file("err"), cwd));
  r.out = read_bytes(scratch.file("out"));
  r.err = read_bytes(scratch.file("err"));
  return r;
}

/// The words of `line`, split at white space.
inline std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> w;
  std::istringstream in(line);
  for (std::string x; in >> x;) w.push_back(x);
  return w;
}

/// run_gravifix of the words of `command_line` ("clean X.ply --quiet"): for tests whose
/// arguments have no white space in them.
inline GravifixRun run_gravifix_line(const std::string& command_line, const std::string& cwd = {}) {
  return run_gravifix(words(command_line), cwd);
}

}  // namespace gftest
