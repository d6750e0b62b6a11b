// The descriptor's kernel for the avx2 level (usurf_descriptor_kernels.h).
#include "../common/simd_mode.h"

#include "usurf_descriptor_kernels.impl.h"
