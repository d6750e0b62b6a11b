// Which way is up in the tracker's odom, from the ground planes the relative pose fits.
//
// Without a base frame the tracker's odom is the first camera pose taken as level
// (initialOdomTCamera()): a camera pitched 7 deg down gives an odom pitched 7 deg, and a drive
// on level ground climbs in it. Each frame whose ground plane was fitted gives the ground's up
// direction in the tracker's odom (TrackingFrame::ground_up). Once kSamples of them agree (each
// within kMaxDisagreementDeg of their mean, so that a plane fitted to a bank or a slope does not
// count), their mean gives the camera's initial pitch and roll, and
// CameraMounting::cameraLevelled() puts odom's z up. Until then (and when the view never shows
// ground) the level is not known.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace ir_terrain::tracking {

class GroundLevel {
 public:
  /// Agreeing ground fits that make the level: a tenth of a second at 30 Hz.
  static constexpr int kSamples = 3;
  /// How far (deg) a fit may be from the others' mean and still agree with them.
  static constexpr double kMaxDisagreementDeg = 5.0;
  /// Fits kept while they do not agree; the oldest goes first.
  static constexpr size_t kMaxFits = 30;

  /// Counts a frame's ground_up (ignored when zero: no plane, or once the level is known).
  void add(const Eigen::Vector3d& ground_up);
  bool known() const { return known_; }
  /// The unit up direction in the tracker's odom; +z (the level assumption) until known().
  Eigen::Vector3d up() const { return up_; }
  /// The fits counted so far.
  int fits() const { return static_cast<int>(fits_.size()); }
  /// Forgets the fits (the tracker's odom was restarted).
  void reset() { *this = GroundLevel(); }

 private:
  std::vector<Eigen::Vector3d> fits_;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitZ();
  bool known_ = false;
};

}  // namespace ir_terrain::tracking
