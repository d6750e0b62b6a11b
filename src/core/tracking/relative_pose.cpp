#include "ir_terrain/tracking/relative_pose.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/name_table.h"
#include "ir_terrain/common/opencv_support.h"
#include "ir_terrain/common/parameter_checks.h"
#include "skew.h"

namespace ir_terrain::tracking {

using detail::skew;

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

double displacement(const cv::Point2f& a, const cv::Point2f& b) {
  return std::hypot(double(b.x) - a.x, double(b.y) - a.y);
}

Eigen::Matrix3d toEigen(const cv::Matx33d& m) {
  Eigen::Matrix3d e;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) e(r, c) = m(r, c);
  return e;
}

struct GroundObservation {
  Eigen::Vector3d X1;   ///< triangulated, camera 1, baselines
  Eigen::Vector3d y1;   ///< K^-1 x1 (z = 1)
  Eigen::Vector3d y2;   ///< K^-1 x2 (z = 1)
  Eigen::Vector3d Ry1;  ///< R y1
};

/// Squared transfer error (px^2) of a ground point through H = R + t m^T (normalised coords),
/// H y1 = R y1 + t (m^T y1); infinite behind camera 2. Zero skew: the pixel error is
/// (fx, fy) times the error in normalised coordinates.
double transferError2(double fx, double fy, const Eigen::Vector3d& t, const Eigen::Vector3d& m,
                      const GroundObservation& o) {
  const Eigen::Vector3d p = o.Ry1 + t * m.dot(o.y1);
  if (!(p.z() > 1e-12)) return std::numeric_limits<double>::infinity();
  const double ex = fx * (p.x() / p.z() - o.y2.x());
  const double ey = fy * (p.y() / p.z() - o.y2.y());
  return ex * ex + ey * ey;
}

struct PlaneFit {
  bool ok = false;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  double distance = 0.0;
  double rel_std = std::numeric_limits<double>::infinity();
  int support = 0;
};

/// Ground plane n^T X1 = d (d > 0) from the ground observations (Ry1 = R y1), see the header.
PlaneFit fitGroundPlane(const std::vector<GroundObservation>& obs, const Eigen::Matrix3d& K,
                        const Eigen::Vector3d& t, double threshold_px, int iterations) {
  PlaneFit fit;
  const int n = static_cast<int>(obs.size());
  if (n < 3) return fit;
  const double thr2 = threshold_px * threshold_px;
  const double fx = K(0, 0);
  const double fy = K(1, 1);

  // RANSAC with MSAC cost over planes through three triangulated points.
  cv::RNG rng(0x5CA1Eu);
  Eigen::Vector3d best_m = Eigen::Vector3d::Zero();
  double best_cost = std::numeric_limits<double>::infinity();
  for (int it = 0; it < iterations; ++it) {
    const int i = rng.uniform(0, n);
    const int j = rng.uniform(0, n);
    const int k = rng.uniform(0, n);
    if (i == j || j == k || i == k) continue;
    const Eigen::Vector3d ab = obs[j].X1 - obs[i].X1;
    const Eigen::Vector3d ac = obs[k].X1 - obs[i].X1;
    Eigen::Vector3d normal = ab.cross(ac);
    const double area = normal.norm();
    if (!(area > 1e-9 * ab.norm() * ac.norm()) || !(area > 0)) continue;
    normal /= area;
    double d = normal.dot(obs[i].X1);
    if (d < 0) {
      normal = -normal;
      d = -d;
    }
    if (!(d > 1e-9)) continue;
    const Eigen::Vector3d m = normal / d;
    // A plane whose partial cost already reaches the best one's cannot win.
    double cost = 0.0;
    for (int q = 0; q < n && cost < best_cost; ++q)
      cost += std::min(transferError2(fx, fy, t, m, obs[q]), thr2);
    if (cost < best_cost) {
      best_cost = cost;
      best_m = m;
    }
  }
  if (!(best_m.norm() > 0)) return fit;

  // Least-squares refinement of m: along the epipolar direction b = y2 x t, each point gives
  // |b|^2 (y1^T m) = -b^T (y2 x R y1), i.e. an inverse depth weighted by its parallax.
  Eigen::Vector3d m = best_m;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  int support = 0;
  for (int round = 0; round < 3; ++round) {
    Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    std::vector<const GroundObservation*> in;
    for (const GroundObservation& o : obs) {
      if (transferError2(fx, fy, t, m, o) > thr2) continue;
      in.push_back(&o);
      const Eigen::Vector3d b = o.y2.cross(t);
      const Eigen::Vector3d a = o.y2.cross(o.Ry1);
      N += b.squaredNorm() * o.y1 * o.y1.transpose();
      rhs -= b.dot(a) * o.y1;
    }
    support = static_cast<int>(in.size());
    if (support < 4) return fit;
    Eigen::FullPivLU<Eigen::Matrix3d> lu(N);
    if (!lu.isInvertible()) return fit;
    m = lu.solve(rhs);
    double ss = 0.0;
    for (const GroundObservation* o : in) {
      const Eigen::Vector3d b = o->y2.cross(t);
      const Eigen::Vector3d a = o->y2.cross(o->Ry1);
      const double bn = b.norm();
      if (bn <= 0) continue;
      const double r = b.dot(a) / bn + bn * o->y1.dot(m);
      ss += r * r;
    }
    cov = (ss / std::max(1, support - 3)) * lu.inverse();
  }
  const double mn = m.norm();
  if (!(mn > 0) || !std::isfinite(mn)) return fit;
  fit.normal = m / mn;
  fit.distance = 1.0 / mn;
  fit.rel_std = std::sqrt(std::max(0.0, fit.normal.dot(cov * fit.normal))) / mn;
  fit.support = support;
  fit.ok = std::isfinite(fit.rel_std);
  return fit;
}

/// Signed Sampson distance (px) of a match under F.
double sampson(const Eigen::Matrix3d& F, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2) {
  const Eigen::Vector3d Fx1 = F * x1;
  const Eigen::Vector3d Ftx2 = F.transpose() * x2;
  const double den =
      std::sqrt(Fx1(0) * Fx1(0) + Fx1(1) * Fx1(1) + Ftx2(0) * Ftx2(0) + Ftx2(1) * Ftx2(1));
  return den > 0 ? x2.dot(Fx1) / den : 0.0;
}

/// Calibrated fundamental matrix K^-T [t]x R K^-1.
Eigen::Matrix3d fundamentalOf(const Eigen::Matrix3d& K_inv, const Eigen::Matrix3d& R,
                              const Eigen::Vector3d& t) {
  return K_inv.transpose() * skew(t) * R * K_inv;
}

/// (R, t) moved by the 5-vector delta: rotation increment (3, left-multiplied) and a step of t
/// on the unit sphere (2, in the tangent plane).
void perturb(const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
             const Eigen::Matrix<double, 5, 1>& d, Eigen::Matrix3d* R_out, Eigen::Vector3d* t_out) {
  const Eigen::Vector3d w = d.head<3>();
  const double angle = w.norm();
  *R_out = angle > 0 ? Eigen::Matrix3d(Eigen::AngleAxisd(angle, w / angle) * R) : R;
  const Eigen::Vector3d helper =
      std::abs(t.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b1 = t.cross(helper).normalized();
  const Eigen::Vector3d b2 = t.cross(b1);
  *t_out = (t + d(3) * b1 + d(4) * b2).normalized();
}

struct Correspondences {
  std::vector<Eigen::Vector3d> x1, x2;  ///< homogeneous pixels
  std::vector<Eigen::Vector3d> y1, y2;  ///< K^-1 x (z = 1)

  void add(const Correspondences& from, size_t i) {
    x1.push_back(from.x1[i]);
    x2.push_back(from.x2[i]);
    y1.push_back(from.y1[i]);
    y2.push_back(from.y2[i]);
  }
  size_t size() const { return x1.size(); }
};

/// Sampson distance r (px) of a match under (R, t) and its gradient over the 5 parameters of
/// perturb(): R <- exp(w) R, t <- t + a b1 + b b2. With z = R y1, s = t x y2, u = t x z = E y1
/// and v = E^T y2 = -R^T s: e = y2^T u = -z^T s, den^2 = (u0/fx)^2 + (u1/fy)^2 + (v0/fx)^2 +
/// (v1/fy)^2 (zero skew) and r = e / den. With alpha = (u0/fx^2, u1/fy^2, 0),
/// p = v0/fx^2 R_0 + v1/fy^2 R_1 (R_k the columns of R) and k = e / den^2, the gradient is
/// G / den with G_w = s x (z - k p) - k ((t.z) alpha - (alpha.z) t) and, over t,
/// z x (y2 - k alpha) + k y2 x p projected on b1 and b2 (only rows 0 and 1 of du and dv enter
/// den, which keeps this to vector products).
double sampsonWithGradient(const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                           const Eigen::Vector3d& b1, const Eigen::Vector3d& b2, double fx,
                           double fy, const Eigen::Vector3d& y1, const Eigen::Vector3d& y2,
                           Eigen::Matrix<double, 5, 1>* J) {
  const Eigen::Vector3d z = R * y1;
  const Eigen::Vector3d s = t.cross(y2);
  const double ifx2 = 1.0 / (fx * fx);
  const double ify2 = 1.0 / (fy * fy);
  const double u0 = t.y() * z.z() - t.z() * z.y();
  const double u1 = t.z() * z.x() - t.x() * z.z();
  const double v0 = -R.col(0).dot(s);
  const double v1 = -R.col(1).dot(s);
  const double den2 = (u0 * u0 + v0 * v0) * ifx2 + (u1 * u1 + v1 * v1) * ify2;
  const double den = std::sqrt(den2);
  if (!(den > 0)) {
    J->setZero();
    return 0.0;
  }
  const double e = -z.dot(s);
  const double k = e / den2;
  const Eigen::Vector3d alpha(u0 * ifx2, u1 * ify2, 0.0);
  const Eigen::Vector3d p = (v0 * ifx2) * R.col(0) + (v1 * ify2) * R.col(1);
  const Eigen::Vector3d G_w = s.cross(z - k * p) - k * (t.dot(z) * alpha - alpha.dot(z) * t);
  const Eigen::Vector3d G_t = z.cross(y2 - k * alpha) + k * y2.cross(p);
  J->head<3>() = G_w / den;
  (*J)(3) = b1.dot(G_t) / den;
  (*J)(4) = b2.dot(G_t) / den;
  return e / den;
}

/// Cauchy cost (scale c) of the Sampson distances (px) of the matches under (R, t), with the
/// Gauss-Newton normal equations A d = -g of its iteratively reweighted least squares.
double linearise(const Correspondences& m, double c, double fx, double fy, const Eigen::Matrix3d& R,
                 const Eigen::Vector3d& t, Eigen::Matrix<double, 5, 5>* A,
                 Eigen::Matrix<double, 5, 1>* g) {
  const Eigen::Vector3d helper =
      std::abs(t.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b1 = t.cross(helper).normalized();
  const Eigen::Vector3d b2 = t.cross(b1);
  A->setZero();
  g->setZero();
  double cost = 0.0;
  for (size_t i = 0; i < m.size(); ++i) {
    Eigen::Matrix<double, 5, 1> J;
    const double r = sampsonWithGradient(R, t, b1, b2, fx, fy, m.y1[i], m.y2[i], &J);
    const double q = (r / c) * (r / c);
    cost += std::log1p(q);
    const double w = 1.0 / (1.0 + q);
    A->selfadjointView<Eigen::Lower>().rankUpdate(J, w);
    *g += w * r * J;
  }
  *A = A->selfadjointView<Eigen::Lower>();
  return cost;
}

/// Iteratively reweighted Gauss-Newton on the Sampson distances (px) of the matches, Cauchy
/// weights of scale c (a few outliers in the set cannot drag the pose), over `dof` parameters:
/// 3 = rotation only (t fixed), 5 = rotation and direction of t. Analytic Jacobian. A step is
/// kept when it lowers the cost (else halved, up to 5 times); the normal equations at the new
/// pose give that cost, so an accepted full step costs one pass over the matches. Stops after a
/// step below kMinStep (rad; the iteration converges linearly, so what is left is of that order,
/// far below the pose's noise).
void refinePose(const Eigen::Matrix3d& K_inv, const Correspondences& m, double c, int dof,
                int max_iterations, Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  constexpr double kMinStep = 1e-6;
  if (static_cast<int>(m.size()) < dof) return;
  const double fx = 1.0 / K_inv(0, 0);
  const double fy = 1.0 / K_inv(1, 1);
  Eigen::Matrix<double, 5, 5> A, An;
  Eigen::Matrix<double, 5, 1> g, gn;
  double cost = linearise(m, c, fx, fy, *R, *t, &A, &g);
  for (int iter = 0; iter < max_iterations; ++iter) {
    Eigen::MatrixXd Ad = A.topLeftCorner(dof, dof);
    Ad.diagonal() *= 1.0 + 1e-9;
    Ad.diagonal().array() += 1e-18;
    Eigen::Matrix<double, 5, 1> step = Eigen::Matrix<double, 5, 1>::Zero();
    step.head(dof) = Ad.ldlt().solve(-g.head(dof));
    if (!step.allFinite()) return;
    bool improved = false;
    for (int halving = 0; halving < 5 && !improved; ++halving, step *= 0.5) {
      Eigen::Matrix3d Rn;
      Eigen::Vector3d tn;
      perturb(*R, *t, step, &Rn, &tn);
      const double cn = linearise(m, c, fx, fy, Rn, tn, &An, &gn);
      if (cn < cost) {
        improved = cost - cn > 1e-12 * (1 + cost) && step.norm() > kMinStep;
        *R = Rn;
        *t = tn;
        cost = cn;
        A = An;
        g = gn;
        if (!improved) return;
      }
    }
    if (!improved) return;
  }
}

/// MSAC cost of a calibrated pose over all matches (Sampson distances truncated at thr).
double msacCost(const Eigen::Matrix3d& K_inv, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                const Correspondences& all, double thr) {
  const Eigen::Matrix3d F = fundamentalOf(K_inv, R, t);
  double cost = 0.0;
  for (size_t i = 0; i < all.size(); ++i) {
    const double r = sampson(F, all.x1[i], all.x2[i]);
    cost += std::min(r * r, thr * thr);
  }
  return cost;
}

Correspondences inliersOf(const Eigen::Matrix3d& K_inv, const Eigen::Matrix3d& R,
                          const Eigen::Vector3d& t, const Correspondences& all, double thr,
                          std::vector<uchar>* mask) {
  const Eigen::Matrix3d F = fundamentalOf(K_inv, R, t);
  Correspondences in;
  mask->assign(all.size(), 0);
  for (size_t i = 0; i < all.size(); ++i) {
    if (std::abs(sampson(F, all.x1[i], all.x2[i])) < thr) {
      (*mask)[i] = 1;
      in.add(all, i);
    }
  }
  return in;
}

/// Calibrated (5-DoF) estimate from the decomposition (R0, t0) of E = K^T F K. With mostly
/// forward motion, a short baseline and a mostly planar scene, a rotation about y and a
/// translation along x explain nearly the same flow (bas-relief ambiguity) and the cost has
/// several minima; the decomposition of the 7-DoF F may sit in the wrong one by tens of degrees
/// of t. So: t0 and kTSearchDirections directions over the half sphere, each with its best
/// rotation (3-DoF LM from R0 on the F-inliers), ranked by the MSAC cost over all matches; the
/// best kTSearchKeep are refined over 5 DoF with inlier re-selection, lowest MSAC cost wins.
/// The sign of t is left to the caller (the Sampson cost does not see it).
void calibratedPose(const Eigen::Matrix3d& K_inv, const Correspondences& all,
                    const Correspondences& f_inliers, double thr,
                    const std::vector<Eigen::Matrix3d>& R_init, const Eigen::Vector3d* t_prior,
                    Eigen::Matrix3d* R, Eigen::Vector3d* t) {
  // With a predicted direction there is no need to search the sphere: t0 and the prediction.
  const int kTSearchDirections = t_prior ? 0 : 160;
  const int kTSearchKeep = t_prior ? 2 : 5;
  constexpr size_t kTSearchPoints = 120;
  constexpr size_t kRefineSubset = 120;
  const Eigen::Vector3d t0 = *t;
  struct Candidate {
    double cost;
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
  };
  // The coarse search fits the rotation on an evenly strided subset of the F-inliers.
  Correspondences subset;
  const size_t stride = std::max<size_t>(1, f_inliers.size() / kTSearchPoints);
  for (size_t i = 0; i < f_inliers.size(); i += stride) subset.add(f_inliers, i);
  std::vector<Candidate> candidates;
  candidates.reserve(R_init.size() * (kTSearchDirections / 2 + 2));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (const Eigen::Matrix3d& R0 : R_init) {
    if (t_prior) {
      Eigen::Vector3d d = t_prior->dot(t0) < 0 ? Eigen::Vector3d(-*t_prior) : *t_prior;
      Eigen::Matrix3d Rk = R0;
      refinePose(K_inv, subset, thr, 3, 4, &Rk, &d);
      candidates.push_back({msacCost(K_inv, Rk, d, all, thr), Rk, d});
    }
    for (int k = -1; k < kTSearchDirections; ++k) {
      Eigen::Vector3d d = t0;
      if (k >= 0) {  // Fibonacci sphere; t and -t are the same epipolar geometry
        const double z = 1.0 - 2.0 * (k + 0.5) / kTSearchDirections;
        const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
        d = Eigen::Vector3d(rho * std::cos(golden * k), rho * std::sin(golden * k), z);
        if (d.dot(t0) < 0) continue;
      }
      Eigen::Matrix3d Rk = R0;
      refinePose(K_inv, subset, thr, 3, 4, &Rk, &d);
      candidates.push_back({msacCost(K_inv, Rk, d, all, thr), Rk, d});
    }
  }
  const size_t keep = std::min<size_t>(kTSearchKeep, candidates.size());
  std::partial_sort(candidates.begin(), candidates.begin() + keep, candidates.end(),
                    [](const Candidate& a, const Candidate& b) { return a.cost < b.cost; });
  // Candidates seeded from different rotations with the same direction (the prediction) mostly
  // end up at the same pose with the same inliers; refining such a duplicate again would give
  // the same result (measured: 1e-11 rad apart after one round), so it is skipped.
  constexpr double kSameAngle = 1e-4;  // rad; the median rotation error is 3e-4
  struct Start {
    std::vector<uchar> mask;
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
  };
  std::vector<Start> starts;
  double best = std::numeric_limits<double>::infinity();
  for (size_t c = 0; c < keep; ++c) {
    Eigen::Matrix3d Rc = candidates[c].R;
    Eigen::Vector3d tc = candidates[c].t;
    std::vector<uchar> mask;
    bool duplicate = false;
    for (int round = 0; round < 3; ++round) {
      const Correspondences in = inliersOf(K_inv, Rc, tc, all, thr, &mask);
      if (round == 0) {
        const auto same = [&](const Start& s) {
          return s.mask == mask && Eigen::AngleAxisd(s.R.transpose() * Rc).angle() < kSameAngle &&
                 std::abs(s.t.dot(tc)) > std::cos(kSameAngle);
        };
        duplicate = std::any_of(starts.begin(), starts.end(), same);
        if (duplicate) break;
        starts.push_back({mask, Rc, tc});
      }
      const Correspondences& fit = in.size() >= 8 ? in : f_inliers;
      // The first rounds only re-select the inliers: an evenly strided subset is enough for
      // them; the last fits all of them.
      if (round < 2 && fit.size() > 2 * kRefineSubset) {
        Correspondences sparse;
        const size_t step = fit.size() / kRefineSubset;
        for (size_t i = 0; i < fit.size(); i += step) sparse.add(fit, i);
        refinePose(K_inv, sparse, thr, 5, 10, &Rc, &tc);
      } else {
        refinePose(K_inv, fit, thr, 5, 30, &Rc, &tc);
      }
    }
    if (duplicate) continue;
    const double cost = msacCost(K_inv, Rc, tc, all, thr);
    if (cost < best && Rc.allFinite() && tc.allFinite()) {
      best = cost;
      *R = Rc;
      *t = tc;
    }
  }
}

/// Number of matches whose two-view depths (least squares of Z2 y2 = Z1 R y1 + t) are positive
/// in both cameras and below max_depth (|t| = 1: in baselines).
int inFront(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, const Correspondences& m,
            double max_depth = std::numeric_limits<double>::infinity()) {
  int count = 0;
  for (size_t i = 0; i < m.size(); ++i) {
    Eigen::Matrix<double, 3, 2> A;
    A.col(0) = R * m.y1[i];
    A.col(1) = -m.y2[i];
    const Eigen::Vector2d z = (A.transpose() * A).ldlt().solve(-A.transpose() * t);
    count += z(0) > 0 && z(1) > 0 && z(0) < max_depth && z(1) < max_depth;
  }
  return count;
}

/// Linear (DLT) triangulation as cv::triangulatePoints computes it: the unit homogeneous X
/// minimising |A X|, A the rows x P^3 - P^1 and y P^3 - P^2 of both views, i.e. the eigenvector
/// of A^T A of the smallest eigenvalue. Found by inverse iteration (OpenCV's 4x4 SVD per point
/// took a fifth of the relative pose's time); by Eigen's SVD when that does not settle (a point
/// so far that two eigenvalues are nearly zero).
Eigen::Vector4d triangulateLinear(const Eigen::Matrix<double, 3, 4>& P1,
                                  const Eigen::Matrix<double, 3, 4>& P2, const cv::Point2f& a,
                                  const cv::Point2f& b) {
  Eigen::Matrix4d A;
  A.row(0) = a.x * P1.row(2) - P1.row(0);
  A.row(1) = a.y * P1.row(2) - P1.row(1);
  A.row(2) = b.x * P2.row(2) - P2.row(0);
  A.row(3) = b.y * P2.row(2) - P2.row(1);
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(A.transpose() * A);
  Eigen::Vector4d x = Eigen::Vector4d::UnitW();
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector4d next = ldlt.solve(x).normalized();
    if (!next.allFinite()) break;
    const bool settled = (next - x).norm() < 1e-12;
    x = next;
    if (settled) return x;
  }
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  return svd.matrixV().col(3);
}

constexpr common::NameTable<RobustEstimator, 3> kRobustEstimatorNames = {{
    {RobustEstimator::kRansac, "ransac"},
    {RobustEstimator::kUsacMagsac, "usac_magsac"},
    {RobustEstimator::kUsacDefault, "usac_default"},
}};

int methodOf(RobustEstimator estimator) {
  switch (estimatorAvailable(estimator)) {
    case RobustEstimator::kRansac:
      return cv::FM_RANSAC;
#if IR_TERRAIN_HAVE_USAC
    case RobustEstimator::kUsacMagsac:
      return cv::USAC_MAGSAC;
    case RobustEstimator::kUsacDefault:
      return cv::USAC_DEFAULT;
#else
    default:
      break;
#endif
  }
  return cv::FM_RANSAC;
}

}  // namespace

RobustEstimator estimatorAvailable(RobustEstimator requested) {
  return common::kHaveUsac ? requested : RobustEstimator::kRansac;
}

const char* toString(RobustEstimator estimator) {
  return common::nameOf(kRobustEstimatorNames, estimator);
}

RobustEstimator robustEstimatorFromString(const std::string& text) {
  if (const auto estimator = common::findNamed(kRobustEstimatorNames, text)) return *estimator;
  common::failParameter("RelativePoseParams.estimator", "\"" + text + "\"",
                        "must be one of " + common::listOfNames(kRobustEstimatorNames, "\"", ", "));
}

void RelativePoseParams::validate() const {
  const char* owner = "RelativePoseParams";
  common::requireParameter(
      std::isfinite(ransac_threshold_px) && ransac_threshold_px > 0 && ransac_threshold_px <= 100,
      owner, "ransac_threshold_px", ransac_threshold_px, "must be in (0, 100]");
  common::requireParameter(std::isfinite(confidence) && confidence > 0 && confidence < 1, owner,
                           "confidence", confidence, "must be in (0, 1)");
  common::requireRange(owner, "max_iterations", max_iterations, 1, 1000000);
  common::requireParameter(min_inliers >= 8, owner, "min_inliers", min_inliers, "must be >= 8");
  common::requireParameter(std::isfinite(min_median_parallax_px) && min_median_parallax_px >= 0,
                           owner, "min_median_parallax_px", min_median_parallax_px,
                           "must be finite and >= 0");
  common::requireParameter(std::isfinite(camera_height_m) && camera_height_m > 0, owner,
                           "camera_height_m", camera_height_m, "must be finite and > 0");
}

RelativePoseEstimator::RelativePoseEstimator(const RelativePoseParams& params) : params_(params) {
  params_.validate();
}

RelativePose RelativePoseEstimator::estimate(const std::vector<cv::Point2f>& pts1,
                                             const std::vector<cv::Point2f>& pts2,
                                             const std::vector<std::uint8_t>& on_ground,
                                             const common::CameraIntrinsics& intrinsics,
                                             const Eigen::Isometry3d* prior) const {
  if (pts1.size() != pts2.size()) {
    throw common::InvalidInput(
        "RelativePoseEstimator: pts1.size() = " + std::to_string(pts1.size()) +
        " differs from pts2.size() = " + std::to_string(pts2.size()));
  }
  if (!on_ground.empty() && on_ground.size() != pts1.size()) {
    throw common::InvalidInput(
        "RelativePoseEstimator: on_ground.size() = " + std::to_string(on_ground.size()) +
        ": must be 0 or pts1.size() = " + std::to_string(pts1.size()));
  }
  for (size_t i = 0; i < pts1.size(); ++i) {
    if (!std::isfinite(pts1[i].x) || !std::isfinite(pts1[i].y) || !std::isfinite(pts2[i].x) ||
        !std::isfinite(pts2[i].y)) {
      throw common::InvalidInput("RelativePoseEstimator: match " + std::to_string(i) +
                                 " has a non-finite coordinate");
    }
  }
  intrinsics.validate();

  RelativePose out;
  const int n = static_cast<int>(pts1.size());
  if (n < std::max(8, params_.min_inliers)) {
    out.failure = "too few matches";
    return out;
  }
  {
    std::vector<double> disp(n);
    for (int i = 0; i < n; ++i) disp[i] = displacement(pts1[i], pts2[i]);
    if (median(disp) < params_.min_median_parallax_px) {
      out.failure = "no motion";
      return out;
    }
  }

  // 1. Fundamental matrix. The USAC and RANSAC samplers may draw from cv::theRNG(): seed it for
  // the call (repeatable results) and hand the caller's generator back untouched.
  cv::Mat mask;
  cv::Mat F;
  {
    const cv::RNG caller_rng = cv::theRNG();
    cv::theRNG() = cv::RNG(20260101u);
    try {
      F = cv::findFundamentalMat(pts1, pts2, methodOf(params_.estimator),
                                 params_.ransac_threshold_px, params_.confidence,
                                 params_.max_iterations, mask);
    } catch (const cv::Exception&) {
      F.release();
    }
    cv::theRNG() = caller_rng;
  }
  if (F.rows != 3 || F.cols != 3 || mask.total() != static_cast<size_t>(n)) {
    out.failure = "degenerate";
    return out;
  }
  F.convertTo(F, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.F(r, c) = F.at<double>(r, c);
  if (!cv::checkRange(F)) {
    out.F = cv::Matx33d::zeros();
    out.failure = "degenerate";
    return out;
  }
  out.inlier_mask.assign(mask.ptr<uchar>(), mask.ptr<uchar>() + n);
  std::vector<int> inlier_index;
  for (int i = 0; i < n; ++i) {
    out.inlier_mask[i] = out.inlier_mask[i] ? 1 : 0;
    if (out.inlier_mask[i]) inlier_index.push_back(i);
  }
  out.inliers = static_cast<int>(inlier_index.size());
  out.f_inliers = out.inliers;
  if (out.inliers < params_.min_inliers) {
    out.failure = "too few inliers";
    return out;
  }
  {
    std::vector<double> disp;
    disp.reserve(out.inliers);
    for (int i : inlier_index) disp.push_back(displacement(pts1[i], pts2[i]));
    if (median(disp) < params_.min_median_parallax_px) {
      out.failure = "no motion";
      return out;
    }
  }

  const cv::Matx33d Kcv = intrinsics.K();
  const Eigen::Matrix3d K = toEigen(Kcv);
  const Eigen::Matrix3d K_inv = K.inverse();
  Correspondences all, f_in;
  for (int i = 0; i < n; ++i) {
    all.x1.emplace_back(pts1[i].x, pts1[i].y, 1.0);
    all.x2.emplace_back(pts2[i].x, pts2[i].y, 1.0);
    all.y1.push_back(K_inv * all.x1.back());
    all.y2.push_back(K_inv * all.x2.back());
  }
  for (int i : inlier_index) f_in.add(all, i);

  // 2. Essential matrix and its decomposition with the cheirality check: of the four (R, +-t),
  // the one with the most F-inliers in front of both cameras and nearer than 50 baselines, as
  // cv::recoverPose counts them (its SVD triangulation of every point under each of the four
  // took a third of the relative pose's time). With a short baseline and a poorly conditioned F
  // none may be in front: then both rotations seed the calibrated search below (which settles
  // t and the cheirality itself).
  const cv::Matx33d E0 = Kcv.t() * out.F * Kcv;
  out.E = E0;
  std::vector<Eigen::Matrix3d> R_init;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  auto toEigenR = [](const cv::Mat& m) {
    cv::Mat d;
    m.convertTo(d, CV_64F);
    Eigen::Matrix3d e;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) e(r, c) = d.at<double>(r, c);
    return e;
  };
  auto toEigenT = [](const cv::Mat& m) {
    cv::Mat d;
    m.convertTo(d, CV_64F);
    return Eigen::Vector3d(d.at<double>(0), d.at<double>(1), d.at<double>(2));
  };
  try {
    cv::Mat R1, R2, tcv;
    cv::decomposeEssentialMat(cv::Mat(E0), R1, R2, tcv);
    if (cv::checkRange(R1) && cv::checkRange(R2) && cv::checkRange(tcv)) {
      const Eigen::Matrix3d Ra = toEigenR(R1), Rb = toEigenR(R2);
      const Eigen::Vector3d ta = toEigenT(tcv);
      constexpr double kRecoverPoseMaxDepth = 50.0;
      int best = 0;
      for (const Eigen::Matrix3d* Rc : {&Ra, &Rb}) {
        for (const Eigen::Vector3d& tc : {ta, Eigen::Vector3d(-ta)}) {
          const int count = inFront(*Rc, tc, f_in, kRecoverPoseMaxDepth);
          if (count > best) {
            best = count;
            R_init = {*Rc};
            t = tc;
          }
        }
      }
      if (best == 0) {
        R_init = {Ra, Rb};
        t = ta;
      }
    }
  } catch (const cv::Exception&) {
    R_init.clear();
  }
  if (R_init.empty() || !(t.norm() > 0) || !t.allFinite()) {
    out.failure = "degenerate";
    return out;
  }
  t.normalize();
  Eigen::Matrix3d R = R_init.front();

  // 3. Calibrated refinement (5 DoF, robust Sampson cost, global search over the direction of t)
  // and the final inlier set under that model.
  const double thr = params_.ransac_threshold_px;
  Eigen::Vector3d t_prior = Eigen::Vector3d::Zero();
  if (prior && prior->translation().norm() > 1e-9 && prior->matrix().allFinite()) {
    t_prior = prior->translation().normalized();
    R_init.push_back(prior->linear());
  }
  const bool use_prior = prior && t_prior.allFinite() && t_prior.norm() > 0.5;
  calibratedPose(K_inv, all, f_in, thr, R_init, use_prior ? &t_prior : nullptr, &R, &t);
  const Correspondences in = inliersOf(K_inv, R, t, all, thr, &out.inlier_mask);
  inlier_index.clear();
  for (int i = 0; i < n; ++i)
    if (out.inlier_mask[i]) inlier_index.push_back(i);
  out.inliers = static_cast<int>(inlier_index.size());
  out.R = R;
  {
    Eigen::Matrix3d F = fundamentalOf(K_inv, R, t);
    F /= F.norm();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out.F(r, c) = F(r, c);
    out.E = Kcv.t() * out.F * Kcv;
  }
  if (out.inliers < params_.min_inliers) {
    out.failure = "too few inliers";
    return out;
  }

  // Cheirality: the Sampson cost sees neither the sign of t nor the twisted pair
  // (R_pi(t) R, same E); keep the one of the four that puts the most inliers in front.
  {
    const Eigen::Matrix3d twist = 2.0 * t * t.transpose() - Eigen::Matrix3d::Identity();
    int best = -1;
    Eigen::Matrix3d R_best = R;
    Eigen::Vector3d t_best = t;
    for (const Eigen::Matrix3d& Rc : {R, Eigen::Matrix3d(twist * R)}) {
      for (const Eigen::Vector3d& tc : {t, Eigen::Vector3d(-t)}) {
        const int count = inFront(Rc, tc, in);
        if (count > best) {
          best = count;
          R_best = Rc;
          t_best = tc;
        }
      }
    }
    R = R_best;
    t = t_best;
    out.R = R;
  }
  {
    // Rotation-only model (Kabsch on the bearings of the inliers) against the epipolar model:
    // under a pure rotation its 2-D transfer error is noise, median 1.177 sigma, while the
    // Sampson distance of the epipolar model is 1-D noise, median 0.674 sigma; translation adds
    // parallax that no rotation can explain.
    // Trimmed: matches far off the current rotation (outliers that happen to lie on their
    // epipolar line) are left out of the next fit.
    std::vector<double> rot_err(out.inliers, 0.0), epi_err(out.inliers);
    Eigen::Matrix3d H_rot = Eigen::Matrix3d::Identity();
    double cutoff = std::numeric_limits<double>::infinity();
    for (int round = 0; round < 3; ++round) {
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      for (int j = 0; j < out.inliers; ++j) {
        if (rot_err[j] > cutoff) continue;
        M += (K_inv * in.x2[j]).normalized() * (K_inv * in.x1[j]).normalized().transpose();
      }
      Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
      H_rot = K * svd.matrixU() * D * svd.matrixV().transpose() * K_inv;
      for (int j = 0; j < out.inliers; ++j) {
        const Eigen::Vector3d p = H_rot * in.x1[j];
        rot_err[j] = p.z() > 0 ? (p.head<2>() / p.z() - in.x2[j].head<2>()).norm() : 1e9;
      }
      cutoff = std::max(5.0 * median(rot_err), 4.0 * thr);
    }
    const Eigen::Matrix3d F = fundamentalOf(K_inv, R, t);
    for (int j = 0; j < out.inliers; ++j) epi_err[j] = std::abs(sampson(F, in.x1[j], in.x2[j]));
    const double noise = median(epi_err) / 0.674;
    const double ratio = median(rot_err) / (1.177 * std::max(noise, 1e-6));
    if (!(ratio >= kMinParallaxToNoise)) {
      out.failure = "degenerate";
      return out;
    }
  }
  std::vector<cv::Point2f> in1, in2;
  for (int i : inlier_index) {
    in1.push_back(pts1[i]);
    in2.push_back(pts2[i]);
  }
  out.t_unit = t;

  // 4. Triangulation of the inliers.
  Eigen::Matrix<double, 3, 4> P1, P2;
  P1 << K, Eigen::Vector3d::Zero();
  P2 << K * R, K * t;
  std::vector<GroundObservation> ground;
  for (int j = 0; j < out.inliers; ++j) {
    const Eigen::Vector4d X = triangulateLinear(P1, P2, in1[j], in2[j]);
    const double w = X(3);
    if (!(std::abs(w) > 1e-15)) continue;
    const Eigen::Vector3d p = X.head<3>() / w;
    if (!p.allFinite() || !(p.z() > 0) || !((R * p + t).z() > 0) || p.norm() > kMaxDepthBaselines)
      continue;
    const int match = inlier_index[j];
    out.points1.push_back(p);
    out.point_match_index.push_back(match);
    if (!on_ground.empty() && on_ground[match]) {
      GroundObservation o;
      o.X1 = p;
      o.y1 = K_inv * Eigen::Vector3d(in1[j].x, in1[j].y, 1.0);
      o.y2 = K_inv * Eigen::Vector3d(in2[j].x, in2[j].y, 1.0);
      o.Ry1 = R * o.y1;
      ground.push_back(o);
    }
  }
  out.valid = true;

  // 5. Scale from the camera height above the ground plane.
  if (static_cast<int>(ground.size()) < kMinScalePoints) return out;
  const PlaneFit plane =
      fitGroundPlane(ground, K, t, 2.0 * params_.ransac_threshold_px, kPlaneRansacIterations);
  if (!plane.ok) return out;
  out.ground_normal = plane.normal;
  out.ground_distance = plane.distance;
  out.scale_points = plane.support;
  const double cos_max = std::cos(kMaxNormalAngleDeg * common::kDeg);
  const bool good =
      plane.support >= kMinScalePoints && 2 * plane.support >= static_cast<int>(ground.size()) &&
      plane.normal.y() >= cos_max && plane.distance > 0 && plane.rel_std <= kMaxScaleRelStd;
  if (!good) return out;
  out.scale = params_.camera_height_m / plane.distance;
  out.t_metric = out.scale * out.t_unit;
  return out;
}

}  // namespace ir_terrain::tracking
