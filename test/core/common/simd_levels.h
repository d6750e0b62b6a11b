// For tests of the vector kernels: the SIMD levels this build and CPU can run, and a guard that
// makes one the level in use for a scope.
#pragma once

#include <vector>

#include "ir_terrain/common/simd_level.h"

namespace ir_terrain::common {

inline std::vector<SimdLevel> supportedSimdLevels() {
  std::vector<SimdLevel> levels;
  for (const SimdLevel level : {SimdLevel::kBaseline, SimdLevel::kAvx2})
    if (simdLevelSupported(level)) levels.push_back(level);
  return levels;
}

class ScopedSimdLevel {
 public:
  explicit ScopedSimdLevel(SimdLevel level) : previous_(simdLevel()) { setSimdLevel(level); }
  ~ScopedSimdLevel() { setSimdLevel(previous_); }
  ScopedSimdLevel(const ScopedSimdLevel&) = delete;
  ScopedSimdLevel& operator=(const ScopedSimdLevel&) = delete;

 private:
  SimdLevel previous_;
};

}  // namespace ir_terrain::common
