#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#include <opencv2/core/utility.hpp>

#include "ir_terrain/common/errors.h"
#include "simd_levels.h"

namespace ir_terrain::common {
namespace {

TEST(SimdLevel, BaselineAlwaysSupportedAndSettable) {
  EXPECT_TRUE(simdLevelSupported(SimdLevel::kBaseline));
  EXPECT_STREQ(simdLevelName(SimdLevel::kBaseline), "baseline");
  EXPECT_STREQ(simdLevelName(SimdLevel::kAvx2), "avx2");
  ScopedSimdLevel baseline(SimdLevel::kBaseline);
  EXPECT_EQ(simdLevel(), SimdLevel::kBaseline);
}

// AVX2 exactly where the build has its kernels and the CPU can run them; never elsewhere.
TEST(SimdLevel, Avx2WhereTheCpuHasIt) {
#if defined(__x86_64__)
  const bool cpu = cv::checkHardwareSupport(CV_CPU_AVX2) && cv::checkHardwareSupport(CV_CPU_FMA3);
  EXPECT_EQ(simdLevelSupported(SimdLevel::kAvx2), cpu);
#else
  EXPECT_FALSE(simdLevelSupported(SimdLevel::kAvx2));
#endif
  if (simdLevelSupported(SimdLevel::kAvx2)) {
    ScopedSimdLevel avx2(SimdLevel::kAvx2);
    EXPECT_EQ(simdLevel(), SimdLevel::kAvx2);
  } else {
    EXPECT_THROW(setSimdLevel(SimdLevel::kAvx2), InvalidParameter);
  }
}

// The default is the best level, unless IR_TERRAIN_SIMD=baseline (ctest runs this test once
// more with it set: SimdLevel.EnvironmentForcesBaseline).
TEST(SimdLevel, DefaultIsBestUnlessForced) {
  const char* forced = std::getenv("IR_TERRAIN_SIMD");
  if (forced && std::strcmp(forced, "baseline") == 0) {
    EXPECT_EQ(simdLevel(), SimdLevel::kBaseline);
  } else {
    EXPECT_EQ(simdLevel(),
              simdLevelSupported(SimdLevel::kAvx2) ? SimdLevel::kAvx2 : SimdLevel::kBaseline);
  }
}

}  // namespace
}  // namespace ir_terrain::common
