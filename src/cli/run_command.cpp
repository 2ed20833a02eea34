#include <pthread.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <thread>

#include "args.hpp"
#include "commands.hpp"
#include "stream/atomic_write.hpp"
#include "pipeline/chunk_store.hpp"
#include "pipeline/run_pipeline.hpp"
#include "report/run_report.hpp"

namespace gravifix::cli {

namespace {

// Ctrl-C or a kill (SIGTERM): remove the chunk folder and the outputs still under their temporary
// names ("<path>.tmp.<pid>"), then exit 130. Best effort: the process is ending anyway, and the
// finished outputs (already renamed) are complete files. The signals are taken by a thread of
// their own (sigwait), not by a handler: a handler interrupts whatever the thread was doing, and
// the cleanup allocates — interrupting malloc (or malloc_trim, which holds the heap's lock for
// milliseconds) deadlocked the process.
std::string g_out_dir;
std::atomic<bool> g_interrupted{false};

void clean_up_and_exit() {
  gravifix::refuse_new_outputs();
  gravifix::remove_all_temp_folders();
  // The run's threads go on until the exit: an output started meanwhile is caught by a later pass
  // (with the chunk folder gone they soon fail, and wait for the exit).
  const std::string suffix = ".tmp." + std::to_string(::getpid());
  const std::filesystem::path out = g_out_dir.empty() ? "." : g_out_dir;
  for (int pass = 0; pass < 3; ++pass) {
    std::error_code ec;
    for (const auto& folder : {out, out / "report"})  // the report's pictures are in report/
      for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
        const std::string n = e.path().filename().string();
        if (n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
          std::filesystem::remove(e.path(), ec);
      }
    ::usleep(20000);
  }
  ::_exit(130);
}

// Blocks SIGINT and SIGTERM in this thread (and so in every thread created after it) and starts
// the thread that waits for them.
void take_interrupts() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set] {
    int sig = 0;
    while (sigwait(&set, &sig) != 0) {
    }
    g_interrupted = true;
    clean_up_and_exit();
  }).detach();
}

// One line per stage change when stderr is not a terminal; a rewritten line when it is.
class ProgressDisplay {
 public:
  explicit ProgressDisplay(bool enabled) : enabled_(enabled), tty_(isatty(STDERR_FILENO)) {}
  ~ProgressDisplay() {
    if (tty_ && printed_) std::fputs("\n", stderr);
  }
  void operator()(const RunProgress& p) {
    if (!enabled_) return;
    char eta[48] = "";
    if (p.eta_seconds >= 0) std::snprintf(eta, sizeof eta, ", about %.0f s left", p.eta_seconds);
    char line[256];
    std::snprintf(line, sizeof line, "gravifix run: %s %llu/%llu, %.1f s%s", p.stage.c_str(),
                  static_cast<unsigned long long>(p.done), static_cast<unsigned long long>(p.total),
                  p.elapsed_seconds, eta);
    if (tty_) {
      std::fprintf(stderr, "\r%-100s", line);
      printed_ = true;
    } else if (p.stage != last_stage_ || p.done == p.total) {
      std::fprintf(stderr, "%s\n", line);
    }
    last_stage_ = p.stage;
  }

 private:
  bool enabled_, tty_;
  bool printed_ = false;
  std::string last_stage_;
};

}  // namespace

int run_command(const std::vector<std::string>& args) {
  RunOptions opt;
  bool quiet = false, with_report = false;
  unsigned threads = 0;
  report::RunReportOptions report_opt;
  const std::string input =
      Args("run")
          .text({"--out", "-o"}, opt.out_dir)
          .size("--memory-budget", opt.memory_budget)
          .count("--threads", threads, 1, 4096)
          .targets("--targets", opt.targets)
          .count("--min-vertices", opt.min_vertices)
          .count("--cluster-faces", opt.cluster_faces, 1, 1u << 30)
          .count("--max-iterations", opt.max_iterations, 0, 1000)
          .text("--temp-dir", opt.temp_dir)
          .text("--converted", opt.converted_input)
          .flag("--no-error", opt.measure_error, false)
          .flag("--recompute-normals", opt.recompute_normals)
          .flag("--quiet", quiet)
          .flag("--report", with_report)
          .picture_size("--report-size", report_opt.width, report_opt.height)
          .parse_one(args, "run: one input file at a time (use batch for folders)");
  if (input.empty()) throw std::invalid_argument("run: give the PLY scan to process");
  g_out_dir = opt.out_dir.empty() ? std::filesystem::path(input).parent_path().string() : opt.out_dir;
  take_interrupts();  // before any worker thread exists, so they all inherit the blocked signals
  std::unique_ptr<tbb::global_control> limit;
  if (threads) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  opt.threads = threads;
  ProgressDisplay display(!quiet);
  opt.progress = [&](const RunProgress& p) { display(p); };
  RunResult r;
  try {
    r = run_pipeline(input, opt);
  } catch (...) {
    // Interrupted: the failure is the cleanup removing the files under the run; the signal
    // thread ends the process with 130.
    if (g_interrupted) for (;;) ::pause();
    throw;
  }
  if (!quiet) std::cout << r.log_text;
  else std::cout << r.status << "\n";
  if (with_report) {
    if (!quiet) display(RunProgress{"report", 0, 1, r.seconds, -1});
    report_opt.input = input;
    const std::filesystem::path dir = g_out_dir.empty() ? "." : g_out_dir;
    const report::RunReport rr =
        report::write_run_report((dir / (std::filesystem::path(input).stem().string() + ".log.jsonl")).string(), report_opt);
    if (!quiet) print_report(rr);
  }
  if (!r.clean_ok || !r.levels_ok) {
    std::cerr << "gravifix: warning: " << input << ": " << (r.clean_ok ? "a level" : "the clean mesh")
              << " did not pass every check; the best result was written (see the log for what remains)\n";
    return kNotClean;
  }
  return kOk;
}

}  // namespace gravifix::cli
