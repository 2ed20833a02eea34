#include "batch/models.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <map>

#include "batch/hash.hpp"
#include "batch/options.hpp"
#include "stream/atomic_write.hpp"
#include "core/errors.hpp"
#include "stream/mesh_formats.hpp"

namespace gravifix::batch {

namespace fs = std::filesystem;

namespace {

constexpr const char* kRecordName = ".batch-row.csv";

bool is_under(const fs::path& p, const fs::path& folder) {
  if (folder.empty()) return false;  // no output folder (batch --plan)
  const auto [f, _] = std::mismatch(folder.begin(), folder.end(), p.begin(), p.end());
  return f == folder.end();
}

void stat_input(BatchModel& m) {
  struct stat st {};
  if (::stat(m.input.c_str(), &st) != 0) throw IoError(m.input + ": cannot stat");
  m.bytes = uint64_t(st.st_size);
  m.mtime_ns = int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
}

}  // namespace

std::vector<BatchModel> find_models(const fs::path& in_dir, const fs::path& out_dir) {
  std::vector<BatchModel> models;
  std::error_code ec;
  const fs::path out = fs::weakly_canonical(out_dir, ec);
  for (auto it = fs::recursive_directory_iterator(in_dir, fs::directory_options::skip_permission_denied, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) throw IoError(in_dir.string() + ": cannot list: " + ec.message());
    if (it->is_directory(ec) && is_under(it->path(), out)) {
      it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file(ec) || !is_mesh_file_name(it->path())) continue;
    BatchModel m;
    const fs::path rel = it->path().lexically_relative(in_dir);
    m.rel = rel.generic_string();
    m.input = it->path().string();
    m.folder = (out_dir / rel.parent_path() / rel.stem()).string();
    m.stem = rel.stem().string();
    stat_input(m);
    models.push_back(std::move(m));
  }
  std::sort(models.begin(), models.end(), [](const BatchModel& a, const BatchModel& b) { return a.rel < b.rel; });
  std::map<std::string, std::string> owner;  // folder -> first model to claim it
  for (auto& m : models) {
    auto [at, fresh] = owner.emplace(m.folder, m.rel);
    if (!fresh) m.clashes_with = at->second;
  }
  return models;
}

const std::string& input_hash(BatchModel& model) {
  if (model.hash.empty()) model.hash = hex64(fnv1a64_file(model.input));
  return model.hash;
}

std::optional<BatchRow> reusable_record(BatchModel& model, const std::string& run_options, bool rehash,
                                        uint64_t memory_budget) {
  const fs::path path = fs::path(model.folder) / kRecordName;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  std::vector<BatchRow> rows;
  try {
    std::string text;
    {
      std::ifstream in(path, std::ios::binary);
      text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    rows = parse_rows_csv(text, path.string());
  } catch (const InputError&) {
    return std::nullopt;  // damaged: the model is simply redone
  }
  // options_text puts the run options first: the skip rules after them are decided again.
  if (rows.size() != 1 || rows[0].path != model.rel || !rows[0].options.starts_with(run_options + ";") ||
      rows[0].input_bytes != model.bytes)
    return std::nullopt;
  BatchRow& row = rows[0];
  if (row.outcome == "done" && row.run_memory != run_memory(header_faces(row), memory_budget)) return std::nullopt;
  if (!rehash && row.input_mtime_ns == model.mtime_ns) {
    model.hash = row.input_hash;
    return row;
  }
  if (row.input_hash != input_hash(model)) return std::nullopt;
  if (row.input_mtime_ns != model.mtime_ns) {
    row.input_mtime_ns = model.mtime_ns;
    write_record(model, row);
  }
  return row;
}

void write_record(const BatchModel& model, const BatchRow& row) {
  write_text_atomic((fs::path(model.folder) / kRecordName).string(), rows_csv({row}, {true, true}));
}

BatchRow new_row(BatchModel& model, const std::string& options) {
  BatchRow row;
  row.path = model.rel;
  row.options = options;
  row.input_bytes = model.bytes;
  row.input_mtime_ns = model.mtime_ns;
  row.input_hash = input_hash(model);
  return row;
}

// The run's pictures (`run --report`) go into the model's report/ file by file: that folder name
// could also be another model's folder (a model report.ply beside the model's own folder), so it
// is never removed as a whole.
static void move_report_pictures(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  for (const auto& e : fs::directory_iterator(from))
    if (e.is_regular_file()) fs::rename(e.path(), to / e.path().filename());
}

void publish_model(const BatchModel& model, const BatchRow& row, bool settled, const fs::path& staged,
                   bool all_staged) {
  const fs::path folder = model.folder;
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw IoError(folder.string() + ": cannot create the model's folder: " + ec.message());
  fs::remove(folder / kRecordName, ec);  // first: from here until the new record, the model is unsettled
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() || e.is_symlink()) fs::remove(e.path());
  if (!staged.empty() && fs::is_directory(staged)) {
    for (const auto& e : fs::directory_iterator(staged)) {
      if (all_staged && e.is_directory() && e.path().filename() == "report") {
        move_report_pictures(e.path(), folder / "report");
        continue;
      }
      if (!e.is_regular_file()) continue;
      if (!all_staged && e.path().extension() != ".stderr") continue;
      fs::rename(e.path(), folder / e.path().filename());
    }
  }
  if (settled) write_record(model, row);
}

}  // namespace gravifix::batch
