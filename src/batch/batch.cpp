// A whole collection, unattended (`gravifix batch IN_DIR --out OUT_DIR`). Every model is diagnosed
// and then run by a child process (`gravifix diagnose --csv`, `gravifix run`), so one model's crash,
// abort or time-out is its own failure; the batch process itself never parses a mesh. See
// docs/cli.md (batch) and docs/scale-out.md.
#include <sys/file.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include "batch/csv.hpp"
#include "batch/models.hpp"
#include "batch/options.hpp"
#include "batch/plan.hpp"
#include "batch/progress.hpp"
#include "batch/runner.hpp"
#include "batch/batch.hpp"
#include "batch/exit_code.hpp"
#include "mesh/status_string.hpp"
#include "pipeline/run_lock.hpp"
#include "report/batch_report.hpp"
#include "stream/atomic_write.hpp"
#include "stream/mesh_formats.hpp"
#include "core/errors.hpp"

namespace gravifix::batch {

namespace fs = std::filesystem;

namespace {

std::string read_file_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string models_text(std::size_t n) { return std::to_string(n) + (n == 1 ? " model" : " models"); }

// "gravifix run: simplify 0/1, 2.5 s" -> "simplify"; "" for other lines.
std::string run_stage(const std::string& line) {
  const std::string prefix = "gravifix run: ";
  if (!line.starts_with(prefix)) return "";
  const std::size_t comma = line.find(',', prefix.size());
  const std::string head = line.substr(prefix.size(), comma == std::string::npos ? std::string::npos : comma - prefix.size());
  const std::size_t space = head.rfind(' ');
  return space == std::string::npos ? head : head.substr(0, space);
}

// The child's last "gravifix: ..." line (its error or warning) without the prefix, else its last
// line: the failure reason. Progress lines ("gravifix run: clean 0/1, ...") are passed over.
std::string last_message(const std::string& stderr_text) {
  std::string last_any, last_gravifix;
  std::size_t start = 0;
  while (start < stderr_text.size()) {
    std::size_t end = stderr_text.find_first_of("\r\n", start);
    if (end == std::string::npos) end = stderr_text.size();
    const std::string line = stderr_text.substr(start, end - start);
    if (!line.empty() && run_stage(line).empty()) {
      last_any = line;
      if (line.starts_with("gravifix: ")) last_gravifix = line.substr(10);
    }
    start = end + 1;
  }
  return last_gravifix.empty() ? last_any : last_gravifix;
}

// The one row of `gravifix diagnose --csv`, by column name; nullopt when the output is not that.
std::optional<std::map<std::string, std::string>> diagnose_csv_row(const std::string& text) {
  std::vector<CsvRecord> records;
  try {
    records = parse_csv(text, "diagnose output");
  } catch (const InputError&) {
    return std::nullopt;
  }
  if (records.size() != 2 || records[0].size() != records[1].size()) return std::nullopt;
  std::map<std::string, std::string> row;
  for (std::size_t i = 0; i < records[0].size(); ++i) row[records[0][i]] = records[1][i];
  if (!row.count("ok") || !row.count("error")) return std::nullopt;
  return row;
}

// Holds OUT_DIR/.batch-work/<name>.lock for the batch's lifetime, so two batches (or two copies of
// one shard) never work in the same folders at once. The kernel drops it when the process dies.
class FolderLock {
 public:
  FolderLock(const fs::path& file, const std::string& what) {
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw IoError(file.string() + ": cannot create the lock file: " + std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0)
      throw IoError(what + ": another gravifix batch is working there (" + file.string() + " is locked)");
  }
  ~FolderLock() { ::close(fd_); }
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// OUT_DIR/report.html (`--report`) from the summary's rows; the models' pages come from their runs.
void write_batch_page(const fs::path& out_dir, const std::string& summary_csv, std::ostream& out) {
  const std::vector<CsvRecord> records = parse_csv(summary_csv, (out_dir / "summary.csv").string());
  if (records.empty()) return;
  out << "wrote " << report::write_batch_report(out_dir.string(), records[0], {records.begin() + 1, records.end()}) << "\n";
}

class Batch {
 public:
  Batch(BatchOptions o, std::ostream& out, std::ostream& err)
      : opt_(std::move(o)), options_(options_text(opt_)), out_(out), err_(err) {}
  int run();

 private:
  CollectionPlan take_shard();
  void check_allocation(const CollectionPlan& plan) const;
  void write_shard_plan(const std::string& fingerprint) const;
  bool diagnose(const std::vector<std::size_t>& todo, std::vector<std::size_t>& to_run);
  bool run_models(const std::vector<std::size_t>& todo);
  void diagnosed(std::size_t m, const Child& child, const ChildEnd& end, std::vector<std::size_t>& to_run);
  void reconsider(std::size_t m, BatchRow record, std::vector<std::size_t>& to_run);
  void queue_run(std::size_t m, BatchRow diagnosed, std::vector<std::size_t>& to_run);
  void ran(std::size_t m, const Child& child, const ChildEnd& end);
  void settle(std::size_t m, BatchRow row, bool settled, bool all_staged = false);
  int finish(bool nothing_to_do);
  fs::path staging(std::size_t m) const { return work_dir_ / std::to_string(m); }
  // An STL or OBJ model's binary PLY, converted once by its diagnose child for its run child (beside
  // the staging folders: not an output); empty for a PLY.
  std::string converted(std::size_t m) const {
    if (mesh_format_of(models_[m].rel) == MeshFormat::ply) return {};
    return (work_dir_ / ("converted-" + std::to_string(m) + ".ply")).string();
  }

  BatchOptions opt_;
  std::string options_;
  std::ostream& out_;
  std::ostream& err_;
  fs::path in_dir_, out_dir_, work_dir_;
  std::vector<BatchModel> models_;
  std::vector<std::optional<BatchRow>> final_;  // per model, once its row is final in this batch
  std::vector<BatchRow> diagnosed_;             // per model, the row its run starts from
  std::vector<uint64_t> faces_;                 // per model, faces declared by its header
  std::unique_ptr<BatchProgress> progress_;
  unsigned cores_ = std::max(1u, std::thread::hardware_concurrency());
};

// This shard's models of the collection's split (all of them unsharded), checked against the
// allocation when there is one.
CollectionPlan Batch::take_shard() {
  std::vector<BatchModel> all = find_models(in_dir_, out_dir_);
  if (all.empty()) throw IoError(opt_.in_dir + ": no *.ply files found");
  CollectionPlan plan = plan_models(all, opt_.shard_count);
  for (std::size_t m = 0; m < all.size(); ++m)
    if (plan.shard[m] == opt_.shard_index) models_.push_back(std::move(all[m]));
  if (opt_.max_memory) check_allocation(plan);
  return plan;
}

// Refuses, before any work, a shard that holds a model the allocation cannot: the scheduler would
// kill the whole task when that model's turn came.
void Batch::check_allocation(const CollectionPlan& plan) const {
  std::string refused;
  uint64_t need = 0;
  std::size_t count = 0;
  for (std::size_t m = 0, a = 0; a < plan.shard.size(); ++a) {
    if (plan.shard[a] != opt_.shard_index) continue;
    const HeaderCounts& c = plan.counts[a];
    const uint64_t peak = planned_peak(models_[m].bytes, c.vertices, c.faces, opt_.memory_budget);
    if (peak > opt_.memory_budget) {
      need = std::max(need, peak);
      if (++count <= 3) refused += (refused.empty() ? "" : ", ") + models_[m].rel + " (" + std::to_string(peak >> 20) + " MiB)";
    }
    ++m;
  }
  if (count == 0) return;
  throw std::invalid_argument(
      "batch: " + std::to_string(count) + (count == 1 ? " model needs" : " models need") + " more than the " +
      std::to_string(opt_.memory_budget >> 20) + " MiB budget that --max-memory " + std::to_string(opt_.max_memory >> 20) +
      " MiB (the allocation) leaves: " + refused + (count > 3 ? ", ..." : "") + "; ask for at least " +
      std::to_string((need + kBatchProcessBytes + (1 << 20) - 1) >> 20) + " MiB (gravifix batch --plan); nothing was done");
}

// The models this shard was given, written before any work: merge tells a shard that started and
// did not finish (this file, no summary) from one that never ran, and a summary from another split.
void Batch::write_shard_plan(const std::string& fingerprint) const {
  std::string text = "fingerprint " + fingerprint + "\nmodels " + std::to_string(models_.size()) + "\n";
  for (const auto& m : models_) text += m.rel + "\n";
  write_text_atomic((out_dir_ / (summary_base_name(opt_) + ".plan")).string(), text);
}

int Batch::run() {
  std::error_code ec;
  if (!fs::is_directory(opt_.in_dir, ec)) throw IoError(opt_.in_dir + ": not a folder (batch needs a folder of *.ply)");
  in_dir_ = fs::canonical(opt_.in_dir);
  fs::create_directories(opt_.out_dir, ec);
  if (ec) throw IoError(opt_.out_dir + ": cannot create the output folder: " + ec.message());
  out_dir_ = fs::canonical(opt_.out_dir);
  if (out_dir_ == in_dir_) throw std::invalid_argument("batch: --out must not be the input folder itself");
  const CollectionPlan plan = take_shard();

  const fs::path work_root = out_dir_ / ".batch-work";
  fs::create_directories(work_root);
  const std::string tag = opt_.shard_count > 1 ? "shard-" + std::to_string(opt_.shard_index) + "-of-" +
                                                     std::to_string(opt_.shard_count)
                                               : "all";
  FolderLock lock(work_root / (tag + ".lock"), out_dir_.string());
  work_dir_ = work_root / tag;
  fs::remove_all(work_dir_);  // what a killed batch left half-done
  // The summaries' temporaries of a batch killed while writing them (a run reclaims its own
  // model folder the same way: pipeline/run_lock.hpp).
  for (const std::string& n : reclaim_dead_temporaries(out_dir_.string()))
    err_ << "batch: removed " << (out_dir_ / n).string() << ", a temporary of a process that is gone\n";
  fs::create_directories(work_dir_);
  // The old summary goes before the new plan: a plan never sits beside a summary of an earlier run
  // unless this run wrote that summary (finish writes it again when there is nothing to do).
  for (const char* ext : {".csv", ".json"}) fs::remove(out_dir_ / (summary_base_name(opt_) + ext), ec);
  if (opt_.shard_count > 1) write_shard_plan(plan.fingerprint);
  final_.resize(models_.size());
  diagnosed_.resize(models_.size());
  faces_.resize(models_.size());

  std::vector<std::size_t> todo, to_run;  // to diagnose (then maybe run); to run on a recorded diagnosis
  for (std::size_t m = 0; m < models_.size(); ++m) {
    BatchModel& model = models_[m];
    if (!model.clashes_with.empty()) {  // its folder is the other model's: leave it alone
      BatchRow row = new_row(model, options_);
      row.outcome = "failed";
      row.cause = "name_clash";
      row.reason = "same output folder as " + model.clashes_with + "; rename one of them";
      final_[m] = row;
    } else if (auto record = opt_.redo ? std::nullopt
                                       : reusable_record(model, run_options_text(opt_), opt_.rehash,
                                                         opt_.memory_budget)) {
      reconsider(m, std::move(*record), to_run);
    } else {
      todo.push_back(m);
    }
  }
  progress_ = std::make_unique<BatchProgress>(!opt_.quiet, models_.size(),
                                              models_.size() - todo.size() - to_run.size());
  if (todo.empty() && to_run.empty()) return finish(true);

  InterruptGuard interrupts;
  const bool complete = (todo.empty() || diagnose(todo, to_run)) && run_models(to_run);
  if (!complete) {
    const int sig = InterruptGuard::signal_received();
    progress_->note(std::string("gravifix batch: stopped by SIG") + sigabbrev_np(sig) +
                    "; the models not yet done are redone by the same command");
    progress_.reset();
    fs::remove_all(work_dir_, ec);
    return 128 + sig;
  }
  return finish(false);
}

bool Batch::diagnose(const std::vector<std::size_t>& todo, std::vector<std::size_t>& to_run) {
  std::vector<BatchTask> tasks;
  uint64_t bytes = 0;
  for (std::size_t m : todo) {
    tasks.push_back({m, diagnose_memory(models_[m].bytes, opt_.memory_budget),
                     ChildSpec{diagnose_argv(opt_, models_[m].rel, converted(m)), in_dir_.string(), true, ""}});
    bytes += models_[m].bytes;
  }
  const std::string others = todo.size() < models_.size() ? " (the others are settled)" : "";
  progress_->phase("diagnose",
                   "gravifix batch: diagnosing " + std::to_string(todo.size()) + " of " + models_text(models_.size()) + others,
                   bytes);
  TaskEvents events;
  events.started = [&](const BatchTask& t) { progress_->started(models_[t.model].rel); };
  events.finished = [&](const BatchTask& t, const Child& c, const ChildEnd& e) { diagnosed(t.model, c, e, to_run); };
  events.tick = [&] { progress_->tick(); };
  return run_tasks(std::move(tasks), {opt_.jobs, opt_.memory_budget, opt_.time_limit_seconds}, events);
}

void Batch::diagnosed(std::size_t m, const Child& child, const ChildEnd& end, std::vector<std::size_t>& to_run) {
  BatchModel& model = models_[m];
  BatchRow row = new_row(model, options_);  // hashes the file, which the child has just read
  row.diagnose_seconds = end.seconds;
  const auto csv = end.exited() && (end.exit_code == kOk || end.exit_code == kInputError)
                       ? diagnose_csv_row(child.stdout_text())
                       : std::nullopt;
  bool settled = true;
  if (!csv) {
    row.outcome = "failed";
    row.cause = end.timed_out ? "timeout" : end.signal ? "crashed" : "diagnose_error";
    const std::string message = last_message(child.stderr_tail());
    row.reason = "diagnose " + end.describe(opt_.time_limit_seconds) + (message.empty() ? "" : ": " + message);
    settled = false;  // may be the machine's fault (memory, time): tried again next time
  } else if (csv->at("ok") != "yes") {
    row.outcome = "failed";
    row.cause = "unreadable";  // a fact about these bytes: not retried until the file changes
    row.reason = csv->at("error");
  } else {
    auto field = [&](const char* name) { return csv->count(name) ? csv->at(name) : std::string(); };
    row.encoding = field("encoding");
    row.vertices = field("vertices");
    row.faces = field("faces");
    row.colour = field("colour");
    row.point_cloud = field("point_cloud");
    row.shells = field("shells");
    row.welded_shells = field("welded_shells");
    row.needs_cleaning = field("needs_cleaning");
    if (const auto skip = skip_rule(row, opt_)) {
      row.outcome = "skipped";
      row.cause = skip->cause;
      row.reason = skip->reason;
    } else {
      queue_run(m, std::move(row), to_run);
      progress_->finished(model.rel, model.bytes, nullptr, end.seconds);
      return;
    }
  }
  progress_->finished(model.rel, model.bytes, &row, end.seconds);
  settle(m, std::move(row), settled);
}

// A record for this input and these run options. This batch's skip rules decide again from its
// diagnosis, so a change of --max-shells or --require-colour runs no done model again; it only
// runs a model that was skipped and no longer is, and skips one that now is (its outputs go).
void Batch::reconsider(std::size_t m, BatchRow record, std::vector<std::size_t>& to_run) {
  BatchRow row = record;
  row.options = options_;
  const auto skip = record.cause == "unreadable" ? std::nullopt : skip_rule(record, opt_);
  if (skip) {
    row.outcome = "skipped";
    row.cause = skip->cause;
    row.reason = skip->reason;
    row.status.clear();
    row.run_seconds = 0;
    row.run_memory = 0;
  } else if (record.outcome == "skipped") {
    queue_run(m, std::move(row), to_run);
    return;
  }
  if (row.outcome != record.outcome || row.reason != record.reason) settle(m, row, true);
  else if (row.options != record.options) write_record(models_[m], row);
  final_[m] = std::move(row);
}

void Batch::queue_run(std::size_t m, BatchRow diagnosed, std::vector<std::size_t>& to_run) {
  diagnosed.outcome.clear();
  diagnosed.cause.clear();
  diagnosed.reason.clear();
  faces_[m] = header_faces(diagnosed);
  diagnosed_[m] = std::move(diagnosed);
  to_run.push_back(m);
}

bool Batch::run_models(const std::vector<std::size_t>& todo) {
  if (todo.empty()) return true;
  std::vector<BatchTask> tasks;
  uint64_t faces = 0;
  for (std::size_t m : todo) {
    const uint64_t memory = run_memory(faces_[m], opt_.memory_budget);
    diagnosed_[m].run_memory = memory;
    // A model that needs more than half the budget runs alone: give it every core.
    const unsigned threads = opt_.threads ? opt_.threads
                             : memory * 2 > opt_.memory_budget ? cores_
                                                               : std::max(1u, cores_ / opt_.jobs);
    fs::create_directories(staging(m));
    // Converted by this batch's diagnosis when there was one (a recorded diagnosis: not).
    std::string from = converted(m);
    if (!from.empty() && !fs::is_regular_file(from)) from.clear();
    ChildSpec spec{run_argv(opt_, models_[m].rel, staging(m).string(), from, memory, threads), in_dir_.string(), false,
                   (staging(m) / (models_[m].stem + ".stderr")).string()};
    tasks.push_back({m, memory, std::move(spec)});
    faces += faces_[m];
  }
  progress_->phase("run", "gravifix batch: running " + models_text(todo.size()), faces);
  TaskEvents events;
  events.started = [&](const BatchTask& t) { progress_->started(models_[t.model].rel); };
  events.stderr_line = [&](const BatchTask& t, const std::string& line) {
    const std::string stage = run_stage(line);
    if (!stage.empty()) progress_->stage(models_[t.model].rel, stage);
  };
  events.finished = [&](const BatchTask& t, const Child& c, const ChildEnd& e) { ran(t.model, c, e); };
  events.tick = [&] { progress_->tick(); };
  return run_tasks(std::move(tasks), {opt_.jobs, opt_.memory_budget, opt_.time_limit_seconds}, events);
}

void Batch::ran(std::size_t m, const Child& child, const ChildEnd& end) {
  BatchRow row = diagnosed_[m];
  row.run_seconds = end.seconds;
  const std::string message = last_message(child.stderr_tail());
  const fs::path status_file = staging(m) / (models_[m].stem + ".status");
  std::string status;
  if (end.exited() && (end.exit_code == kOk || end.exit_code == kNotClean)) {
    status = read_file_text(status_file);
    if (!status.empty() && status.back() == '\n') status.pop_back();
    try {
      parse_status_string(status);
    } catch (const StatusParseError&) {
      status.clear();
    }
  }
  const bool done = !status.empty();
  if (done) {
    row.outcome = "done";
    row.status = status;
    if (end.exit_code == kNotClean) {
      row.cause = "partial";
      row.reason = message.empty() ? "a check still fails (see the log)" : message;
    }
  } else {
    row.outcome = "failed";
    row.cause = end.timed_out ? "timeout" : end.signal ? "crashed" : "run_error";
    row.reason = "run " + end.describe(opt_.time_limit_seconds);
    if (end.exited() && (end.exit_code == kOk || end.exit_code == kNotClean)) row.reason += ", but no valid status string";
    if (!message.empty()) row.reason += ": " + message;
  }
  progress_->finished(models_[m].rel, faces_[m], &row, end.seconds);
  settle(m, std::move(row), done, done);
}

// The row is final for this batch; the model folder is made to hold it (and the record when the
// outcome is settled). The run's staging folder goes away either way.
void Batch::settle(std::size_t m, BatchRow row, bool settled, bool all_staged) {
  publish_model(models_[m], row, settled, staging(m), all_staged);
  std::error_code ec;
  fs::remove_all(staging(m), ec);
  if (const std::string c = converted(m); !c.empty()) fs::remove(c, ec);
  final_[m] = std::move(row);
}

int Batch::finish(bool nothing_to_do) {
  std::vector<BatchRow> rows;
  for (auto& r : final_) rows.push_back(std::move(*r));
  sort_rows(rows);
  const std::string base = summary_base_name(opt_);
  write_text_atomic((out_dir_ / (base + ".csv")).string(), rows_csv(rows, {opt_.timings, false}));
  write_text_atomic((out_dir_ / (base + ".json")).string(), rows_json(rows, options_, opt_.timings));
  std::error_code ec;
  fs::remove_all(work_dir_, ec);
  if (opt_.report) write_batch_page(out_dir_, rows_csv(rows, {opt_.timings, false}), out_);
  const BatchTotals totals = batch_totals(rows);
  if (nothing_to_do)
    progress_->note("gravifix batch: nothing to do: " + models_text(rows.size()) +
                    ", all settled for these inputs and options (--redo to do them again)");
  progress_.reset();
  out_ << "wrote " << (out_dir_ / (base + ".csv")).string() << " and " << base << ".json ("
            << models_text(rows.size()) << ")\n"
            << totals_text(totals);
  return totals.failed ? kNotClean : kOk;
}

}  // namespace

int run_batch(BatchOptions options, std::ostream& out, std::ostream& err) {
  return Batch(std::move(options), out, err).run();
}

}  // namespace gravifix::batch
