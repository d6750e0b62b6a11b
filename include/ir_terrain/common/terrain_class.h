// The method's three terrain classes, and the simulator's water. A model or a dataset may have
// classes of its own (class_set.h); the method's three are the default class set and what the
// simulator renders, water as a fourth class when asked (WorldParams::ponds_per_hectare).
// Label images are CV_8UC1 with the class's value; 0 means unlabelled in ground truth and
// unknown in a prediction.
#pragma once

#include <cstdint>

namespace ir_terrain::common {

enum class TerrainClass : std::uint8_t {
  kUnknown = 0,  ///< sky, unlabelled, or no confident prediction
  kGrass = 1,    ///< grass and small shrubs
  kTrees = 2,    ///< trunks and crowns
  kRoad = 3,     ///< road, gravel and soil
  kWater = 4,    ///< the simulator's ponds: not one of the method's classes
};

}  // namespace ir_terrain::common
