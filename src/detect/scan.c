/* Cascade evaluation as OpenCV 4's CascadeClassifier does it: for each scale
 * factor f (1, s, s^2, ...) whose window round(win*f) lies within
 * [min, max], the gray image is resized (bilinear) to round(size/f), its
 * integral, squared integral (Haar) and tilted integral (only if a feature is
 * tilted) are built, and the cascade is run at every window position with
 * step 2 below f = 2 (1 above) and one extra step after a window rejected by
 * the first stage. Haar feature values are divided by the window's standard
 * deviation times the area of its inner rect (1,1,W-2,H-2); windows whose
 * standard deviation is below 10 grey levels are rejected outright, as in
 * OpenCV's HaarEvaluator::setWindow. All sums are uint32 modular arithmetic:
 * the difference of four entries is exact for a window of <= 256 x 256
 * pixels (squared sums < 2^32), the loader's limit.
 *
 * On x86-64 with AVX2 an LBP cascade of stumps (the default one) runs 8
 * windows of a row at once (ft__run_lbp_stumps8): the same integer codes,
 * float sums in the same order and the same early rejections as the scalar
 * code, so the same windows pass; the row's last group runs with its
 * missing lanes dead, and once the first stage is done the windows the
 * scalar scan skips after a first-stage rejection are dropped (they need
 * no further stage). The resize and the integral image (LBP) also run 8
 * pixels at a time there, in the same integer arithmetic: the same bytes.
 */
#include <math.h>
#include <string.h>

#include "core/ft_internal.h"
#include "detect/detect_internal.h"

/* Offsets of one feature for the current integral-image stride. */
typedef struct ft__haar_opt {
    int ofs[3][4];
    float w[3];
    int nrects;
    int tilted;
} ft__haar_opt;

typedef struct ft__lbp_opt {
    int ofs[16];
} ft__lbp_opt;

static int ft__push_rect(ft__rectvec *v, int x, int y, int w, int h)
{
    if (v->n == v->cap) {
        size_t ncap = v->cap ? v->cap * 2 : 256, bytes;
        ft__irect *q;
        if (!ft__mul_size(ncap, sizeof *q, &bytes))
            return 0;
        q = ft__realloc(v->v, bytes);
        if (!q)
            return 0;
        v->v = q;
        v->cap = ncap;
    }
    v->v[v->n].x = x;
    v->v[v->n].y = y;
    v->v[v->n].w = w;
    v->v[v->n].h = h;
    v->n++;
    return 1;
}

/* The two passes of ft__resize_linear. Horizontal: pixels x0.. of the
 * row r from the source row s (11-bit weights, the edge clamped). */
static void ft__hpass(const uint8_t *s, int sw, int dw, int x0, const int *xofs,
                      const int16_t *alpha, int32_t *r)
{
    int x;
    for (x = x0; x < dw; x++) {
        int a = xofs[x], a1 = a + 1 < sw ? a + 1 : a;
        r[x] = s[a] * alpha[2 * x] + s[a1] * alpha[2 * x + 1];
    }
}

/* Vertical: pixels x0.. of the destination row from the two rows. */
static void ft__vpass(const int32_t *r0, const int32_t *r1, int b0, int b1, int x0,
                      int dw, uint8_t *d)
{
    int x;
    for (x = x0; x < dw; x++)
        d[x] = (uint8_t)((b0 * r0[x] + b1 * r1[x] + (1 << 21)) >> 22);
}

typedef void (*ft__hpass_fn)(const uint8_t *s, int sw, int dw, int x0,
                             const int *xofs, const int16_t *alpha, int32_t *r);
typedef void (*ft__vpass_fn)(const int32_t *r0, const int32_t *r1, int b0, int b1,
                             int x0, int dw, uint8_t *d);

/* Bilinear resize with OpenCV's INTER_LINEAR conventions (pixel centres at
 * +0.5, 11-bit fixed-point weights, edge clamping), with the given passes
 * (ft__hpass / ft__vpass, or their AVX2 forms, which give the same bytes).
 * hp's x0 is the number of leading pixels whose 4 source bytes a + 0..3
 * lie in the row, rounded down to 8 (what an 8-pixel gather may read);
 * the scalar pass starts where its x0 says, so it is given 0. */
static void ft__resize_linear(const uint8_t *src, int sw, int sh,
                              ptrdiff_t sstride, uint8_t *dst, int dw, int dh,
                              int *xofs, int16_t *alpha, int32_t *rows,
                              ft__hpass_fn hp, ft__vpass_fn vp)
{
    double sx_scale = (double)sw / dw, sy_scale = (double)sh / dh;
    int32_t *r0 = rows, *r1 = rows + dw;
    int prev0 = -1, prev1 = -1;
    int x, y, nv = 0;
    for (x = 0; x < dw; x++) {
        double fx = (x + 0.5) * sx_scale - 0.5;
        int sx = (int)floor(fx);
        fx -= sx;
        if (sx < 0)
            fx = 0, sx = 0;
        if (sx >= sw - 1)
            fx = 0, sx = sw - 1;
        xofs[x] = sx;
        alpha[2 * x] = (int16_t)lrint((1.0 - fx) * 2048);
        alpha[2 * x + 1] = (int16_t)(2048 - alpha[2 * x]);
    }
    if (hp != ft__hpass) {
        for (nv = 0; nv < dw && xofs[nv] + 3 < sw; nv++)
            ;
        nv &= ~7;
    }
    for (y = 0; y < dh; y++) {
        double fy = (y + 0.5) * sy_scale - 0.5;
        int sy = (int)floor(fy), sy1, b0, b1;
        fy -= sy;
        if (sy < 0)
            fy = 0, sy = 0;
        if (sy >= sh - 1)
            fy = 0, sy = sh - 1;
        sy1 = sy + 1 < sh ? sy + 1 : sy;
        b0 = (int)lrint((1.0 - fy) * 2048);
        b1 = 2048 - b0;
        /* horizontal pass for the two source rows, reused across dst rows */
        if (sy != prev0) {
            if (sy == prev1) {
                int32_t *t = r0;
                r0 = r1;
                r1 = t;
                prev0 = prev1;
                prev1 = -1;
            } else {
                hp(src + (ptrdiff_t)sy * sstride, sw, dw, nv, xofs, alpha, r0);
                prev0 = sy;
            }
        }
        if (sy1 != prev1) {
            hp(src + (ptrdiff_t)sy1 * sstride, sw, dw, nv, xofs, alpha, r1);
            prev1 = sy1;
        }
        vp(r0, r1, b0, b1, 0, dw, dst + (size_t)y * (size_t)dw);
    }
}

static void ft__integrals(const uint8_t *img, int w, int h, uint32_t *sum,
                          uint32_t *sq)
{
    int st = w + 1, x, y;
    memset(sum, 0, (size_t)st * sizeof *sum);
    if (sq)
        memset(sq, 0, (size_t)st * sizeof *sq);
    for (y = 0; y < h; y++) {
        const uint8_t *p = img + (size_t)y * (size_t)w;
        uint32_t *s0 = sum + (size_t)y * st, *s1 = s0 + st;
        uint32_t rs = 0, rq = 0;
        s1[0] = 0;
        if (sq) {
            uint32_t *q0 = sq + (size_t)y * st, *q1 = q0 + st;
            q1[0] = 0;
            for (x = 0; x < w; x++) {
                uint32_t v = p[x];
                rs += v;
                rq += v * v;
                s1[x + 1] = s0[x + 1] + rs;
                q1[x + 1] = q0[x + 1] + rq;
            }
        } else {
            for (x = 0; x < w; x++) {
                rs += p[x];
                s1[x + 1] = s0[x + 1] + rs;
            }
        }
    }
}

/* T = A - B where, with R_y(X) the prefix sum of row y clamped to [0, w],
 *   A(X,Y) = sum_{y<Y} R_y(X+Y-1-y) = A(X+1,Y-1) + R_{Y-1}(X),
 *            A(w+1,Y-1) = sum of all rows above Y-1;
 *   B(X,Y) = sum_{y<Y} R_y(X-Y+y)   = B(X-1,Y-1) + R_{Y-1}(X-1), B(-1,.) = 0.
 * A is updated in place left to right (reads X+1 before it is overwritten),
 * B right to left (reads X-1 before it is overwritten). */
void ft__tilted_integral(const uint8_t *img, int w, int h, ptrdiff_t stride,
                         uint32_t *out, uint32_t *scratch)
{
    int st = w + 1, x, y;
    uint32_t *A = scratch, *B = scratch + (w + 2);
    uint32_t above = 0;
    memset(out, 0, (size_t)st * sizeof *out);
    memset(A, 0, (size_t)(w + 2) * sizeof *A);
    memset(B, 0, (size_t)(w + 2) * sizeof *B);
    for (y = 1; y <= h; y++) {
        const uint8_t *p = img + (ptrdiff_t)(y - 1) * stride;
        uint32_t *o = out + (size_t)y * (size_t)st;
        uint32_t r = 0, total;
        for (x = 0; x <= w; x++) {                 /* r = R(X) */
            A[x] = (x < w ? A[x + 1] : above) + r;
            if (x < w)
                r += p[x];
        }
        total = r;
        for (x = w; x >= 1; x--) {                 /* r = R(X-1) */
            r -= p[x - 1];
            B[x] = B[x - 1] + r;
        }
        B[0] = 0;
        for (x = 0; x <= w; x++)
            o[x] = A[x] - B[x];
        above += total;
    }
}

static void ft__haar_opts(const ft__cascade *c, int st, ft__haar_opt *o)
{
    int i, k;
    for (i = 0; i < c->nfeatures; i++) {
        const ft__haar_feat *f = &c->haar[i];
        o[i].nrects = f->nrects;
        o[i].tilted = f->tilted;
        for (k = 0; k < 3; k++) {
            const ft__haar_rect *r = &f->r[k];
            if (k >= f->nrects) {
                o[i].w[k] = 0.f;
                memset(o[i].ofs[k], 0, sizeof o[i].ofs[k]);
                continue;
            }
            o[i].w[k] = r->weight;
            if (f->tilted) {
                o[i].ofs[k][0] = r->x + st * r->y;
                o[i].ofs[k][1] = r->x - r->h + st * (r->y + r->h);
                o[i].ofs[k][2] = r->x + r->w + st * (r->y + r->w);
                o[i].ofs[k][3] = r->x + r->w - r->h + st * (r->y + r->w + r->h);
            } else {
                o[i].ofs[k][0] = r->x + st * r->y;
                o[i].ofs[k][1] = r->x + r->w + st * r->y;
                o[i].ofs[k][2] = r->x + st * (r->y + r->h);
                o[i].ofs[k][3] = r->x + r->w + st * (r->y + r->h);
            }
        }
    }
}

static void ft__lbp_opts(const ft__cascade *c, int st, ft__lbp_opt *o)
{
    int i, r, k;
    for (i = 0; i < c->nfeatures; i++) {
        const ft__lbp_feat *f = &c->lbp[i];
        for (r = 0; r < 4; r++)
            for (k = 0; k < 4; k++)
                o[i].ofs[r * 4 + k] = (f->x + k * f->w) + st * (f->y + r * f->h);
    }
}

#define FT__EARLY_MARGIN 1e-4f

#define FT__SUM4(p, a, b, c, d) ((int32_t)((p)[a] - (p)[b] - (p)[c] + (p)[d]))

static inline float ft__haar_value(const ft__haar_opt *o, const uint32_t *ps,
                                   const uint32_t *pt)
{
    const uint32_t *p = o->tilted ? pt : ps;
    float v = o->w[0] * (float)FT__SUM4(p, o->ofs[0][0], o->ofs[0][1],
                                        o->ofs[0][2], o->ofs[0][3]) +
              o->w[1] * (float)FT__SUM4(p, o->ofs[1][0], o->ofs[1][1],
                                        o->ofs[1][2], o->ofs[1][3]);
    if (o->nrects > 2)
        v += o->w[2] * (float)FT__SUM4(p, o->ofs[2][0], o->ofs[2][1],
                                       o->ofs[2][2], o->ofs[2][3]);
    return v;
}

static inline int ft__lbp_code(const ft__lbp_opt *o, const uint32_t *p)
{
    const int *f = o->ofs;
    /* block (r,c) = d[r][c] - d[r+1][c] with d[r][c] = p[r][c] - p[r][c+1]
     * over the 4x4 grid corners */
    uint32_t d00 = p[f[0]] - p[f[1]], d01 = p[f[1]] - p[f[2]], d02 = p[f[2]] - p[f[3]];
    uint32_t d10 = p[f[4]] - p[f[5]], d11 = p[f[5]] - p[f[6]], d12 = p[f[6]] - p[f[7]];
    uint32_t d20 = p[f[8]] - p[f[9]], d21 = p[f[9]] - p[f[10]], d22 = p[f[10]] - p[f[11]];
    uint32_t d30 = p[f[12]] - p[f[13]], d31 = p[f[13]] - p[f[14]], d32 = p[f[14]] - p[f[15]];
    int32_t cv = (int32_t)(d11 - d21);
    return ((int32_t)(d00 - d10) >= cv ? 128 : 0) |
           ((int32_t)(d01 - d11) >= cv ? 64 : 0) |
           ((int32_t)(d02 - d12) >= cv ? 32 : 0) |
           ((int32_t)(d12 - d22) >= cv ? 16 : 0) |
           ((int32_t)(d22 - d32) >= cv ? 8 : 0) |
           ((int32_t)(d21 - d31) >= cv ? 4 : 0) |
           ((int32_t)(d20 - d30) >= cv ? 2 : 0) |
           ((int32_t)(d10 - d20) >= cv ? 1 : 0);
}

/* Returns 1 when every stage passes, -si when stage si rejects, and -1 when
 * the window has too little variance (OpenCV's setWindow failure). */
static int ft__run_haar(const ft__cascade *c, const ft__haar_opt *of,
                        const uint32_t *ps, const uint32_t *pq,
                        const uint32_t *pt, const int nofs[4], float area)
{
    int32_t vs = FT__SUM4(ps, nofs[0], nofs[1], nofs[2], nofs[3]);
    uint32_t vq = pq[nofs[0]] - pq[nofs[1]] - pq[nofs[2]] + pq[nofs[3]];
    double nf = (double)area * vq - (double)vs * vs;
    float norm; /* area * stddev: value = weighted sum / norm */
    int si, wi;
    const ft__dnode *nodes = c->nodes;
    const float *leaves = c->leaves, *rest = c->rest_max;
    if (nf <= 0.)
        return -1;
    nf = sqrt(nf);
    if (area * (float)(1. / nf) >= 1e-1f)
        return -1;
    norm = (float)(1. / nf);
    for (si = 0; si < c->nstages; si++) {
        const ft__stage *sg = &c->stages[si];
        /* margin: the early test must never reject what the full sum keeps */
        float s = 0.f, thr = sg->threshold - FT__EARLY_MARGIN;
        if (c->stumps) {
            for (wi = 0; wi < sg->nweak; wi++) {
                const ft__weak *wk = &c->weaks[sg->weak0 + wi];
                const ft__dnode *nd = &nodes[wk->node0];
                float v = ft__haar_value(&of[nd->feature], ps, pt) * norm;
                s += leaves[wk->leaf0 + (v < nd->threshold ? 0 : 1)];
                if (s + rest[sg->weak0 + wi] < thr)
                    return -si;
            }
        } else {
            for (wi = 0; wi < sg->nweak; wi++) {
                const ft__weak *wk = &c->weaks[sg->weak0 + wi];
                int idx = 0;
                do {
                    const ft__dnode *nd = &nodes[wk->node0 + idx];
                    float v = ft__haar_value(&of[nd->feature], ps, pt) * norm;
                    idx = v < nd->threshold ? nd->left : nd->right;
                } while (idx > 0);
                s += leaves[wk->leaf0 - idx];
                if (s + rest[sg->weak0 + wi] < thr)
                    return -si;
            }
        }
        if (s < sg->threshold)
            return -si;
    }
    return 1;
}

static int ft__run_lbp(const ft__cascade *c, const ft__lbp_opt *of,
                       const uint32_t *ps)
{
    int si, wi;
    const int32_t *subsets = c->subsets;
    const float *rest = c->rest_max;
    for (si = 0; si < c->nstages; si++) {
        const ft__stage *sg = &c->stages[si];
        float s = 0.f, thr = sg->threshold - FT__EARLY_MARGIN;
        for (wi = 0; wi < sg->nweak; wi++) {
            const ft__weak *wk = &c->weaks[sg->weak0 + wi];
            int idx = 0;
            do {
                int ni = wk->node0 + idx;
                const ft__dnode *nd = &c->nodes[ni];
                const int32_t *sub = subsets + (size_t)ni * FT__LBP_SUBSET_WORDS;
                int code = ft__lbp_code(&of[nd->feature], ps);
                idx = ((uint32_t)sub[code >> 5] & (1u << (code & 31))) ? nd->left
                                                                     : nd->right;
            } while (idx > 0);
            s += c->leaves[wk->leaf0 - idx];
            if (s + rest[sg->weak0 + wi] < thr)
                return -si;
        }
        if (s < sg->threshold)
            return -si;
    }
    return 1;
}

/* Flat table of the weak classifiers of a stump cascade (every tree one
 * node, leaves 0 / -1): one cache-friendly record per weak, evaluated
 * without a tree walk. */
typedef struct ft__stump {
    const ft__haar_opt *haar;
    ft__lbp_opt lbp;       /* LBP: the feature's offsets, copied per scale */
    int pofs[16];          /* ... in the column-parity planes (AVX2, step 2) */
    uint32_t subset[FT__LBP_SUBSET_WORDS];
    float thr;             /* Haar: leaf[0] when value < thr */
    float leaf[2];
    float rest;            /* rest_max of this weak */
} ft__stump;

static void ft__build_stumps(const ft__cascade *c, const ft__haar_opt *hopt,
                             const ft__lbp_opt *lopt, ft__stump *t)
{
    int i;
    for (i = 0; i < c->nweaks; i++) {
        const ft__weak *wk = &c->weaks[i];
        const ft__dnode *nd = &c->nodes[wk->node0];
        t[i].haar = hopt ? &hopt[nd->feature] : NULL;
        if (lopt)
            t[i].lbp = lopt[nd->feature];
        if (c->subsets)
            memcpy(t[i].subset, c->subsets + (size_t)wk->node0 * FT__LBP_SUBSET_WORDS,
                   sizeof t[i].subset);
        t[i].thr = nd->threshold;
        t[i].leaf[0] = c->leaves[wk->leaf0];
        t[i].leaf[1] = c->leaves[wk->leaf0 + 1];
        t[i].rest = c->rest_max[i];
    }
}

static int ft__run_lbp_stumps(const ft__cascade *c, const ft__stump *t,
                              const uint32_t *ps)
{
    int si;
    for (si = 0; si < c->nstages; si++) {
        const ft__stage *sg = &c->stages[si];
        const ft__stump *w = t + sg->weak0, *e = w + sg->nweak;
        float s = 0.f, thr = sg->threshold - FT__EARLY_MARGIN;
        for (; w < e; w++) {
            int code = ft__lbp_code(&w->lbp, ps);
            uint32_t bit = (w->subset[code >> 5] >> (code & 31)) & 1u;
            s += w->leaf[1u - bit]; /* subset bit set: left = leaf 0 */
            if (s + w->rest < thr)
                return -si;
        }
        if (s < sg->threshold)
            return -si;
    }
    return 1;
}

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && \
    !defined(FT_NO_SIMD_DISPATCH)
#include <immintrin.h>
#define FT__SCAN_AVX2 1
#define FT__LANES 8
#define FT__PAD 16 /* entries after the integral image and the planes */

/* Step 2 (scales below 2): the integral image is split into its even and
 * odd columns (ft__parity_planes), where the entries of 8 windows 2 apart
 * are 8 consecutive ones: every load below is one plain vector load. */
__attribute__((target("avx2"))) static void
ft__parity_planes(const uint32_t *sum, int sw, int sh, uint32_t *pl,
                  size_t plane, int hs)
{
    int x, y, st = sw + 1;
    const __m256i deal = _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7);
    for (y = 0; y <= sh; y++) {
        const uint32_t *s = sum + (size_t)y * (size_t)st;
        uint32_t *e = pl + (size_t)y * (size_t)hs, *o = e + plane;
        /* 16 entries: their even ones to e, their odd ones to o */
        for (x = 0; x + 16 <= st; x += 16) {
            __m256i a = _mm256_permutevar8x32_epi32(
                _mm256_loadu_si256((const __m256i *)(s + x)), deal);
            __m256i b = _mm256_permutevar8x32_epi32(
                _mm256_loadu_si256((const __m256i *)(s + x + 8)), deal);
            _mm256_storeu_si256((__m256i *)(e + (x >> 1)),
                                _mm256_permute2x128_si256(a, b, 0x20));
            _mm256_storeu_si256((__m256i *)(o + (x >> 1)),
                                _mm256_permute2x128_si256(a, b, 0x31));
        }
        for (; x + 1 < st; x += 2) {
            e[x >> 1] = s[x];
            o[x >> 1] = s[x + 1];
        }
        if (x < st)
            e[x >> 1] = s[x];
    }
}

/* the offsets of each stump's 16 grid corners in those planes */
static void ft__parity_offsets(const ft__cascade *c, ft__stump *t, size_t plane,
                               int hs)
{
    int i, r, k;
    for (i = 0; i < c->nweaks; i++) {
        const ft__lbp_feat *f = &c->lbp[c->nodes[c->weaks[i].node0].feature];
        for (r = 0; r < 4; r++)
            for (k = 0; k < 4; k++) {
                int col = f->x + k * f->w, row = f->y + r * f->h;
                t[i].pofs[r * 4 + k] =
                    (int)((size_t)(col & 1) * plane) + row * hs + (col >> 1);
            }
    }
}

/* ft__lbp_code for 8 windows: the same wrapping uint32 differences, the
 * same signed comparisons */
__attribute__((target("avx2"), always_inline)) static inline __m256i
ft__lbp_code8(const int *f, const uint32_t *p)
{
#define FT__L(i) _mm256_loadu_si256((const __m256i *)(p + f[i]))
#define FT__GE(x, bitv) \
    _mm256_andnot_si256(_mm256_cmpgt_epi32(cv, (x)), _mm256_set1_epi32(bitv))
    __m256i a0 = FT__L(0), a1 = FT__L(1), a2 = FT__L(2), a3 = FT__L(3);
    __m256i b0 = FT__L(4), b1 = FT__L(5), b2 = FT__L(6), b3 = FT__L(7);
    __m256i d00 = _mm256_sub_epi32(a0, a1), d01 = _mm256_sub_epi32(a1, a2);
    __m256i d02 = _mm256_sub_epi32(a2, a3);
    __m256i d10 = _mm256_sub_epi32(b0, b1), d11 = _mm256_sub_epi32(b1, b2);
    __m256i d12 = _mm256_sub_epi32(b2, b3);
    __m256i c0 = FT__L(8), c1 = FT__L(9), c2 = FT__L(10), c3 = FT__L(11);
    __m256i d20 = _mm256_sub_epi32(c0, c1), d21 = _mm256_sub_epi32(c1, c2);
    __m256i d22 = _mm256_sub_epi32(c2, c3);
    __m256i e0 = FT__L(12), e1 = FT__L(13), e2 = FT__L(14), e3 = FT__L(15);
    __m256i d30 = _mm256_sub_epi32(e0, e1), d31 = _mm256_sub_epi32(e1, e2);
    __m256i d32 = _mm256_sub_epi32(e2, e3);
    /* x >= cv  <=>  !(cv > x) */
    __m256i cv = _mm256_sub_epi32(d11, d21);
    __m256i code = _mm256_or_si256(FT__GE(_mm256_sub_epi32(d00, d10), 128),
                                   FT__GE(_mm256_sub_epi32(d01, d11), 64));
    code = _mm256_or_si256(code, FT__GE(_mm256_sub_epi32(d02, d12), 32));
    code = _mm256_or_si256(code, FT__GE(_mm256_sub_epi32(d12, d22), 16));
    code = _mm256_or_si256(code, FT__GE(_mm256_sub_epi32(d22, d32), 8));
    code = _mm256_or_si256(code, FT__GE(_mm256_sub_epi32(d21, d31), 4));
    code = _mm256_or_si256(code, FT__GE(_mm256_sub_epi32(d20, d30), 2));
    code = _mm256_or_si256(code, FT__GE(_mm256_sub_epi32(d10, d20), 1));
    return code;
#undef FT__L
#undef FT__GE
}

/* The scan's skip rule over a group of n windows: window j is skipped when
 * window j - 1 was looked at and rejected by the first stage (bit j - 1 of
 * z); *skip: in, whether window 0 is skipped; out, whether the window
 * after the group is. Returns the skipped windows' bits. */
static inline int ft__skip_chain(int z, int n, int *skip)
{
    int j, sk = 0, k = *skip;
    for (j = 0; j < n; j++) {
        if (k) {
            sk |= 1 << j;
            k = 0;
        } else {
            k = (z >> j) & 1;
        }
    }
    *skip = k;
    return sk;
}

/* ft__run_lbp_stumps for the n (1..8) windows p + j, j < n, of a row, in
 * the integral image (planar 0: step 1) or the parity planes (planar 1:
 * step 2): the same integer codes, float sums in the same order and early
 * rejections as the scalar code for each window. Returns the bits of the
 * windows that pass every stage and that the scan does not skip (the
 * window after one the first stage rejects; *skip as ft__skip_chain).
 * Lanes from n on are no window of the row (their loads read the next row
 * or the buffers' zero padding): dead from the start. */
__attribute__((target("avx2"))) static int
ft__run_lbp_stumps8(const ft__cascade *c, const ft__stump *t, const uint32_t *p,
                    int planar, int n, int *skip)
{
    /* resv: each lane's result so far (1: not rejected, -si: rejected by
     * stage si); alivev: lanes not rejected yet (all bits set) */
    const __m256i bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
    __m256i resv = _mm256_set1_epi32(1);
    __m256i alivev = _mm256_cmpgt_epi32(_mm256_set1_epi32(n),
                                        _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
    int si, sk = -1, skip_out = *skip, pass;
    for (si = 0; si < c->nstages; si++) {
        const ft__stage *sg = &c->stages[si];
        const ft__stump *w = t + sg->weak0, *e = w + sg->nweak;
        __m256 s = _mm256_setzero_ps();
        __m256 thr = _mm256_set1_ps(sg->threshold - FT__EARLY_MARGIN);
        __m256i stage = _mm256_set1_epi32(-si), rej;
        for (; w < e; w++) {
            __m256i code = ft__lbp_code8(planar ? w->pofs : w->lbp.ofs, p);
            __m256i words = _mm256_permutevar8x32_epi32(
                _mm256_loadu_si256((const __m256i *)w->subset), _mm256_srli_epi32(code, 5));
            /* the subset bit (code & 31) of its word moved to the sign bit:
             * shifted left by 31 - (code & 31) = ~code & 31 */
            __m256i bit = _mm256_sllv_epi32(
                words, _mm256_andnot_si256(code, _mm256_set1_epi32(31)));
            /* subset bit set: leaf 0 */
            __m256 leaf = _mm256_blendv_ps(_mm256_set1_ps(w->leaf[1]), _mm256_set1_ps(w->leaf[0]),
                                           _mm256_castsi256_ps(bit));
            s = _mm256_add_ps(s, leaf);
            rej = _mm256_and_si256(alivev, _mm256_castps_si256(_mm256_cmp_ps(
                                               _mm256_add_ps(s, _mm256_set1_ps(w->rest)), thr,
                                               _CMP_LT_OQ)));
            resv = _mm256_blendv_epi8(resv, stage, rej);
            alivev = _mm256_andnot_si256(rej, alivev);
            if (_mm256_testz_si256(alivev, alivev))
                goto out;
        }
        rej = _mm256_and_si256(alivev, _mm256_castps_si256(_mm256_cmp_ps(
                                           s, _mm256_set1_ps(sg->threshold), _CMP_LT_OQ)));
        resv = _mm256_blendv_epi8(resv, stage, rej);
        alivev = _mm256_andnot_si256(rej, alivev);
        if (si == 0) {
            /* the first stage's rejections are known, so are the skipped
             * windows: they need no further stage */
            skip_out = *skip;
            sk = ft__skip_chain(_mm256_movemask_ps(_mm256_castsi256_ps(
                                    _mm256_cmpeq_epi32(resv, _mm256_setzero_si256()))),
                                n, &skip_out);
            alivev = _mm256_andnot_si256(
                _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(sk), bits), bits),
                alivev);
        }
        if (_mm256_testz_si256(alivev, alivev))
            break;
    }
out:
    if (sk < 0) { /* every window ended in the first stage */
        skip_out = *skip;
        sk = ft__skip_chain(_mm256_movemask_ps(_mm256_castsi256_ps(
                                _mm256_cmpeq_epi32(resv, _mm256_setzero_si256()))),
                            n, &skip_out);
    }
    *skip = skip_out;
    pass = _mm256_movemask_ps(_mm256_castsi256_ps(
        _mm256_cmpgt_epi32(resv, _mm256_setzero_si256())));
    return pass & ~sk & ((1 << n) - 1);
}

/* ft__resize_linear's two passes, 8 pixels at a time, in the same integer
 * arithmetic (so the same bytes). Horizontal: s[a] * alpha0 + s[a + 1] *
 * alpha1 with one 32-bit gather of s[a..a+3] per pixel, for the pixels
 * whose 4 bytes lie in the row (a + 3 < sw; xofs is non-decreasing: the
 * first nv pixels), the rest as the scalar code. */
__attribute__((target("avx2"))) static void
ft__hpass8(const uint8_t *s, int sw, int dw, int nv, const int *xofs,
           const int16_t *alpha, int32_t *r)
{
    const __m256i lo = _mm256_set1_epi32(0xff), hi = _mm256_set1_epi32(0xff00);
    int x;
    for (x = 0; x < nv; x += 8) {
        __m256i v = _mm256_i32gather_epi32((const int *)(const void *)s,
                                           _mm256_loadu_si256((const __m256i *)(xofs + x)), 1);
        /* 16-bit pairs (s[a], s[a + 1]) times (alpha0, alpha1), summed */
        __m256i pr = _mm256_or_si256(_mm256_and_si256(v, lo),
                                     _mm256_slli_epi32(_mm256_and_si256(v, hi), 8));
        _mm256_storeu_si256((__m256i *)(r + x),
                            _mm256_madd_epi16(pr, _mm256_loadu_si256(
                                                      (const __m256i *)(alpha + 2 * x))));
    }
    ft__hpass(s, sw, dw, nv, xofs, alpha, r);
}

__attribute__((target("avx2"))) static void
ft__vpass8(const int32_t *r0, const int32_t *r1, int b0, int b1, int x0, int dw,
           uint8_t *d)
{
    const __m256i w0 = _mm256_set1_epi32(b0), w1 = _mm256_set1_epi32(b1);
    const __m256i half = _mm256_set1_epi32(1 << 21);
    const __m256i pick = _mm256_setr_epi32(0, 4, 0, 4, 0, 4, 0, 4);
    int x;
    for (x = x0; x + 8 <= dw; x += 8) {
        __m256i v = _mm256_add_epi32(
            _mm256_add_epi32(_mm256_mullo_epi32(w0, _mm256_loadu_si256((const __m256i *)(r0 + x))),
                             _mm256_mullo_epi32(w1, _mm256_loadu_si256((const __m256i *)(r1 + x)))),
            half);
        v = _mm256_srai_epi32(v, 22); /* 0..255 */
        v = _mm256_packus_epi32(v, v);
        v = _mm256_packus_epi16(v, v);
        v = _mm256_permutevar8x32_epi32(v, pick);
        _mm_storel_epi64((__m128i *)(d + x), _mm256_castsi256_si128(v));
    }
    ft__vpass(r0, r1, b0, b1, x, dw, d);
}

/* ft__integrals without the squares, 8 pixels at a time: the row's prefix
 * sums in the same uint32 arithmetic (exact: the same integers) */
__attribute__((target("avx2"))) static void
ft__integral8(const uint8_t *img, int w, int h, uint32_t *sum)
{
    int st = w + 1, x, y;
    memset(sum, 0, (size_t)st * sizeof *sum);
    for (y = 0; y < h; y++) {
        const uint8_t *p = img + (size_t)y * (size_t)w;
        uint32_t *s0 = sum + (size_t)y * st, *s1 = s0 + st;
        __m256i rsv = _mm256_setzero_si256();
        uint32_t rs;
        s1[0] = 0;
        for (x = 0; x + 8 <= w; x += 8) {
            __m256i v = _mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(p + x)));
            v = _mm256_add_epi32(v, _mm256_slli_si256(v, 4));
            v = _mm256_add_epi32(v, _mm256_slli_si256(v, 8));
            /* the low half's total onto the high half */
            v = _mm256_add_epi32(v, _mm256_shuffle_epi32(
                                        _mm256_permute2x128_si256(v, v, 0x08), 0xff));
            v = _mm256_add_epi32(v, rsv);
            rsv = _mm256_permutevar8x32_epi32(v, _mm256_set1_epi32(7));
            _mm256_storeu_si256((__m256i *)(s1 + x + 1),
                                _mm256_add_epi32(v, _mm256_loadu_si256(
                                                        (const __m256i *)(s0 + x + 1))));
        }
        rs = (uint32_t)_mm256_cvtsi256_si32(rsv);
        for (; x < w; x++) {
            rs += p[x];
            s1[x + 1] = s0[x + 1] + rs;
        }
    }
}

static int ft__scan_avx2(void)
{
    return __builtin_cpu_supports("avx2");
}
#endif

static int ft__run_haar_stumps(const ft__cascade *c, const ft__stump *t,
                               const uint32_t *ps, const uint32_t *pq,
                               const uint32_t *pt, const int nofs[4],
                               float area)
{
    int32_t vs = FT__SUM4(ps, nofs[0], nofs[1], nofs[2], nofs[3]);
    uint32_t vq = pq[nofs[0]] - pq[nofs[1]] - pq[nofs[2]] + pq[nofs[3]];
    double nf = (double)area * vq - (double)vs * vs;
    float norm;
    int si;
    if (nf <= 0.)
        return -1;
    nf = sqrt(nf);
    if (area * (float)(1. / nf) >= 1e-1f)
        return -1;
    norm = (float)(1. / nf);
    for (si = 0; si < c->nstages; si++) {
        const ft__stage *sg = &c->stages[si];
        const ft__stump *w = t + sg->weak0, *e = w + sg->nweak;
        float s = 0.f, thr = sg->threshold - FT__EARLY_MARGIN;
        for (; w < e; w++) {
            float v = ft__haar_value(w->haar, ps, pt) * norm;
            s += w->leaf[v < w->thr ? 0 : 1];
            if (s + w->rest < thr)
                return -si;
        }
        if (s < sg->threshold)
            return -si;
    }
    return 1;
}

ft_status ft__cascade_scan(const ft__cascade *c, const uint8_t *gray, int w,
                           int h, ptrdiff_t stride, double scale_factor,
                           int min_w, int min_h, int max_w, int max_h,
                           ft__rectvec *out)
{
    ft_status st = FT_OK;
    double factor;
    int first = 1, max_sw = 0, max_sh = 0;
    size_t npix = 0, nint = 0;
    uint8_t *img = NULL;
    uint32_t *sum = NULL, *sq = NULL, *tilt = NULL, *tscratch = NULL;
    int *xofs = NULL;
    int16_t *alpha = NULL;
    int32_t *rows = NULL;
    ft__haar_opt *hopt = NULL;
    ft__lbp_opt *lopt = NULL;
    ft__stump *stumps = NULL;
    int W = c->win_w, H = c->win_h;
#ifdef FT__SCAN_AVX2
    /* cpu8: the resize and (LBP) the integral 8 pixels at a time; avx2:
     * the windows of an LBP cascade of stumps 8 at a time */
    const int cpu8 = ft__scan_avx2();
    const int avx2 = c->type == FT__FEAT_LBP && c->stumps && cpu8;
    uint32_t *planes = NULL; /* the parity planes, 2 x plane entries */
    size_t plane = 0;
    int hs = 0;
#endif

    if (max_w <= 0 || max_w > w)
        max_w = w;
    if (max_h <= 0 || max_h > h)
        max_h = h;
    if (w < W || h < H)
        return FT_OK;
    for (factor = 1.0;; factor *= scale_factor) {
        float sc = (float)factor;
        int ww = (int)lrint(W * factor), wh = (int)lrint(H * factor);
        int sw, sh, sst, x, y, ystep, y1, x1;
        int nofs[4];
        float area = (float)((W - 2) * (H - 2));
        if (ww > max_w || wh > max_h)
            break;
        if (ww < min_w || wh < min_h)
            continue;
        sw = (int)lrintf((float)w / sc);
        sh = (int)lrintf((float)h / sc);
        if (sw < W || sh < H)
            break;
        if (first) {
            /* the first scale kept is the largest image: size buffers once */
            max_sw = sw;
            max_sh = sh;
            if (!ft__mul_size((size_t)sw, (size_t)sh, &npix) ||
                !ft__mul_size((size_t)sw + 1, (size_t)sh + 1, &nint))
                return FT_ERR_TOO_LARGE;
            img = ft__alloc_array(npix, 1);
#ifdef FT__SCAN_AVX2
            /* the lanes past a row's last window read up to FT__PAD entries
             * past the last row: zeros, defined */
            if (avx2)
                sum = ft__calloc(nint + FT__PAD, sizeof *sum);
            else
#endif
                sum = ft__alloc_array(nint, sizeof *sum);
            xofs = ft__alloc_array((size_t)sw, sizeof *xofs);
            alpha = ft__alloc_array((size_t)sw, 2 * sizeof *alpha);
            rows = ft__alloc_array((size_t)sw, 2 * sizeof *rows);
            if (c->type == FT__FEAT_HAAR) {
                sq = ft__alloc_array(nint, sizeof *sq);
                hopt = ft__alloc_array((size_t)c->nfeatures, sizeof *hopt);
                if (!sq || !hopt)
                    st = FT_ERR_NOMEM;
                if (c->has_tilted) {
                    tilt = ft__alloc_array(nint, sizeof *tilt);
                    tscratch = ft__alloc_array((size_t)sw + 2, 2 * sizeof *tscratch);
                    if (!tilt || !tscratch)
                        st = FT_ERR_NOMEM;
                }
            } else {
                lopt = ft__alloc_array((size_t)c->nfeatures, sizeof *lopt);
                if (!lopt)
                    st = FT_ERR_NOMEM;
            }
            if (!img || !sum || !xofs || !alpha || !rows)
                st = FT_ERR_NOMEM;
            if (st == FT_OK && c->stumps) {
                stumps = ft__alloc_array((size_t)c->nweaks, sizeof *stumps);
                if (!stumps)
                    st = FT_ERR_NOMEM;
            }
#ifdef FT__SCAN_AVX2
            if (st == FT_OK && avx2) {
                plane = ((size_t)sw / 2 + 1) * ((size_t)sh + 1);
                planes = ft__calloc(2 * plane + FT__PAD, sizeof *planes);
                if (!planes)
                    st = FT_ERR_NOMEM;
            }
#endif
            if (st != FT_OK)
                goto done;
            first = 0;
        }
        if (sw > max_sw || sh > max_sh)
            continue; /* rounding guard; cannot happen for factor >= 1 */
        if (sw == w && sh == h) {
            size_t yy;
            for (yy = 0; yy < (size_t)h; yy++)
                memcpy(img + yy * (size_t)w, gray + (ptrdiff_t)yy * stride,
                       (size_t)w);
        } else {
#ifdef FT__SCAN_AVX2
            if (cpu8)
                ft__resize_linear(gray, w, h, stride, img, sw, sh, xofs, alpha, rows,
                                  ft__hpass8, ft__vpass8);
            else
#endif
                ft__resize_linear(gray, w, h, stride, img, sw, sh, xofs, alpha, rows,
                                  ft__hpass, ft__vpass);
        }
        sst = sw + 1;
#ifdef FT__SCAN_AVX2
        if (cpu8 && c->type != FT__FEAT_HAAR)
            ft__integral8(img, sw, sh, sum);
        else
#endif
            ft__integrals(img, sw, sh, sum, c->type == FT__FEAT_HAAR ? sq : NULL);
        if (tilt)
            ft__tilted_integral(img, sw, sh, sw, tilt, tscratch);
        if (c->type == FT__FEAT_HAAR)
            ft__haar_opts(c, sst, hopt);
        else
            ft__lbp_opts(c, sst, lopt);
        if (stumps)
            ft__build_stumps(c, hopt, lopt, stumps);
#ifdef FT__SCAN_AVX2
        if (avx2 && sc < 2.f) { /* step 2 below */
            hs = (sst + 1) / 2;
            ft__parity_planes(sum, sw, sh, planes, plane, hs);
            ft__parity_offsets(c, stumps, plane, hs);
        }
#endif
        nofs[0] = 1 + sst * 1;
        nofs[1] = (W - 1) + sst * 1;
        nofs[2] = 1 + sst * (H - 1);
        nofs[3] = (W - 1) + sst * (H - 1);
        ystep = sc >= 2.f ? 1 : 2;
        y1 = sh - H + 1;
        x1 = sw - W + 1;
        for (y = 0; y < y1; y += ystep) {
            int skip = 0; /* the window after a first-stage rejection */
            for (x = 0; x < x1; x += ystep) {
                size_t o = (size_t)y * (size_t)sst + (size_t)x;
                int res;
#ifdef FT__SCAN_AVX2
                /* LBP stumps: the row's windows 8 at a time (the last group
                 * with fewer live lanes); then the windows the scalar scan
                 * skips are dropped in order */
                if (avx2) {
                    int pass, nl = (x1 - x + ystep - 1) / ystep;
                    if (nl > FT__LANES)
                        nl = FT__LANES;
                    if (ystep == 2)
                        pass = ft__run_lbp_stumps8(c, stumps, planes + (size_t)y * (size_t)hs + (size_t)(x >> 1),
                                                   1, nl, &skip);
                    else
                        pass = ft__run_lbp_stumps8(c, stumps, sum + o, 0, nl, &skip);
                    for (; pass; pass &= pass - 1) { /* in window order */
                        int j = __builtin_ctz((unsigned)pass);
                        if (!ft__push_rect(out, (int)lrintf((x + j * ystep) * sc),
                                           (int)lrintf(y * sc), ww, wh)) {
                            st = FT_ERR_NOMEM;
                            goto done;
                        }
                    }
                    x += (FT__LANES - 1) * ystep;
                    continue;
                }
#endif
                if (skip) {
                    skip = 0;
                    continue;
                }
                if (stumps && c->type == FT__FEAT_HAAR)
                    res = ft__run_haar_stumps(c, stumps, sum + o, sq + o,
                                              tilt ? tilt + o : NULL, nofs,
                                              area);
                else if (c->type == FT__FEAT_HAAR)
                    res = ft__run_haar(c, hopt, sum + o, sq + o,
                                       tilt ? tilt + o : NULL, nofs, area);
                else if (stumps)
                    res = ft__run_lbp_stumps(c, stumps, sum + o);
                else
                    res = ft__run_lbp(c, lopt, sum + o);
                if (res > 0) {
                    if (!ft__push_rect(out, (int)lrintf(x * sc),
                                       (int)lrintf(y * sc), ww, wh)) {
                        st = FT_ERR_NOMEM;
                        goto done;
                    }
                }
                skip = res == 0;
            }
        }
    }
done:
    ft__free(img);
    ft__free(sum);
    ft__free(sq);
    ft__free(tilt);
    ft__free(tscratch);
    ft__free(xofs);
    ft__free(alpha);
    ft__free(rows);
    ft__free(hopt);
    ft__free(lopt);
    ft__free(stumps);
#ifdef FT__SCAN_AVX2
    ft__free(planes);
#endif
    return st;
}
