#include "run_log.hpp"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/errors.hpp"

namespace gravifix::report {

RunLog read_run_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot open the run's log");
  RunLog log;
  log.path = path;
  std::string name = std::filesystem::path(path).filename().string();
  const std::string suffix = ".log.jsonl";
  if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
    throw InputError(path + ": not a run log (its name must end in .log.jsonl)");
  log.stem = name.substr(0, name.size() - suffix.size());
  std::string line;
  bool finished = false;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
      LogStage s;
      s.routine = j.at("routine").get<std::string>();
      s.seconds = j.value("seconds", 0.0);
      s.peak_rss_bytes = j.value("peak_rss_bytes", uint64_t(0));
      s.stage_peak_rss_bytes = j.value("stage_peak_rss_bytes", uint64_t(0));
      log.stages.push_back(s);
      if (s.routine == "clean" && j.contains("log")) log.input = j["log"].value("input_file", std::string());
      if (s.routine == "stitch and write clean") {
        log.clean_faces = j.value("clean_faces", uint64_t(0));
        log.clean_vertices = j.value("clean_vertices", uint64_t(0));
      }
      if (s.routine.rfind("level ", 0) == 0) {
        LogLevel l;
        l.name = s.routine.substr(6);
        l.vertices = j.value("vertices", uint64_t(0));
        l.faces = j.value("faces", uint64_t(0));
        // null (not measured) reads as -1
        l.max_error_percent = j["max_error_percent"].is_number() ? j["max_error_percent"].get<double>() : -1;
        l.mean_error_percent = j["mean_error_percent"].is_number() ? j["mean_error_percent"].get<double>() : -1;
        l.repaired = j.value("repaired", false);
        l.clean = j.value("clean", false);
        l.file = std::filesystem::path(j.value("path", std::string())).filename().string();
        log.levels.push_back(l);
      }
      if (s.routine == "run") {
        log.status = j.at("status").get<std::string>();
        log.seconds = s.seconds;
        log.peak_rss_bytes = s.peak_rss_bytes;
        finished = true;
      }
    } catch (const nlohmann::json::exception& e) {
      throw InputError(path + ":" + std::to_string(number) + ": not a line of a run log: " + e.what());
    }
  }
  if (!finished) throw InputError(path + ": the run's last line (routine \"run\", with its status) is missing");
  return log;
}

}  // namespace gravifix::report
