#include "ir_terrain/common/simd_level.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string>

#include <opencv2/core/utility.hpp>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {

namespace {

// -1 until the first use.
std::atomic<int> current_level{-1};

SimdLevel initialLevel() {
  const char* forced = std::getenv("IR_TERRAIN_SIMD");
  if (forced && std::strcmp(forced, "baseline") == 0) return SimdLevel::kBaseline;
  return simdLevelSupported(SimdLevel::kAvx2) ? SimdLevel::kAvx2 : SimdLevel::kBaseline;
}

}  // namespace

const char* simdLevelName(SimdLevel level) {
  return level == SimdLevel::kAvx2 ? "avx2" : "baseline";
}

bool simdLevelSupported(SimdLevel level) {
  if (level == SimdLevel::kBaseline) return true;
#ifdef IR_TERRAIN_AVX2_KERNELS
  static const bool avx2 =
      cv::checkHardwareSupport(CV_CPU_AVX2) && cv::checkHardwareSupport(CV_CPU_FMA3);
  return avx2;
#else
  return false;
#endif
}

SimdLevel simdLevel() {
  int level = current_level.load(std::memory_order_relaxed);
  if (level < 0) {
    int unset = -1;
    current_level.compare_exchange_strong(unset, static_cast<int>(initialLevel()));
    level = current_level.load(std::memory_order_relaxed);
  }
  return static_cast<SimdLevel>(level);
}

void setSimdLevel(SimdLevel level) {
  if (!simdLevelSupported(level))
    throw InvalidParameter(std::string("setSimdLevel(") + simdLevelName(level) +
                           "): not supported by this build or CPU");
  current_level.store(static_cast<int>(level), std::memory_order_relaxed);
}

}  // namespace ir_terrain::common
