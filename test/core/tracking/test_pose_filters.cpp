#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Cholesky>

#include "ir_terrain/common/angles.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/tracking/orientation_filter.h"
#include "ir_terrain/tracking/pose_filter.h"
#include "ir_terrain/tracking/position_filter.h"

namespace ir_terrain::tracking {
namespace {

using common::kDeg;
using common::kPi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d gaussian3(std::mt19937& rng, double sigma) {
  std::normal_distribution<double> n(0.0, sigma);
  return {n(rng), n(rng), n(rng)};
}

template <int N>
void expectSymmetricPositiveDefinite(const Eigen::Matrix<double, N, N>& P) {
  EXPECT_TRUE(P.allFinite());
  EXPECT_EQ((P - P.transpose()).cwiseAbs().maxCoeff(), 0.0);
  using MatrixN = Eigen::Matrix<double, N, N>;
  Eigen::LLT<MatrixN> llt(P);
  ASSERT_EQ(llt.info(), Eigen::Success);
  const MatrixN L = llt.matrixL();
  EXPECT_GT(L.diagonal().minCoeff(), 0.0);
}

template <typename Fn>
void expectInvalidParameter(Fn fn, const std::string& field) {
  try {
    fn();
    ADD_FAILURE() << "no exception for " << field;
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

// Normalised estimation error squared e^T P^-1 e; chi-square with 6 dof for a consistent filter
// (99.9 % quantile 22.46).
double nees(const Eigen::Matrix<double, 6, 1>& e, const Eigen::Matrix<double, 6, 6>& P) {
  return e.dot(P.llt().solve(e));
}
constexpr double kChi2Dof6P999 = 22.46;

// ---------------------------------------------------------------------------------------------
// PositionFilter

TEST(PositionFilter, ConvergesOnConstantVelocityTrack) {
  std::mt19937 rng(7);
  const Eigen::Vector3d v(4.0, 0.5, 0.0), p0(1.0, -2.0, 0.3);
  const double sigma = 0.05, dt = 1.0 / 30.0;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * sigma * sigma;
  // A truly constant velocity: tune for it (the default 2 m/s^2 leaves ~0.5 m/s velocity noise).
  PositionFilterParams params;
  params.accel_noise = 0.02;
  PositionFilter f(params);
  EXPECT_FALSE(f.initialized());
  f.initialize(p0 + gaussian3(rng, sigma), R, 0.0);
  EXPECT_TRUE(f.initialized());
  double pred_se = 0.0, est_se = 0.0, meas_se = 0.0;
  int n = 0;
  for (int k = 1; k <= 300; ++k) {
    const double t = k * dt;
    const Eigen::Vector3d truth = p0 + v * t;
    const Eigen::Vector3d pred = f.predictedPosition(t);
    f.predict(t);
    EXPECT_LT((f.position() - pred).norm(), 1e-12);
    const Eigen::Vector3d z = truth + gaussian3(rng, sigma);
    f.update(z, R);
    expectSymmetricPositiveDefinite<6>(f.covariance());
    if (k > 200) {
      pred_se += (pred - truth).squaredNorm();
      est_se += (f.position() - truth).squaredNorm();
      meas_se += (z - truth).squaredNorm();
      ++n;
    }
  }
  const double pred_rms = std::sqrt(pred_se / n), est_rms = std::sqrt(est_se / n),
               meas_rms = std::sqrt(meas_se / n);
  const double v_err = (f.velocity() - v).norm();
  RecordProperty("velocity_error", std::to_string(v_err));
  std::printf(
      "[ figures  ] position: |v err| = %.4f m/s, est rms = %.4f m, one-step pred rms = "
      "%.4f m, meas rms = %.4f m\n",
      v_err, est_rms, pred_rms, meas_rms);
  EXPECT_LT(v_err, 0.1);
  EXPECT_LT(est_rms, 0.6 * meas_rms);
  EXPECT_LT(pred_rms, meas_rms);
  EXPECT_NEAR(f.time(), 10.0, 1e-9);
}

TEST(PositionFilter, VariableDtAndCovarianceStaysPositiveDefinite) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> skip(1, 5);
  const Eigen::Vector3d v(-1.5, 2.0, 0.2);
  const double sigma = 0.05;
  PositionFilterParams params;
  params.measurement_sigma = sigma;
  params.accel_noise = 0.05;
  PositionFilter f(params);
  f.initialize(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * sigma * sigma, 0.0);
  double t = 0.0;
  for (int k = 0; k < 200; ++k) {
    t += skip(rng) / 30.0;
    f.predict(t);
    expectSymmetricPositiveDefinite<6>(f.covariance());
    f.update(v * t + gaussian3(rng, sigma));  // default measurement sigma
    expectSymmetricPositiveDefinite<6>(f.covariance());
  }
  EXPECT_LT((f.velocity() - v).norm(), 0.1);
  EXPECT_LT((f.position() - v * t).norm(), 0.1);
  Eigen::Matrix<double, 6, 1> e;
  e << f.position() - v * t, f.velocity() - v;
  EXPECT_LT(nees(e, f.covariance()), kChi2Dof6P999);
  // A long gap: the covariance grows but stays SPD, the prediction extrapolates.
  f.predict(t + 3.0);
  expectSymmetricPositiveDefinite<6>(f.covariance());
  EXPECT_LT((f.position() - v * (t + 3.0)).norm(), 3.0 * 0.1 + 0.1);
  EXPECT_GT(f.covariance()(0, 0), 10.0 * sigma * sigma);
}

TEST(PositionFilter, PredictionDoesNotChangeStateAndEarlierTimeThrows) {
  PositionFilter f;
  EXPECT_THROW(f.predict(1.0), common::InvalidInput);
  EXPECT_THROW(f.position(), common::InvalidInput);
  f.initialize(Eigen::Vector3d(1, 2, 3), Eigen::Matrix3d::Identity() * 0.01, 5.0);
  f.predict(5.1);
  f.update(Eigen::Vector3d(1.2, 2, 3));
  const auto P = f.covariance();
  const Eigen::Vector3d p = f.position();
  const Eigen::Matrix3d Pp = f.predictedPositionCovariance(5.5);
  EXPECT_GT(Pp(0, 0), P(0, 0));
  EXPECT_EQ(f.covariance(), P);
  EXPECT_EQ(f.position(), p);
  EXPECT_THROW(f.predict(5.0), common::InvalidInput);
  EXPECT_THROW(f.predictedPosition(5.0), common::InvalidInput);
  EXPECT_THROW(f.predict(kNaN), common::InvalidInput);
  EXPECT_DOUBLE_EQ(f.time(), 5.1);
  f.predict(5.1);  // same time: no-op
  EXPECT_EQ(f.covariance(), P);
}

TEST(PositionFilter, RefusesBadMeasurementsWithoutChangingState) {
  PositionFilter f;
  f.initialize(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 0.01, 0.0);
  f.predict(0.1);
  const auto P = f.covariance();
  const Eigen::Vector3d p = f.position();
  EXPECT_THROW(f.update(Eigen::Vector3d(kNaN, 0, 0)), common::InvalidInput);
  EXPECT_THROW(f.update(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * -1.0),
               common::InvalidInput);
  Eigen::Matrix3d asym = Eigen::Matrix3d::Identity();
  asym(0, 1) = 0.5;
  EXPECT_THROW(f.update(Eigen::Vector3d::Zero(), asym), common::InvalidInput);
  Eigen::Matrix3d inf = Eigen::Matrix3d::Identity();
  inf(2, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(f.update(Eigen::Vector3d::Zero(), inf), common::InvalidInput);
  EXPECT_EQ(f.covariance(), P);
  EXPECT_EQ(f.position(), p);
}

TEST(PositionFilter, MahalanobisGating) {
  PositionFilter f;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 0.05 * 0.05;
  f.initialize(Eigen::Vector3d::Zero(), R, 0.0);
  EXPECT_NEAR(f.mahalanobis2(Eigen::Vector3d::Zero(), R), 0.0, 1e-12);
  // S = 2 R: a 0.05 m offset gives 0.05^2 / (2 * 0.05^2) = 0.5.
  EXPECT_NEAR(f.mahalanobis2(Eigen::Vector3d(0.05, 0, 0), R), 0.5, 1e-9);
  EXPECT_GT(f.mahalanobis2(Eigen::Vector3d(5, 0, 0), R), 1000.0);
}

TEST(PositionFilter, RefusesBadParams) {
  PositionFilterParams p;
  p.accel_noise = -1.0;
  expectInvalidParameter([&] { p.validate(); }, "PositionFilterParams.accel_noise = -1");
  p = PositionFilterParams();
  p.initial_velocity_sigma = 0.0;
  expectInvalidParameter([&] { PositionFilter f(p); },
                         "PositionFilterParams.initial_velocity_sigma");
  p = PositionFilterParams();
  p.measurement_sigma = kNaN;
  expectInvalidParameter([&] { p.validate(); }, "PositionFilterParams.measurement_sigma");
}

// ---------------------------------------------------------------------------------------------
// Quaternion helpers and OrientationFilter

TEST(QuaternionMaps, ExpLogRoundTrip) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    Eigen::Vector3d phi = gaussian3(rng, 1.0);
    if (phi.norm() > 3.0) phi *= 3.0 / phi.norm();
    const Eigen::Quaterniond q = quaternionExp(phi);
    EXPECT_NEAR(q.norm(), 1.0, 1e-15);
    EXPECT_LT((quaternionLog(q) - phi).norm(), 1e-12);
    EXPECT_LT((quaternionLog(Eigen::Quaterniond(-q.coeffs())) - phi).norm(), 1e-12);
    const Eigen::AngleAxisd aa(q);
    EXPECT_NEAR(aa.angle(), phi.norm(), 1e-12);
  }
  const Eigen::Vector3d tiny(1e-9, -2e-9, 3e-10);
  EXPECT_LT((quaternionLog(quaternionExp(tiny)) - tiny).norm(), 1e-20);
  EXPECT_EQ(quaternionLog(Eigen::Quaterniond::Identity()), Eigen::Vector3d::Zero());
}

struct RotationTrack {
  Eigen::Quaterniond q0 =
      Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()));
  Eigen::Vector3d w = Eigen::Vector3d(0.1, -0.2, 0.8);  // camera frame, rad/s
  Eigen::Quaterniond at(double t) const { return (q0 * quaternionExp(w * t)).normalized(); }
};

TEST(OrientationFilter, TracksConstantBodyRate) {
  std::mt19937 rng(5);
  std::bernoulli_distribution flip(0.5);
  const RotationTrack track;
  const double sigma = 0.5 * kDeg, dt = 1.0 / 30.0;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * sigma * sigma;
  OrientationFilterParams params;
  params.angular_accel_noise = 0.02;  // constant rate
  OrientationFilter f(params);
  f.initialize(track.at(0.0) * quaternionExp(gaussian3(rng, sigma)), R, 0.0);
  double pred_se = 0.0, est_se = 0.0, meas_se = 0.0, pred_max = 0.0, norm_dev = 0.0;
  int n = 0;
  for (int k = 1; k <= 300; ++k) {
    const double t = k * dt;
    const Eigen::Quaterniond truth = track.at(t);
    const Eigen::Quaterniond pred = f.predictedOrientation(t);
    norm_dev = std::max(norm_dev, std::abs(pred.norm() - 1.0));
    f.predict(t);
    norm_dev = std::max(norm_dev, std::abs(f.orientation().norm() - 1.0));
    Eigen::Quaterniond z = truth * quaternionExp(gaussian3(rng, sigma));
    if (flip(rng)) z.coeffs() = -z.coeffs();
    f.update(z, R);
    norm_dev = std::max(norm_dev, std::abs(f.orientation().norm() - 1.0));
    expectSymmetricPositiveDefinite<6>(f.covariance());
    if (k > 150) {
      const double e = rotationAngle(pred, truth);
      pred_se += e * e;
      pred_max = std::max(pred_max, e);
      const double es = rotationAngle(f.orientation(), truth);
      est_se += es * es;
      const double m = rotationAngle(z, truth);
      meas_se += m * m;
      ++n;
    }
  }
  const double w_err = (f.angularVelocity() - track.w).norm();
  const double est_err = std::sqrt(est_se / n);
  std::printf(
      "[ figures  ] orientation: |w err| = %.4f rad/s, est rms = %.3f deg, one-step pred "
      "rms = %.3f deg (max %.3f), meas rms = %.3f deg, max |norm-1| = %.2e\n",
      w_err, est_err / kDeg, std::sqrt(pred_se / n) / kDeg, pred_max / kDeg,
      std::sqrt(meas_se / n) / kDeg, norm_dev);
  EXPECT_LT(norm_dev, 1e-9);
  // Measurement noise is 0.5 deg per axis (0.87 deg rms angle); the one-frame prediction is
  // better than a raw measurement.
  EXPECT_LT(std::sqrt(pred_se / n), 0.5 * kDeg);
  EXPECT_LT(pred_max, 1.0 * kDeg);
  EXPECT_LT(std::sqrt(pred_se / n), std::sqrt(meas_se / n));
  EXPECT_LT(w_err, 0.05);
  EXPECT_LT(est_err, 0.5 * kDeg);
}

TEST(OrientationFilter, SignOfMeasurementDoesNotMatter) {
  std::mt19937 rng(9);
  const RotationTrack track;
  OrientationFilter a, b;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * std::pow(0.5 * kDeg, 2);
  a.initialize(track.at(0.0), R, 0.0);
  b.initialize(Eigen::Quaterniond(-track.at(0.0).coeffs()), R, 0.0);
  for (int k = 1; k <= 60; ++k) {
    const double t = k / 30.0;
    const Eigen::Quaterniond z = track.at(t) * quaternionExp(gaussian3(rng, 0.5 * kDeg));
    a.predict(t);
    b.predict(t);
    EXPECT_NEAR(a.mahalanobis2(z, R), b.mahalanobis2(Eigen::Quaterniond(-z.coeffs()), R), 1e-9);
    a.update(z, R);
    b.update(Eigen::Quaterniond(-z.coeffs()), R);
    EXPECT_LT(rotationAngle(a.orientation(), b.orientation()), 1e-12);
    EXPECT_LT((a.angularVelocity() - b.angularVelocity()).norm(), 1e-12);
    EXPECT_LT((a.covariance() - b.covariance()).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(OrientationFilter, VariableDtLargeRotationsAndGating) {
  std::mt19937 rng(21);
  std::uniform_int_distribution<int> skip(1, 4);
  RotationTrack track;
  track.w = Eigen::Vector3d(0.3, 0.4, -1.0);  // fast yaw with roll/pitch
  const double sigma = 0.5 * kDeg;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * sigma * sigma;
  OrientationFilterParams params;
  params.angular_accel_noise = 0.05;
  OrientationFilter f(params);
  f.initialize(track.at(0.0), R, 0.0);
  double t = 0.0;
  for (int k = 0; k < 300; ++k) {
    t += skip(rng) / 30.0;
    f.predict(t);
    f.update(track.at(t) * quaternionExp(gaussian3(rng, sigma)), R);
    expectSymmetricPositiveDefinite<6>(f.covariance());
    EXPECT_NEAR(f.orientation().norm(), 1.0, 1e-12);
  }
  // Fewer measurements per second than at 30 Hz: looser bounds, plus a consistency check.
  EXPECT_LT((f.angularVelocity() - track.w).norm(), 0.1);
  EXPECT_LT(rotationAngle(f.orientation(), track.at(t)), 1.5 * kDeg);
  Eigen::Matrix<double, 6, 1> e;
  e << quaternionLog(f.orientation().conjugate() * track.at(t)), track.w - f.angularVelocity();
  EXPECT_LT(nees(e, f.covariance()), kChi2Dof6P999);
  // Prediction 0.2 s ahead.
  EXPECT_LT(rotationAngle(f.predictedOrientation(t + 0.2), track.at(t + 0.2)), 2.0 * kDeg);
  const Eigen::Matrix3d Pp = f.predictedOrientationCovariance(t + 0.2);
  const Eigen::Matrix3d Pnow = f.covariance().topLeftCorner<3, 3>();
  EXPECT_GT(Pp.trace(), Pnow.trace());
  // Gating: the true orientation is consistent, a 10 degree error is not.
  EXPECT_LT(f.mahalanobis2(track.at(t), R), 16.0);
  const Eigen::Quaterniond off = track.at(t) * quaternionExp(Eigen::Vector3d(0, 10 * kDeg, 0));
  EXPECT_GT(f.mahalanobis2(off, R), 100.0);
  const Eigen::Vector3d dr = f.innovation(off) - f.innovation(track.at(t));
  EXPECT_LT((dr - Eigen::Vector3d(0, 10 * kDeg, 0)).norm(), 0.3 * kDeg);
}

TEST(OrientationFilter, RefusesBadInputsWithoutChangingState) {
  OrientationFilter f;
  EXPECT_THROW(f.update(Eigen::Quaterniond::Identity()), common::InvalidInput);
  EXPECT_THROW(f.orientation(), common::InvalidInput);
  EXPECT_THROW(f.initialize(Eigen::Quaterniond(0, 0, 0, 0), Eigen::Matrix3d::Identity(), 0.0),
               common::InvalidInput);
  EXPECT_FALSE(f.initialized());
  // A non-unit input quaternion is normalised.
  f.initialize(Eigen::Quaterniond(2, 0, 0, 0), Eigen::Matrix3d::Identity() * 1e-4, 1.0);
  EXPECT_NEAR(f.orientation().norm(), 1.0, 1e-15);
  f.predict(1.1);
  const auto P = f.covariance();
  const Eigen::Quaterniond q = f.orientation();
  EXPECT_THROW(f.update(Eigen::Quaterniond(kNaN, 0, 0, 0)), common::InvalidInput);
  EXPECT_THROW(f.update(Eigen::Quaterniond::Identity(), Eigen::Matrix3d::Zero()),
               common::InvalidInput);
  EXPECT_THROW(f.predict(1.0), common::InvalidInput);
  EXPECT_THROW(f.predictedOrientation(1.0), common::InvalidInput);
  EXPECT_EQ(f.covariance(), P);
  EXPECT_EQ(f.orientation().coeffs(), q.coeffs());
  f.reset();
  EXPECT_FALSE(f.initialized());
}

TEST(OrientationFilter, RefusesBadParams) {
  OrientationFilterParams p;
  p.angular_accel_noise = -3.0;
  expectInvalidParameter([&] { OrientationFilter f(p); },
                         "OrientationFilterParams.angular_accel_noise = -3");
  p = OrientationFilterParams();
  p.initial_rate_sigma = std::numeric_limits<double>::infinity();
  expectInvalidParameter([&] { p.validate(); }, "OrientationFilterParams.initial_rate_sigma");
  p = OrientationFilterParams();
  p.measurement_sigma = 0.0;
  expectInvalidParameter([&] { p.validate(); }, "OrientationFilterParams.measurement_sigma");
}

// ---------------------------------------------------------------------------------------------
// PoseFilter

struct PoseTrack {
  Eigen::Vector3d p0 = Eigen::Vector3d(2.0, -1.0, 0.5);
  Eigen::Vector3d v = Eigen::Vector3d(1.0, 0.3, 0.05);  // world frame
  RotationTrack rot;
  PoseTrack() { rot.w = Eigen::Vector3d(0.05, -0.1, 0.4); }
  Eigen::Isometry3d at(double t) const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = rot.at(t).toRotationMatrix();
    T.translation() = p0 + v * t;
    return T;
  }
};

Eigen::Matrix<double, 6, 6> poseCov(double sp, double sr) {
  Eigen::Matrix<double, 6, 1> d;
  d << sp * sp, sp * sp, sp * sp, sr * sr, sr * sr, sr * sr;
  return d.asDiagonal();
}

Eigen::Isometry3d noisy(const Eigen::Isometry3d& T, std::mt19937& rng, double sp, double sr) {
  Eigen::Isometry3d N = T;
  N.translation() += gaussian3(rng, sp);
  N.linear() = T.linear() * quaternionExp(gaussian3(rng, sr)).toRotationMatrix();
  return N;
}

double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return rotationAngle(Eigen::Quaterniond(a.linear()), Eigen::Quaterniond(b.linear()));
}

// Runs `steps` frames of the track at 30 Hz from t0; the first frame must give `first`, the
// others kAccepted or (the chi-square tail: 16 on 6 dof rejects ~1.4 % of consistent
// measurements) kRejectedOutlier. Returns the last time.
double runTrack(PoseFilter& f, const PoseTrack& track, std::mt19937& rng, int steps, double sp,
                double sr, double t0 = 0.0,
                PoseFilter::Update first = PoseFilter::Update::kInitialized) {
  const auto cov = poseCov(sp, sr);
  double t = t0;
  for (int k = 0; k < steps; ++k) {
    t = t0 + k / 30.0;
    const auto r = f.update(t, noisy(track.at(t), rng, sp, sr), cov);
    if (k == 0) {
      EXPECT_EQ(r, first);
    } else {
      EXPECT_TRUE(r == PoseFilter::Update::kAccepted || r == PoseFilter::Update::kRejectedOutlier)
          << "frame " << k;
    }
  }
  return t;
}

// Tuned for the smooth constant-twist test track.
PoseFilterParams smoothParams() {
  PoseFilterParams p;
  p.position.accel_noise = 0.05;
  p.orientation.angular_accel_noise = 0.05;
  return p;
}

TEST(PoseFilter, PredictsConstantTwistMotion) {
  std::mt19937 rng(13);
  const PoseTrack track;
  PoseFilter f(smoothParams());
  EXPECT_FALSE(f.initialized());
  const double sp = 0.02, sr = 0.3 * kDeg;
  double t = runTrack(f, track, rng, 120, sp, sr);
  EXPECT_TRUE(f.initialized());
  // 120 more frames: before each, record the one-frame and 0.2 s predictions.
  const auto cov = poseCov(sp, sr);
  double next_p = 0, next_r = 0, ahead_p = 0, ahead_r = 0, meas_p = 0, meas_r = 0;
  const int n = 120;
  for (int k = 1; k <= n; ++k) {
    const double t1 = t + 1.0 / 30.0, t2 = t + 0.2;
    const Eigen::Isometry3d next = f.predict(t1), ahead = f.predict(t2);
    next_p += (next.translation() - track.at(t1).translation()).squaredNorm();
    next_r += std::pow(rotationError(next, track.at(t1)), 2);
    ahead_p += (ahead.translation() - track.at(t2).translation()).squaredNorm();
    ahead_r += std::pow(rotationError(ahead, track.at(t2)), 2);
    const Eigen::Isometry3d m = noisy(track.at(t1), rng, sp, sr);
    meas_p += (m.translation() - track.at(t1).translation()).squaredNorm();
    meas_r += std::pow(rotationError(m, track.at(t1)), 2);
    f.update(t1, m, cov);
    t = t1;
  }
  for (double* v : {&next_p, &next_r, &ahead_p, &ahead_r, &meas_p, &meas_r}) *v = std::sqrt(*v / n);
  EXPECT_LE(f.rejectedCount(), 240 * 4 / 100);  // chi-square tail only
  const auto tw = f.twist();
  const double v_err = (tw.head<3>() - track.v).norm(), w_err = (tw.tail<3>() - track.rot.w).norm();
  std::printf(
      "[ figures  ] pose: |v err| = %.4f m/s, |w err| = %.4f rad/s; rms one-frame pred %.4f m / "
      "%.3f deg, 0.2 s pred %.4f m / %.3f deg, meas %.4f m / %.3f deg; rejected %d of 240\n",
      v_err, w_err, next_p, next_r / kDeg, ahead_p, ahead_r / kDeg, meas_p, meas_r / kDeg,
      f.rejectedCount());
  EXPECT_LT(v_err, 0.08);
  EXPECT_LT(w_err, 0.05);
  EXPECT_LT(next_p, 0.5 * meas_p);
  EXPECT_LT(next_r, 0.75 * meas_r);
  EXPECT_LT(ahead_p, 0.03);
  EXPECT_LT(ahead_r, 0.75 * kDeg);
  expectSymmetricPositiveDefinite<6>(f.covariance());
  const auto Cp = f.predictedCovariance(t + 0.2);
  EXPECT_GT(Cp(0, 0), f.covariance()(0, 0));
  EXPECT_GT(Cp(5, 5), f.covariance()(5, 5));
  EXPECT_THROW(f.predict(t - 0.1), common::InvalidInput);
  // The estimate is a proper rigid transform.
  const Eigen::Matrix3d Rm = f.estimate().linear();
  EXPECT_LT((Rm.transpose() * Rm - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(PoseFilter, RejectsAndCountsOutliers) {
  std::mt19937 rng(17);
  const PoseTrack track;
  PoseFilter f;
  const double sp = 0.02, sr = 0.3 * kDeg;
  const auto cov = poseCov(sp, sr);
  double t = runTrack(f, track, rng, 90, sp, sr);
  const int base = f.rejectedCount();

  t += 1.0 / 30.0;
  Eigen::Isometry3d jump = track.at(t);
  jump.translation() += Eigen::Vector3d(5.0, 0.0, 0.0);
  const Eigen::Isometry3d predicted = f.predict(t);
  EXPECT_EQ(f.update(t, jump, cov), PoseFilter::Update::kRejectedOutlier);
  EXPECT_EQ(f.rejectedCount(), base + 1);
  EXPECT_DOUBLE_EQ(f.time(), t);  // predicted to the frame time
  EXPECT_LT((f.estimate().translation() - predicted.translation()).norm(), 1e-12);
  EXPECT_LT((f.estimate().translation() - track.at(t).translation()).norm(), 0.1);

  t += 1.0 / 30.0;
  Eigen::Isometry3d twisted = track.at(t);
  twisted.linear() =
      twisted.linear() * quaternionExp(Eigen::Vector3d(0, 0, 20 * kDeg)).toRotationMatrix();
  EXPECT_EQ(f.update(t, twisted, cov), PoseFilter::Update::kRejectedOutlier);
  EXPECT_EQ(f.rejectedCount(), base + 2);

  t += 1.0 / 30.0;
  EXPECT_EQ(f.update(t, noisy(track.at(t), rng, sp, sr), cov), PoseFilter::Update::kAccepted);
  EXPECT_EQ(f.rejectedCount(), base + 2);
  f.reset();
  EXPECT_EQ(f.rejectedCount(), 0);
  EXPECT_FALSE(f.initialized());
}

TEST(PoseFilter, NoGatingDuringWarmup) {
  const PoseTrack track;
  const auto cov = poseCov(0.02, 0.3 * kDeg);
  for (int warmup : {0, 3}) {
    PoseFilterParams params;
    params.warmup_updates = warmup;
    PoseFilter f(params);
    EXPECT_EQ(f.update(0.0, track.at(0.0), cov), PoseFilter::Update::kInitialized);
    for (int k = 1; k <= 3; ++k) {
      Eigen::Isometry3d m = track.at(k / 30.0);
      if (k == 3) m.translation().x() += 5.0;
      const auto r = f.update(k / 30.0, m, cov);
      if (k < 3 || warmup == 0) {
        EXPECT_EQ(r, k < 3 ? PoseFilter::Update::kAccepted : PoseFilter::Update::kRejectedOutlier);
      } else {
        EXPECT_EQ(r, PoseFilter::Update::kAccepted);  // third update: still in the warm-up
      }
    }
  }
}

TEST(PoseFilter, TimeJumpsResetAndReinitialise) {
  std::mt19937 rng(19);
  const PoseTrack track;
  PoseFilter f;
  const double sp = 0.02, sr = 0.3 * kDeg;
  const auto cov = poseCov(sp, sr);
  double t = runTrack(f, track, rng, 60, sp, sr);

  // Backwards (bag replay restarted).
  const Eigen::Isometry3d m = noisy(track.at(0.5), rng, sp, sr);
  EXPECT_EQ(f.update(t - 1.5, m, cov), PoseFilter::Update::kResetTimeJump);
  EXPECT_DOUBLE_EQ(f.time(), t - 1.5);
  EXPECT_LT((f.estimate().translation() - m.translation()).norm(), 1e-12);
  EXPECT_LT(rotationError(f.estimate(), m), 1e-9);
  EXPECT_EQ(f.twist(), PoseFilter::Vector6d::Zero());
  EXPECT_LT((f.covariance() - cov).cwiseAbs().maxCoeff(), 1e-15);

  // Forward gap longer than max_dt.
  runTrack(f, track, rng, 30, sp, sr, 10.0, PoseFilter::Update::kResetTimeJump);
  const double t_gap = 10.0 + 29.0 / 30.0 + 1.5;
  const Eigen::Isometry3d m2 = noisy(track.at(t_gap), rng, sp, sr);
  EXPECT_EQ(f.update(t_gap, m2, cov), PoseFilter::Update::kResetTimeJump);
  EXPECT_LT((f.estimate().translation() - m2.translation()).norm(), 1e-12);
}

TEST(PoseFilter, PredictToBridgesShortLossesAndResetsOnLongOnes) {
  std::mt19937 rng(23);
  const PoseTrack track;
  PoseFilter f(smoothParams());
  f.predictTo(0.0);  // uninitialised: no-op
  EXPECT_FALSE(f.initialized());
  const double sp = 0.02, sr = 0.3 * kDeg;
  const auto cov = poseCov(sp, sr);
  double t = runTrack(f, track, rng, 90, sp, sr);
  // 15 frames without measurement (0.5 s < max_dt): predicted, then accepted again.
  for (int k = 1; k <= 15; ++k) f.predictTo(t + k / 30.0);
  t += 15.0 / 30.0;
  EXPECT_DOUBLE_EQ(f.time(), t);
  EXPECT_LT((f.estimate().translation() - track.at(t).translation()).norm(), 0.1);
  EXPECT_LT(rotationError(f.estimate(), track.at(t)), 2.0 * kDeg);
  t += 1.0 / 30.0;
  EXPECT_EQ(f.update(t, noisy(track.at(t), rng, sp, sr), cov), PoseFilter::Update::kAccepted);
  // Time going backwards in predictTo resets.
  f.predictTo(t - 0.1);
  EXPECT_FALSE(f.initialized());
  EXPECT_THROW(f.estimate(), common::InvalidInput);
  EXPECT_EQ(f.update(t, noisy(track.at(t), rng, sp, sr), cov), PoseFilter::Update::kInitialized);
  // predictTo beyond max_dt since the last measurement resets too.
  f.predictTo(t + 0.5);
  EXPECT_TRUE(f.initialized());
  f.predictTo(t + 1.2);
  EXPECT_FALSE(f.initialized());
}

TEST(PoseFilter, PersistentJumpEndsInReinitialisation) {
  std::mt19937 rng(29);
  const PoseTrack track;
  // Low process noise: the gate stays narrow over 1 s (with the defaults the predicted covariance
  // grows enough in ~1 s that a 5 m jump may pass the gate; it then ends in a reset later).
  PoseFilter f(smoothParams());
  const double sp = 0.02, sr = 0.3 * kDeg;
  const auto cov = poseCov(sp, sr);
  const double t0 = runTrack(f, track, rng, 60, sp, sr);
  const int base = f.rejectedCount();
  // The front end re-localises 5 m away: gated out until max_dt has passed, then re-initialised.
  int rejected_before_reset = 0, rejected = 0, resets = 0, reset_frame = -1;
  for (int k = 1; k <= 40; ++k) {
    const double t = t0 + k / 30.0;
    Eigen::Isometry3d m = noisy(track.at(t), rng, sp, sr);
    m.translation() += Eigen::Vector3d(0, 5, 0);
    const auto r = f.update(t, m, cov);
    if (r == PoseFilter::Update::kRejectedOutlier) {
      ++rejected;
      if (resets == 0) ++rejected_before_reset;
    }
    if (r == PoseFilter::Update::kResetTimeJump) {
      ++resets;
      reset_frame = k;
    }
  }
  EXPECT_EQ(resets, 1);
  // The reset comes at the first frame more than max_dt = 1 s after the last accepted one (frame
  // 30 or 31 here, depending on rounding of t and on whether frame 0 was accepted).
  EXPECT_GE(reset_frame, 30);
  EXPECT_LE(reset_frame, 31);
  EXPECT_EQ(rejected_before_reset, reset_frame - 1);
  EXPECT_EQ(f.rejectedCount(), base + rejected);
  // Now tracking the new location.
  const double t_end = t0 + 40.0 / 30.0;
  const Eigen::Vector3d moved = track.at(t_end).translation() + Eigen::Vector3d(0, 5, 0);
  EXPECT_LT((f.estimate().translation() - moved).norm(), 0.2);
}

TEST(PoseFilter, NonFiniteMeasurementRefusedWithoutChangingState) {
  std::mt19937 rng(31);
  const PoseTrack track;
  PoseFilter f;
  const double sp = 0.02, sr = 0.3 * kDeg;
  const auto cov = poseCov(sp, sr);
  // Uninitialised: refused, still uninitialised.
  Eigen::Isometry3d bad = track.at(0.0);
  bad.translation().x() = kNaN;
  EXPECT_THROW(f.update(0.0, bad, cov), common::InvalidInput);
  EXPECT_FALSE(f.initialized());

  const double t = runTrack(f, track, rng, 30, sp, sr);
  const Eigen::Isometry3d est = f.estimate();
  const auto C = f.covariance();
  const auto tw = f.twist();
  const double time = f.time();
  const int rejected = f.rejectedCount();
  const double t1 = t + 1.0 / 30.0;
  EXPECT_THROW(f.update(t1, bad, cov), common::InvalidInput);
  Eigen::Isometry3d bad_rot = track.at(t1);
  bad_rot.linear()(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(f.update(t1, bad_rot, cov), common::InvalidInput);
  Eigen::Isometry3d not_rot = track.at(t1);
  not_rot.linear() *= 2.0;
  EXPECT_THROW(f.update(t1, not_rot, cov), common::InvalidInput);
  auto bad_cov = cov;
  bad_cov(3, 3) = kNaN;
  EXPECT_THROW(f.update(t1, track.at(t1), bad_cov), common::InvalidInput);
  bad_cov = cov;
  bad_cov(4, 4) = -1.0;
  EXPECT_THROW(f.update(t1, track.at(t1), bad_cov), common::InvalidInput);
  EXPECT_THROW(f.update(kNaN, track.at(t1), cov), common::InvalidInput);
  EXPECT_THROW(f.predictTo(kNaN), common::InvalidInput);
  EXPECT_TRUE(f.estimate().isApprox(est, 0.0));
  EXPECT_EQ(f.covariance(), C);
  EXPECT_EQ(f.twist(), tw);
  EXPECT_EQ(f.time(), time);
  EXPECT_EQ(f.rejectedCount(), rejected);
  EXPECT_TRUE(f.estimate().matrix().allFinite());
  EXPECT_EQ(f.update(t1, noisy(track.at(t1), rng, sp, sr), cov), PoseFilter::Update::kAccepted);
}

TEST(PoseFilter, RefusesBadParams) {
  PoseFilterParams p;
  p.gate_chi2 = 0.0;
  expectInvalidParameter([&] { p.validate(); }, "PoseFilterParams.gate_chi2 = 0");
  p = PoseFilterParams();
  p.max_dt = kNaN;
  expectInvalidParameter([&] { PoseFilter f(p); }, "PoseFilterParams.max_dt");
  p = PoseFilterParams();
  p.position.accel_noise = -1.0;
  expectInvalidParameter([&] { PoseFilter f(p); }, "PositionFilterParams.accel_noise = -1");
  p = PoseFilterParams();
  p.orientation.initial_rate_sigma = -2.0;
  expectInvalidParameter(
      [&] { p.validate(); },
      "PoseFilterParams.orientation: OrientationFilterParams.initial_rate_sigma");
  p = PoseFilterParams();
  p.warmup_updates = -1;
  expectInvalidParameter([&] { p.validate(); }, "PoseFilterParams.warmup_updates = -1");
  p = PoseFilterParams();
  p.gate_chi2 = std::numeric_limits<double>::infinity();  // gating disabled
  EXPECT_NO_THROW(PoseFilter f(p));
  // And the filter made with it gates nothing: the 5 m jump that RejectsAndCountsOutliers sees
  // rejected is fused.
  PoseFilter ungated(p);
  EXPECT_EQ(ungated.params().gate_chi2, std::numeric_limits<double>::infinity());
  std::mt19937 rng(17);
  const PoseTrack track;
  const double sp = 0.02, sr = 0.3 * kDeg;
  double t = runTrack(ungated, track, rng, 90, sp, sr);
  EXPECT_EQ(ungated.rejectedCount(), 0) << "consistent measurements rejected without a gate";
  t += 1.0 / 30.0;
  Eigen::Isometry3d jump = track.at(t);
  jump.translation() += Eigen::Vector3d(5.0, 0.0, 0.0);
  EXPECT_EQ(ungated.update(t, jump, poseCov(sp, sr)), PoseFilter::Update::kAccepted);
  EXPECT_EQ(ungated.rejectedCount(), 0);
  EXPECT_GT((ungated.estimate().translation() - track.at(t).translation()).norm(), 1.0)
      << "the jump was not fused";
}

}  // namespace
}  // namespace ir_terrain::tracking
