// The detector's kernels for the avx2 level (fast_hessian_kernels.h).
#include "../common/simd_mode.h"

#include "fast_hessian_kernels.impl.h"
