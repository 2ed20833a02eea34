#pragma once
// The page of a whole batch, OUT/report.html: one row per model of summary.csv (thumbnail,
// outcome and cause, counts before/after, level errors, times, peak memory), sortable by any column
// and filterable by outcome (a small inline script), each row linked to the model's own report;
// above it the collection's performance drawn from the models' logs. Reads no mesh.
#include <string>
#include <vector>

namespace gravifix::report {

/// `header` and `rows` are summary.csv's (columns as docs/cli.md lists them; `path` and `outcome`
/// are required). A model's folder is OUT/<path without its extension>; its log, report page and
/// thumbnail are used when they are there. Returns the page's path. Throws InputError when a
/// required column is missing, IoError when the page cannot be written.
std::string write_batch_report(const std::string& out_dir, const std::vector<std::string>& header,
                               const std::vector<std::vector<std::string>>& rows);

}  // namespace gravifix::report
