// Which way is up in the tracker's odom, from the ground planes the relative pose fits.
//
// Without a base frame the tracker's odom is the first camera pose taken as level
// (initialOdomTCamera()): a camera pitched 7 deg down gives an odom pitched 7 deg, and a drive
// on level ground climbs in it. Each frame whose ground plane was fitted gives the ground's up
// direction in the tracker's odom (TrackingFrame::ground_up); the first kSamples of them,
// averaged, give the camera's initial pitch and roll, and CameraMounting::cameraLevelled() then
// puts odom's z up. Until then (and when the view never shows ground) the level is not known.
#pragma once

#include <Eigen/Core>

namespace ir_terrain::tracking {

class GroundLevel {
 public:
  /// Ground fits averaged for the level: a few frames, a tenth of a second at 30 Hz.
  static constexpr int kSamples = 3;
  /// A fit further than this from the average of the ones before is not counted (deg).
  static constexpr double kMaxDisagreementDeg = 5.0;

  /// Counts a frame's ground_up (ignored when zero: no plane, or once the level is known).
  void add(const Eigen::Vector3d& ground_up);
  bool known() const { return samples_ >= kSamples; }
  /// The unit up direction in the tracker's odom; +z (the level assumption) until known().
  Eigen::Vector3d up() const;
  int samples() const { return samples_; }
  /// Forgets the fits (the tracker's odom was restarted).
  void reset() { *this = GroundLevel(); }

 private:
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  int samples_ = 0;
};

}  // namespace ir_terrain::tracking
