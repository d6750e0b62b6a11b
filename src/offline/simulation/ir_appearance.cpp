#include "ir_terrain/offline/simulation/ir_appearance.h"

#include <algorithm>
#include <cmath>

#include "ir_terrain/offline/simulation/procedural_noise.h"

namespace ir_terrain::offline::simulation {

namespace {

// Texture scales (coarsest wavelength, octaves). Grass has fine isotropic blades, shrubs are
// bright clumps of a metre or two, the road has fine gravel and wheel tracks, crowns have
// foliage clusters with gaps between them.
const FbmParams kGrassPatches{5.0, 3, 0.5};
const FbmParams kGrassBlades{0.24, 5, 0.6};
const FbmParams kShrubs{1.2, 3, 0.5};
const FbmParams kShrubLeaves{0.3, 3, 0.6};
const FbmParams kRoadStains{3.0, 3, 0.5};
const FbmParams kGravel{0.10, 4, 0.6};
const FbmParams kPebbles{0.05, 2, 0.5};
const FbmParams kFoliage{0.45, 4, 0.6};
const FbmParams kLeaves{0.15, 3, 0.6};
const FbmParams kBark{0.5, 3, 0.5};
const FbmParams kRipples{0.6, 2, 0.5};

}  // namespace

IrAppearance::IrAppearance(const TerrainWorld& world, const AppearanceParams& params,
                           TextureOverrides overrides)
    : world_(world), params_(params), overrides_(std::move(overrides)) {}

double IrAppearance::sky(const Eigen::Vector3d& dir) const {
  const double elevation = std::asin(std::clamp(dir.z(), 0.0, 1.0));
  return params_.sky_zenith +
         (params_.sky_horizon - params_.sky_zenith) * std::exp(-elevation / 0.25);
}

double IrAppearance::grass(const Eigen::Vector3d& p, double f) const {
  const std::uint32_t s = params_.seed;
  if (const auto& tex = overrides_[0]) return tex->sample(p.x(), p.y(), f);
  double v = params_.grass_level + 14 * fbm2(p.x(), p.y(), kGrassPatches, f, s + 101) +
             26 * fbm2(p.x(), p.y(), kGrassBlades, f, s + 102);
  const double shrub = smoothstep(0.35, 0.6, fbm2(p.x(), p.y(), kShrubs, f, s + 103));
  v += shrub * (params_.shrub_boost + 14 * fbm2(p.x(), p.y(), kShrubLeaves, f, s + 104));
  return v;
}

double IrAppearance::road(const Eigen::Vector3d& p, double f) const {
  const std::uint32_t s = params_.seed;
  if (const auto& tex = overrides_[2]) return tex->sample(p.x(), p.y(), f);
  // Two wheel tracks, darker and smoother than the gravel between them.
  const double lateral = std::abs(world_.roadLateralOffset(p.x(), p.y()));
  const double track = std::exp(-std::pow((lateral - 0.8) / 0.28, 2));
  double v = params_.road_level + 9 * fbm2(p.x(), p.y(), kRoadStains, f, s + 201) - 11 * track;
  v += (1 - 0.5 * track) * 16 * fbm2(p.x(), p.y(), kGravel, f, s + 202);
  v += 18 * smoothstep(0.35, 0.6, fbm2(p.x(), p.y(), kPebbles, f, s + 203));
  return v;
}

double IrAppearance::water(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double f) const {
  // Reflectance of water in the long-wave infrared: about 0.02 looking down, rising steeply
  // towards grazing incidence (Schlick's approximation of Fresnel's equations).
  const double cos_incidence = std::clamp(-dir.z(), 0.0, 1.0);
  const double reflectance = 0.02 + 0.98 * std::pow(1 - cos_incidence, 5);
  const Eigen::Vector3d mirrored(dir.x(), dir.y(), -dir.z());
  const double emitted =
      params_.water_level + 3 * fbm2(p.x(), p.y(), kRipples, f, params_.seed + 301);
  return (1 - reflectance) * emitted + reflectance * sky(mirrored);
}

double IrAppearance::crown(const RayHit& hit, double f) const {
  const Eigen::Vector3d& p = hit.point;
  const Tree& tree = world_.trees()[hit.tree];
  // Warmer at the top, where the sun heats the foliage.
  const double shade = 0.82 + 0.18 * std::max(0.0, hit.normal.z());
  if (const auto& tex = overrides_[1]) {
    const double u = std::abs(hit.normal.x()) > std::abs(hit.normal.y()) ? p.y() : p.x();
    return shade * tex->sample(u, p.z(), f);
  }
  const double foliage = fbm3(p.x(), p.y(), p.z(), kFoliage, f, tree.texture_seed);
  const double leaf = smoothstep(-0.4, -0.15, foliage);
  const double v = params_.gap_level + (params_.crown_level - params_.gap_level) * leaf +
                   16 * fbm3(p.x(), p.y(), p.z(), kLeaves, f, tree.texture_seed + 1);
  return shade * v;
}

double IrAppearance::trunk(const RayHit& hit, double f) const {
  const Tree& tree = world_.trees()[hit.tree];
  const double u = std::atan2(hit.normal.y(), hit.normal.x()) * tree.trunk_radius;
  if (const auto& tex = overrides_[1]) return tex->sample(u, hit.point.z(), f);
  // Bark: stretched noise, fine across the trunk and long along it.
  const double bark = fbm2(u * 8.0, hit.point.z(), kBark, f * 8.0, tree.texture_seed + 2);
  return params_.trunk_level + 20 * bark;
}

double IrAppearance::radiance(const RayHit& hit, common::TerrainClass label,
                              const Eigen::Vector3d& dir, double footprint_m) const {
  double v;
  switch (hit.kind) {
    case SurfaceKind::kSky:
      return sky(dir);
    case SurfaceKind::kGround:
      v = label == common::TerrainClass::kRoad    ? road(hit.point, footprint_m)
          : label == common::TerrainClass::kWater ? water(hit.point, dir, footprint_m)
                                                  : grass(hit.point, footprint_m);
      break;
    case SurfaceKind::kCrown:
      v = crown(hit, footprint_m);
      break;
    default:
      v = trunk(hit, footprint_m);
      break;
  }
  const double a = std::exp(-hit.t / params_.atmosphere_range_m);
  return v * a + params_.atmosphere_level * (1 - a);
}

}  // namespace ir_terrain::offline::simulation
