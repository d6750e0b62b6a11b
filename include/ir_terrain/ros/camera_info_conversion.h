// Conversions between sensor_msgs/CameraInfo and the core library's CameraIntrinsics, through
// image_geometry: the intrinsics describe the image as it arrives (binning and ROI applied).
#pragma once

#include <sensor_msgs/CameraInfo.h>
#include <std_msgs/Header.h>

#include "ir_terrain/common/camera_intrinsics.h"

namespace ir_terrain::ros_io {

/// The intrinsics of the image that `info` describes. A raw image (`rectified` false, as
/// `image_raw`): K and the distortion D, which the tracker undoes on its keypoints. A rectified
/// one (`image_rect`, image_proc's output): the projection P, no distortion. Binning and ROI
/// are applied as image_geometry applies them: the intrinsics are those of the binned, cropped
/// image, whose size they carry. Throws InvalidInput naming the problem ("camera_info: ..."): an
/// all-zero K (an uncalibrated camera) or P, a distortion model the core cannot apply, a
/// stereo P (Tx, Ty not zero), values the core refuses (CameraIntrinsics::validate).
common::CameraIntrinsics intrinsicsFromCameraInfo(const sensor_msgs::CameraInfo& info,
                                                  bool rectified);

/// The camera_info of an image with these intrinsics: K, D, R = I and P = [K | 0], no binning,
/// no ROI. What the simulator's bags carry and what the label images are published with.
sensor_msgs::CameraInfo cameraInfoOf(const common::CameraIntrinsics& intrinsics,
                                     const std_msgs::Header& header);

}  // namespace ir_terrain::ros_io
