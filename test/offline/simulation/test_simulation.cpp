#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"
#include "ir_terrain/offline/simulation/procedural_noise.h"

namespace ir_terrain::offline::simulation {
namespace {

// A camera at `height` looking along +x, level: optical z = world x, x = -y, y = -z.
Eigen::Isometry3d levelCameraAt(const Eigen::Vector3d& position) {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = R;
  pose.translation() = position;
  return pose;
}

WorldParams emptyWorld() {
  WorldParams w;
  w.tree_density = 0.0;
  return w;
}

TEST(TerrainWorld, GroundHitWhereGeometrySays) {
  const TerrainWorld world(emptyWorld());
  const auto k = common::CameraIntrinsics::fromFieldOfView(640, 512, 50.0);
  const double h = 1.6;
  const Eigen::Isometry3d pose = levelCameraAt({5.0, 0.3, h});
  // Rows below the principal point see the ground at distance h / tan(angle below horizon).
  for (int dv : {20, 60, 150, 250}) {
    const double v = k.cy + dv;
    const double expected_ahead = h / ((v - k.cy) / k.fy);
    const Eigen::Vector3d dir = (pose.linear() * k.ray(k.cx, v)).normalized();
    const RayHit hit = world.castRay(pose.translation(), dir, 1000.0);
    ASSERT_EQ(hit.kind, SurfaceKind::kGround) << "row " << v;
    EXPECT_NEAR(hit.point.x(), 5.0 + expected_ahead, 1e-9);
    EXPECT_NEAR(hit.point.y(), 0.3, 1e-9);
    EXPECT_NEAR(hit.point.z(), 0.0, 1e-12);
    EXPECT_NEAR(hit.t, std::hypot(expected_ahead, h), 1e-9);
  }
  // A row above the principal point sees the sky in a world without trees.
  const Eigen::Vector3d up = (pose.linear() * k.ray(k.cx, k.cy - 10)).normalized();
  EXPECT_EQ(world.castRay(pose.translation(), up, 1000.0).kind, SurfaceKind::kSky);
}

TEST(TerrainWorld, TreeProjectsWhereTheRayCasterPutsIt) {
  TerrainWorld world(emptyWorld());
  Tree tree{{30.0, -4.0}, 0.3, 2.0, 2.0, 2.5, 3.5, 7};
  world.addTree(tree);
  const auto k = common::CameraIntrinsics::fromFieldOfView(640, 512, 50.0);
  const Eigen::Isometry3d pose = levelCameraAt({5.0, 0.0, 1.6});
  // Project the crown's centre and silhouette edge through the pinhole model.
  Eigen::Vector2d centre, edge;
  const Eigen::Vector3d crown_c(30.0, -4.0, 3.5);
  ASSERT_TRUE(k.project(pose.inverse() * crown_c, &centre));
  ASSERT_TRUE(k.project(pose.inverse() * Eigen::Vector3d(30.0, -4.0, 3.5 + 2.5), &edge));
  auto cast = [&](double u, double v) {
    return world.castRay(pose.translation(), (pose.linear() * k.ray(u, v)).normalized(), 500);
  };
  const RayHit at_centre = cast(std::round(centre.x()), std::round(centre.y()));
  EXPECT_EQ(at_centre.kind, SurfaceKind::kCrown);
  EXPECT_EQ(at_centre.tree, 0);
  // The crown's top, seen from below, lies within a pixel of the projected top of the ellipsoid
  // (the silhouette of an ellipsoid seen from a point is slightly above its top point).
  EXPECT_EQ(cast(edge.x(), edge.y() + 1.0).kind, SurfaceKind::kCrown);
  EXPECT_NE(cast(edge.x(), edge.y() - 3.0).kind, SurfaceKind::kCrown);

  // A ground point projects to a pixel whose ray hits that very point.
  const Eigen::Vector3d ground(12.0, 1.0, 0.0);
  Eigen::Vector2d uv;
  ASSERT_TRUE(k.project(pose.inverse() * ground, &uv));
  const RayHit g = cast(uv.x(), uv.y());
  ASSERT_EQ(g.kind, SurfaceKind::kGround);
  EXPECT_LT((g.point - ground).norm(), 1e-9);
}

SimulationParams smallDrive(std::uint32_t seed) {
  SimulationParams p;
  p.intrinsics = common::CameraIntrinsics::fromFieldOfView(160, 128, 50.0);
  p.setSeed(seed);
  p.fitWorldToDrive(10);
  return p;
}

// The grid walk and its end above the highest tree top give what testing every tree gives, for
// rays from the rover's height and from above the crowns, rising and falling, at the highest
// crown, and out of the region that holds trees at the crowns that reach beyond it.
TEST(TerrainWorld, CastRayGivesWhatTestingEveryTreeGives) {
  const TerrainWorld world{WorldParams{}};
  ASSERT_GT(world.trees().size(), 100u);
  const auto top = [](const Tree& t) { return t.crown_center_z + t.crown_half_height; };
  const Tree& highest =
      *std::max_element(world.trees().begin(), world.trees().end(),
                        [&](const Tree& a, const Tree& b) { return top(a) < top(b); });
  std::vector<Tree> edge_trees;  // reaching out of the region at its near end
  for (const Tree& t : world.trees()) {
    if (t.base.x() - t.crown_radius < world.params().x_min_m) edge_trees.push_back(t);
  }
  ASSERT_FALSE(edge_trees.empty());
  cv::RNG rng(17);
  int tree_hits = 0, sky = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d origin(rng.uniform(-60.0, 320.0), rng.uniform(-60.0, 60.0),
                           i % 5 == 0 ? rng.uniform(6.0, 25.0) : rng.uniform(0.3, 3.0));
    Eigen::Vector3d dir;
    if (i % 2 == 0) {
      // Mostly near the horizon, as a camera sees: rays graze the crowns and rise over them.
      const double elevation = rng.uniform(-0.3, 0.5), azimuth = rng.uniform(0.0, 2 * M_PI);
      dir = {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
             std::sin(elevation)};
    } else {
      // At the top of a crown, where an early end of the walk would first miss a hit: the
      // highest one's (where the walk ends) every other time.
      const Tree& tree =
          i % 4 == 1 ? highest
                     : world.trees()[rng.uniform(0, static_cast<int>(world.trees().size()))];
      const double r = tree.crown_radius * rng.uniform(0.0, 0.3);
      const double angle = rng.uniform(0.0, 2 * M_PI);
      const Eigen::Vector3d aim(tree.base.x() + r * std::cos(angle),
                                tree.base.y() + r * std::sin(angle),
                                top(tree) - tree.crown_half_height * rng.uniform(0.0, 0.1));
      dir = (aim - origin).normalized();
    }
    if (i % 10 == 3) {
      // Out of the region, at the part of an edge tree's crown that reaches beyond it.
      const Tree& tree = edge_trees[rng.uniform(0, static_cast<int>(edge_trees.size()))];
      const Eigen::Vector3d aim(tree.base.x() - 0.9 * tree.crown_radius, tree.base.y(),
                                tree.crown_center_z);
      origin = aim + Eigen::Vector3d(rng.uniform(2.0, 8.0), rng.uniform(-4.0, 4.0), 0);
      origin.z() = rng.uniform(0.3, 3.0);
      dir = (aim - origin).normalized();
    }
    const RayHit fast = world.castRay(origin, dir, 300.0);
    const RayHit plain = world.castRayTestingEveryTree(origin, dir, 300.0);
    ASSERT_EQ(static_cast<int>(fast.kind), static_cast<int>(plain.kind)) << "ray " << i;
    ASSERT_EQ(fast.tree, plain.tree) << "ray " << i;
    ASSERT_EQ(fast.t, plain.t) << "ray " << i;
    ASSERT_EQ(fast.normal, plain.normal) << "ray " << i;
    tree_hits += fast.tree >= 0;
    sky += fast.kind == SurfaceKind::kSky;
  }
  // Both kinds of ray are in the sample, so that the test sees the walk end and hit.
  EXPECT_GT(tree_hits, 100);
  EXPECT_GT(sky, 100);
}

TEST(DriveSimulation, LabelsAgreeWithTheWorld) {
  DriveSimulation sim(smallDrive(2));
  cv::Mat image, labels;
  common::StampedPose pose;
  sim.renderFrame(3, image, labels, pose);
  const auto& k = sim.intrinsics();
  int checked = 0;
  for (int v = 0; v < labels.rows; v += 7) {
    for (int u = 0; u < labels.cols; u += 5) {
      const RayHit hit =
          sim.world().castRay(pose.world_T_camera.translation(),
                              (pose.world_T_camera.linear() * k.ray(u, v)).normalized(), 300.0);
      common::TerrainClass expected = common::TerrainClass::kUnknown;
      if (hit.kind == SurfaceKind::kGround) {
        expected = sim.world().groundClass(hit.point.x(), hit.point.y());
      } else if (hit.kind != SurfaceKind::kSky) {
        expected = common::TerrainClass::kTrees;
      }
      ASSERT_EQ(labels.at<std::uint8_t>(v, u), static_cast<int>(expected)) << u << "," << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
  // The camera drives on the road: the bottom centre of the image is road.
  EXPECT_EQ(labels.at<std::uint8_t>(labels.rows - 1, labels.cols / 2),
            static_cast<int>(common::TerrainClass::kRoad));
  // All three classes and the sky appear in a frame of the default world.
  std::array<int, 4> counts{};
  for (int v = 0; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) ++counts[labels.at<std::uint8_t>(v, u)];
  }
  EXPECT_GT(counts[1], 100);
  EXPECT_GT(counts[3], 100);
}

// Ponds: a fourth class, water, where the world says, darker than the grass around it (it
// emits less and mirrors the sky); without ponds, the method's three and the same world.
TEST(DriveSimulation, PondsAreAFourthClass) {
  SimulationParams p = smallDrive(2);
  EXPECT_EQ(TerrainWorld(p.world).classes(), common::ClassSet::method());
  const size_t trees_without_ponds = TerrainWorld(p.world).trees().size();
  p.world.ponds_per_hectare = 25;
  p.sensor.noise_sigma = 0;
  DriveSimulation sim(p);
  const TerrainWorld& world = sim.world();
  ASSERT_EQ(world.classes().size(), 4);
  EXPECT_EQ(world.classes().name(4), "water");
  EXPECT_TRUE(world.classes().isGround(4));
  ASSERT_FALSE(world.ponds().empty());
  for (const Pond& pond : world.ponds()) {
    const bool on_road =
        world.groundClass(pond.center.x(), pond.center.y()) == common::TerrainClass::kRoad;
    if (!on_road) {
      EXPECT_EQ(world.groundClass(pond.center.x(), pond.center.y()), common::TerrainClass::kWater);
    }
  }
  for (const Tree& tree : world.trees()) {
    EXPECT_NE(world.groundClass(tree.base.x(), tree.base.y()), common::TerrainClass::kWater);
  }
  EXPECT_LT(world.trees().size(), trees_without_ponds) << "no tree stands in a pond";
  cv::Mat image, labels;
  common::StampedPose pose;
  double sum[5] = {}, n[5] = {};
  for (int f = 0; f < 10; f += 3) {
    sim.renderFrame(f, image, labels, pose);
    for (int v = 0; v < labels.rows; ++v) {
      for (int u = 0; u < labels.cols; ++u) {
        const int l = labels.at<std::uint8_t>(v, u);
        ASSERT_LE(l, 4);
        sum[l] += image.at<std::uint8_t>(v, u);
        ++n[l];
      }
    }
  }
  ASSERT_GT(n[4], 100) << "water in view";
  EXPECT_LT(sum[4] / n[4], sum[1] / n[1] - 20) << "water darker than grass";
  p.world.ponds_per_hectare = 26;
  EXPECT_THROW(p.world.validate(), common::InvalidParameter);
}

TEST(DriveSimulation, IrAppearanceOrdersTheClasses) {
  // Vegetation is bright, the road darker, the sky darkest: compare class means.
  SimulationParams p = smallDrive(4);
  p.sensor.noise_sigma = 0;
  p.sensor.vignetting = 0;
  DriveSimulation sim(p);
  cv::Mat image, labels;
  common::StampedPose pose;
  double sum[4] = {0, 0, 0, 0};
  int n[4] = {0, 0, 0, 0};
  for (int f = 0; f < 10; f += 3) {
    sim.renderFrame(f, image, labels, pose);
    for (int v = 0; v < labels.rows; ++v) {
      for (int u = 0; u < labels.cols; ++u) {
        const int l = labels.at<std::uint8_t>(v, u);
        sum[l] += image.at<std::uint8_t>(v, u);
        ++n[l];
      }
    }
  }
  ASSERT_GT(n[1], 0);
  ASSERT_GT(n[3], 0);
  const double grass = sum[1] / n[1], road = sum[3] / n[3];
  EXPECT_GT(grass, road + 25);
  if (n[0] > 0) {
    EXPECT_LT(sum[0] / n[0], road);
  }
}

TEST(DriveSimulation, SameSeedSameBytes) {
  cv::Mat a_img, a_lab, b_img, b_lab, c_img, c_lab;
  common::StampedPose pose;
  DriveSimulation a(smallDrive(5)), b(smallDrive(5)), c(smallDrive(6));
  a.renderFrame(4, a_img, a_lab, pose);
  b.renderFrame(4, b_img, b_lab, pose);
  c.renderFrame(4, c_img, c_lab, pose);
  EXPECT_EQ(cv::norm(a_img, b_img, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a_lab, b_lab, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a_img, c_img, cv::NORM_L1), 1000.0);
}

TEST(DriveSimulation, ConsecutiveFramesAdvanceBySpeedOverFps) {
  SimulationParams p = smallDrive(1);
  p.drive.speed_mps = 6.0;
  p.drive.fps = 30.0;
  DriveSimulation sim(p);
  for (int f = 0; f < 60; f += 10) {
    const common::StampedPose a = sim.trajectory().frame(f), b = sim.trajectory().frame(f + 1);
    // A double holds a 1.7e9 s stamp to about 0.24 us.
    EXPECT_NEAR(b.stamp - a.stamp, 1.0 / 30.0, 1e-6);
    const Eigen::Vector3d d = b.world_T_camera.translation() - a.world_T_camera.translation();
    // Along the road at 6 m/s; lateral offset and bumps change the 3-D step by a few percent.
    EXPECT_NEAR(d.head<2>().norm(), 0.2, 0.02);
    // The camera looks along its direction of travel (optical z), within the road's bend.
    const Eigen::Vector3d forward = a.world_T_camera.linear().col(2);
    EXPECT_GT(forward.head<2>().normalized().dot(d.head<2>().normalized()), 0.98);
  }
}

TEST(DriveSimulation, SixteenBitModeUsesANarrowBand) {
  SimulationParams p = smallDrive(3);
  p.sensor.bit_depth = 16;
  DriveSimulation sim(p);
  cv::Mat image, labels;
  common::StampedPose pose;
  sim.renderFrame(0, image, labels, pose);
  ASSERT_EQ(image.type(), CV_16UC1);
  double lo = 0, hi = 0;
  cv::minMaxLoc(image, &lo, &hi);
  EXPECT_GE(lo, p.sensor.raw_offset);
  EXPECT_LE(hi, p.sensor.raw_offset + 255 * p.sensor.raw_gain);
  EXPECT_GT(hi - lo, 500);  // real contrast, not a constant frame
}

TEST(DriveSimulation, TextureOverrideReplacesTheClassTexture) {
  const std::string path = testing::TempDir() + "/flat_texture.png";
  cv::Mat flat(64, 64, CV_8UC1, cv::Scalar(40));
  ASSERT_TRUE(cv::imwrite(path, flat));
  SimulationParams p = smallDrive(2);
  p.sensor.noise_sigma = 0;
  p.sensor.vignetting = 0;
  p.texture_files[0] = path;  // grass
  DriveSimulation sim(p);
  cv::Mat image, labels;
  common::StampedPose pose;
  sim.renderFrame(0, image, labels, pose);
  int grass = 0;
  for (int v = labels.rows / 2; v < labels.rows; ++v) {
    for (int u = 0; u < labels.cols; ++u) {
      if (labels.at<std::uint8_t>(v, u) != 1) continue;
      ++grass;
      // Near ground: the texture's value, pulled a little toward the haze by distance.
      EXPECT_NEAR(image.at<std::uint8_t>(v, u), 40, 3) << u << "," << v;
    }
  }
  EXPECT_GT(grass, 50);
  p.texture_files[0] = "/nonexistent/texture.png";
  EXPECT_THROW({ DriveSimulation bad(p); }, common::InvalidParameter);
}

TEST(ImageTexture, DistanceFilteringConvergesToTheMean) {
  cv::Mat checker(64, 64, CV_8UC1);
  for (int r = 0; r < 64; ++r) {
    for (int c = 0; c < 64; ++c) checker.at<std::uint8_t>(r, c) = ((r / 2 + c / 2) % 2) ? 200 : 40;
  }
  const ImageTexture tex(checker, 1.0);
  // Seen from afar (a footprint of a whole tile) every sample is the tile's mean.
  for (double u : {0.1, 0.37, 0.81}) EXPECT_NEAR(tex.sample(u, 0.5, 2.0), 120.0, 1.0);
  // Seen from close by, the pattern is there.
  EXPECT_GT(std::abs(tex.sample(0.5 / 64, 0.5 / 64, 0.001) - 120.0), 60.0);
}

TEST(ProceduralNoise, BandLimitingRemovesFineOctaves) {
  const FbmParams p{1.0, 6, 0.5};
  double var_near = 0, var_far = 0;
  for (int i = 0; i < 2000; ++i) {
    const double x = i * 0.173, y = i * 0.291;
    var_near += std::pow(fbm2(x, y, p, 0.0, 9), 2);
    var_far += std::pow(fbm2(x, y, p, 0.3, 9), 2);  // only the two coarsest octaves survive
  }
  EXPECT_LT(var_far, var_near);
  EXPECT_EQ(fbm2(1.3, 2.7, p, 10.0, 9), 0.0);  // coarser than every octave: flat
  EXPECT_DOUBLE_EQ(fbm2(1.3, 2.7, p, 0.0, 9), fbm2(1.3, 2.7, p, 0.0, 9));
}

TEST(SimulationParams, BadValuesAreRefusedByName) {
  WorldParams w;
  w.tree_density = 1.5;
  try {
    TerrainWorld world(w);
    FAIL() << "tree_density 1.5 accepted";
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("tree_density"), std::string::npos) << e.what();
  }
  SimulationParams p = smallDrive(1);
  p.drive.fps = 0;
  try {
    DriveSimulation sim(p);
    FAIL() << "fps 0 accepted";
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("fps"), std::string::npos) << e.what();
  }
  p = smallDrive(1);
  p.intrinsics.fx = std::nan("");
  try {
    DriveSimulation sim(p);
    FAIL() << "NaN fx accepted";
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("fx"), std::string::npos) << e.what();
  }
  p = smallDrive(1);
  p.sensor.bit_depth = 12;
  EXPECT_THROW(DriveSimulation{p}, common::InvalidParameter);
}

}  // namespace
}  // namespace ir_terrain::offline::simulation
