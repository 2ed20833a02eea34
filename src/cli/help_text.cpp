#include "help_text.hpp"

#include <embree3/rtcore_config.h>
#include <tbb/version.h>

#include <boost/version.hpp>
#include <map>

#include "git_revision.hpp"  // generated at build time (cmake/git_revision.cmake)

namespace gravifix::cli {

namespace {

const char* kExitCodes =
    "\n"
    "exit codes: 0 success, 1 bad command line, 2 an input could not be read or an output not\n"
    "written, 3 internal error, 4 written but some check still fails (see the log; batch: some\n"
    "model failed), 5 merge: a shard is missing or incomplete, 130 interrupted (run)\n";

// One entry per command, in the order of the overview. Options are those the command's parser
// accepts (src/cli/*_command.cpp); docs/cli.md has the full description of each.
const std::map<std::string, std::string>& command_texts() {
  static const std::map<std::string, std::string> texts = {
      {"diagnose",
       "usage: gravifix diagnose PATH... [options]\n"
       "One row per scan (PLY, STL, OBJ); folders are searched recursively for *.ply, *.stl, *.obj.\n"
       "Writes nothing.\n"
       "  --intersections   also find self-intersecting face pairs (exact)\n"
       "  --json            JSON output: every count and every step's time\n"
       "  --csv             CSV output, one row per file\n"
       "  --steps           (table) the seconds of every step per file\n"
       "  --strict          a face index out of range is an error, not a dropped face\n"
       "  --keep-converted PATH  (one STL or OBJ file; what `batch` passes) leave its converted PLY at PATH\n"},
      {"clean",
       "usage: gravifix clean SCAN.ply [options]\n"
       "Repairs the scan automatically, keeping native holes; writes SCAN_clean.ply and SCAN_clean.log.\n"
       "  -o, --output OUT.ply   output file (the log becomes OUT.log)\n"
       "  --log-json FILE        also write the log as JSON\n"
       "  --max-iterations N     iterations of the clean loop (default 10)\n"
       "  --recompute-normals    write area-weighted normals of the clean mesh (default: the scanner's)\n"
       "  --quiet                print only the status string\n"},
      {"simplify",
       "usage: gravifix simplify SCAN_clean.ply [options]\n"
       "Nested QEM levels keeping original vertices: SCAN_1M.ply, SCAN_100K.ply ... (vertex property\n"
       "orig_index) and SCAN_simplify.log.\n"
       "  --targets A,B,...      vertex counts of the levels (default 1000000,100000,50000)\n"
       "  --out DIR              output folder (default: beside the input; made when missing)\n"
       "  --min-vertices N       inputs with fewer vertices are not simplified (default 50000)\n"
       "  --recompute-normals    write each level's area-weighted normals (default: the input's)\n"},
      {"run",
       "usage: gravifix run SCAN.ply [options]\n"
       "The whole pipeline in bounded memory: DIR/SCAN_clean.ply, the levels, SCAN.log,\n"
       "SCAN.log.jsonl and SCAN.status. Progress goes to stderr.\n"
       "  -o, --out DIR          output folder (default: beside the input; made when missing)\n"
       "  --memory-budget SIZE   memory the run plans for (default 768M; 2G, 512M ...)\n"
       "  --threads N            worker threads (default: every core)\n"
       "  --targets A,B,...      vertex counts of the levels (default 1000000,100000,50000)\n"
       "  --min-vertices N       no levels for a clean mesh under N vertices (default 50000)\n"
       "  --cluster-faces N      faces per cluster instead of the budget's choice\n"
       "  --max-iterations N     iterations of the clean loop (default 10)\n"
       "  --temp-dir DIR         folder for the chunk files (default: the output folder)\n"
       "  --no-error             do not measure the levels' errors\n"
       "  --recompute-normals    the clean mesh's and each level's own normals (default: the scanner's)\n"
       "  --report               also write the run's visual report (see `gravifix help report`)\n"
       "  --report-size WxH      size of the report's pictures (default 1024x768)\n"
       "  --converted PATH       (an STL or OBJ input; what `batch` passes) read the PLY that\n"
       "                         `diagnose --keep-converted` left at PATH instead of converting again\n"
       "  --quiet                no progress; print only the status string\n"},
      {"batch",
       "usage: gravifix batch IN_DIR --out OUT_DIR [options]\n"
       "       gravifix batch --plan IN_DIR [--max-memory M] [--jobs N] [--shard I/N]\n"
       "Every *.ply, *.stl, *.obj under IN_DIR: diagnose, skip rules, `run` in child processes;\n"
       "OUT_DIR/<model>/, OUT_DIR/summary.csv and summary.json; a rerun does only what is missing.\n"
       "  -o, --out DIR          output folder (must not be IN_DIR)\n"
       "  -j, --jobs N           children at a time (default: one per core)\n"
       "  --memory-budget SIZE   memory all children together may use (default 4G)\n"
       "  --time-limit SECONDS   a child still running after this is killed (cause timeout)\n"
       "  --max-shells N         skip models with more shells (default 10)\n"
       "  --require-colour, --require-color  skip models without vertex colour\n"
       "  --shard I/N            take only shard I of N of the models (docs/scale-out.md)\n"
       "  --targets, --min-vertices, --max-iterations, --no-error, --cluster-faces  passed to run\n"
       "  --threads N            threads of each child\n"
       "  --no-timings           leave the duration columns out of the summaries\n"
       "  --quiet                no progress on stderr\n"
       "  --rehash               hash every input even when size and time match its record\n"
       "  --redo                 ignore the records: diagnose and run every model again\n"
       "  --gravifix PATH        the gravifix binary the children run (default: this one)\n"
       "  --max-memory SIZE      the memory the batch may use in all (a scheduler's allocation)\n"
       "  --plan                 print what each model needs and the suggested job array; run nothing\n"
       "  --report               every model's report and OUT_DIR/report.html, one row per model\n"},
      {"report",
       "usage: gravifix report DIR/SCAN.log.jsonl [--input SCAN.ply] [--report-size WxH]\n"
       "Pictures and a page of a finished run, from the files it wrote: DIR/SCAN_report.html with\n"
       "the pictures in DIR/report/ (self-contained: no network, no outside script).\n"
       "  --input SCAN.ply       the run's input, for the picture of its defects (default: the log's)\n"
       "  --report-size WxH      size of the pictures (default 1024x768)\n"},
      {"merge",
       "usage: gravifix merge [--out DIR] [--no-timings] OUT_DIR...\n"
       "Joins the shard summaries of one batch into summary.csv and summary.json (exit 5 when a\n"
       "shard is missing or did not finish; nothing is written then).\n"
       "  -o, --out DIR          where the merged summaries go\n"
       "  --no-timings           leave the duration columns out\n"},
      {"compare",
       "usage: gravifix compare A.ply B.ply [--heatmap OUT.ply]\n"
       "Symmetric Hausdorff, mean and RMS distances between two surfaces, also as % of A's diagonal.\n"
       "  --heatmap OUT.ply      B with each vertex's distance to A as quality and a colour ramp\n"},
      {"sample",
       "usage: gravifix sample OUT.ply [--faces N] [--clean]\n"
       "Writes the built-in scan-like sample: a terracotta sherd with incisions, native holes and a\n"
       "few defects.\n"
       "  --faces N              about N triangles\n"
       "  --clean                without the defects\n"},
  };
  return texts;
}

}  // namespace

const std::string& usage_text() {
  static const std::string text =
      "usage: gravifix <command> [options]\n"
      "       gravifix help COMMAND | gravifix COMMAND --help | gravifix --version\n"
      "\n"
      "Turns raw 3D scans (PLY; STL and OBJ are read too) of archaeological fragments into clean,\n"
      "analysis-ready meshes and nested simplified levels, fully automatically, in bounded memory.\n"
      "\n"
      "commands:\n"
      "  diagnose PATH... [--intersections] [--json|--csv] [--steps] [--strict]\n"
      "                     one row per scan (folders are searched recursively for *.ply, *.stl, *.obj)\n"
      "  clean SCAN.ply [-o OUT.ply] [--log-json FILE] [--max-iterations N] [--quiet]\n"
      "                     repair automatically, keeping native holes; writes SCAN_clean.ply and\n"
      "                     SCAN_clean.log; exit 4 when some check still fails\n"
      "  simplify SCAN_clean.ply [--targets 1000000,100000,50000] [--out DIR] [--min-vertices N]\n"
      "                     nested QEM levels keeping original vertices: SCAN_1M.ply, SCAN_100K.ply ...\n"
      "  run SCAN.ply [--out DIR] [--memory-budget 768M] [--threads N] [--targets ...]\n"
      "                     the whole pipeline in bounded memory: DIR/SCAN_clean.ply, the levels,\n"
      "                     SCAN.log, SCAN.log.jsonl and SCAN.status; exit 4 when a check still fails\n"
      "  batch IN_DIR --out OUT_DIR [--jobs N] [--memory-budget 4G] [--time-limit S] [--shard I/N] ...\n"
      "                     every *.ply, *.stl, *.obj under IN_DIR: diagnose, skip rules, `run` in children;\n"
      "                     OUT_DIR/<model>/ and OUT_DIR/summary.csv, summary.json; resumable\n"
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
      "  help [COMMAND]     this text, or one command's options\n"
      "\n"
      "options:\n"
      "  -h, --help         this text\n"
      "  --version          version, git revision and the Embree, TBB and Boost versions built with\n" +
      std::string(kExitCodes) +
      "\n"
      "See docs/cli.md for every option.\n";
  return text;
}

std::string command_help(const std::string& command) {
  const auto& texts = command_texts();
  const auto it = texts.find(command);
  return it == texts.end() ? std::string() : it->second + kExitCodes;
}

std::string version_text() {
  const std::string boost = std::to_string(BOOST_VERSION / 100000) + "." + std::to_string(BOOST_VERSION / 100 % 1000) +
                            "." + std::to_string(BOOST_VERSION % 100);
  return std::string("gravifix ") + GRAVIFIX_VERSION + "\n" +
         "git revision " + kGitRevision + "\n" +
         "built with Embree " + RTC_VERSION_STRING + ", TBB " + TBB_VERSION_STRING + ", Boost " + boost + "\n";
}

}  // namespace gravifix::cli
