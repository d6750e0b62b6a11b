// Which instruction set the core's vector kernels run on. Every kernel is written once with
// OpenCV's universal intrinsics (or as plain loops for the auto-vectoriser) and compiled for the
// baseline of the target (SSE2 on x86-64, NEON on arm64) and, on x86-64, once more with AVX2 and
// FMA (256-bit vectors). The level is chosen once, at the first use: AVX2 when the CPU has AVX2
// and FMA, unless the environment variable IR_TERRAIN_SIMD=baseline forces the baseline. Results
// of the levels agree up to float rounding (FMA contraction, reduction order); the detector's
// responses are bit-identical.
#pragma once

namespace ir_terrain::common {

enum class SimdLevel {
  kBaseline,  ///< SSE2 on x86-64, NEON on arm64
  kAvx2,      ///< x86-64 with AVX2 and FMA
};

/// "baseline" or "avx2".
const char* simdLevelName(SimdLevel level);

/// Whether this build has kernels for `level` and the CPU can run them (kBaseline always).
bool simdLevelSupported(SimdLevel level);

/// The level in use.
SimdLevel simdLevel();

/// Makes `level` the one in use (for tests and benchmarks of each path); throws InvalidParameter
/// if it is not supported. Objects that chose their kernels already (PrunedPrototypeSearch at
/// build()) keep them.
void setSimdLevel(SimdLevel level);

}  // namespace ir_terrain::common
