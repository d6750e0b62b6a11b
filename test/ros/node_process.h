// The process of a ROS node started by roslaunch on this machine, for tests that watch or kill
// it: found by the `__name:=` argument roslaunch gives it.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

namespace ir_terrain::test {

/// The pid of the process whose command line holds `__name:=<name>`, or -1.
inline int pidOfNode(const std::string& name) {
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = entry.path().filename();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "cmdline");
    std::string arg;
    while (std::getline(in, arg, '\0')) {
      if (arg == "__name:=" + name) return std::stoi(pid);
    }
  }
  return -1;
}

/// Resident memory of a process in MB (VmRSS), or -1.
inline double residentMb(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return -1;
}

}  // namespace ir_terrain::test
