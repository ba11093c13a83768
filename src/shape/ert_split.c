/* The regression-cascade training's hot loop (ert_train.c): the right-side
 * target sums of a node's candidate splits over a block of its samples,
 * candidate by candidate. A candidate's sums are kept in registers while
 * the samples it sends right are added in their order, so every sum
 * receives the same double additions in the same order as one add per
 * sample and candidate in memory: bit for bit the same numbers, with a
 * load and an add per 4 coefficients instead of a load, an add and a
 * store. Portable code here; the AVX2 one, in the kernel table
 * (kernels.h), gives the same bits. */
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

/* sums [p0, p0 + 4 N) of the listed rows, in N registers */
__attribute__((target("avx2"), always_inline)) static inline void
ft__split_addN(double *a, const double *tb, const int *lst, int nr, int P, int N)
{
    __m256d s[12];
    int i, r;
#pragma GCC unroll 12
    for (i = 0; i < 12; i++)
        if (i < N)
            s[i] = _mm256_loadu_pd(a + 4 * i);
    for (r = 0; r < nr; r++) {
        const double *x = tb + (size_t)lst[r] * P;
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

__attribute__((target("avx2"))) void
ft__ert_split_add_avx2(const int16_t *vals, const ptrdiff_t *offs, const double *tb, int nb,
                       int P, const uint16_t *cu, const uint16_t *cv, const int *ct,
                       int nc, double *acc, int *cnt)
{
    int lst[FT__ERT_SPLIT_BLOCK];
    int k, r, p, p0;
    for (k = 0; k < nc; k++) {
        double *a = acc + (size_t)k * P;
        int nr = ft__split_list(vals, offs, nb, cu[k], cv[k], ct[k], lst);
        cnt[k] += nr;
        if (nr == 0)
            continue;
        /* 48 sums at a time, then 4 N, then one by one */
        for (p0 = 0; p0 + 48 <= P; p0 += 48)
            ft__split_addN(a + p0, tb + p0, lst, nr, P, 12);
        switch ((P - p0) / 4) {
        case 11: ft__split_addN(a + p0, tb + p0, lst, nr, P, 11); break;
        case 10: ft__split_addN(a + p0, tb + p0, lst, nr, P, 10); break;
        case 9: ft__split_addN(a + p0, tb + p0, lst, nr, P, 9); break;
        case 8: ft__split_addN(a + p0, tb + p0, lst, nr, P, 8); break;
        case 7: ft__split_addN(a + p0, tb + p0, lst, nr, P, 7); break;
        case 6: ft__split_addN(a + p0, tb + p0, lst, nr, P, 6); break;
        case 5: ft__split_addN(a + p0, tb + p0, lst, nr, P, 5); break;
        case 4: ft__split_addN(a + p0, tb + p0, lst, nr, P, 4); break;
        case 3: ft__split_addN(a + p0, tb + p0, lst, nr, P, 3); break;
        case 2: ft__split_addN(a + p0, tb + p0, lst, nr, P, 2); break;
        case 1: ft__split_addN(a + p0, tb + p0, lst, nr, P, 1); break;
        default: break;
        }
        p0 += (P - p0) / 4 * 4;
        for (r = 0; r < nr; r++) {
            const double *x = tb + (size_t)lst[r] * P;
            for (p = p0; p < P; p++)
                a[p] += x[p];
        }
    }
}
#endif
