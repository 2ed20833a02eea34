// gravifix: turns raw 3D scans of archaeological fragments into analysis-ready meshes.
#include <csignal>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "stream/errors.hpp"

namespace {

const char* kUsageText =
    "usage: gravifix <command> [options]\n"
    "\n"
    "commands:\n"
    "  diagnose PATH... [--intersections] [--json|--csv] [--steps] [--strict]\n"
    "                     one row per PLY scan (folders are searched recursively for *.ply)\n"
    "  clean SCAN.ply [-o OUT.ply] [--log-json FILE] [--max-iterations N] [--quiet]\n"
    "                     repair automatically, keeping native holes; writes SCAN_clean.ply and\n"
    "                     SCAN_clean.log; exit 4 when some check still fails\n"
    "  simplify SCAN_clean.ply [--targets 1000000,100000,50000] [--out DIR] [--min-vertices N]\n"
    "                     nested QEM levels keeping original vertices: SCAN_1M.ply, SCAN_100K.ply ...\n"
    "  run SCAN.ply [--out DIR] [--memory-budget 768M] [--threads N] [--targets ...]\n"
    "                     the whole pipeline in bounded memory: DIR/SCAN_clean.ply, the levels,\n"
    "                     SCAN.log, SCAN.log.jsonl and SCAN.status; exit 4 when a check still fails;\n"
    "                     --report [--report-size WxH]: also its report (see `report`)\n"
    "  batch IN_DIR --out OUT_DIR [--jobs N] [--memory-budget 4G] [--time-limit S] [--shard I/N] ...\n"
    "                     every *.ply under IN_DIR: diagnose, skip rules, `run` in child processes;\n"
    "                     OUT_DIR/<model>/ and OUT_DIR/summary.csv, summary.json; resumable;\n"
    "                     --report: every model's report and OUT_DIR/report.html\n"
    "  batch --plan IN_DIR [--max-memory M] [--jobs N] [--shard I/N]\n"
    "                     what each model needs (faces, peak memory, time) and its shard; the job\n"
    "                     array size and per-task memory to ask a scheduler for\n"
    "  report DIR/SCAN.log.jsonl [--input SCAN.ply] [--report-size 1024x768]\n"
    "                     pictures and a page of a finished run: DIR/SCAN_report.html, DIR/report/\n"
    "  merge [--out DIR] OUT_DIR...\n"
    "                     join the shard summaries of one batch into summary.csv and summary.json;\n"
    "                     exit 5 when a shard is missing or did not finish\n"
    "  compare A.ply B.ply [--heatmap OUT.ply]\n"
    "                     symmetric Hausdorff, mean and RMS distances, also as % of A's diagonal\n"
    "  sample OUT.ply [--faces N] [--clean]\n"
    "                     write the built-in scan-like sample (a terracotta sherd with incisions,\n"
    "                     native holes and a few defects)\n"
    "  help               this text\n"
    "\n"
    "See docs/cli.md for every option and the exit codes.\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace gravifix::cli;
  if (argc < 2) {
    std::cerr << kUsageText;
    return kUsage;
  }
  // Past a file-size limit (ulimit -f) a write raises SIGXFSZ, which ends the process where it
  // stands; ignored, the write fails with EFBIG instead and the error is reported like a full disk
  // (exit 2, temporaries removed, finished outputs untouched).
  std::signal(SIGXFSZ, SIG_IGN);
  const std::string cmd = argv[1];
  std::vector<std::string> args(argv + 2, argv + argc);
  try {
    if (cmd == "diagnose") return diagnose_command(args);
    if (cmd == "sample") return sample_command(args);
    if (cmd == "clean") return clean_command(args);
    if (cmd == "compare") return compare_command(args);
    if (cmd == "simplify") return simplify_command(args);
    if (cmd == "run") return run_command(args);
    if (cmd == "batch") return batch_command(args);
    if (cmd == "merge") return merge_command(args);
    if (cmd == "report") return report_command(args);
    if (cmd == "help" || cmd == "--help" || cmd == "-h") {
      std::cout << kUsageText;
      return kOk;
    }
    std::cerr << "gravifix: unknown command \"" << cmd << "\"\n" << kUsageText;
    return kUsage;
  } catch (const gravifix::InputError& e) {
    std::cerr << "gravifix: error: " << e.what() << "\n";
    return kInputError;
  } catch (const std::invalid_argument& e) {
    std::cerr << "gravifix: " << e.what() << "\n";
    return kUsage;
  } catch (const std::exception& e) {
    std::cerr << "gravifix: internal error: " << e.what() << "\n";
    return kInternal;
  }
}
