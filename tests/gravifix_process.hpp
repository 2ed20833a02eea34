#pragma once
// The gravifix binary as a child process, as the CLI tests run it: no shell (arguments are passed
// as they are), stdout and stderr captured in files outside the working folder, so a test that
// lists that folder sees only what gravifix wrote.
#include <catch2/catch.hpp>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "test_util.hpp"

extern char** environ;

namespace gftest {

struct GravifixRun {
  int exit_code = -1;  // 128 + the signal when one ended it
  std::string out, err;
};

/// Starts `gravifix args...` in `cwd` (empty: this process's folder), stdout and stderr into the
/// named files.
inline pid_t start_gravifix(const std::vector<std::string>& args, const std::string& out, const std::string& err,
                            const std::string& cwd = {}) {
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

/// Waits for the child: its exit code, or 128 + the signal that ended it.
inline int exit_code_of(pid_t pid) {
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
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

}  // namespace gftest
