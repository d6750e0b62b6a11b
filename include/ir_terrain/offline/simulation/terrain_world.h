// The procedural 3-D world of the IR drive simulator: a ground plane z = 0 with a winding road,
// grass and small shrubs beside it, trees (a vertical cylinder trunk under an ellipsoid crown)
// scattered in groves, and, when asked for, ponds in the meadows (a fourth class, water). World
// frame: x along the drive, y to the left, z up, metres.
//
// The world is generated once for a rectangular region from a seed; trees are kept in a uniform
// grid (each tree listed in every cell its footprint overlaps) so that a ray visits only the
// cells it crosses.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/terrain_class.h"

namespace ir_terrain::offline::simulation {

struct WorldParams {
  std::uint32_t seed = 1;
  double road_half_width_m = 1.9;    ///< nominal half width; the edge wanders around it
  double road_edge_wander_m = 0.3;   ///< amplitude of the edge's irregularity
  double road_amplitude_m = 7.0;     ///< lateral amplitude of the main bend
  double road_wavelength_m = 110.0;  ///< length of one full bend
  double tree_spacing_m = 5.5;       ///< spacing of the jittered grid trees are drawn on
  double tree_density = 0.75;        ///< probability of a tree per grid site inside a grove
  double tree_clearance_m = 1.0;     ///< free space between the road edge and a crown
  /// Ponds (class water, label 4, a class whenever this is above 0) per hectare of the region,
  /// 0-25 (a site per 20 m square,
  /// with a pond with probability ponds_per_hectare / 25): round pools of 3-8 m radius with a
  /// wandering shore, beside the road (which cuts them) or farther, with no tree in them. 0, the
  /// default, keeps the method's three classes.
  double ponds_per_hectare = 0;
  double x_min_m = -30, x_max_m = 300, y_half_extent_m = 160;  ///< region holding trees

  void validate() const;  ///< throws InvalidParameter naming the field and value
};

struct Pond {
  Eigen::Vector2d center;  ///< (x, y), m
  double radius;           ///< mean radius of the shore, m
  std::uint32_t seed;      ///< of the shore's wander
};

struct Tree {
  Eigen::Vector2d base;      ///< trunk axis on the ground (x, y)
  double trunk_radius;       ///< m
  double trunk_height;       ///< m, where the trunk ends inside the crown
  double crown_radius;       ///< horizontal semi-axis, m
  double crown_half_height;  ///< vertical semi-axis, m
  double crown_center_z;     ///< m
  std::uint32_t texture_seed;
};

enum class SurfaceKind : std::uint8_t { kSky, kGround, kTrunk, kCrown };

struct RayHit {
  SurfaceKind kind = SurfaceKind::kSky;
  double t = 0;  ///< distance along the unit ray direction, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  int tree = -1;  ///< index into trees() for trunk and crown hits
};

class TerrainWorld {
 public:
  explicit TerrainWorld(const WorldParams& params);

  const WorldParams& params() const { return params_; }
  const std::vector<Tree>& trees() const { return trees_; }
  const std::vector<Pond>& ponds() const { return ponds_; }
  /// The classes it renders: the method's three, and water when it has ponds.
  common::ClassSet classes() const;

  /// Lateral position of the road's centre line at x, and its derivative dy/dx.
  double roadCenterY(double x) const;
  double roadSlope(double x) const;
  /// Signed lateral distance of (x, y) from the centre line, measured across the road.
  double roadLateralOffset(double x, double y) const;
  /// Half width of the road at x (the edge wanders along the road).
  double roadHalfWidth(double x) const;

  /// The ground class at a ground point: road, grass or water.
  common::TerrainClass groundClass(double x, double y) const;
  /// The ground-truth class of a hit.
  common::TerrainClass classify(const RayHit& hit) const;

  /// Nearest surface along origin + t dir, 0 < t <= max_range_m; dir must be a unit vector.
  RayHit castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                 double max_range_m) const;
  /// What castRay must give, by testing every tree along the whole range: the plain computation
  /// that its grid walk and early end are checked against (tests; slow).
  RayHit castRayTestingEveryTree(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                 double max_range_m) const;

  /// Places one tree by hand (tests); it is added to the acceleration grid.
  void addTree(const Tree& tree);

 private:
  void plantTrees();
  void digPonds();
  bool inPond(double x, double y) const;
  void insertIntoGrid(int index);
  bool intersectTree(const Tree& tree, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     double t_max, RayHit* hit) const;

  WorldParams params_;
  double phase1_, phase2_, edge_seed_;
  double sin_phase1_, sin_phase2_;  // the road's offset at x = 0, once (it is per pixel)
  std::vector<Tree> trees_;
  double cell_size_m_ = 4.0;
  double highest_tree_top_m_ = 0;  // over trees_: no ray above it hits a tree
  int overhang_cells_ = 0;         // how far out of the grid a tree reaches, in cells
  int grid_cols_ = 0, grid_rows_ = 0;
  std::vector<std::vector<int>> grid_;  // per cell: indices into trees_
  std::vector<Pond> ponds_;
  std::vector<std::vector<int>> pond_grid_;  // per pond cell (kPondCellM): indices into ponds_
};

}  // namespace ir_terrain::offline::simulation
