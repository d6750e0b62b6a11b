#include "progress_bar.h"

#include <unistd.h>

#include <cstdio>

namespace ir_terrain::tools {

ProgressBar::ProgressBar(std::string label, int total)
    : label_(std::move(label)),
      total_(total > 0 ? total : 1),
      tty_(isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()) {}

void ProgressBar::update(int done, const std::string& note) {
  const int tenth = done * 10 / total_;
  if (!tty_ && tenth == last_printed_) return;
  last_printed_ = tenth;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int width = 30;
  const int filled = done * width / total_;
  std::fprintf(stderr, "%s%s [%.*s%*s] %d/%d %.1fs %s%s", tty_ ? "\r" : "", label_.c_str(), filled,
               "##############################", width - filled, "", done, total_, elapsed,
               note.c_str(), tty_ ? "\033[K" : "\n");
  std::fflush(stderr);
}

void ProgressBar::finish(const std::string& note) {
  // Redraw as complete unless the last line already said so (and there is nothing to add).
  if (tty_ || !note.empty() || last_printed_ != 10) {
    last_printed_ = -1;
    update(total_, note);
  }
  if (tty_) std::fputc('\n', stderr);
}

}  // namespace ir_terrain::tools
