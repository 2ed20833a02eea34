#pragma once
// The exit codes of the gravifix commands (documented in docs/cli.md). The CLI returns them; the
// batch reads them from its children (`gravifix diagnose`, `gravifix run`) and returns them for
// itself, so they are defined here, below the CLI.
namespace gravifix {

enum ExitCode : int {
  kOk = 0,
  kUsage = 1,       // bad command line
  kInputError = 2,  // at least one input could not be read (others are still reported)
  kInternal = 3,    // unexpected failure (a bug)
  kNotClean = 4,    // clean wrote its best result, but some check still fails (see the log)
  kIncomplete = 5,  // merge: a shard is missing or did not finish; nothing written
};

}  // namespace gravifix
