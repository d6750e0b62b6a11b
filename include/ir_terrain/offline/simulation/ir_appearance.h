// How the world looks to a long-wave infrared camera, before the sensor: a radiance in 8-bit
// grey levels (0-255) for every surface hit. Vegetation that the sun warms is bright, the
// road is darker, tree crowns are bright with dark gaps, the sky is cold and smooth. All
// textures live in world coordinates and are band-limited by the pixel footprint.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "ir_terrain/offline/simulation/image_texture.h"
#include "ir_terrain/offline/simulation/terrain_world.h"

namespace ir_terrain::offline::simulation {

struct AppearanceParams {
  double grass_level = 145;  ///< mean radiance of grass
  double shrub_boost = 30;   ///< shrubs are this much brighter than grass
  double road_level = 92;    ///< mean radiance of the road
  double crown_level = 192;  ///< sunlit foliage
  double gap_level = 88;     ///< gaps between foliage clusters
  double trunk_level = 118;
  /// Still water: emits less than the sunlit grass around it and mirrors the cold sky at grazing
  /// angles (reflectance rising towards the horizon), with only a faint ripple.
  double water_level = 78;
  double sky_horizon = 64;          ///< sky just above the horizon
  double sky_zenith = 26;           ///< sky straight up
  double atmosphere_range_m = 400;  ///< e-folding distance of the haze
  double atmosphere_level = 72;     ///< radiance of the haze
  std::uint32_t seed = 1;
};

class IrAppearance {
 public:
  /// The classes that an image texture can replace: grass, trees, road (label values 1-3).
  static constexpr int kTexturedClasses = 3;
  /// Image textures replace a class's procedural texture; index = label - 1.
  using TextureOverrides = std::array<std::optional<ImageTexture>, kTexturedClasses>;

  IrAppearance(const TerrainWorld& world, const AppearanceParams& params,
               TextureOverrides overrides = {});

  /// Radiance of a surface hit seen along unit `dir` with a pixel footprint in metres.
  double radiance(const RayHit& hit, common::TerrainClass label, const Eigen::Vector3d& dir,
                  double footprint_m) const;
  /// Radiance of the sky in direction `dir` (unit, world frame).
  double sky(const Eigen::Vector3d& dir) const;

 private:
  double grass(const Eigen::Vector3d& p, double f) const;
  double road(const Eigen::Vector3d& p, double f) const;
  double water(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double f) const;
  double crown(const RayHit& hit, double f) const;
  double trunk(const RayHit& hit, double f) const;

  const TerrainWorld& world_;
  AppearanceParams params_;
  TextureOverrides overrides_;
};

}  // namespace ir_terrain::offline::simulation
