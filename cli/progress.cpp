#include "cli/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace mepack::cli {

bool stderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

ProgressBar::ProgressBar(bool enabled) : active_(enabled && stderrIsTerminal()) {}

ProgressBar::~ProgressBar() { clear(); }

void ProgressBar::update(const std::string& label, double fraction) {
  if (!active_) return;
  auto now = std::chrono::steady_clock::now();
  bool finished = fraction >= 1.0;
  if (drawn_ && label == last_label_ && !finished && now - last_draw_ < std::chrono::milliseconds(50)) return;
  last_draw_ = now;
  last_label_ = label;
  fraction = std::min(1.0, std::max(0.0, fraction));
  constexpr int kWidth = 30;
  int filled = int(fraction * kWidth + 0.5);
  std::string bar(size_t(filled), '#');
  bar += std::string(size_t(kWidth - filled), '.');
  std::fprintf(stderr, "\r%-12.12s [%s] %3d%%", label.c_str(), bar.c_str(), int(fraction * 100 + 0.5));
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::clear() {
  if (!drawn_) return;
  std::fprintf(stderr, "\r%60s\r", "");
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace mepack::cli
