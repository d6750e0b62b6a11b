// IR_TERRAIN_CPU_CLONES: put before a function whose loops are written for the auto-vectoriser.
// The project is built without -march flags (SSE2 only on x86-64); on x86-64 GCC then compiles
// the function twice, for x86-64-v3 (AVX2, FMA) and for the baseline, and picks the version
// when the library is loaded (ifunc). Inline callees are compiled into each version. Elsewhere
// the macro is empty. Float results of the versions may differ in the last bits (FMA
// contraction).
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define IR_TERRAIN_CPU_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define IR_TERRAIN_CPU_CLONES
#endif
