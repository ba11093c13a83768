/* The shape module's kernel table (kernels.c), libwebp dsp/ style: the
 * CPU is asked once, on first use (ft__kern_init), and the table holds the
 * SIMD kernels it runs; NULL entries mean the portable code of the caller
 * (pyramid.c, descriptor.c, fit.c), which every SIMD kernel matches up to
 * float rounding (tests/test_shape_kernels.c). Also the scalar pieces the
 * SIMD and portable pyramid code share. Private to src/shape/. */
#ifndef FT_SHAPE_KERNELS_H
#define FT_SHAPE_KERNELS_H

#include <math.h>
#include <stdatomic.h>

#include "shape_internal.h"

/* x86-64 builds carry AVX2 + FMA versions of the hot kernels, put in the
 * table when the CPU has them; other machines, and builds with
 * FT_NO_SIMD_DISPATCH, have an empty table: the portable code runs. */
#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && \
    !defined(FT_NO_SIMD_DISPATCH)
#define FT__AVX2 1
#endif

typedef struct ft__shape_kernels {
    /* first k of n grey values of a row of 3/4-channel pixels; returns k */
    int (*grey_row)(const uint8_t *p, int c, int n, float *out);
    /* a level's blur, gradients and cell histograms, 8 bins */
    void (*level_derive8)(const ft_shape_model *m, ft__level *L,
                          const float *raw, float *hsum);
    /* first k of n bilinear samples along a line; returns k */
    int (*sample_row)(const float *im, int sw, int sh, double x, double y,
                      double dx, double dy, int n, float *out);
    /* the 2D descriptor, 8 bins, nc x nc cells (nc <= 4) */
    void (*desc2d8)(const ft__level *L, int nc, int cp, int u, int v,
                    float *out);
    /* the Mahalanobis distance of a 72-value, rank-12 2D profile */
    float (*dist2d72r12)(const ft__profile *p, const float *g);
    /* the fit's P^T W P from scratch, k a multiple of 4 (A zeroed, upper
     * triangle; ws: FT__SM_DIM x k scratch) */
    void (*gram4)(const double *pt, const double *w, int k, double *A,
                  double *ws);
    /* x += a p and a . b over the FT__SM_DIM shape coordinates */
    void (*axpy_dim)(double *x, double a, const double *p);
    double (*dot_dim)(const double *a, const double *b);
    /* a cascade stage's trees (ert_fit.c): walk each of n_trees trees of
     * the given depth on vals and add its leaf's P int16 coefficients into
     * acc (P int32, zeroed by the caller). Integer sums: the same result
     * as the portable code, bit for bit. */
    void (*ert_leaves)(const float *vals, const uint16_t *fa, const uint16_t *fb,
                       const float *thr, const int16_t *leaf, int n_trees,
                       int depth, int P, int32_t *acc);
    /* delta (FT__SM_DIM, zeroed by the caller) += c[j] * basis row ks[j]
     * for j = 0 .. nk - 1 in that order, a double multiply then a double
     * add per coordinate (no fused multiply-add): bit for bit the portable
     * code's sums; at least the coordinates [c0, c1) (others may be
     * computed as well) */
    void (*ert_project)(const double *c, const int *ks, int nk,
                        const float *basis, double *delta, int c0, int c1);
    /* a cascade stage's feature samples (ert_fit.c): the first k of n
     * vals[i] = ft__ert_sample(img, x, y, f, flip) at x = shape[2 a] +
     * ta ox - tb oy, y = shape[2 a + 1] + tb ox + ta oy (a = anchor[i],
     * ox, oy = off[2 i], off[2 i + 1]), bit for bit; returns k (a multiple
     * of 8; 0 for an image it does not read: 1 channel, rows under 8
     * bytes) */
    int (*ert_sample)(const ft_image *img, const double *shape,
                      const uint8_t *anchor, const float *off, int n, double ta,
                      double tb, int f, int flip, float *vals);
    /* the cascade training's split sums (ert_split.c): as
     * ft__ert_split_add, bit for bit */
    void (*ert_split_add)(const int16_t *vals, const ptrdiff_t *offs, const double *tb,
                          int nb, int P, const uint16_t *cu, const uint16_t *cv,
                          const int *ct, int nc, double *acc, int *cnt);
    /* every build: the BT.601 luma weights times 0..255, as floats
     * (0.299f * v, 0.587f * v, 0.114f * v at [0][v], [1][v], [2][v]): the
     * sum of three is the float luma 0.299f * r + 0.587f * g + 0.114f * b
     * bit for bit, without the conversions and products (ert_fit.c) */
    float luma3[3][256];
} ft__shape_kernels;

/* The most samples of one block of ft__ert_split_add. */
#define FT__ERT_SPLIT_BLOCK 32

/* The right-side sums of a node's nc candidate splits over a block of nb
 * (<= FT__ERT_SPLIT_BLOCK) of its samples (ert_train.c, ert_split.c):
 * sample j's feature values at vals + offs[j], its P targets at tb + j P.
 * For each candidate k in order, for each sample j in order that it sends
 * right (value cu[k] - value cv[k] > ct[k]): acc[k P + p] += tb[j P + p]
 * (a double add each, in that order) and cnt[k]++. The portable code;
 * ft__kern()->ert_split_add, where set, gives the same bits. */
void ft__ert_split_add(const int16_t *vals, const ptrdiff_t *offs, const double *tb, int nb,
                       int P, const uint16_t *cu, const uint16_t *cv, const int *ct,
                       int nc, double *acc, int *cnt);
#ifdef FT__AVX2
void ft__ert_split_add_avx2(const int16_t *vals, const ptrdiff_t *offs, const double *tb,
                            int nb, int P, const uint16_t *cu, const uint16_t *cv,
                            const int *ct, int nc, double *acc, int *cnt);
#endif

extern const ft__shape_kernels *_Atomic ft__kern_ready;
const ft__shape_kernels *ft__kern_init(void);

/* The table; after the first call one load, not a call. */
static inline const ft__shape_kernels *ft__kern(void)
{
    const ft__shape_kernels *k =
        atomic_load_explicit(&ft__kern_ready, memory_order_acquire);
    return k ? k : ft__kern_init();
}

/* atan2 in [-pi, pi], max error ~0.005 rad: plenty for 8 soft bins. */
static inline float ft__atan2f(float y, float x)
{
    float ax = fabsf(x), ay = fabsf(y), a, s, r;
    if (ax < 1e-20f && ay < 1e-20f)
        return 0;
    a = (ax < ay ? ax : ay) / (ax > ay ? ax : ay);
    s = a * a;
    r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
    if (ay > ax)
        r = 1.57079637f - r;
    if (x < 0)
        r = 3.14159274f - r;
    if (y < 0)
        r = -r;
    return r;
}

/* Gradient of the blurred rows u, c, d (above, at, below) at x of w
 * (neighbours clamped): its magnitude, and its orientation as a bin
 * position in [0, bins). */
static inline float ft__grad_bin(const float *u, const float *c, const float *d,
                                 int x, int w, float bins, float *mag)
{
    int xl = x > 0 ? x - 1 : 0, xr = x < w - 1 ? x + 1 : w - 1;
    float gx = 0.5f * (c[xr] - c[xl]), gy = 0.5f * (d[x] - u[x]);
    float b = (ft__atan2f(gy, gx) + 3.14159265f) * (bins / 6.2831853f);
    if (b >= bins) b -= bins;
    if (b < 0) b = 0;
    *mag = sqrtf(gx * gx + gy * gy);
    return b;
}

/* Separable [1 2 1]/4 blur of a level's raw image into L->img (L->mag as
 * scratch); pyramid.c. */
void ft__blur121(ft__level *L, const float *raw);

#endif
