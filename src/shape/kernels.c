/* The shape module's kernel table (kernels.h), libwebp dsp/ style: the
 * CPU is asked once (AVX2 + FMA), on first use, and the table is filled
 * with the SIMD kernels it runs; callers go through the table and run
 * their portable code where an entry is NULL. The AVX2 kernels live here:
 * luma rows, crop sampling, a level's gradient histograms, the 2D
 * descriptor and its Mahalanobis distance (pyramid.c, descriptor.c), and
 * the fit's Gram matrix, axpy and dot product (fit.c). They differ from
 * the portable code only in float rounding (tests/test_shape_kernels.c),
 * except the regression cascade's tree sums, basis projection and grey
 * samples (ert_fit.c), which give the portable code's numbers bit for
 * bit. */
#include <math.h>
#include <pthread.h>
#include <string.h>

#include "kernels.h"

#ifdef FT__AVX2
#include <immintrin.h>

__attribute__((target("avx2,fma"))) static inline float ft__hsum8(__m256 v)
{
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
    return _mm_cvtss_f32(s);
}

/* 8 pixels at a time: one 32-bit gather per pixel (its R, G, B and the next
 * byte, which the block's last pixel takes from the following pixel: the
 * loop stops a pixel early), the same float operations as the scalar code.
 * Returns how many pixels were done. */
__attribute__((target("avx2,fma"))) static int
ft__grey_row_avx2(const uint8_t *p, int c, int n, float *out)
{
    const __m256i idx = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                                           _mm256_set1_epi32(c));
    const __m256i m8 = _mm256_set1_epi32(255);
    const __m256 wr = _mm256_set1_ps(0.299f), wg = _mm256_set1_ps(0.587f),
                 wb = _mm256_set1_ps(0.114f);
    int k;
    for (k = 0; k + 8 < n; k += 8) {
        __m256i v = _mm256_i32gather_epi32((const int *)(const void *)(p + (size_t)k * c), idx, 1);
        __m256 r = _mm256_cvtepi32_ps(_mm256_and_si256(v, m8));
        __m256 g = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(v, 8), m8));
        __m256 b = _mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(v, 16), m8));
        _mm256_storeu_ps(out + k, _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(wr, r),
                                                              _mm256_mul_ps(wg, g)),
                                                _mm256_mul_ps(wb, b)));
    }
    return k;
}

/* atan2 of 8 lanes, the same approximation as ft__atan2f */
__attribute__((target("avx2,fma"))) static inline __m256 ft__atan2_8(__m256 y,
                                                                   __m256 x)
{
    const __m256 sign = _mm256_set1_ps(-0.0f), zero = _mm256_setzero_ps();
    __m256 ax = _mm256_andnot_ps(sign, x), ay = _mm256_andnot_ps(sign, y);
    __m256 mn = _mm256_min_ps(ax, ay), mx = _mm256_max_ps(ax, ay);
    __m256 tiny = _mm256_and_ps(_mm256_cmp_ps(ax, _mm256_set1_ps(1e-20f), _CMP_LT_OQ),
                                _mm256_cmp_ps(ay, _mm256_set1_ps(1e-20f), _CMP_LT_OQ));
    __m256 a = _mm256_div_ps(mn, _mm256_blendv_ps(mx, _mm256_set1_ps(1), tiny));
    __m256 q = _mm256_mul_ps(a, a), r;
    r = _mm256_fmadd_ps(_mm256_set1_ps(-0.0464964749f), q, _mm256_set1_ps(0.15931422f));
    r = _mm256_fmsub_ps(r, q, _mm256_set1_ps(0.327622764f));
    r = _mm256_fmadd_ps(_mm256_mul_ps(r, q), a, a);
    r = _mm256_blendv_ps(r, _mm256_sub_ps(_mm256_set1_ps(1.57079637f), r),
                         _mm256_cmp_ps(ay, ax, _CMP_GT_OQ));
    r = _mm256_blendv_ps(r, _mm256_sub_ps(_mm256_set1_ps(3.14159274f), r),
                         _mm256_cmp_ps(x, zero, _CMP_LT_OQ));
    r = _mm256_blendv_ps(r, _mm256_sub_ps(zero, r), _mm256_cmp_ps(y, zero, _CMP_LT_OQ));
    return _mm256_blendv_ps(r, zero, tiny);
}

/* ft__level_derive for 8 orientation bins: one pixel's soft histogram is
 * one 8-lane vector, max(0, 1 - |circular distance to the bin|) times the
 * magnitude, which is the two-bin linear split of the portable code. */
__attribute__((target("avx2,fma"))) static void
ft__level_derive8_avx2(const ft_shape_model *m, ft__level *L, const float *raw,
                       float *hsum)
{
    const int w = L->w, h = L->h, cp = m->patch_cell_px;
    float *rowh = hsum + (size_t)w * h * 8, *acc = rowh + (size_t)w * 8;
    const __m256 iota = _mm256_setr_ps(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256 one = _mm256_set1_ps(1), eight = _mm256_set1_ps(8);
    const __m256 four = _mm256_set1_ps(4), mfour = _mm256_set1_ps(-4);
    const __m256 sign = _mm256_set1_ps(-0.0f);
    const int x0 = L->rx0, x1 = L->rx1, y0 = L->ry0, y1 = L->ry1;
    const int xb = x1 + cp - 1 < w ? x1 + cp - 1 : w - 1;
    const int yb = y1 + cp - 1 < h ? y1 + cp - 1 : h - 1;
    int x, y, k;
    ft__blur121(L, raw);
    for (y = y0; y <= yb; y++) {
        const float *u = L->img + (size_t)(y > 0 ? y - 1 : 0) * w;
        const float *c = L->img + (size_t)y * w;
        const float *d = L->img + (size_t)(y < h - 1 ? y + 1 : h - 1) * w;
        float *mg = L->mag + (size_t)y * w, *ori = L->ori + (size_t)y * w;
        float *out = hsum + (size_t)y * w * 8;
        __m256 run = _mm256_setzero_ps();
        /* magnitude and bin position: 8 pixels at a time inside, with the
         * clamped neighbours at both ends done one by one */
        x = x0;
        while (x <= xb) {
            if (x >= 1 && x + 9 <= w && x + 8 <= xb + 1) {
                __m256 gx = _mm256_mul_ps(_mm256_set1_ps(0.5f),
                                          _mm256_sub_ps(_mm256_loadu_ps(c + x + 1),
                                                        _mm256_loadu_ps(c + x - 1)));
                __m256 gy = _mm256_mul_ps(_mm256_set1_ps(0.5f),
                                          _mm256_sub_ps(_mm256_loadu_ps(d + x),
                                                        _mm256_loadu_ps(u + x)));
                __m256 o = ft__atan2_8(gy, gx), b;
                b = _mm256_mul_ps(_mm256_add_ps(o, _mm256_set1_ps(3.14159265f)),
                                  _mm256_set1_ps(8.0f / 6.2831853f));
                b = _mm256_blendv_ps(b, _mm256_sub_ps(b, eight),
                                     _mm256_cmp_ps(b, eight, _CMP_GE_OQ));
                b = _mm256_max_ps(b, _mm256_setzero_ps());
                _mm256_storeu_ps(ori + x, b);
                _mm256_storeu_ps(mg + x, _mm256_sqrt_ps(_mm256_fmadd_ps(
                                             gx, gx, _mm256_mul_ps(gy, gy))));
                x += 8;
            } else {
                ori[x] = ft__grad_bin(u, c, d, x, w, 8.0f, &mg[x]);
                x++;
            }
        }
        for (x = x0; x <= xb; x++) {
            __m256 dd = _mm256_sub_ps(_mm256_set1_ps(ori[x]), iota), wt;
            dd = _mm256_blendv_ps(dd, _mm256_sub_ps(dd, eight), _mm256_cmp_ps(dd, four, _CMP_GT_OQ));
            dd = _mm256_blendv_ps(dd, _mm256_add_ps(dd, eight), _mm256_cmp_ps(dd, mfour, _CMP_LT_OQ));
            wt = _mm256_max_ps(_mm256_setzero_ps(), _mm256_sub_ps(one, _mm256_andnot_ps(sign, dd)));
            _mm256_storeu_ps(rowh + (size_t)x * 8, _mm256_mul_ps(wt, _mm256_set1_ps(mg[x])));
        }
        /* cells: sums of cp pixels to the right, the last pixel repeated */
        for (k = 0; k < cp; k++)
            run = _mm256_add_ps(run, _mm256_loadu_ps(rowh + (size_t)(x0 + k < xb ? x0 + k : xb) * 8));
        for (x = x0; x <= x1; x++) {
            __m256 add = _mm256_loadu_ps(rowh + (size_t)(x + cp < xb ? x + cp : xb) * 8);
            _mm256_storeu_ps(out + (size_t)x * 8, run);
            run = _mm256_add_ps(run, _mm256_sub_ps(add, _mm256_loadu_ps(rowh + (size_t)x * 8)));
        }
    }
    /* vertical sums over cp rows downwards */
    {
        size_t rw = (size_t)w * 8, i, i0 = (size_t)x0 * 8, i1 = (size_t)(x1 + 1) * 8;
        for (i = i0; i < i1; i += 8)
            _mm256_storeu_ps(acc + i, _mm256_setzero_ps());
        for (k = 0; k < cp; k++) {
            const float *src = hsum + (size_t)(y0 + k < yb ? y0 + k : yb) * rw;
            for (i = i0; i < i1; i += 8)
                _mm256_storeu_ps(acc + i, _mm256_add_ps(_mm256_loadu_ps(acc + i),
                                                        _mm256_loadu_ps(src + i)));
        }
        for (y = y0; y <= y1; y++) {
            const float *add = hsum + (size_t)(y + cp < yb ? y + cp : yb) * rw;
            const float *sub = hsum + (size_t)y * rw;
            float *out = L->cells + (size_t)y * rw;
            for (i = i0; i < i1; i += 8) {
                __m256 a = _mm256_loadu_ps(acc + i);
                _mm256_storeu_ps(out + i, a);
                _mm256_storeu_ps(acc + i, _mm256_add_ps(a, _mm256_sub_ps(_mm256_loadu_ps(add + i),
                                                                         _mm256_loadu_ps(sub + i))));
            }
        }
    }
}

/* 8 inside samples at a time with gathers; returns how many were done
 * (a multiple of 8: it stops at the first block that leaves the inside) */
__attribute__((target("avx2,fma"))) static int
ft__sample_row_avx2(const float *im, int sw, int sh, double x, double y,
                    double dx, double dy, int n, float *out)
{
    const __m256d k4 = _mm256_setr_pd(0, 1, 2, 3);
    const __m256 zero = _mm256_setzero_ps();
    const __m256 xmax = _mm256_set1_ps((float)(sw - 1)), ymax = _mm256_set1_ps((float)(sh - 1));
    const __m256i wv = _mm256_set1_epi32(sw);
    int k;
    for (k = 0; k + 8 <= n; k += 8) {
        /* coordinates in double, as the scalar path, then float */
        __m256d xa = _mm256_fmadd_pd(_mm256_add_pd(k4, _mm256_set1_pd(k)), _mm256_set1_pd(dx), _mm256_set1_pd(x));
        __m256d xb = _mm256_fmadd_pd(_mm256_add_pd(k4, _mm256_set1_pd(k + 4)), _mm256_set1_pd(dx), _mm256_set1_pd(x));
        __m256d ya = _mm256_fmadd_pd(_mm256_add_pd(k4, _mm256_set1_pd(k)), _mm256_set1_pd(dy), _mm256_set1_pd(y));
        __m256d yb = _mm256_fmadd_pd(_mm256_add_pd(k4, _mm256_set1_pd(k + 4)), _mm256_set1_pd(dy), _mm256_set1_pd(y));
        __m256d fxa = _mm256_floor_pd(xa), fxb = _mm256_floor_pd(xb);
        __m256d fya = _mm256_floor_pd(ya), fyb = _mm256_floor_pd(yb);
        __m256 xf = _mm256_set_m128(_mm256_cvtpd_ps(fxb), _mm256_cvtpd_ps(fxa));
        __m256 yf = _mm256_set_m128(_mm256_cvtpd_ps(fyb), _mm256_cvtpd_ps(fya));
        __m256 fx = _mm256_set_m128(_mm256_cvtpd_ps(_mm256_sub_pd(xb, fxb)),
                                    _mm256_cvtpd_ps(_mm256_sub_pd(xa, fxa)));
        __m256 fy = _mm256_set_m128(_mm256_cvtpd_ps(_mm256_sub_pd(yb, fyb)),
                                    _mm256_cvtpd_ps(_mm256_sub_pd(ya, fya)));
        __m256 ok = _mm256_and_ps(_mm256_and_ps(_mm256_cmp_ps(xf, zero, _CMP_GE_OQ),
                                                _mm256_cmp_ps(yf, zero, _CMP_GE_OQ)),
                                  _mm256_and_ps(_mm256_cmp_ps(xf, xmax, _CMP_LT_OQ),
                                                _mm256_cmp_ps(yf, ymax, _CMP_LT_OQ)));
        __m256i idx;
        __m256 p00, p01, p10, p11, top, bot;
        if (_mm256_movemask_ps(ok) != 0xff)
            break;
        idx = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_cvtps_epi32(yf), wv),
                               _mm256_cvtps_epi32(xf));
        p00 = _mm256_i32gather_ps(im, idx, 4);
        p01 = _mm256_i32gather_ps(im + 1, idx, 4);
        p10 = _mm256_i32gather_ps(im + sw, idx, 4);
        p11 = _mm256_i32gather_ps(im + sw + 1, idx, 4);
        top = _mm256_fmadd_ps(_mm256_sub_ps(p01, p00), fx, p00);
        bot = _mm256_fmadd_ps(_mm256_sub_ps(p11, p10), fx, p10);
        _mm256_storeu_ps(out + k, _mm256_fmadd_ps(_mm256_sub_ps(bot, top), fy, top));
    }
    return k;
}

/* 2D profile distance, d = 8 n8 at most FT__SM_MAX_DESC and rank (a
 * multiple of 4) eigenvectors: the projections on the eigenvectors four at
 * a time, reduced together. Inlined with constant n8 and rank: the loops
 * unroll and e stays in registers (2.6x fewer instructions than the
 * loops). */
__attribute__((target("avx2,fma"), always_inline)) static inline float
ft__dist2d_avx2_body(const ft__profile *p, const float *g, int n8, int rank)
{
    __m256 e[FT__SM_MAX_DESC / 8], acc = _mm256_setzero_ps();
    __m128 rr = _mm_setzero_ps(), pp = _mm_setzero_ps();
    int i, j;
    size_t d = (size_t)n8 * 8;
    float r, proj, ee;
#pragma GCC unroll 32
    for (j = 0; j < n8; j++) {
        e[j] = _mm256_sub_ps(_mm256_loadu_ps(g + 8 * j),
                             _mm256_loadu_ps(p->mean + 8 * j));
        acc = _mm256_fmadd_ps(e[j], e[j], acc);
    }
    ee = ft__hsum8(acc);
#pragma GCC unroll 8
    for (i = 0; i + 4 <= rank; i += 4) {
        const float *v = p->evec + (size_t)i * d;
        __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0, s01, s23;
        __m128 c;
#pragma GCC unroll 32
        for (j = 0; j < n8; j++) {
            a0 = _mm256_fmadd_ps(_mm256_loadu_ps(v + 8 * j), e[j], a0);
            a1 = _mm256_fmadd_ps(_mm256_loadu_ps(v + d + 8 * j), e[j], a1);
            a2 = _mm256_fmadd_ps(_mm256_loadu_ps(v + 2 * d + 8 * j), e[j], a2);
            a3 = _mm256_fmadd_ps(_mm256_loadu_ps(v + 3 * d + 8 * j), e[j], a3);
        }
        /* lanes of hadd(hadd(a0, a1), hadd(a2, a3)): each 128-bit half
         * holds partial sums of c0..c3; add the halves */
        s01 = _mm256_hadd_ps(a0, a1);
        s23 = _mm256_hadd_ps(a2, a3);
        s01 = _mm256_hadd_ps(s01, s23);
        c = _mm_add_ps(_mm256_castps256_ps128(s01), _mm256_extractf128_ps(s01, 1));
        c = _mm_mul_ps(c, c);
        pp = _mm_add_ps(pp, c);
        rr = _mm_fmadd_ps(c, _mm_loadu_ps(p->ieval + i), rr);
    }
    rr = _mm_hadd_ps(rr, pp);
    rr = _mm_hadd_ps(rr, rr); /* r, proj */
    r = _mm_cvtss_f32(rr);
    proj = _mm_cvtss_f32(_mm_shuffle_ps(rr, rr, 1));
    ee -= proj;
    if (ee < 0)
        ee = 0;
    return r + ee * p->iresid;
}

/* the shipped model's profiles: 3 x 3 cells of 8 bins, 12 eigenvectors
 * (other geometries run the portable code) */
__attribute__((target("avx2,fma"))) static float
ft__dist2d72r12_avx2(const ft__profile *p, const float *g)
{
    return ft__dist2d_avx2_body(p, g, 9, 12);
}

/* ft__desc2d for 8 bins and nc x nc cells, nc at most 4: the cells'
 * histograms are gathered into registers and normalised there. Inlined
 * with constant nc (below): the loops unroll. */
__attribute__((target("avx2,fma"), always_inline)) static inline void
ft__desc2d8_avx2_body(const ft__level *L, int nc, int cp, int u, int v, float *out)
{
    __m256 c[16], acc = _mm256_setzero_ps(), sv, cv = _mm256_set1_ps(0.2f);
    int half = nc * cp / 2, n = nc * nc, cy, cx, j;
    float s;
#pragma GCC unroll 4
    for (cy = 0; cy < nc; cy++) {
        int y = ft__clampi(v - half + cy * cp, L->ry0, L->ry1);
#pragma GCC unroll 4
        for (cx = 0; cx < nc; cx++) {
            int x = ft__clampi(u - half + cx * cp, L->rx0, L->rx1);
            __m256 h = _mm256_loadu_ps(L->cells + ((size_t)y * L->w + x) * 8);
            c[cy * nc + cx] = h;
            acc = _mm256_fmadd_ps(h, h, acc);
        }
    }
    s = 1.0f / (sqrtf(ft__hsum8(acc)) + 1e-3f * (float)(n * 8));
    sv = _mm256_set1_ps(s);
    acc = _mm256_setzero_ps();
#pragma GCC unroll 16
    for (j = 0; j < n; j++) {
        c[j] = _mm256_min_ps(_mm256_mul_ps(c[j], sv), cv);
        acc = _mm256_fmadd_ps(c[j], c[j], acc);
    }
    sv = _mm256_set1_ps(1.0f / (sqrtf(ft__hsum8(acc)) + 1e-6f));
#pragma GCC unroll 16
    for (j = 0; j < n; j++)
        _mm256_storeu_ps(out + 8 * j, _mm256_mul_ps(c[j], sv));
}

__attribute__((target("avx2,fma"))) static void
ft__desc2d8_avx2(const ft__level *L, int nc, int cp, int u, int v, float *out)
{
    switch (nc) {
    case 1: ft__desc2d8_avx2_body(L, 1, cp, u, v, out); break;
    case 2: ft__desc2d8_avx2_body(L, 2, cp, u, v, out); break;
    case 3: ft__desc2d8_avx2_body(L, 3, cp, u, v, out); break;
    default: ft__desc2d8_avx2_body(L, 4, cp, u, v, out); break;
    }
}

/* fit.c's P^T W P (ft__gram_portable) with AVX2 + FMA for k a multiple
 * of 4 (at most 256): the rows
 * scaled by their weights once (ws, FT__SM_DIM x k scratch), then 4 x 4
 * blocks of the upper triangle held in registers over all the rows */
__attribute__((target("avx2,fma"))) static void
ft__gram_avx2(const double *pt, const double *w, int k, double *A, double *ws)
{
    int r, i, j;
    for (r = 0; r < FT__SM_DIM; r++) {
        __m256d wr = _mm256_set1_pd(w[r / 2]);
        for (j = 0; j < k; j += 4)
            _mm256_storeu_pd(ws + (size_t)r * k + j,
                             _mm256_mul_pd(wr, _mm256_loadu_pd(pt + (size_t)r * k + j)));
    }
    for (i = 0; i < k; i += 4)
        for (j = i; j < k; j += 4) {
            __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0;
            for (r = 0; r < FT__SM_DIM; r++) {
                const double *row = pt + (size_t)r * k;
                __m256d vj = _mm256_loadu_pd(ws + (size_t)r * k + j);
                a0 = _mm256_fmadd_pd(_mm256_broadcast_sd(row + i), vj, a0);
                a1 = _mm256_fmadd_pd(_mm256_broadcast_sd(row + i + 1), vj, a1);
                a2 = _mm256_fmadd_pd(_mm256_broadcast_sd(row + i + 2), vj, a2);
                a3 = _mm256_fmadd_pd(_mm256_broadcast_sd(row + i + 3), vj, a3);
            }
            _mm256_storeu_pd(A + (size_t)i * k + j, a0);
            _mm256_storeu_pd(A + (size_t)(i + 1) * k + j, a1);
            _mm256_storeu_pd(A + (size_t)(i + 2) * k + j, a2);
            _mm256_storeu_pd(A + (size_t)(i + 3) * k + j, a3);
        }
}

/* fit.c's x += a p and a . b over the FT__SM_DIM shape coordinates with
 * AVX2 + FMA (FT__SM_DIM is a multiple of 4) */
__attribute__((target("avx2,fma"))) static void ft__axpy_dim_avx2(double *x, double a,
                                                                const double *p)
{
    __m256d av = _mm256_set1_pd(a);
    int j;
    for (j = 0; j + 4 <= FT__SM_DIM; j += 4)
        _mm256_storeu_pd(x + j, _mm256_fmadd_pd(av, _mm256_loadu_pd(p + j),
                                                _mm256_loadu_pd(x + j)));
    for (; j < FT__SM_DIM; j++)
        x[j] += a * p[j];
}
__attribute__((target("avx2,fma"))) static double ft__dot_dim_avx2(const double *a,
                                                                 const double *b)
{
    __m256d s0 = _mm256_setzero_pd(), s1 = s0;
    __m128d h;
    double r;
    int j;
    for (j = 0; j + 8 <= FT__SM_DIM; j += 8) {
        s0 = _mm256_fmadd_pd(_mm256_loadu_pd(a + j), _mm256_loadu_pd(b + j), s0);
        s1 = _mm256_fmadd_pd(_mm256_loadu_pd(a + j + 4), _mm256_loadu_pd(b + j + 4), s1);
    }
    s0 = _mm256_add_pd(s0, s1);
    h = _mm_add_pd(_mm256_castpd256_pd128(s0), _mm256_extractf128_pd(s0, 1));
    r = _mm_cvtsd_f64(_mm_add_sd(h, _mm_unpackhi_pd(h, h)));
    for (; j < FT__SM_DIM; j++)
        r += a[j] * b[j];
    return r;
}

/* ---- the regression cascade (ert_fit.c) -------------------------------- */

/* One tree's walk, as the portable code's. */
__attribute__((always_inline)) static inline int
ft__ert_walk(const float *vals, const uint16_t *a, const uint16_t *b,
             const float *t, int depth)
{
    int node = 0, d;
    for (d = 0; d < depth; d++)
        node = 2 * node + 1 + (vals[a[node]] - vals[b[node]] > t[node]);
    return node;
}

/* trees walked (their leaves prefetched) before their sums: 128-1024 the
 * same, 4-5% faster than 64 on the held-out fits, 32 10% slower */
#define FT__ERT_BATCH 256
#define FT__ERT_ACC(j)                                                          \
    if (nb > j)                                                                 \
        A##j = _mm256_add_epi32(A##j, _mm256_cvtepi16_epi32(_mm_loadu_si128(   \
                                          (const __m128i *)(const void *)(lf + 8 * j))))
#define FT__ERT_OUT(j)                                                          \
    if (nb > j)                                                                 \
        _mm256_storeu_si256((__m256i *)(void *)(acc + 8 * j),                   \
                            _mm256_add_epi32(_mm256_loadu_si256(                \
                                                 (const __m256i *)(const void *)(acc + 8 * j)), \
                                             A##j))

/* The walks as the portable code's (depth 4, the shipped cascade's,
 * unrolled), FT__ERT_BATCH at a time with their leaves prefetched; the leaves' first
 * 64 coefficients summed 8 at a time in registers (sign-extended to int32:
 * exact), below 64 the 4 and 2 after the last 8 too, the rest in acc. */
__attribute__((target("avx2,fma"))) static void
ft__ert_leaves_avx2(const float *vals, const uint16_t *fa, const uint16_t *fb,
                    const float *thr, const int16_t *leaf, int n_trees, int depth,
                    int P, int32_t *acc)
{
    const int ns = (1 << depth) - 1, nl = 1 << depth, nr = P / 8 < 8 ? P / 8 : 8;
    const int nb = nr, r4 = nr < 8 && P - 8 * nr >= 4;
    const int r2 = nr < 8 && P - 8 * nr - 4 * r4 >= 2, jr = 8 * nr + 4 * r4 + 2 * r2;
    __m256i A0 = _mm256_setzero_si256(), A1 = A0, A2 = A0, A3 = A0, A4 = A0,
            A5 = A0, A6 = A0, A7 = A0;
    __m128i B4 = _mm_setzero_si128(), B2 = B4;
    const int16_t *lfs[FT__ERT_BATCH];
    int k0, k, j;
    for (k0 = 0; k0 < n_trees; k0 += FT__ERT_BATCH) {
        const int nk = n_trees - k0 < FT__ERT_BATCH ? n_trees - k0 : FT__ERT_BATCH;
        /* the walks of the batch first, their leaves asked of memory (the
         * leaf table is megabytes: mostly not in cache), then the sums */
        for (k = 0; k < nk; k++) {
            const size_t q = (size_t)(k0 + k);
            const uint16_t *a = fa + q * ns, *b = fb + q * ns;
            const float *t = thr + q * ns;
            int node = depth == 4 ? ft__ert_walk(vals, a, b, t, 4)
                                  : ft__ert_walk(vals, a, b, t, depth);
            const int16_t *lf = leaf + (q * nl + (size_t)(node - ns)) * (size_t)P;
            _mm_prefetch((const char *)lf, _MM_HINT_T0);
            _mm_prefetch((const char *)(lf + P) - 1, _MM_HINT_T0);
            lfs[k] = lf;
        }
        for (k = 0; k < nk; k++) {
            const int16_t *lf = lfs[k];
            FT__ERT_ACC(0); FT__ERT_ACC(1); FT__ERT_ACC(2); FT__ERT_ACC(3);
            FT__ERT_ACC(4); FT__ERT_ACC(5); FT__ERT_ACC(6); FT__ERT_ACC(7);
            if (r4)
                B4 = _mm_add_epi32(B4, _mm_cvtepi16_epi32(_mm_loadl_epi64(
                                           (const __m128i *)(const void *)(lf + 8 * nr))));
            if (r2) {
                int32_t two;
                memcpy(&two, lf + 8 * nr + 4 * r4, sizeof two);
                B2 = _mm_add_epi32(B2, _mm_cvtepi16_epi32(_mm_cvtsi32_si128(two)));
            }
            for (j = jr; j < P; j++)
                acc[j] += lf[j];
        }
    }
    FT__ERT_OUT(0); FT__ERT_OUT(1); FT__ERT_OUT(2); FT__ERT_OUT(3);
    FT__ERT_OUT(4); FT__ERT_OUT(5); FT__ERT_OUT(6); FT__ERT_OUT(7);
    if (r4)
        _mm_storeu_si128((__m128i *)(void *)(acc + 8 * nr),
                         _mm_add_epi32(_mm_loadu_si128((const __m128i *)(const void *)(acc + 8 * nr)),
                                       B4));
    if (r2) {
        acc[8 * nr + 4 * r4] += _mm_cvtsi128_si32(B2);
        acc[8 * nr + 4 * r4 + 1] += _mm_extract_epi32(B2, 1);
    }
}
#undef FT__ERT_ACC
#undef FT__ERT_OUT

/* 8 coordinates at a time in two registers over every row: per coordinate
 * the portable code's operations in its order (mul_pd and add_pd, not
 * fused); the blocks of 8 that hold [c0, c1). */
__attribute__((target("avx2,fma"))) static void
ft__ert_project_avx2(const double *c, const int *ks, int nk, const float *basis,
                     double *delta, int c0, int c1)
{
    int i, j;
    for (i = c0 & ~7; i < c1 && i + 8 <= FT__SM_DIM; i += 8) {
        __m256d s0 = _mm256_loadu_pd(delta + i), s1 = _mm256_loadu_pd(delta + i + 4);
        for (j = 0; j < nk; j++) {
            const float *b = basis + (size_t)ks[j] * FT__SM_DIM + i;
            __m256d cj = _mm256_set1_pd(c[j]);
            s0 = _mm256_add_pd(s0, _mm256_mul_pd(cj, _mm256_cvtps_pd(_mm_loadu_ps(b))));
            s1 = _mm256_add_pd(s1, _mm256_mul_pd(cj, _mm256_cvtps_pd(_mm_loadu_ps(b + 4))));
        }
        _mm256_storeu_pd(delta + i, s0);
        _mm256_storeu_pd(delta + i + 4, s1);
    }
    for (; i < c1; i++)
        for (j = 0; j < nk; j++)
            delta[i] += c[j] * basis[(size_t)ks[j] * FT__SM_DIM + i];
}

/* The cascade's grey samples (ert_fit.c: ft__ert_sample_l), 8 at a time:
 * the same double coordinates, clamps and truncations, the luma as the
 * three float products summed red + green first, the bilinear mix and the
 * box filter's taps in the scalar code's order, each a plain multiply or
 * add (no fused multiply-add): bit for bit the scalar values. A sample's
 * two pixels of a row come in one 8-byte gather that stays inside the row
 * (3 channels: from 2 bytes before the first; at the row's ends the 8
 * first or last bytes), so rows of at least 8 bytes. */
__attribute__((target("avx2,fma"), always_inline)) static inline __m256
ft__ert_luma_of(__m256i v)
{
    const __m256i m8 = _mm256_set1_epi32(255);
    __m256 r, g, b;
    r = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(v, m8)), _mm256_set1_ps(0.299f));
    g = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(v, 8), m8)),
                      _mm256_set1_ps(0.587f));
    b = _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32(v, 16), m8)),
                      _mm256_set1_ps(0.114f));
    return _mm256_add_ps(_mm256_add_ps(r, g), b);
}

/* the low 32 bits of u's and v's 64-bit lanes, u's first */
__attribute__((target("avx2,fma"), always_inline)) static inline __m256i
ft__lo32x8(__m256i u, __m256i v)
{
    __m256 t = _mm256_shuffle_ps(_mm256_castsi256_ps(u), _mm256_castsi256_ps(v), 0x88);
    return _mm256_permute4x64_epi64(_mm256_castps_si256(t), 0xd8);
}

/* two neighbouring pixels' lumas of 8 samples: the 8 bytes at data + off
 * shifted right by sh bits (0-63) hold the first pixel, then the second */
__attribute__((target("avx2,fma"), always_inline)) static inline void
ft__ert_pair8(const uint8_t *data, __m256i off, __m256i sh, int ch, __m256 *pa,
              __m256 *pb)
{
    const long long *base = (const long long *)(const void *)data;
    const __m128i nb = _mm_cvtsi32_si128(8 * ch);
    __m256i g0 = _mm256_i32gather_epi64(base, _mm256_castsi256_si128(off), 1);
    __m256i g1 = _mm256_i32gather_epi64(base, _mm256_extracti128_si256(off, 1), 1);
    g0 = _mm256_srlv_epi64(g0, _mm256_cvtepu32_epi64(_mm256_castsi256_si128(sh)));
    g1 = _mm256_srlv_epi64(g1, _mm256_cvtepu32_epi64(_mm256_extracti128_si256(sh, 1)));
    *pa = ft__ert_luma_of(ft__lo32x8(g0, g1));
    *pb = ft__ert_luma_of(ft__lo32x8(_mm256_srl_epi64(g0, nb), _mm256_srl_epi64(g1, nb)));
}

/* one clamped coordinate pair's truncation and fraction, 4 lanes */
__attribute__((target("avx2,fma"), always_inline)) static inline __m256d
ft__ert_clamp4(__m256d v, __m256d mx)
{
    v = _mm256_and_pd(v, _mm256_cmp_pd(v, _mm256_setzero_pd(), _CMP_GT_OQ)); /* NaN too */
    return _mm256_min_pd(v, mx);
}

__attribute__((target("avx2,fma"), always_inline)) static inline __m256
ft__ert_bilinear8(const uint8_t *data, int stride, int ch, int w, int h,
                  __m256d xa, __m256d xb, __m256d ya, __m256d yb)
{
    const __m256d mx = _mm256_set1_pd(w - 1), my = _mm256_set1_pd(h - 1);
    __m128i xia, xib, yia, yib;
    __m256i x0, y0, y1, r0, r1;
    __m256 fx, fy, a, b, c, d;
    xa = ft__ert_clamp4(xa, mx);
    xb = ft__ert_clamp4(xb, mx);
    ya = ft__ert_clamp4(ya, my);
    yb = ft__ert_clamp4(yb, my);
    xia = _mm256_cvttpd_epi32(xa);
    xib = _mm256_cvttpd_epi32(xb);
    yia = _mm256_cvttpd_epi32(ya);
    yib = _mm256_cvttpd_epi32(yb);
    fx = _mm256_set_m128(_mm256_cvtpd_ps(_mm256_sub_pd(xb, _mm256_cvtepi32_pd(xib))),
                         _mm256_cvtpd_ps(_mm256_sub_pd(xa, _mm256_cvtepi32_pd(xia))));
    fy = _mm256_set_m128(_mm256_cvtpd_ps(_mm256_sub_pd(yb, _mm256_cvtepi32_pd(yib))),
                         _mm256_cvtpd_ps(_mm256_sub_pd(ya, _mm256_cvtepi32_pd(yia))));
    x0 = _mm256_set_m128i(xib, xia);
    y0 = _mm256_set_m128i(yib, yia);
    /* y0 + 1 where it is inside, else y0 (compare gives -1) */
    y1 = _mm256_sub_epi32(y0, _mm256_cmpgt_epi32(_mm256_set1_epi32(h - 1), y0));
    r0 = _mm256_mullo_epi32(y0, _mm256_set1_epi32(stride));
    r1 = _mm256_mullo_epi32(y1, _mm256_set1_epi32(stride));
    {
        /* the 8 bytes of the row holding pixels x0 and x0 + 1 (at the
         * right edge x0 and the bytes before it: there fx is 0 and the
         * second pixel's value is not used) */
        __m256i cx = _mm256_mullo_epi32(x0, _mm256_set1_epi32(ch));
        __m256i st = _mm256_min_epi32(
            _mm256_max_epi32(_mm256_sub_epi32(cx, _mm256_set1_epi32(ch == 3 ? 2 : 0)),
                             _mm256_setzero_si256()),
            _mm256_set1_epi32(ch * w - 8));
        __m256i sh = _mm256_slli_epi32(_mm256_sub_epi32(cx, st), 3);
        ft__ert_pair8(data, _mm256_add_epi32(r0, st), sh, ch, &a, &b);
        ft__ert_pair8(data, _mm256_add_epi32(r1, st), sh, ch, &c, &d);
    }
    a = _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), fx));
    c = _mm256_add_ps(c, _mm256_mul_ps(_mm256_sub_ps(d, c), fx));
    return _mm256_add_ps(_mm256_mul_ps(a, _mm256_sub_ps(_mm256_set1_ps(1), fy)),
                         _mm256_mul_ps(c, fy));
}

__attribute__((target("avx2,fma"))) static int
ft__ert_sample_avx2(const ft_image *img, const double *shape, const uint8_t *anchor,
                    const float *off, int n, double ta, double tb, int f, int flip,
                    float *vals)
{
    const int w = img->width, h = img->height, ch = img->channels;
    const __m256i perm = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
    const __m256d vta = _mm256_set1_pd(ta), vtb = _mm256_set1_pd(tb);
    const __m256d wm1 = _mm256_set1_pd(w - 1);
    int i, nt = f <= 1 ? 1 : (f < 4 ? f : 4), ti, tj;
    double step = f <= 1 ? 0 : (double)f / nt, o = -0.5 * (nt - 1) * step;
    /* 3 or 4 channels, rows of 8 bytes at least, every byte offset an
     * int */
    if ((ch != 3 && ch != 4) || w * ch < 8 || h < 1 || img->stride < (ptrdiff_t)w * ch ||
        (double)img->stride * h > 2147483647.0)
        return 0;
    for (i = 0; i + 8 <= n; i += 8) {
        __m256i ai = _mm256_slli_epi32(
            _mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)(anchor + i))), 1);
        __m256 o0 = _mm256_permutevar8x32_ps(_mm256_loadu_ps(off + 2 * i), perm);
        __m256 o1 = _mm256_permutevar8x32_ps(_mm256_loadu_ps(off + 2 * i + 8), perm);
        __m256d oxa = _mm256_cvtps_pd(_mm256_castps256_ps128(o0));
        __m256d oya = _mm256_cvtps_pd(_mm256_extractf128_ps(o0, 1));
        __m256d oxb = _mm256_cvtps_pd(_mm256_castps256_ps128(o1));
        __m256d oyb = _mm256_cvtps_pd(_mm256_extractf128_ps(o1, 1));
        __m128i ia = _mm256_castsi256_si128(ai), ib = _mm256_extracti128_si256(ai, 1);
        __m256d sxa = _mm256_i32gather_pd(shape, ia, 8), sxb = _mm256_i32gather_pd(shape, ib, 8);
        __m256d sya = _mm256_i32gather_pd(shape + 1, ia, 8);
        __m256d syb = _mm256_i32gather_pd(shape + 1, ib, 8);
        /* shape + T.a ox - T.b oy, shape + T.b ox + T.a oy, left to right */
        __m256d xa = _mm256_sub_pd(_mm256_add_pd(sxa, _mm256_mul_pd(vta, oxa)),
                                   _mm256_mul_pd(vtb, oya));
        __m256d xb = _mm256_sub_pd(_mm256_add_pd(sxb, _mm256_mul_pd(vta, oxb)),
                                   _mm256_mul_pd(vtb, oyb));
        __m256d ya = _mm256_add_pd(_mm256_add_pd(sya, _mm256_mul_pd(vtb, oxa)),
                                   _mm256_mul_pd(vta, oya));
        __m256d yb = _mm256_add_pd(_mm256_add_pd(syb, _mm256_mul_pd(vtb, oxb)),
                                   _mm256_mul_pd(vta, oyb));
        __m256 s;
        if (flip) {
            xa = _mm256_sub_pd(wm1, xa);
            xb = _mm256_sub_pd(wm1, xb);
        }
        if (f <= 1) {
            s = ft__ert_bilinear8(img->data, (int)img->stride, ch, w, h, xa, xb, ya, yb);
        } else {
            /* (x + o) + i step, j outer, summed in that order */
            const __m256d vo = _mm256_set1_pd(o);
            xa = _mm256_add_pd(xa, vo);
            xb = _mm256_add_pd(xb, vo);
            ya = _mm256_add_pd(ya, vo);
            yb = _mm256_add_pd(yb, vo);
            s = _mm256_setzero_ps();
            for (tj = 0; tj < nt; tj++) {
                const __m256d dy = _mm256_set1_pd(tj * step);
                for (ti = 0; ti < nt; ti++) {
                    const __m256d dx = _mm256_set1_pd(ti * step);
                    s = _mm256_add_ps(s, ft__ert_bilinear8(img->data, (int)img->stride, ch, w, h,
                                                           _mm256_add_pd(xa, dx),
                                                           _mm256_add_pd(xb, dx),
                                                           _mm256_add_pd(ya, dy),
                                                           _mm256_add_pd(yb, dy)));
                }
            }
            s = _mm256_div_ps(s, _mm256_set1_ps((float)(nt * nt)));
        }
        _mm256_storeu_ps(vals + i, s);
    }
    return i;
}

/* ---- the kernel table --------------------------------------------------- */

static int ft__have_avx2(void)
{
    /* reads a table libgcc fills before main; no state of our own */
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#endif /* FT__AVX2 */

static ft__shape_kernels ft__kern_table;
static pthread_once_t ft__kern_once = PTHREAD_ONCE_INIT;
const ft__shape_kernels *_Atomic ft__kern_ready; /* set once filled */

/* The one place the CPU is asked. */
static void ft__kern_fill(void)
{
    int v;
    memset(&ft__kern_table, 0, sizeof ft__kern_table);
    for (v = 0; v < 256; v++) {
        ft__kern_table.luma3[0][v] = 0.299f * v;
        ft__kern_table.luma3[1][v] = 0.587f * v;
        ft__kern_table.luma3[2][v] = 0.114f * v;
    }
#ifdef FT__AVX2
    if (ft__have_avx2()) {
        ft__kern_table.grey_row = ft__grey_row_avx2;
        ft__kern_table.level_derive8 = ft__level_derive8_avx2;
        ft__kern_table.sample_row = ft__sample_row_avx2;
        ft__kern_table.desc2d8 = ft__desc2d8_avx2;
        ft__kern_table.dist2d72r12 = ft__dist2d72r12_avx2;
        ft__kern_table.gram4 = ft__gram_avx2;
        ft__kern_table.axpy_dim = ft__axpy_dim_avx2;
        ft__kern_table.dot_dim = ft__dot_dim_avx2;
        ft__kern_table.ert_leaves = ft__ert_leaves_avx2;
        ft__kern_table.ert_project = ft__ert_project_avx2;
        ft__kern_table.ert_sample = ft__ert_sample_avx2;
        ft__kern_table.ert_split_add = ft__ert_split_add_avx2;
    }
#endif
}

const ft__shape_kernels *ft__kern_init(void)
{
    pthread_once(&ft__kern_once, ft__kern_fill);
    atomic_store_explicit(&ft__kern_ready, &ft__kern_table, memory_order_release);
    return &ft__kern_table;
}
