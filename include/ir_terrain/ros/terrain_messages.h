// The nodelet's messages built from a processed frame, without a node: what `features`,
// `status`, `odometry` and `points` carry (README, "The nodelet"), testable without a master.
#pragma once

#include <string>
#include <vector>

#include <nav_msgs/Odometry.h>
#include <ros/time.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Header.h>
#include <Eigen/Core>

#include "ir_terrain/TerrainFeatures.h"
#include "ir_terrain/TerrainStatus.h"
#include "ir_terrain/common/class_set.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "ir_terrain/tracking/camera_mounting.h"

namespace ir_terrain::ros_io {

/// `features`: the model's class names and, per feature, its position, SURF scale, response,
/// Laplacian sign, membership per class (in the order of the names), track id and age.
ir_terrain::TerrainFeatures toFeaturesMessage(const std_msgs::Header& header,
                                              const pipeline::FrameResult& frame,
                                              const common::ClassSet& classes);

/// `status`: feature, tracked, classified and inlier counts, tracking state, per-stage times.
ir_terrain::TerrainStatus toStatusMessage(const std_msgs::Header& header,
                                          const pipeline::FrameResult& frame);

/// `odometry` of `child` in `odom_frame`: the pose, the twist in the child frame, and both
/// covariances row-major as nav_msgs defines them ([x y z, rotation about x y z]).
nav_msgs::Odometry toOdometryMessage(const ros::Time& stamp, const std::string& odom_frame,
                                     const std::string& child,
                                     const tracking::ChildOdometry& odometry);

/// `points`: x, y, z (float32) of each point, in `frame`; an empty cloud for no points.
sensor_msgs::PointCloud2 toPointCloudMessage(const ros::Time& stamp, const std::string& frame,
                                             const std::vector<Eigen::Vector3d>& points);

}  // namespace ir_terrain::ros_io
