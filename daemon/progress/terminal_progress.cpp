#include "daemon/progress/terminal_progress.hpp"

namespace refmap::daemon::progress {

TerminalProgress::TerminalProgress(std::string label, ProgressUnit unit, double total, int fd)
    : fd_(fd),
      active_(::isatty(fd) == 1),
      origin_(std::chrono::steady_clock::now()),
      meter_(std::move(label), unit, total, 0.0) {}

TerminalProgress::~TerminalProgress() { finish(last_); }

double TerminalProgress::now_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - origin_).count();
}

void TerminalProgress::update(const ProgressState& state) {
  last_ = state;
  if (!active_ || finished_) return;
  if (const auto text = meter_.update(state, now_s())) draw(*text, false);
}

void TerminalProgress::finish(const ProgressState& state) {
  if (finished_) return;
  finished_ = true;
  if (active_) draw(meter_.final_line(state, now_s()), true);
}

void TerminalProgress::draw(const std::string& text, bool end_line) {
  // "\r" back to the start, ESC [ K erases what a longer earlier line left to the right.
  const std::string out = "\r" + text + "\x1b[K" + (end_line ? "\n" : "");
  std::size_t written = 0;
  while (written < out.size()) {
    const ssize_t n = ::write(fd_, out.data() + written, out.size() - written);
    if (n <= 0) return;  // a closed terminal: the work goes on without its progress line
    written += static_cast<std::size_t>(n);
  }
}

}  // namespace refmap::daemon::progress
