/* The regression-cascade training's hot loop (ert_train.c): the right-side
 * target sums of a node's candidate splits over a block of its samples,
 * candidate by candidate. A candidate's sums are kept in registers while
 * the samples it sends right are added in their order, so every sum
 * receives the same double additions in the same order as one add per
 * sample and candidate in memory: bit for bit the same numbers, with a
 * load and an add per 4 coefficients instead of a load, an add and a
 * store. Portable code here; the AVX2 one, in the kernel table
 * (kernels.h), gives the same bits. */
#include <stdint.h>

#include "kernels.h"

/* the samples j of the block that candidate (u, v, t) sends right, in
 * order; returns their count */
static inline int ft__split_list(const int16_t *vals, const ptrdiff_t *offs, int nb,
                                 int u, int v, int t, int *lst)
{
    const int16_t *bu = vals + u, *bv = vals + v;
    int j, nr = 0;
    for (j = 0; j < nb; j++) {
        lst[nr] = j;
        nr += bu[offs[j]] - bv[offs[j]] > t;
    }
    return nr;
}

void ft__ert_split_add(const int16_t *vals, const ptrdiff_t *offs, const double *tb, int nb,
                       int P, const uint16_t *cu, const uint16_t *cv, const int *ct,
                       int nc, double *acc, int *cnt)
{
    int lst[FT__ERT_SPLIT_BLOCK];
    int k, r, p, p0, i;
    for (k = 0; k < nc; k++) {
        double *a = acc + (size_t)k * P;
        int nr = ft__split_list(vals, offs, nb, cu[k], cv[k], ct[k], lst);
        cnt[k] += nr;
        /* 8 sums at a time in locals (registers), then the rest */
        for (p0 = 0; p0 + 8 <= P; p0 += 8) {
            double s[8];
            for (i = 0; i < 8; i++)
                s[i] = a[p0 + i];
            for (r = 0; r < nr; r++) {
                const double *x = tb + (size_t)lst[r] * P + p0;
                for (i = 0; i < 8; i++)
                    s[i] += x[i];
            }
            for (i = 0; i < 8; i++)
                a[p0 + i] = s[i];
        }
        for (r = 0; r < nr; r++) {
            const double *x = tb + (size_t)lst[r] * P;
            for (p = p0; p < P; p++)
                a[p] += x[p];
        }
    }
}

#ifdef FT__AVX2
#include <immintrin.h>

/* sums [0, 4 N) of a: the rows j of tb (stride P) whose bit is set in m,
 * in increasing j, in N registers */
__attribute__((target("avx2"), always_inline)) static inline void
ft__split_addN(double *a, const double *tb, uint32_t m, int P, int N)
{
    __m256d s[12];
    int i;
#pragma GCC unroll 12
    for (i = 0; i < 12; i++)
        if (i < N)
            s[i] = _mm256_loadu_pd(a + 4 * i);
    while (m) {
        const double *x = tb + (size_t)__builtin_ctz(m) * P;
        m &= m - 1;
#pragma GCC unroll 12
        for (i = 0; i < 12; i++)
            if (i < N)
                s[i] = _mm256_add_pd(s[i], _mm256_loadu_pd(x + 4 * i));
    }
#pragma GCC unroll 12
    for (i = 0; i < 12; i++)
        if (i < N)
            _mm256_storeu_pd(a + 4 * i, s[i]);
}

/* the candidates a block's gathered values are kept for at a time */
#define FT__SPLIT_KC 64

/* The block's values of each candidate's two features copied to rows of
 * 32 int32 lanes (a block's samples), compared as in the portable code
 * (int arithmetic), 32 samples to a bit mask (AVX2 gathers were slower
 * here than the scalar copies). */
__attribute__((target("avx2"))) void
ft__ert_split_add_avx2(const int16_t *vals, const ptrdiff_t *offs, const double *tb, int nb,
                       int P, const uint16_t *cu, const uint16_t *cv, const int *ct,
                       int nc, double *acc, int *cnt)
{
    int32_t M[2 * FT__SPLIT_KC][32] __attribute__((aligned(32)));
    int32_t o32[32] __attribute__((aligned(32)));
    uint32_t full;
    int k0, k, j, g, p, p0;
    if (nb <= 0)
        return;
    for (j = 0; j < 32; j++) {
        ptrdiff_t o = offs[j < nb ? j : 0];
        if (o < 0 || o > INT32_MAX) {
            ft__ert_split_add(vals, offs, tb, nb, P, cu, cv, ct, nc, acc, cnt);
            return;
        }
        o32[j] = (int32_t)o;
    }
    full = nb >= 32 ? 0xffffffffu : (1u << nb) - 1;
    for (k0 = 0; k0 < nc; k0 += FT__SPLIT_KC) {
        int k1 = k0 + FT__SPLIT_KC < nc ? k0 + FT__SPLIT_KC : nc;
        for (k = k0; k < k1; k++) {
            const int16_t *bu = vals + cu[k], *bv = vals + cv[k];
            int32_t *ru = M[2 * (k - k0)], *rv = M[2 * (k - k0) + 1];
            for (j = 0; j < 32; j++) {
                ru[j] = bu[o32[j]];
                rv[j] = bv[o32[j]];
            }
        }
        for (k = k0; k < k1; k++) {
            const int32_t *mu = M[2 * (k - k0)], *mv = M[2 * (k - k0) + 1];
            __m256i t = _mm256_set1_epi32(ct[k]);
            uint32_t m = 0, mm;
            double *a = acc + (size_t)k * P;
            for (g = 0; g < 4; g++) {
                __m256i d = _mm256_sub_epi32(
                    _mm256_load_si256((const __m256i *)(const void *)(mu + 8 * g)),
                    _mm256_load_si256((const __m256i *)(const void *)(mv + 8 * g)));
                m |= (uint32_t)_mm256_movemask_ps(
                         _mm256_castsi256_ps(_mm256_cmpgt_epi32(d, t)))
                     << (8 * g);
            }
            m &= full;
            if (!m)
                continue;
            for (mm = m; mm; mm &= mm - 1)
                cnt[k]++;
            /* 48 sums at a time, then 4 N, then one by one */
            for (p0 = 0; p0 + 48 <= P; p0 += 48)
                ft__split_addN(a + p0, tb + p0, m, P, 12);
            switch ((P - p0) / 4) {
            case 11: ft__split_addN(a + p0, tb + p0, m, P, 11); break;
            case 10: ft__split_addN(a + p0, tb + p0, m, P, 10); break;
            case 9: ft__split_addN(a + p0, tb + p0, m, P, 9); break;
            case 8: ft__split_addN(a + p0, tb + p0, m, P, 8); break;
            case 7: ft__split_addN(a + p0, tb + p0, m, P, 7); break;
            case 6: ft__split_addN(a + p0, tb + p0, m, P, 6); break;
            case 5: ft__split_addN(a + p0, tb + p0, m, P, 5); break;
            case 4: ft__split_addN(a + p0, tb + p0, m, P, 4); break;
            case 3: ft__split_addN(a + p0, tb + p0, m, P, 3); break;
            case 2: ft__split_addN(a + p0, tb + p0, m, P, 2); break;
            case 1: ft__split_addN(a + p0, tb + p0, m, P, 1); break;
            default: break;
            }
            p0 += (P - p0) / 4 * 4;
            if (p0 < P)
                for (mm = m; mm; mm &= mm - 1) {
                    const double *x = tb + (size_t)__builtin_ctz(mm) * P;
                    for (p = p0; p < P; p++)
                        a[p] += x[p];
                }
        }
    }
}
#endif
