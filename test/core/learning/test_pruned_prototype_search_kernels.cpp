// The pruned search's kernels at every SIMD level this machine runs, against the plain C++ ones.
// Inputs are small integers, so that every sum is exact whatever the order and fusing of the
// operations: the answers must then be equal. NaN norms stand for padding rows.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../common/simd_levels.h"
#include "core/learning/pruned_prototype_search_kernels.h"

namespace ir_terrain::learning {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

class Integers {
 public:
  explicit Integers(unsigned seed) : rng_(seed) {}
  float operator()(int lo, int hi) {
    return static_cast<float>(std::uniform_int_distribution<int>(lo, hi)(rng_));
  }
  bool chance(double p) { return std::bernoulli_distribution(p)(rng_); }

 private:
  std::mt19937 rng_;
};

// Equal, or both NaN.
void expectSame(const std::vector<float>& expected, const std::vector<float>& actual,
                const char* what) {
  ASSERT_EQ(expected.size(), actual.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    if (std::isnan(expected[i]))
      EXPECT_TRUE(std::isnan(actual[i])) << what << "[" << i << "]";
    else
      EXPECT_EQ(expected[i], actual[i]) << what << "[" << i << "]";
  }
}

TEST(PrunedSearchKernels, BoundGroupsAgreeWithPlain) {
  Integers random(1);
  const PrunedSearchKernels& plain = plainPrunedSearchKernels();
  for (const int groups : {0, 1, 2, 5}) {
    for (const int m : {1, 3, 8, 10, 16}) {
      const int rows = groups * kGroupRows;
      std::vector<float> lanes(static_cast<size_t>(rows) * m), norms(rows), minus_2q(m * kLanes);
      for (auto& v : lanes) v = random(-4, 4);
      for (int r = 0; r < rows; ++r) norms[r] = random.chance(0.15) ? kNaN : random(0, 60);
      if (groups > 1)  // a whole group of padding
        for (int r = kGroupRows; r < 2 * kGroupRows; ++r) norms[r] = kNaN;
      for (int d = 0; d < m; ++d) {
        const float w = 2 * random(-4, 4);
        for (int l = 0; l < kLanes; ++l) minus_2q[d * kLanes + l] = w;
      }
      const float q_norm = random(0, 40);
      for (const bool track_best : {false, true}) {
        std::vector<float> partial(rows), group_min(groups * kLanes);
        std::vector<int> best(kLanes, -2);
        plain.bound_groups(lanes.data(), norms.data(), groups, m, minus_2q.data(), q_norm,
                           partial.data(), group_min.data(), track_best ? best.data() : nullptr);
        for (const common::SimdLevel level : common::supportedSimdLevels()) {
          SCOPED_TRACE(std::string(common::simdLevelName(level)) + " groups " +
                       std::to_string(groups) + " m " + std::to_string(m) + " best " +
                       std::to_string(track_best));
          std::vector<float> p(rows, -1.0f), g(groups * kLanes, -1.0f);
          std::vector<int> b(kLanes, -2);
          prunedSearchKernels(level).bound_groups(lanes.data(), norms.data(), groups, m,
                                                  minus_2q.data(), q_norm, p.data(), g.data(),
                                                  track_best ? b.data() : nullptr);
          expectSame(partial, p, "partial");
          expectSame(group_min, g, "group_min");
          EXPECT_EQ(best, b);
        }
      }
    }
  }
}

TEST(PrunedSearchKernels, ExtendGroupAgreesWithPlain) {
  Integers random(2);
  const PrunedSearchKernels& plain = plainPrunedSearchKernels();
  for (const int stages : {0, 1, 2, 5}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<float> rest(static_cast<size_t>(kGroupBlocks) * stages * kStageDims * kLanes);
      std::vector<float> rest_norms(static_cast<size_t>(kGroupBlocks) * stages * kLanes);
      std::vector<float> start(kGroupRows);
      for (auto& v : rest) v = random(-4, 4);
      for (auto& v : rest_norms) v = random(0, 40);
      for (auto& v : start) v = random.chance(0.1) ? kNaN : random(0, 200);
      StageTerms q{};
      for (int i = 0; i < stages * kStageDims; ++i) q.minus_2q[i] = 2 * random(-4, 4);
      for (int s = 0; s < stages; ++s) q.norm[s] = random(0, 40);
      for (const float limit : {-1.0f, 50.5f, 150.5f, 400.5f, kInf}) {
        const unsigned expected =
            plain.extend_group(rest.data(), rest_norms.data(), stages, q, start.data(), limit);
        for (const common::SimdLevel level : common::supportedSimdLevels()) {
          SCOPED_TRACE(std::string(common::simdLevelName(level)) + " stages " +
                       std::to_string(stages) + " limit " + std::to_string(limit));
          EXPECT_EQ(prunedSearchKernels(level).extend_group(rest.data(), rest_norms.data(), stages,
                                                            q, start.data(), limit),
                    expected);
        }
      }
    }
  }
}

TEST(PrunedSearchKernels, NextGroupAgreesWithPlain) {
  Integers random(3);
  const PrunedSearchKernels& plain = plainPrunedSearchKernels();
  for (const int groups : {0, 1, 2, 7, 20}) {
    std::vector<float> group_min(groups * kLanes);
    for (auto& v : group_min)
      v = random.chance(0.1) ? kNaN : random.chance(0.1) ? kInf : random(0, 100);
    for (int from = 0; from <= groups; ++from) {
      for (const float limit : {-1.0f, 3.5f, 20.5f, 99.5f, kInf}) {
        const int expected = plain.next_group(group_min.data(), from, groups, limit);
        for (const common::SimdLevel level : common::supportedSimdLevels()) {
          SCOPED_TRACE(std::string(common::simdLevelName(level)) + " groups " +
                       std::to_string(groups));
          EXPECT_EQ(prunedSearchKernels(level).next_group(group_min.data(), from, groups, limit),
                    expected);
        }
      }
    }
  }
}

TEST(PrunedSearchKernels, SquaredDistanceAndRotationAgreeWithPlain) {
  Integers random(4);
  const PrunedSearchKernels& plain = plainPrunedSearchKernels();
  for (const int n : {0, 8, 16, 40, 256}) {
    std::vector<float> a(n), b(n);
    for (auto& v : a) v = random(-50, 50);
    for (auto& v : b) v = random(-50, 50);
    for (const common::SimdLevel level : common::supportedSimdLevels()) {
      SCOPED_TRACE(std::string(common::simdLevelName(level)) + " n " + std::to_string(n));
      EXPECT_EQ(prunedSearchKernels(level).squared_distance(a.data(), b.data(), n),
                plain.squared_distance(a.data(), b.data(), n));
    }
  }
  for (const int dims : {1, 2, 3, 8, 9, 36}) {
    std::vector<float> x(dims), axes(dims * dims), mean(dims);
    for (auto& v : x) v = random(-8, 8);
    for (auto& v : axes) v = random(-8, 8);
    for (auto& v : mean) v = random(-8, 8);
    std::vector<float> expected(dims);
    plain.to_axes(x.data(), axes.data(), mean.data(), dims, expected.data());
    for (int r = 0; r < dims; ++r) {
      float sum = -mean[r];
      for (int d = 0; d < dims; ++d) sum += x[d] * axes[d * dims + r];
      EXPECT_EQ(expected[r], sum);
    }
    for (const common::SimdLevel level : common::supportedSimdLevels()) {
      SCOPED_TRACE(std::string(common::simdLevelName(level)) + " dims " + std::to_string(dims));
      std::vector<float> out(dims + 1, -1.0f);
      prunedSearchKernels(level).to_axes(x.data(), axes.data(), mean.data(), dims, out.data());
      EXPECT_EQ(out[dims], -1.0f) << "wrote past the row";
      out.pop_back();
      EXPECT_EQ(out, expected);
    }
  }
}

}  // namespace
}  // namespace ir_terrain::learning
