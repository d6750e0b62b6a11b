// The terrain classes of the method and their label values. Label images are CV_8UC1 with these
// values; 0 means unlabelled in ground truth and unknown in a prediction.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

namespace ir_terrain::common {

enum class TerrainClass : std::uint8_t {
  kUnknown = 0,  ///< sky, unlabelled, or no confident prediction
  kGrass = 1,    ///< grass and small shrubs
  kTrees = 2,    ///< trunks and crowns
  kRoad = 3,     ///< road, gravel and soil
};

/// Number of real classes (labels 1..kNumClasses); memberships are vectors of this length.
constexpr int kNumClasses = 3;

/// Class names as used in files and on the command line: "grass", "trees", "road".
const std::array<std::string, kNumClasses>& terrainClassNames();

/// "grass" -> kGrass; throws InvalidParameter naming the text for anything else.
TerrainClass terrainClassFromName(const std::string& name);

/// BGR colour of a label for overlays and label maps (unknown is black).
cv::Vec3b terrainClassColor(std::uint8_t label);

}  // namespace ir_terrain::common
