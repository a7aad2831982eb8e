// A progress bar on stderr, drawn only when stderr is a terminal (never in pipes, logs, tests).
// Stages never print: they call the std::function<void(double)> in their options, which the
// CLI connects to a ProgressBar.
#pragma once

#include <chrono>
#include <string>

namespace mepack::cli {

class ProgressBar {
 public:
  // enabled: draw at all (false for -q or when the caller knows better); the bar also stays
  // silent when stderr is not a terminal.
  explicit ProgressBar(bool enabled = true);
  ~ProgressBar();  // clears the line

  // Shows `label` at fraction 0..1; redraws at most ~20 times a second.
  void update(const std::string& label, double fraction);
  void clear();
  bool active() const { return active_; }

 private:
  bool active_ = false;
  bool drawn_ = false;
  std::string last_label_;
  std::chrono::steady_clock::time_point last_draw_{};
};

bool stderrIsTerminal();

}  // namespace mepack::cli
