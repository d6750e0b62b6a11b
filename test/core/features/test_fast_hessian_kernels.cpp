// The detector's kernels at every SIMD level this machine runs, against plain references: on
// random inputs, row lengths that are not whole vectors, empty and one-sample rows. The levels
// must agree bit for bit (the detector compares responses).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "../common/simd_levels.h"
#include "core/features/fast_hessian_kernels.h"

namespace ir_terrain::features {
namespace {

const int kLengths[] = {0, 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 33, 100};

// det(H) of sample j in double from the kernel's float derivatives; `scale` gets the magnitude
// of its two terms (the float result's rounding is relative to it).
template <typename Sum>
double hessianReference(const std::vector<std::vector<Sum>>& taps, int j, float norm,
                        double& scale) {
  using S = std::make_signed_t<Sum>;
  auto at = [&](int k) { return taps[k][j]; };
  auto box = [&](int k) { return at(k + 3) - at(k + 1) - at(k + 2) + at(k); };
  auto quad = [&](int k) { return at(k + 5) - at(k + 1) - at(k + 4) + at(k); };
  const float dyy = static_cast<float>(static_cast<S>(box(0) - Sum(3) * box(4))) * norm;
  const float dxx = static_cast<float>(static_cast<S>(box(8) - Sum(3) * box(12))) * norm;
  const float dxy =
      static_cast<float>(static_cast<S>(quad(16) + quad(26) - quad(18) - quad(24))) * norm;
  const double product = static_cast<double>(dxx) * dyy, cross = 0.81 * dxy * dxy;
  scale = std::abs(product) + std::abs(cross);
  return product - cross;
}

template <typename Sum>
void checkHessianRows(void (*FastHessianKernels::*row)(const Sum* const*, int, float, float*)) {
  std::mt19937 rng(7);
  // Entries like an integral table's: any 32-bit value (modular arithmetic), moderate 64-bit.
  std::uniform_int_distribution<int64_t> value(
      0, std::is_same_v<Sum, uint32_t> ? 0xffffffffLL : (1LL << 40));
  for (const int n : kLengths) {
    std::vector<std::vector<Sum>> taps(32, std::vector<Sum>(n + 1));
    for (auto& tap : taps)
      for (auto& v : tap) v = static_cast<Sum>(value(rng));
    const Sum* p[32];
    for (int k = 0; k < 32; ++k) p[k] = taps[k].data();
    const float norm = 1.0f / (255.0f * 81.0f);
    std::vector<float> first;
    for (const common::SimdLevel level : common::supportedSimdLevels()) {
      SCOPED_TRACE(std::string(common::simdLevelName(level)) + " n " + std::to_string(n));
      std::vector<float> out(n + 1, -1.0f);
      (fastHessianKernels(level).*row)(p, n, norm, out.data());
      for (int j = 0; j < n; ++j) {
        double scale = 0;
        const double expected = hessianReference(taps, j, norm, scale);
        EXPECT_NEAR(out[j], expected, 1e-6 * scale + 1e-30) << j;
      }
      EXPECT_EQ(out[n], -1.0f) << "wrote past the row";
      if (first.empty()) first = out;
      EXPECT_EQ(std::memcmp(first.data(), out.data(), n * sizeof(float)), 0);
    }
  }
}

TEST(FastHessianKernels, HessianRow32AgreesWithReference) {
  checkHessianRows<uint32_t>(&FastHessianKernels::hessian_row32);
}

TEST(FastHessianKernels, HessianRow64AgreesWithReference) {
  checkHessianRows<int64_t>(&FastHessianKernels::hessian_row64);
}

TEST(FastHessianKernels, MarkCandidatesAgreesWithReference) {
  std::mt19937 rng(8);
  // Few distinct values, so that ties (never a candidate) are common.
  std::uniform_int_distribution<int> level_of(0, 5);
  for (const int n : kLengths) {
    std::vector<float> row(n + 2), up(n), down(n);
    for (auto& v : row) v = 0.25f * level_of(rng);
    for (auto& v : up) v = 0.25f * level_of(rng);
    for (auto& v : down) v = 0.25f * level_of(rng);
    const float threshold = 0.3f;
    for (const common::SimdLevel level : common::supportedSimdLevels()) {
      SCOPED_TRACE(std::string(common::simdLevelName(level)) + " n " + std::to_string(n));
      std::vector<uint8_t> mask(n + 1, 7);
      fastHessianKernels(level).mark_candidates(row.data() + 1, up.data(), down.data(), n,
                                                threshold, mask.data());
      for (int j = 0; j < n; ++j) {
        const float c = row[j + 1];
        const bool expected =
            c > threshold && c > row[j] && c > row[j + 2] && c > up[j] && c > down[j];
        EXPECT_EQ(mask[j], expected ? 1 : 0) << j;
      }
      EXPECT_EQ(mask[n], 7) << "wrote past the row";
    }
  }
}

template <typename Sum>
void checkDeinterleave(void (*FastHessianKernels::*deinterleave)(const Sum*, int, int, int, Sum*,
                                                                 size_t, int)) {
  std::mt19937 rng(9);
  for (const int stride : {1, 2, 3, 5, 8, 9, 16, 17, 33, 67}) {
    for (const int rows : {1, 3}) {
      for (const int step : {2, 3, 4, 8}) {
        std::vector<Sum> table(static_cast<size_t>(stride) * rows);
        for (auto& v : table) v = static_cast<Sum>(rng());
        const int phase_len = (stride + step - 1) / step;
        const size_t row_len = static_cast<size_t>(phase_len) * step;
        for (const common::SimdLevel level : common::supportedSimdLevels()) {
          SCOPED_TRACE(std::string(common::simdLevelName(level)) + " stride " +
                       std::to_string(stride) + " rows " + std::to_string(rows) + " step " +
                       std::to_string(step));
          std::vector<Sum> buffer(row_len * rows + 1, Sum(12345));
          (fastHessianKernels(level).*deinterleave)(table.data(), stride, rows, step, buffer.data(),
                                                    row_len, phase_len);
          for (int r = 0; r < rows; ++r)
            for (int c = 0; c < stride; ++c)
              ASSERT_EQ(buffer[r * row_len + static_cast<size_t>(c % step) * phase_len + c / step],
                        table[static_cast<size_t>(r) * stride + c])
                  << "row " << r << " column " << c;
          EXPECT_EQ(buffer[row_len * rows], Sum(12345)) << "wrote past the buffer";
        }
      }
    }
  }
}

TEST(FastHessianKernels, DeinterleaveGivesPhaseCopies32) {
  checkDeinterleave<uint32_t>(&FastHessianKernels::deinterleave32);
}

TEST(FastHessianKernels, DeinterleaveGivesPhaseCopies64) {
  checkDeinterleave<int64_t>(&FastHessianKernels::deinterleave64);
}

}  // namespace
}  // namespace ir_terrain::features
