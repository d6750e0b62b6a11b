#include "ir_terrain/offline/simulation/terrain_world.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/offline/simulation/procedural_noise.h"

namespace ir_terrain::offline::simulation {

namespace {

// Secondary bend: shorter and weaker, so the road does not look like a sine wave.
constexpr double kSecondBendRatio = 0.37;
constexpr double kSecondAmplitudeRatio = 0.3;

}  // namespace

void WorldParams::validate() const {
  const auto require = [](bool ok, const char* field, double value, const char* rule) {
    common::requireParameter(ok, "WorldParams", field, value, rule);
  };
  require(road_half_width_m > 0.3 && road_half_width_m < 50, "road_half_width_m", road_half_width_m,
          "must be in (0.3, 50)");
  require(road_edge_wander_m >= 0 && road_edge_wander_m < road_half_width_m, "road_edge_wander_m",
          road_edge_wander_m, "must be in [0, road_half_width_m)");
  require(std::abs(road_amplitude_m) < 100, "road_amplitude_m", road_amplitude_m,
          "must be below 100");
  require(road_wavelength_m >= 20, "road_wavelength_m", road_wavelength_m, "must be >= 20");
  require(tree_spacing_m >= 2 && tree_spacing_m <= 100, "tree_spacing_m", tree_spacing_m,
          "must be in [2, 100]");
  require(tree_density >= 0 && tree_density <= 1, "tree_density", tree_density,
          "must be in [0, 1]");
  require(tree_clearance_m >= 0, "tree_clearance_m", tree_clearance_m, "must be >= 0");
  require(ponds_per_hectare >= 0 && ponds_per_hectare <= 25, "ponds_per_hectare", ponds_per_hectare,
          "must be in [0, 25] (at most one pond per 20 m square)");
  require(x_max_m > x_min_m, "x_max_m", x_max_m, "must exceed x_min_m");
  require(y_half_extent_m > road_half_width_m, "y_half_extent_m", y_half_extent_m,
          "must exceed road_half_width_m");
  require((x_max_m - x_min_m) * y_half_extent_m < 5e6, "y_half_extent_m", y_half_extent_m,
          "region too large (more than 1e7 m^2)");
}

TerrainWorld::TerrainWorld(const WorldParams& params) : params_(params) {
  params_.validate();
  phase1_ = hashToUnit(hashLattice(1, 0, 0, params_.seed)) * 2 * M_PI;
  phase2_ = hashToUnit(hashLattice(2, 0, 0, params_.seed)) * 2 * M_PI;
  sin_phase1_ = std::sin(phase1_);
  sin_phase2_ = std::sin(phase2_);
  edge_seed_ = hashLattice(3, 0, 0, params_.seed) & 0xFFFF;
  grid_cols_ = static_cast<int>(std::ceil((params_.x_max_m - params_.x_min_m) / cell_size_m_));
  grid_rows_ = static_cast<int>(std::ceil(2 * params_.y_half_extent_m / cell_size_m_));
  grid_.assign(static_cast<size_t>(grid_cols_) * grid_rows_, {});
  digPonds();  // first: no tree stands in a pond
  plantTrees();
}

namespace {

// Ponds are drawn on a jittered grid of this spacing, one site per cell anywhere in it, and
// looked up in the cell of a point and its eight neighbours (a pond is smaller than a cell).
constexpr double kPondCellM = 20.0;
constexpr double kPondMinRadiusM = 3.0;
constexpr double kPondMaxRadiusM = 8.0;
constexpr double kPondShoreWander = 0.25;  // share of the radius

}  // namespace

common::ClassSet TerrainWorld::classes() const {
  // Asked for ponds: water is a class even where none was dug in view.
  if (params_.ponds_per_hectare <= 0) return common::ClassSet::method();
  std::vector<common::TerrainClassInfo> classes = common::ClassSet::method().classes();
  classes.push_back({"water", common::paletteColor(4), true});
  return common::ClassSet(std::move(classes));
}

void TerrainWorld::digPonds() {
  if (params_.ponds_per_hectare <= 0) return;
  const std::uint32_t seed = params_.seed;
  // A site per cell with the probability that gives the density asked for.
  const double p = params_.ponds_per_hectare * kPondCellM * kPondCellM / 1e4;
  const int cols = static_cast<int>(std::ceil((params_.x_max_m - params_.x_min_m) / kPondCellM));
  const int rows = static_cast<int>(std::ceil(2 * params_.y_half_extent_m / kPondCellM));
  pond_grid_.assign(static_cast<size_t>(cols) * rows, {});
  for (int ix = 0; ix < cols; ++ix) {
    for (int iy = 0; iy < rows; ++iy) {
      auto draw = [&](int k) { return hashToUnit(hashLattice(ix, iy, k, seed + 31)); };
      if (draw(0) >= p) continue;
      Pond pond;
      pond.radius = kPondMinRadiusM + (kPondMaxRadiusM - kPondMinRadiusM) * draw(1);
      pond.center = {params_.x_min_m + (ix + draw(2)) * kPondCellM,
                     -params_.y_half_extent_m + (iy + draw(3)) * kPondCellM};
      pond.seed = hashLattice(ix, iy, 4, seed + 31);
      const double lateral = std::abs(roadLateralOffset(pond.center.x(), pond.center.y()));
      // Beside the road or farther: the road (checked first in groundClass) cuts a pond that
      // reaches it, as a track's edge does.
      if (lateral < params_.road_half_width_m + 1.0) continue;
      pond_grid_[static_cast<size_t>(ix) * rows + iy].push_back(static_cast<int>(ponds_.size()));
      ponds_.push_back(pond);
    }
  }
}

bool TerrainWorld::inPond(double x, double y) const {
  if (ponds_.empty()) return false;
  const int rows = static_cast<int>(std::ceil(2 * params_.y_half_extent_m / kPondCellM));
  const int cols = static_cast<int>(pond_grid_.size()) / rows;
  const int ix = static_cast<int>(std::floor((x - params_.x_min_m) / kPondCellM));
  const int iy = static_cast<int>(std::floor((y + params_.y_half_extent_m) / kPondCellM));
  static const FbmParams kShore{2.0, 2, 0.5};
  for (int cx = std::max(0, ix - 1); cx <= std::min(cols - 1, ix + 1); ++cx) {
    for (int cy = std::max(0, iy - 1); cy <= std::min(rows - 1, iy + 1); ++cy) {
      for (int index : pond_grid_[static_cast<size_t>(cx) * rows + cy]) {
        const Pond& pond = ponds_[index];
        const double d = (Eigen::Vector2d(x, y) - pond.center).norm();
        if (d > pond.radius * (1 + kPondShoreWander)) continue;
        // The noise clamped to [-1, 1]: within the bound tested above.
        const double wander = std::clamp(fbm2(x, y, kShore, 0.0, pond.seed), -1.0, 1.0);
        const double shore = pond.radius * (1 + kPondShoreWander * wander);
        if (d < shore) return true;
      }
    }
  }
  return false;
}

double TerrainWorld::roadCenterY(double x) const {
  const double k1 = 2 * M_PI / params_.road_wavelength_m;
  const double k2 = k1 / kSecondBendRatio;
  return params_.road_amplitude_m *
         (std::sin(k1 * x + phase1_) + kSecondAmplitudeRatio * std::sin(k2 * x + phase2_) -
          sin_phase1_ - kSecondAmplitudeRatio * sin_phase2_);
}

double TerrainWorld::roadSlope(double x) const {
  const double k1 = 2 * M_PI / params_.road_wavelength_m;
  const double k2 = k1 / kSecondBendRatio;
  return params_.road_amplitude_m * (k1 * std::cos(k1 * x + phase1_) +
                                     kSecondAmplitudeRatio * k2 * std::cos(k2 * x + phase2_));
}

double TerrainWorld::roadLateralOffset(double x, double y) const {
  // Distance across the road: the vertical offset times the cosine of the road's heading.
  const double slope = roadSlope(x);
  return (y - roadCenterY(x)) / std::sqrt(1 + slope * slope);
}

double TerrainWorld::roadHalfWidth(double x) const {
  static const FbmParams kEdge{6.0, 3, 0.5};
  return params_.road_half_width_m +
         params_.road_edge_wander_m * fbm2(x, 0.0, kEdge, 0.0, params_.seed + 77);
}

common::TerrainClass TerrainWorld::groundClass(double x, double y) const {
  // Each side of the road has its own wandering edge.
  static const FbmParams kEdge{3.0, 2, 0.4};
  const double lateral = roadLateralOffset(x, y);
  const double side_wander = 0.5 * params_.road_edge_wander_m *
                             fbm2(x, lateral > 0 ? 1000.0 : -1000.0, kEdge, 0.0, params_.seed + 91);
  if (std::abs(lateral) < roadHalfWidth(x) + side_wander) return common::TerrainClass::kRoad;
  return inPond(x, y) ? common::TerrainClass::kWater : common::TerrainClass::kGrass;
}

common::TerrainClass TerrainWorld::classify(const RayHit& hit) const {
  switch (hit.kind) {
    case SurfaceKind::kGround:
      return groundClass(hit.point.x(), hit.point.y());
    case SurfaceKind::kTrunk:
    case SurfaceKind::kCrown:
      return common::TerrainClass::kTrees;
    default:
      return common::TerrainClass::kUnknown;
  }
}

void TerrainWorld::plantTrees() {
  const std::uint32_t seed = params_.seed;
  static const FbmParams kGroves{60.0, 3, 0.5};
  const double spacing = params_.tree_spacing_m;
  for (double gx = params_.x_min_m; gx < params_.x_max_m; gx += spacing) {
    for (double gy = -params_.y_half_extent_m; gy < params_.y_half_extent_m; gy += spacing) {
      const auto ix = static_cast<std::int32_t>(std::floor(gx / spacing));
      const auto iy = static_cast<std::int32_t>(std::floor(gy / spacing));
      auto draw = [&](int k) { return hashToUnit(hashLattice(ix, iy, k, seed + 5)); };
      // Groves: tree probability follows a slow noise field, with open meadows between.
      const double grove = fbm2(gx, gy, kGroves, 0.0, seed + 11);
      const double p = params_.tree_density * smoothstep(-0.45, 0.1, grove);
      if (draw(0) >= p) continue;
      Tree t;
      t.base = {gx + draw(1) * spacing, gy + draw(2) * spacing};
      t.trunk_radius = 0.12 + 0.2 * draw(3);
      t.crown_radius = 1.4 + 2.0 * draw(4);
      t.crown_half_height = t.crown_radius * (1.0 + 0.6 * draw(5));
      t.trunk_height = 1.2 + 2.5 * draw(6);
      t.crown_center_z = t.trunk_height + 0.6 * t.crown_half_height;
      t.texture_seed = hashLattice(ix, iy, 7, seed);
      if (inPond(t.base.x(), t.base.y())) continue;
      const double lateral = std::abs(roadLateralOffset(t.base.x(), t.base.y()));
      if (lateral < params_.road_half_width_m + params_.road_edge_wander_m +
                        params_.tree_clearance_m + t.crown_radius) {
        continue;
      }
      trees_.push_back(t);
      insertIntoGrid(static_cast<int>(trees_.size()) - 1);
    }
  }
}

void TerrainWorld::addTree(const Tree& tree) {
  trees_.push_back(tree);
  insertIntoGrid(static_cast<int>(trees_.size()) - 1);
}

void TerrainWorld::insertIntoGrid(int index) {
  const Tree& t = trees_[index];
  highest_tree_top_m_ =
      std::max({highest_tree_top_m_, t.crown_center_z + t.crown_half_height, t.trunk_height});
  const double r = std::max(t.crown_radius, t.trunk_radius);
  const auto cell = [&](double grid_m) {
    return static_cast<int>(std::floor(grid_m / cell_size_m_));
  };
  const int c0 = cell(t.base.x() - r - params_.x_min_m),
            c1 = cell(t.base.x() + r - params_.x_min_m);
  const int r0 = cell(t.base.y() - r + params_.y_half_extent_m),
            r1 = cell(t.base.y() + r + params_.y_half_extent_m);
  // A tree at the region's edge reaches out of the grid: it is kept in the edge cells, and the
  // walk looks there while the ray is this many cells outside.
  overhang_cells_ =
      std::max({overhang_cells_, -c0, c1 - (grid_cols_ - 1), -r0, r1 - (grid_rows_ - 1)});
  for (int row = std::max(0, r0); row <= std::min(grid_rows_ - 1, r1); ++row) {
    for (int col = std::max(0, c0); col <= std::min(grid_cols_ - 1, c1); ++col)
      grid_[static_cast<size_t>(row) * grid_cols_ + col].push_back(index);
  }
}

bool TerrainWorld::intersectTree(const Tree& tree, const Eigen::Vector3d& o,
                                 const Eigen::Vector3d& d, double t_max, RayHit* hit) const {
  bool found = false;
  const double ox = o.x() - tree.base.x(), oy = o.y() - tree.base.y();
  // Crown: ellipsoid scaled to a unit sphere.
  {
    const double a = tree.crown_radius, b = tree.crown_half_height;
    const Eigen::Vector3d os(ox / a, oy / a, (o.z() - tree.crown_center_z) / b);
    const Eigen::Vector3d ds(d.x() / a, d.y() / a, d.z() / b);
    const double A = ds.squaredNorm(), B = os.dot(ds), C = os.squaredNorm() - 1;
    const double disc = B * B - A * C;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      double t = (-B - sq) / A;
      if (t <= 1e-6) t = (-B + sq) / A;  // origin inside the crown
      if (t > 1e-6 && t < t_max) {
        const Eigen::Vector3d p = os + t * ds;
        hit->kind = SurfaceKind::kCrown;
        hit->t = t;
        hit->normal = Eigen::Vector3d(p.x() / a, p.y() / a, p.z() / b).normalized();
        t_max = t;
        found = true;
      }
    }
  }
  // Trunk: vertical cylinder from the ground to trunk_height.
  {
    const double A = d.x() * d.x() + d.y() * d.y();
    if (A > 1e-12) {
      const double B = ox * d.x() + oy * d.y();
      const double C = ox * ox + oy * oy - tree.trunk_radius * tree.trunk_radius;
      const double disc = B * B - A * C;
      if (disc >= 0) {
        const double t = (-B - std::sqrt(disc)) / A;
        const double z = o.z() + t * d.z();
        if (t > 1e-6 && t < t_max && z >= 0 && z <= tree.trunk_height) {
          hit->kind = SurfaceKind::kTrunk;
          hit->t = t;
          hit->normal = Eigen::Vector3d(ox + t * d.x(), oy + t * d.y(), 0).normalized();
          found = true;
        }
      }
    }
  }
  return found;
}

namespace {

// The ground plane z = 0 seen along a ray, when it is within range.
RayHit groundHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range_m) {
  RayHit hit;
  if (d.z() < -1e-12) {
    const double t_ground = -o.z() / d.z();
    if (t_ground > 0 && t_ground < max_range_m) {
      hit.kind = SurfaceKind::kGround;
      hit.t = t_ground;
      hit.normal = Eigen::Vector3d::UnitZ();
    }
  }
  return hit;
}

}  // namespace

RayHit TerrainWorld::castRayTestingEveryTree(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                             double max_range_m) const {
  RayHit best = groundHit(o, d, max_range_m);
  double t_limit = best.kind == SurfaceKind::kGround ? best.t : max_range_m;
  for (int index = 0; index < static_cast<int>(trees_.size()); ++index) {
    RayHit candidate;
    if (intersectTree(trees_[index], o, d, t_limit, &candidate)) {
      best = candidate;
      best.tree = index;
      t_limit = candidate.t;
    }
  }
  if (best.kind != SurfaceKind::kSky) best.point = o + best.t * d;
  return best;
}

RayHit TerrainWorld::castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                             double max_range_m) const {
  RayHit best = groundHit(o, d, max_range_m);
  double t_limit = best.kind == SurfaceKind::kGround ? best.t : max_range_m;

  // 2-D digital differential analyser over the tree grid (Amanatides & Woo), in t units.
  const double gx = (o.x() - params_.x_min_m) / cell_size_m_;
  const double gy = (o.y() + params_.y_half_extent_m) / cell_size_m_;
  int col = static_cast<int>(std::floor(gx)), row = static_cast<int>(std::floor(gy));
  const double inf = std::numeric_limits<double>::infinity();
  const int step_c = d.x() > 0 ? 1 : -1, step_r = d.y() > 0 ? 1 : -1;
  const double dtx = std::abs(d.x()) > 1e-12 ? cell_size_m_ / std::abs(d.x()) : inf;
  const double dty = std::abs(d.y()) > 1e-12 ? cell_size_m_ / std::abs(d.y()) : inf;
  double tx = std::abs(d.x()) > 1e-12
                  ? ((d.x() > 0 ? col + 1 - gx : gx - col) * cell_size_m_) / std::abs(d.x())
                  : inf;
  double ty = std::abs(d.y()) > 1e-12
                  ? ((d.y() > 0 ? row + 1 - gy : gy - row) * cell_size_m_) / std::abs(d.y())
                  : inf;
  // A rising ray is above every tree once it passes the highest top: the walk ends there (most
  // sky rays would otherwise cross the whole grid). The margin keeps a crown's hit, computed with
  // rounding, inside the walk: the cut changes no hit.
  const double t_above_trees = d.z() > 1e-12 ? (highest_tree_top_m_ + 1e-3 - o.z()) / d.z() : inf;
  double t_enter = 0;
  int tree_hit = -1;
  while (t_enter < std::min(t_limit, t_above_trees)) {
    const int cells_out_c = std::max({0, -col, col - (grid_cols_ - 1)});
    const int cells_out_r = std::max({0, -row, row - (grid_rows_ - 1)});
    const int band = overhang_cells_;
    if (cells_out_c <= band && cells_out_r <= band) {
      const size_t cell = static_cast<size_t>(std::clamp(row, 0, grid_rows_ - 1)) * grid_cols_ +
                          std::clamp(col, 0, grid_cols_ - 1);
      for (int index : grid_[cell]) {
        RayHit candidate;
        if (intersectTree(trees_[index], o, d, t_limit, &candidate)) {
          best.kind = candidate.kind;
          best.t = candidate.t;
          best.normal = candidate.normal;
          t_limit = candidate.t;
          tree_hit = index;
        }
      }
    } else if ((col < -band && step_c < 0) || (col >= grid_cols_ + band && step_c > 0) ||
               (row < -band && step_r < 0) || (row >= grid_rows_ + band && step_r > 0)) {
      break;  // left the region and its trees for good
    }
    if (tx < ty) {
      t_enter = tx;
      tx += dtx;
      col += step_c;
    } else {
      t_enter = ty;
      ty += dty;
      row += step_r;
    }
  }
  best.tree = best.kind == SurfaceKind::kSky || best.kind == SurfaceKind::kGround ? -1 : tree_hit;
  if (best.kind != SurfaceKind::kSky) best.point = o + best.t * d;
  return best;
}

}  // namespace ir_terrain::offline::simulation
