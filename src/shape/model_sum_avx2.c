/* XXH3-64 of the model file (model_sum.c) with libxxhash's AVX2 code: the
 * same hash in about half the instructions (1.7 M instead of 3.5 M for the
 * 5 MB model), chosen at run time on x86-64 CPUs with AVX2. The header is
 * compiled for AVX2 in this file only. */
#include <stddef.h>
#include <stdint.h>

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && \
    !defined(FT_NO_SIMD_DISPATCH)
#include <immintrin.h>
#ifdef __clang__
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#else
#pragma GCC push_options
#pragma GCC target("avx2")
#endif
#define XXH_INLINE_ALL
#define XXH_VECTOR XXH_AVX2
#include <xxhash.h>

uint64_t ft__sm_xxh3_avx2(const uint8_t *p, size_t n);

uint64_t ft__sm_xxh3_avx2(const uint8_t *p, size_t n)
{
    return (uint64_t)XXH3_64bits(p, n);
}
#ifdef __clang__
#pragma clang attribute pop
#else
#pragma GCC pop_options
#endif
#else
typedef int ft__sm_no_avx2;
#endif
