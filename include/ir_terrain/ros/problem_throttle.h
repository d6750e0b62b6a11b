// Throttling of error messages per kind of problem: a problem is reported the first time it
// happens, then at most once per period, so a camera that keeps sending a bad encoding does
// not flood the log while a new kind of problem still shows up at once (ROS's *_THROTTLE
// macros throttle per call site, which would hide the second problem behind the first).
#pragma once

#include <map>
#include <string>

#include <ros/time.h>

namespace ir_terrain::ros_io {

class ProblemThrottle {
 public:
  explicit ProblemThrottle(double period_s = 5.0) : period_(period_s) {}

  /// True when `problem` should be reported now; then `repeats` (if given) is the number of
  /// times it happened unreported since it was last reported.
  bool shouldReport(const std::string& problem, long* repeats = nullptr);

 private:
  struct Entry {
    ros::WallTime last;
    long suppressed = 0;
  };
  double period_;
  std::map<std::string, Entry> entries_;
};

}  // namespace ir_terrain::ros_io
