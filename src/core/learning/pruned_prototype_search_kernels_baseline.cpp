// The pruned k-NN search's kernels for the baseline level (pruned_prototype_search_kernels.h).
#include "../common/simd_mode.h"

#include "pruned_prototype_search_kernels.impl.h"
