// Included first by every per-level kernel translation unit: sets up OpenCV's universal
// intrinsics for the instruction set that unit is compiled for, and names the namespace its
// kernel tables go in (IR_TERRAIN_SIMD_NAMESPACE).
//
// The build compiles such a unit twice on x86-64: for the baseline, and with -mavx2 -mfma and
// IR_TERRAIN_SIMD_AVX2 defined. OpenCV derives its SIMD width from its own build's flags, not
// the compiler's, in code outside OpenCV: this header sets the macros an OpenCV dispatch unit
// gets (CV_CPU_DISPATCH_MODE and CV_AVX2 ...), so that v_float32 / vx_load are 256 bits wide and
// the inline intrinsic functions live in cv::hal_AVX2, not cv::hal_baseline. Without that the
// linker could keep the AVX2 copy of an inline function for the baseline unit too, and the
// baseline path would crash on a CPU without AVX2. The kernels themselves have internal linkage;
// only the table in IR_TERRAIN_SIMD_NAMESPACE is visible.
#pragma once

#ifdef IR_TERRAIN_SIMD_AVX2
#if !defined(__AVX2__) || !defined(__FMA__)
#error "IR_TERRAIN_SIMD_AVX2 units must be compiled with -mavx2 -mfma"
#endif
#include <immintrin.h>
#define CV_CPU_DISPATCH_MODE AVX2
#define CV_SSE3 1
#define CV_SSSE3 1
#define CV_SSE4_1 1
#define CV_SSE4_2 1
#define CV_AVX 1
#define CV_AVX2 1
#define CV_FMA3 1
#define IR_TERRAIN_SIMD_NAMESPACE kernels_avx2
#else
#define IR_TERRAIN_SIMD_NAMESPACE kernels_baseline
#endif

#include <opencv2/core/hal/intrin.hpp>

#if !CV_SIMD
#error "OpenCV's universal intrinsics are not available for this target"
#endif
#if defined(IR_TERRAIN_SIMD_AVX2) && !CV_SIMD256
#error "OpenCV's 256-bit intrinsics did not come with CV_AVX2"
#endif
