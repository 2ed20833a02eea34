#include "batch/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace gravifix::batch {

namespace {

double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

constexpr std::size_t kLineWidth = 110;

}  // namespace

std::string clock_text(double seconds) {
  const long s = long(seconds + 0.5);
  char text[32];
  if (s >= 3600) std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

BatchProgress::BatchProgress(bool enabled, std::size_t total, std::size_t settled)
    : enabled_(enabled), tty_(isatty(STDERR_FILENO)), total_(total), settled_(settled),
      start_(std::chrono::steady_clock::now()), phase_start_(start_), last_draw_(start_) {}

BatchProgress::~BatchProgress() { clear_line(); }

void BatchProgress::phase(const std::string& name, const std::string& line, uint64_t work) {
  phase_ = name;
  phase_work_ = work;
  phase_done_ = 0;
  phase_start_ = std::chrono::steady_clock::now();
  note(line);
}

void BatchProgress::started(const std::string& model) {
  running_[model] = phase_;
  redraw();
}

void BatchProgress::stage(const std::string& model, const std::string& stage) {
  running_[model] = stage;
}

// The phase's rate so far applied to the work left; unknown until something finished.
std::string BatchProgress::eta_text() const {
  if (phase_done_ == 0 || phase_done_ >= phase_work_) return "";
  const double left = since(phase_start_) * double(phase_work_ - phase_done_) / double(phase_done_);
  return ", about " + clock_text(left) + " left in " + phase_;
}

void BatchProgress::finished(const std::string& model, uint64_t work, const BatchRow* row, double seconds) {
  running_.erase(model);
  phase_done_ += work;
  if (!row) return;  // diagnosed and queued for its run: not settled yet
  ++settled_;
  if (!enabled_) return;
  std::string what = row->outcome;
  if (!row->reason.empty()) what += ": " + row->reason;
  if (what.size() > 160) what = what.substr(0, 157) + "...";
  char head[64];
  std::snprintf(head, sizeof head, "[%zu/%zu] ", settled_, total_);
  char tail[64];
  std::snprintf(tail, sizeof tail, " (%.1f s; ", seconds);
  const std::string line = "gravifix batch: " + std::string(head) + model + ": " + what + tail +
                           clock_text(since(start_)) + " elapsed" + eta_text() + ")";
  if (!tty_ || row->outcome == "failed") note(line);
  else redraw();
}

void BatchProgress::tick() {
  if (tty_ && since(last_draw_) >= 1.0) redraw();
}

void BatchProgress::note(const std::string& line) {
  if (!enabled_) return;
  clear_line();
  std::fprintf(stderr, "%s\n", line.c_str());
  redraw();
}

void BatchProgress::clear_line() {
  if (line_shown_) std::fprintf(stderr, "\r%*s\r", int(kLineWidth), "");
  line_shown_ = false;
}

void BatchProgress::redraw() {
  if (!enabled_ || !tty_) return;
  last_draw_ = std::chrono::steady_clock::now();
  char head[96];
  std::snprintf(head, sizeof head, "batch: %zu/%zu models, %s elapsed", settled_, total_, clock_text(since(start_)).c_str());
  std::string line = head + eta_text();
  std::string sep = "; running ";
  for (const auto& [model, stage] : running_) {
    line += sep + model + " (" + stage + ")";
    sep = ", ";
  }
  if (line.size() > kLineWidth) line = line.substr(0, kLineWidth - 3) + "...";
  std::fprintf(stderr, "\r%-*s", int(kLineWidth), line.c_str());
  std::fflush(stderr);
  line_shown_ = true;
}

}  // namespace gravifix::batch
