// What the OpenCV this is built against has beyond 4.2 (ROS Noetic on Ubuntu 20.04): USAC
// robust estimation in calib3d (4.5) and SIFT in features2d (4.4). Without them the code falls
// back: RANSAC for the fundamental matrix, and no SIFT column in the detector comparisons. The
// CMake option IR_TERRAIN_OPENCV_FALLBACKS defines IR_TERRAIN_FORCE_OPENCV_FALLBACKS, so that a
// newer OpenCV compiles and tests the fallbacks (the arm64 job does: scripts/test --arm64).
#pragma once

#include <opencv2/core/version.hpp>

#define IR_TERRAIN_OPENCV_AT_LEAST(major, minor) \
  (CV_VERSION_MAJOR > (major) || (CV_VERSION_MAJOR == (major) && CV_VERSION_MINOR >= (minor)))

#if IR_TERRAIN_OPENCV_AT_LEAST(4, 5) && !defined(IR_TERRAIN_FORCE_OPENCV_FALLBACKS)
#define IR_TERRAIN_HAVE_USAC 1
#else
#define IR_TERRAIN_HAVE_USAC 0
#endif

#if IR_TERRAIN_OPENCV_AT_LEAST(4, 4) && !defined(IR_TERRAIN_FORCE_OPENCV_FALLBACKS)
#define IR_TERRAIN_HAVE_SIFT 1
#else
#define IR_TERRAIN_HAVE_SIFT 0
#endif

namespace ir_terrain::common {

inline constexpr bool kHaveUsac = IR_TERRAIN_HAVE_USAC;
inline constexpr bool kHaveSift = IR_TERRAIN_HAVE_SIFT;

}  // namespace ir_terrain::common
