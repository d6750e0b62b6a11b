#include "ir_terrain/ros/problem_throttle.h"

namespace ir_terrain::ros_io {

bool ProblemThrottle::shouldReport(const std::string& problem, long* repeats) {
  // Problem texts may carry numbers (sizes, stamps): keep the memory bounded.
  if (entries_.size() > 256) entries_.clear();
  const ros::WallTime now = ros::WallTime::now();
  auto [it, inserted] = entries_.try_emplace(problem);
  Entry& e = it->second;
  if (!inserted && (now - e.last).toSec() < period_) {
    ++e.suppressed;
    return false;
  }
  if (repeats) *repeats = e.suppressed;
  e.last = now;
  e.suppressed = 0;
  return true;
}

}  // namespace ir_terrain::ros_io
