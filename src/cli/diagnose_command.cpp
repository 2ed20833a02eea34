#include <algorithm>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "args.hpp"
#include "commands.hpp"
#include "report_format.hpp"
#include "core/errors.hpp"
#include "stream/mesh_formats.hpp"

namespace gravifix::cli {

namespace fs = std::filesystem;

namespace {

// Files named on the command line are taken as they are; folders give their *.ply, *.stl and *.obj
// files (stream/mesh_formats.hpp), sorted so the output order does not depend on the file system.
std::vector<std::string> collect_inputs(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<std::string> found;
      for (auto it = fs::recursive_directory_iterator(p, fs::directory_options::skip_permission_denied, ec);
           it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (ec) break;
        if (it->is_regular_file(ec) && is_mesh_file_name(it->path())) found.push_back(it->path().string());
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
  const std::vector<std::string> paths = Args("diagnose")
                                             .flag("--intersections", opt.intersections)
                                             .flag("--json", [&] { format = kJson; })
                                             .flag("--csv", [&] { format = kCsv; })
                                             .flag("--steps", steps)
                                             .flag("--strict", opt.read.strict_indices)
                                             .text("--keep-converted", opt.read.keep_converted)
                                             .parse(args);
  if (paths.empty()) throw std::invalid_argument("diagnose: give at least one PLY file or folder");
  if (!opt.read.keep_converted.empty() && (paths.size() != 1 || !std::filesystem::is_regular_file(paths[0])))
    throw std::invalid_argument("diagnose: --keep-converted takes one STL or OBJ file");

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
    std::cerr << "gravifix: no *.ply, *.stl or *.obj files found\n";
    return kInputError;
  }
  return failed ? kInputError : kOk;
}

}  // namespace gravifix::cli
