// The pruned k-NN search's kernels for the avx2 level (exact_nearest_neighbors_kernels.h).
#include "../common/simd_mode.h"

#include "exact_nearest_neighbors_kernels.impl.h"
