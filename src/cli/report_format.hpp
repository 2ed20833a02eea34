#pragma once
// Renders diagnose results: an aligned table for people, JSON and CSV for scripts.
#include <ostream>
#include <string>
#include <vector>

#include "mesh/diagnose_file.hpp"

namespace gravifix::cli {

/// One input: either a diagnosis or the error that stopped its reading.
struct DiagnoseRow {
  std::string path;
  bool ok = false;
  std::string error;
  FileDiagnosis diagnosis;
};

void print_table(std::ostream& out, const std::vector<DiagnoseRow>& rows, bool show_steps);
void print_json(std::ostream& out, const std::vector<DiagnoseRow>& rows);
void print_csv(std::ostream& out, const std::vector<DiagnoseRow>& rows);


}  // namespace gravifix::cli
