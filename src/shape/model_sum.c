/* The model file's checksums (doc/model-format.md): FNV-1a 32 of format
 * versions 2 to 4 (byte-serial: about 6 instructions a byte, 31 M for the
 * shipped 5 MB model) and XXH3-64 of version 5 on (libxxhash's XXH3_64bits,
 * inlined from Debian's libxxhash-dev header: about 0.7 instructions a
 * byte with its SSE2 code, 0.3 with its AVX2 code (model_sum_avx2.c, on
 * CPUs that have it), no library to load). */
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "shape_internal.h"

uint32_t ft__sm_fnv1a(const uint8_t *p, size_t n)
{
    uint32_t h = 2166136261u;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 16777619u;
    }
    return h;
}

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && \
    !defined(FT_NO_SIMD_DISPATCH)
uint64_t ft__sm_xxh3_avx2(const uint8_t *p, size_t n); /* model_sum_avx2.c */
#define FT__SM_XXH3_AVX2 1
#endif

uint64_t ft__sm_xxh3(const uint8_t *p, size_t n)
{
#ifdef FT__SM_XXH3_AVX2
    if (__builtin_cpu_supports("avx2"))
        return ft__sm_xxh3_avx2(p, n);
#endif
    return (uint64_t)XXH3_64bits(p, n);
}
