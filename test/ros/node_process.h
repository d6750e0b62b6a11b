// The process of a ROS node, for tests that watch or kill it: asked of the node itself through
// this test's master (lookupNode, then the node's getPid, as `rosnode info` asks), so that the
// node of another rostest running beside this one, with a master of its own, is never taken.
#pragma once

#include <ros/master.h>
#include <ros/names.h>
#include <ros/network.h>
#include <ros/this_node.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include <cstdint>
#include <fstream>
#include <string>

namespace ir_terrain::test {

/// The pid of the node `name` (resolved as this node resolves names), or -1 when the master does
/// not know it or it does not answer.
inline int pidOfNode(const std::string& name) {
  XmlRpc::XmlRpcValue request, response, payload;
  request[0] = ros::this_node::getName();
  request[1] = ros::names::resolve(name);
  if (!ros::master::execute("lookupNode", request, response, payload, false)) return -1;
  std::string host;
  std::uint32_t port = 0;
  if (payload.getType() != XmlRpc::XmlRpcValue::TypeString ||
      !ros::network::splitURI(static_cast<std::string>(payload), host, port)) {
    return -1;
  }
  XmlRpc::XmlRpcClient node(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue ask, answer;
  ask[0] = ros::this_node::getName();
  const bool answered = node.execute("getPid", ask, answer);
  node.close();
  // [code, status message, pid], code 1 for success.
  if (!answered || answer.getType() != XmlRpc::XmlRpcValue::TypeArray || answer.size() < 3 ||
      static_cast<int>(answer[0]) != 1) {
    return -1;
  }
  return static_cast<int>(answer[2]);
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
