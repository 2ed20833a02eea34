// Joins the summaries of a sharded batch (`gravifix merge`): see batch/merge.hpp.
#include <filesystem>
#include <fstream>
#include <ostream>
#include <iterator>
#include <map>
#include <optional>
#include <regex>
#include <set>

#include "batch/csv.hpp"
#include "batch/row.hpp"
#include "batch/exit_code.hpp"
#include "batch/merge.hpp"
#include "stream/atomic_write.hpp"
#include "core/errors.hpp"

namespace gravifix::batch {

namespace fs = std::filesystem;

namespace {

struct SummaryFile {
  fs::path path;
  unsigned shard = 0, shards = 1;  // 1: an unsharded (or already merged) summary
};

// The files summary.shard-I-of-N.EXT of `dir` (EXT: "csv" or "plan"), with I and N.
std::vector<SummaryFile> shard_files(const fs::path& dir, const std::string& ext) {
  static const std::regex shard_name(R"(summary\.shard-(\d+)-of-(\d+)\.(csv|plan))");
  std::vector<SummaryFile> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, shard_name) && m[3] == ext)
      found.push_back({e.path(), unsigned(std::stoul(m[1])), unsigned(std::stoul(m[2]))});
  }
  if (ec) throw IoError(dir.string() + ": cannot list: " + ec.message());
  return found;
}

// The shard summaries of `dir`, or its summary.csv when it holds no shards.
std::vector<SummaryFile> summaries_in(const fs::path& dir, bool may_be_empty) {
  std::vector<SummaryFile> found = shard_files(dir, "csv");
  if (found.empty() && fs::is_regular_file(dir / "summary.csv")) found.push_back({dir / "summary.csv"});
  if (found.empty() && !may_be_empty) throw IoError(dir.string() + ": no batch summary here (summary.csv or summary.shard-I-of-N.csv)");
  return found;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path.string() + ": cannot open");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// What a shard wrote before its work (summary.shard-I-of-N.plan): the split's fingerprint and
// the models it was given.
struct ShardPlan {
  std::string fingerprint;
  std::set<std::string> models;
};

std::optional<ShardPlan> read_plan(const fs::path& summary) {
  fs::path path = summary;
  path.replace_extension(".plan");
  std::ifstream in(path);
  if (!in) return std::nullopt;
  ShardPlan plan;
  std::string line;
  while (std::getline(in, line)) {
    if (line.starts_with("fingerprint ")) plan.fingerprint = line.substr(12);
    else if (!line.starts_with("models ")) plan.models.insert(line);
  }
  return plan;
}

// The shard plans of `dir` whose summary is not there: tasks that started and did not finish.
std::vector<SummaryFile> unfinished_in(const fs::path& dir) {
  std::vector<SummaryFile> found;
  for (SummaryFile& plan : shard_files(dir, "plan")) {
    plan.path.replace_extension(".csv");
    if (!fs::exists(plan.path)) found.push_back(std::move(plan));
  }
  return found;
}

std::string shard_text(unsigned i, unsigned n) { return std::to_string(i) + "/" + std::to_string(n); }

// Every shard 0..N-1 of one N, each once, each finished, each from the same split. Returns one line
// per shard that is not, empty when the set is whole. A given-twice or mixed-N set is a usage
// mistake, thrown.
std::vector<std::string> shard_problems(const std::vector<SummaryFile>& files, const std::vector<SummaryFile>& unfinished) {
  std::map<unsigned, std::set<unsigned>> seen;  // N -> shards
  for (const auto& f : files) {
    if (f.shards == 1) continue;
    if (!seen[f.shards].insert(f.shard).second)
      throw InputError("merge: shard " + shard_text(f.shard, f.shards) + " is given twice (" + f.path.string() + ")");
  }
  if (seen.size() > 1) throw InputError("merge: the summaries come from batches split into different numbers of shards");
  if (seen.empty() && !unfinished.empty()) seen[unfinished.front().shards];  // nothing finished yet
  std::vector<std::string> problems;
  std::set<unsigned> started;
  for (const auto& u : unfinished) {
    if (seen.begin()->first != u.shards) continue;  // a stale plan of another split
    started.insert(u.shard);
    problems.push_back("shard " + shard_text(u.shard, u.shards) + " is incomplete: it started (" +
                       fs::path(u.path).replace_extension(".plan").string() +
                       ") but wrote no summary (killed, out of time or memory, or still running)");
  }
  for (const auto& [n, shards] : seen) {
    std::string missing;
    for (unsigned i = 0; i < n; ++i)
      if (!shards.count(i) && !started.count(i)) missing += (missing.empty() ? "" : ", ") + shard_text(i, n);
    if (!missing.empty()) problems.push_back("missing shard summaries: " + missing + " (never started here)");
  }
  // A summary whose rows are not the models its plan gave it, or plans of different splits.
  std::map<std::string, std::vector<std::string>> by_fingerprint;
  for (const auto& f : files) {
    if (f.shards == 1) continue;
    const auto plan = read_plan(f.path);
    if (!plan) continue;  // a summary copied without its plan: its rows are checked for overlaps only
    by_fingerprint[plan->fingerprint].push_back(shard_text(f.shard, f.shards));
    std::set<std::string> rows;
    for (const auto& r : parse_rows_csv(read_text(f.path), f.path.string())) rows.insert(r.path);
    if (rows != plan->models)
      problems.push_back("shard " + shard_text(f.shard, f.shards) + " is incomplete: " + f.path.string() + " has " +
                         std::to_string(rows.size()) + " rows, its plan " + std::to_string(plan->models.size()) +
                         " models (a summary of an earlier run?)");
  }
  if (by_fingerprint.size() > 1) {
    std::string groups;
    for (const auto& [fp, list] : by_fingerprint) {
      groups += (groups.empty() ? "" : "; ") + fp + ":";
      for (const auto& s : list) groups += " " + s;
    }
    problems.push_back("the shards split different collections (the inputs changed between tasks): " + groups +
                       "; rerun the shards of the stale split");
  }
  return problems;
}

}  // namespace

int merge_summaries(const std::vector<fs::path>& dirs, std::string out, bool timings, std::ostream& log,
                    std::ostream& err) {
  if (out.empty()) out = dirs.front().string();
  std::vector<SummaryFile> files, unfinished;
  for (const auto& d : dirs) {
    for (auto& f : unfinished_in(d)) unfinished.push_back(std::move(f));
    for (auto& f : summaries_in(d, !unfinished.empty())) files.push_back(std::move(f));
  }
  if (const auto problems = shard_problems(files, unfinished); !problems.empty()) {
    for (const auto& p : problems) err << "gravifix: merge: " << p << "\n";
    err << "gravifix: merge: nothing written; resubmit the shards named (they resume)\n";
    return kIncomplete;
  }

  std::vector<BatchRow> rows;
  std::map<std::string, std::string> source_of;  // path -> summary file
  for (const auto& f : files) {
    const std::string text = read_text(f.path);
    const std::vector<CsvRecord> head = parse_csv(text.substr(0, text.find('\n') + 1), f.path.string());
    if (head.empty() || std::find(head[0].begin(), head[0].end(), "run_seconds") == head[0].end()) timings = false;
    for (auto& r : parse_rows_csv(text, f.path.string())) {
      auto [at, fresh] = source_of.emplace(r.path, f.path.string());
      if (!fresh) throw InputError("merge: " + r.path + " is in both " + at->second + " and " + f.path.string());
      if (!rows.empty() && r.options != rows.front().options)
        throw InputError("merge: " + f.path.string() + " was made with other options (\"" + r.options + "\", not \"" +
                         rows.front().options + "\")");
      rows.push_back(std::move(r));
    }
  }
  sort_rows(rows);
  const std::string options = rows.empty() ? std::string() : rows.front().options;
  std::error_code ec;
  fs::create_directories(out, ec);
  write_text_atomic((fs::path(out) / "summary.csv").string(), rows_csv(rows, {timings, false}));
  write_text_atomic((fs::path(out) / "summary.json").string(), rows_json(rows, options, timings));
  log << "merged " << files.size() << " summaries into " << (fs::path(out) / "summary.csv").string() << " and summary.json ("
      << rows.size() << " models)\n"
      << totals_text(batch_totals(rows));
  return kOk;
}

}  // namespace gravifix::batch
