// Waiting in the rostests: on a condition, with a deadline, never for a fixed time. The
// conditions read what the test's callbacks recorded (served by the test's ros::AsyncSpinner)
// or ask the master; a failure names what was awaited.
#pragma once

#include <gtest/gtest.h>
#include <ros/network.h>
#include <ros/ros.h>
#include <std_srvs/SetBool.h>
#include <xmlrpcpp/XmlRpcClient.h>

#include <algorithm>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace ir_terrain::test {

/// How often the conditions are polled (not a wait: the condition decides when it ends).
constexpr double kPollPeriodS = 0.02;

/// Polls `condition` until it holds (success) or `timeout_s` of wall time have passed or ROS
/// shuts down (failure: "<what> did not happen within <timeout_s> s").
inline testing::AssertionResult waitFor(const std::function<bool()>& condition, double timeout_s,
                                        const std::string& what) {
  const ros::WallTime start = ros::WallTime::now();
  const ros::WallTime deadline = start + ros::WallDuration(timeout_s);
  while (!condition()) {
    if (!ros::ok()) {
      return testing::AssertionFailure() << "ROS shut down while waiting for " << what;
    }
    if (ros::WallTime::now() >= deadline) {
      return testing::AssertionFailure()
             << "waited " << timeout_s << " s for " << what << ", in vain";
    }
    ros::WallDuration(kPollPeriodS).sleep();
  }
  return testing::AssertionSuccess()
         << what << " after " << (ros::WallTime::now() - start).toSec() << " s";
}

/// The opposite: checks that `condition` holds throughout `seconds` (an observation window for
/// something that must not happen, e.g. a subscription nobody asked for). Fails as soon as it
/// stops holding: "<what> stopped holding after <t> s".
inline testing::AssertionResult holdsFor(const std::function<bool()>& condition, double seconds,
                                         const std::string& what) {
  const ros::WallTime start = ros::WallTime::now();
  const ros::WallTime end = start + ros::WallDuration(seconds);
  do {
    if (!condition()) {
      return testing::AssertionFailure()
             << what << " stopped holding after " << (ros::WallTime::now() - start).toSec() << " s";
    }
    ros::WallDuration(kPollPeriodS).sleep();
  } while (ros::WallTime::now() < end && ros::ok());
  return condition() ? testing::AssertionSuccess()
                     : testing::AssertionFailure()
                           << what << " stopped holding at the end of " << seconds << " s";
}

/// The nodes the master lists as publishers (`publishers`) or subscribers of `topic`. A node
/// that died without unregistering stays listed: this says what was registered, not what lives.
inline std::vector<std::string> registeredNodes(const std::string& topic, bool publishers) {
  XmlRpc::XmlRpcValue request, response, payload;
  request[0] = ros::this_node::getName();
  std::vector<std::string> nodes;
  if (!ros::master::execute("getSystemState", request, response, payload, false)) return nodes;
  XmlRpc::XmlRpcValue& list = payload[publishers ? 0 : 1];
  for (int i = 0; i < list.size(); ++i) {
    if (static_cast<std::string>(list[i][0]) != topic) continue;
    for (int j = 0; j < list[i][1].size(); ++j) nodes.push_back(list[i][1][j]);
  }
  return nodes;
}

/// Whether `node` is registered with the master as a publisher of `topic`.
inline bool publishes(const std::string& node, const std::string& topic) {
  const std::vector<std::string> nodes = registeredNodes(topic, true);
  return std::find(nodes.begin(), nodes.end(), node) != nodes.end();
}

/// The nodes that `node` (a roscpp node) has a connection to as the publisher of `topic`: what
/// it reports itself (XML-RPC getBusInfo), so the subscribers it will really send to.
inline std::vector<std::string> connectedSubscribers(const std::string& node,
                                                     const std::string& topic) {
  std::vector<std::string> nodes;
  XmlRpc::XmlRpcValue request, response, payload;
  request[0] = ros::this_node::getName();
  request[1] = node;
  if (!ros::master::execute("lookupNode", request, response, payload, false)) return nodes;
  std::string host;
  uint32_t port = 0;
  if (!ros::network::splitURI(static_cast<std::string>(payload), host, port)) return nodes;
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue args, result;
  args[0] = ros::this_node::getName();
  if (!client.execute("getBusInfo", args, result) ||
      result.getType() != XmlRpc::XmlRpcValue::TypeArray || result.size() < 3 ||
      static_cast<int>(result[0]) != 1) {
    return nodes;
  }
  // Each connection: [id, the node at the other end, "o" (outbound) or "i", transport, topic,
  // connected, ...].
  XmlRpc::XmlRpcValue& connections = result[2];
  for (int i = 0; i < connections.size(); ++i) {
    XmlRpc::XmlRpcValue& c = connections[i];
    if (c.size() < 6 || static_cast<std::string>(c[2]) != "o" ||
        static_cast<std::string>(c[4]) != topic) {
      continue;
    }
    if (c[5].getType() == XmlRpc::XmlRpcValue::TypeBoolean && !static_cast<bool>(c[5])) continue;
    nodes.push_back(c[1]);
  }
  return nodes;
}

/// Whether `publisher` (a node) has a connection to `subscriber` (a node) on `topic`.
inline bool connected(const std::string& publisher, const std::string& topic,
                      const std::string& subscriber) {
  const std::vector<std::string> nodes = connectedSubscribers(publisher, topic);
  return std::find(nodes.begin(), nodes.end(), subscriber) != nodes.end();
}

/// A message of any type, not read: what MessageCounter subscribes with (md5sum "*", as
/// rostopic's AnyMsg).
struct AnyMessage {};

}  // namespace ir_terrain::test

namespace ros {
namespace message_traits {
template <>
struct MD5Sum<ir_terrain::test::AnyMessage> {
  static const char* value() { return "*"; }
  static const char* value(const ir_terrain::test::AnyMessage&) { return "*"; }
};
template <>
struct DataType<ir_terrain::test::AnyMessage> {
  static const char* value() { return "*"; }
  static const char* value(const ir_terrain::test::AnyMessage&) { return "*"; }
};
template <>
struct Definition<ir_terrain::test::AnyMessage> {
  static const char* value() { return ""; }
  static const char* value(const ir_terrain::test::AnyMessage&) { return ""; }
};
}  // namespace message_traits
namespace serialization {
template <>
struct Serializer<ir_terrain::test::AnyMessage> {
  template <typename Stream>
  static void read(Stream&, ir_terrain::test::AnyMessage&) {}
  template <typename Stream>
  static void write(Stream&, const ir_terrain::test::AnyMessage&) {}
  static uint32_t serializedLength(const ir_terrain::test::AnyMessage&) { return 0; }
};
}  // namespace serialization
}  // namespace ros

namespace ir_terrain::test {

/// Counts the messages on a topic, whatever their type, by the node that sent them.
class MessageCounter {
 public:
  MessageCounter(ros::NodeHandle& nh, const std::string& topic) {
    const boost::function<void(const ros::MessageEvent<AnyMessage const>&)> count =
        [this](const ros::MessageEvent<AnyMessage const>& event) {
          std::lock_guard<std::mutex> lock(mutex_);
          ++counts_[event.getPublisherName()];
        };
    subscriber_ =
        nh.subscribe<AnyMessage, const ros::MessageEvent<AnyMessage const>&>(topic, 100, count);
  }
  MessageCounter(const MessageCounter&) = delete;
  MessageCounter& operator=(const MessageCounter&) = delete;

  /// Messages received from `node` so far.
  long from(const std::string& node) const {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = counts_.find(node);
    return it == counts_.end() ? 0 : it->second;
  }
  const ros::Subscriber& subscriber() const { return subscriber_; }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, long> counts_;
  ros::Subscriber subscriber_;
};

/// Whether the service answers: ros::service::exists connects to it, so a service whose node
/// died (still registered with the master) does not count.
inline bool serviceAnswers(const std::string& service) {
  return ros::service::exists(service, false);
}

/// Waits until a nodelet is loaded and up in its manager: its dynamic_reconfigure service
/// (`<nodelet>/set_parameters`) and every service of `services` answer, and the manager node
/// publishes every topic of `topics`. The failure names the first thing missing.
inline testing::AssertionResult waitForNodelet(const std::string& manager,
                                               const std::string& nodelet,
                                               const std::vector<std::string>& topics,
                                               const std::vector<std::string>& services,
                                               double timeout_s) {
  std::vector<std::string> all_services = {nodelet + "/set_parameters"};
  all_services.insert(all_services.end(), services.begin(), services.end());
  for (const std::string& service : all_services) {
    testing::AssertionResult up =
        waitFor([&] { return serviceAnswers(service); }, timeout_s,
                "the service " + service + " of the nodelet " + nodelet + " (is it loaded in " +
                    manager + " and started? see its log)");
    if (!up) return up;
  }
  for (const std::string& topic : topics) {
    testing::AssertionResult up =
        waitFor([&] { return publishes(manager, topic); }, timeout_s,
                manager + " advertising " + topic + " (the nodelet " + nodelet + "'s output)");
    if (!up) return up;
  }
  return testing::AssertionSuccess();
}

/// Resumes (or pauses) a `rosbag play --pause` named `player` once its pause service answers,
/// so that a test starts the bag when everything it watches is connected, not after a delay.
inline testing::AssertionResult setPlaybackPaused(bool paused, double timeout_s,
                                                  const std::string& player = "/player") {
  const std::string service = player + "/pause_playback";
  testing::AssertionResult up = waitFor([&] { return serviceAnswers(service); }, timeout_s,
                                        "the service " + service + " of rosbag play");
  if (!up) return up;
  std_srvs::SetBool call;
  call.request.data = paused;
  if (!ros::service::call(service, call)) {
    return testing::AssertionFailure() << "the call of " << service << " failed";
  }
  if (!call.response.success) {
    return testing::AssertionFailure() << service << ": " << call.response.message;
  }
  return testing::AssertionSuccess() << service << ": " << call.response.message;
}

}  // namespace ir_terrain::test
