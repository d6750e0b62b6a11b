// The detector's kernels for the baseline level (fast_hessian_kernels.h).
#include "../common/simd_mode.h"

#include "fast_hessian_kernels.impl.h"
