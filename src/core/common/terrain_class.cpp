#include "ir_terrain/common/terrain_class.h"

#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {

const std::array<std::string, kNumClasses>& terrainClassNames() {
  static const std::array<std::string, kNumClasses> names = {"grass", "trees", "road"};
  return names;
}

TerrainClass terrainClassFromName(const std::string& name) {
  const auto& names = terrainClassNames();
  for (int i = 0; i < kNumClasses; ++i) {
    if (names[i] == name) return static_cast<TerrainClass>(i + 1);
  }
  throw InvalidParameter("unknown terrain class '" + name + "': expected grass, trees or road");
}

cv::Vec3b terrainClassColor(std::uint8_t label) {
  // Colour-blind friendly and distinct on a grey IR image: green, dark teal, orange.
  switch (label) {
    case 1:
      return {60, 200, 90};
    case 2:
      return {120, 90, 0};
    case 3:
      return {0, 140, 255};
    default:
      return {0, 0, 0};
  }
}

}  // namespace ir_terrain::common
