#pragma once
// HDR3D_CLONES compiles a hot function twice, for AVX2 and for the baseline (SSE2), and the CPU
// picks one at load time (GCC's target_clones, an ELF ifunc). Neither clone enables FMA, so both
// execute the same IEEE operations in the same order and give identical results. A function so
// marked must not throw (with GCC 12 an exception leaving a target_clones function terminated
// the program).
#if defined(__x86_64__) && defined(__ELF__) && defined(__GNUC__) && !defined(HDR3D_NO_CLONES)
#define HDR3D_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define HDR3D_CLONES
#endif
