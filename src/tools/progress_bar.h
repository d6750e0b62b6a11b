// A one-line progress bar on stderr for long jobs; redraws in place on a terminal and prints
// every tenth step otherwise (logs of CI stay short).
#pragma once

#include <chrono>
#include <string>

namespace ir_terrain::tools {

class ProgressBar {
 public:
  ProgressBar(std::string label, int total);
  /// Marks `done` steps complete, with an optional note (e.g. "train err 0.12").
  void update(int done, const std::string& note = "");
  void finish(const std::string& note = "");

 private:
  std::string label_;
  int total_;
  bool tty_;
  int last_printed_ = -1;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace ir_terrain::tools
