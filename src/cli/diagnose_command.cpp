#include <algorithm>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "commands.hpp"
#include "sample/scan_sample.hpp"
#include "report_format.hpp"
#include "stream/errors.hpp"
#include "stream/ply_writer.hpp"

namespace gravifix::cli {

namespace fs = std::filesystem;

namespace {

bool has_ply_extension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".ply";
}

// Files named on the command line are taken as they are; folders give their *.ply files, sorted so
// the output order does not depend on the file system.
std::vector<std::string> collect_inputs(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> found;
      for (auto it = fs::recursive_directory_iterator(p, fs::directory_options::skip_permission_denied, ec);
           it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (ec) break;
        if (it->is_regular_file(ec) && has_ply_extension(it->path())) found.push_back(it->path().string());
      }
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else {
      out.push_back(p);  // a missing file becomes an error row, not a silent skip
    }
  }
  return out;
}

}  // namespace

int diagnose_command(const std::vector<std::string>& args) {
  DiagnoseOptions opt;
  enum { kTable, kJson, kCsv } format = kTable;
  bool steps = false;
  std::vector<std::string> paths;
  for (const auto& a : args) {
    if (a == "--intersections") opt.intersections = true;
    else if (a == "--json") format = kJson;
    else if (a == "--csv") format = kCsv;
    else if (a == "--steps") steps = true;
    else if (a == "--strict") opt.read.strict_indices = true;
    else if (a.starts_with("--")) throw std::invalid_argument("diagnose: unknown option " + a);
    else paths.push_back(a);
  }
  if (paths.empty()) throw std::invalid_argument("diagnose: give at least one PLY file or folder");

  std::vector<DiagnoseRow> rows;
  for (const auto& path : collect_inputs(paths)) {
    DiagnoseRow row;
    row.path = path;
    try {
      row.diagnosis = diagnose_file(path, opt);
      row.ok = true;
    } catch (const InputError& e) {
      row.error = e.what();
    } catch (const std::bad_alloc&) {
      row.error = path + ": out of memory while reading";
    }
    rows.push_back(std::move(row));
  }
  if (format == kJson) print_json(std::cout, rows);
  else if (format == kCsv) print_csv(std::cout, rows);
  else print_table(std::cout, rows, steps);

  bool failed = false;
  for (const auto& r : rows)
    if (!r.ok) {
      failed = true;
      if (format != kTable) std::cerr << "gravifix: error: " << r.error << "\n";
    }
  if (rows.empty()) {
    std::cerr << "gravifix: no *.ply files found\n";
    return kInputError;
  }
  return failed ? kInputError : kOk;
}

int sample_command(const std::vector<std::string>& args) {
  ScanSampleOptions opt;
  std::string out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const auto& a = args[i];
    if (a == "--faces" && i + 1 < args.size()) {
      const uint64_t faces = parse_count(args[++i], "sample: --faces", 1, uint64_t(1) << 31);
      const bool defects = opt.defects;
      opt = scan_sample_options_for_faces(faces);
      opt.defects = defects;
    } else if (a == "--clean") {
      opt.defects = false;
    } else if (a.starts_with("--")) {
      throw std::invalid_argument("sample: unknown option " + a);
    } else {
      out = a;
    }
  }
  if (out.empty()) throw std::invalid_argument("sample: give the output file name");
  IndexedMesh m = make_scan_sample(opt);
  WriteOptions wo;
  wo.comments.push_back("gravifix built-in scan-like sample (synthetic terracotta sherd)");
  write_ply(out, m, wo);
  std::cout << "wrote " << out << ": " << m.vertex_count() << " vertices, " << m.face_count() << " faces\n";
  return kOk;
}

}  // namespace gravifix::cli
