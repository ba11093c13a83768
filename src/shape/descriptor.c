/* The profile descriptors (1D normal strips, 2D orientation-histogram
 * patches) and their Mahalanobis distance under a profile model: the
 * portable code, and the dispatch to the kernel table's SIMD versions
 * (kernels.c) where the model's sizes fit them. */
#include <math.h>
#include <string.h>

#include "kernels.h"

int ft__desc_dim(const ft_shape_model *m, int l, int i)
{
    if (ft__is_1d(m, l, i))
        return 2 * m->prof_half + 1;
    return m->patch_cells * m->patch_cells * m->patch_bins;
}

static float ft__bilinear_f(const ft__level *L, double x, double y)
{
    int x0, y0, x1, y1;
    double fx, fy;
    const float *im = L->img;
    if (!(x > -1e6 && x < 1e6 && y > -1e6 && y < 1e6))
        return 0;
    x0 = (int)floor(x);
    y0 = (int)floor(y);
    fx = x - x0;
    fy = y - y0;
    x1 = ft__clampi(x0 + 1, 0, L->w - 1);
    y1 = ft__clampi(y0 + 1, 0, L->h - 1);
    x0 = ft__clampi(x0, 0, L->w - 1);
    y0 = ft__clampi(y0, 0, L->h - 1);
    return (float)((im[y0 * L->w + x0] * (1 - fx) + im[y0 * L->w + x1] * fx) *
                       (1 - fy) +
                   (im[y1 * L->w + x0] * (1 - fx) + im[y1 * L->w + x1] * fx) *
                       fy);
}

void ft__strip_sample(const ft__level *L, double x, double y, double nx,
                      double ny, int len, float *strip)
{
    int c = len / 2, k;
    for (k = 0; k < len; k++)
        strip[k] = ft__bilinear_f(L, x + (k - c) * nx, y + (k - c) * ny);
}

void ft__prof1d_at(const float *strip, int half, int centre, float *out)
{
    int j, d = 2 * half + 1;
    float s = 0;
    for (j = 0; j < d; j++) {
        int k = centre - half + j;
        out[j] = 0.5f * (strip[k + 1] - strip[k - 1]);
        s += fabsf(out[j]);
    }
    s = 1.0f / (s + 1.0f);
    for (j = 0; j < d; j++)
        out[j] *= s;
}

#if defined(__GNUC__) || defined(__clang__)
typedef float ft__v4 __attribute__((vector_size(16)));
static inline ft__v4 ft__ld4(const float *p)
{
    ft__v4 v;
    memcpy(&v, p, sizeof v);
    return v;
}
/* dot product of n floats, n a multiple of 8 */
static inline float ft__dot8(const float *a, const float *b, int n)
{
    ft__v4 s0 = {0, 0, 0, 0}, s1 = {0, 0, 0, 0};
    int j;
    for (j = 0; j < n; j += 8) {
        s0 += ft__ld4(a + j) * ft__ld4(b + j);
        s1 += ft__ld4(a + j + 4) * ft__ld4(b + j + 4);
    }
    s0 += s1;
    return s0[0] + s0[1] + s0[2] + s0[3];
}
typedef int ft__v4i __attribute__((vector_size(16)));
/* x[j] = min(x[j] * s, clip), n a multiple of 4 */
static inline void ft__scale_clip(float *x, int n, float s, float clip)
{
    const ft__v4 sv = {s, s, s, s}, cv = {clip, clip, clip, clip};
    int j;
    for (j = 0; j < n; j += 4) {
        ft__v4 t = ft__ld4(x + j) * sv;
        ft__v4i mk = t > cv;
        t = (ft__v4)(((ft__v4i)t & ~mk) | ((ft__v4i)cv & mk));
        memcpy(x + j, &t, sizeof t);
    }
}
#else
static inline void ft__scale_clip(float *x, int n, float s, float clip)
{
    int j;
    for (j = 0; j < n; j++) {
        float t = x[j] * s;
        x[j] = t > clip ? clip : t;
    }
}
static inline float ft__dot8(const float *a, const float *b, int n)
{
    float s[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    int j, k;
    for (j = 0; j < n; j += 8)
        for (k = 0; k < 8; k++)
            s[k] += a[j + k] * b[j + k];
    return (s[0] + s[4]) + (s[1] + s[5]) + (s[2] + s[6]) + (s[3] + s[7]);
}
#endif

/* the profiles the SIMD distance kernel is instantiated for */
static int ft__dist2d72r12_ok(int dim, int rank)
{
    return dim == 72 && rank == 12;
}

/* the SIMD descriptor fits this model and runs here */
static int ft__desc2d_simd_ok(const ft_shape_model *m)
{
    return m->patch_bins == 8 && m->patch_cells >= 1 && m->patch_cells <= 4 &&
           ft__kern()->desc2d8;
}

static void ft__desc2d_pick_simd(const ft_shape_model *m, const ft__level *L,
                                 int u, int v, float *out)
{
    ft__kern()->desc2d8(L, m->patch_cells, m->patch_cell_px, u, v, out);
}

void ft__desc2d(const ft_shape_model *m, const ft__level *L, int u, int v,
                float *out)
{
    if (ft__desc2d_simd_ok(m)) {
        ft__desc2d_pick_simd(m, L, u, v, out);
        return;
    }
    ft__desc2d_portable(m, L, u, v, out);
}

void ft__desc2d_portable(const ft_shape_model *m, const ft__level *L, int u,
                         int v, float *out)
{
    int nc = m->patch_cells, cp = m->patch_cell_px, nb = m->patch_bins;
    int d = nc * nc * nb, half = nc * cp / 2, cy, cx, j;
    float s = 0;
    for (cy = 0; cy < nc; cy++) {
        int y = ft__clampi(v - half + cy * cp, L->ry0, L->ry1);
        for (cx = 0; cx < nc; cx++) {
            int x = ft__clampi(u - half + cx * cp, L->rx0, L->rx1);
            const float *src = L->cells + ((size_t)y * L->w + x) * nb;
            float *dst = out + (cy * nc + cx) * nb;
            if (nb == 8)
                memcpy(dst, src, 8 * sizeof *dst); /* inlined: constant size */
            else
                for (j = 0; j < nb; j++)
                    dst[j] = src[j];
        }
    }
    /* SIFT-style normalisation: L2, clip at 0.2, L2 again */
    if ((d & 7) == 0) {
        s = 1.0f / (sqrtf(ft__dot8(out, out, d)) + 1e-3f * (float)d);
        ft__scale_clip(out, d, s, 0.2f);
        s = 1.0f / (sqrtf(ft__dot8(out, out, d)) + 1e-6f);
    } else {
        for (j = 0; j < d; j++)
            s += out[j] * out[j];
        s = 1.0f / (sqrtf(s) + 1e-3f * (float)d);
        for (j = 0; j < d; j++) {
            float t = out[j] * s;
            out[j] = t > 0.2f ? 0.2f : t;
        }
        s = 0;
        for (j = 0; j < d; j++)
            s += out[j] * out[j];
        s = 1.0f / (sqrtf(s) + 1e-6f);
    }
    for (j = 0; j < d; j++)
        out[j] *= s;
}

float ft__prof_dist(const ft__profile *p, const float *g)
{
    if (p->kind != FT__PROF_1D && ft__dist2d72r12_ok(p->dim, p->rank) &&
        ft__kern()->dist2d72r12)
        return ft__kern()->dist2d72r12(p, g);
    return ft__prof_dist_portable(p, g);
}

float ft__prof_dist_portable(const ft__profile *p, const float *g)
{
    float e[FT__SM_MAX_DESC + 8];
    int d = p->dim, i, j, d8 = (d + 7) & ~7;
    float r = 0;
    for (i = 0; i < d; i++)
        e[i] = g[i] - p->mean[i];
    for (; i < d8; i++)
        e[i] = 0;
    if (p->kind == FT__PROF_1D) {
        for (i = 0; i < d; i++) {
            const float *row = p->icov + (size_t)i * d;
            float acc = 0;
            for (j = 0; j < d; j++)
                acc += row[j] * e[j];
            r += acc * e[i];
        }
        return r;
    } else {
        float ee, proj = 0;
        if (d8 != d) {
            /* rows are not padded: scalar path */
            ee = 0;
            for (i = 0; i < d; i++)
                ee += e[i] * e[i];
            for (i = 0; i < p->rank; i++) {
                const float *v = p->evec + (size_t)i * d;
                float c = 0;
                for (j = 0; j < d; j++)
                    c += v[j] * e[j];
                proj += c * c;
                r += c * c * p->ieval[i];
            }
        } else {
            ee = ft__dot8(e, e, d);
            for (i = 0; i < p->rank; i++) {
                float c = ft__dot8(p->evec + (size_t)i * d, e, d);
                proj += c * c;
                r += c * c * p->ieval[i];
            }
        }
        ee -= proj;
        if (ee < 0)
            ee = 0;
        return r + ee * p->iresid;
    }
}

/* The kernels for a model's 2D profiles, chosen once (see ft__eval). */
void ft__pick_kernels2d(const ft_shape_model *m, ft__dist_fn *dist,
                        ft__desc_fn *desc)
{
    *dist = ft__prof_dist;
    *desc = ft__desc2d;
    if (ft__desc2d_simd_ok(m)) {
        *desc = ft__desc2d_pick_simd;
        /* every 2D profile: dim = cells^2 * 8, rank patch_rank */
        if (ft__dist2d72r12_ok(m->patch_cells * m->patch_cells * 8, m->patch_rank) &&
            ft__kern()->dist2d72r12)
            *dist = ft__kern()->dist2d72r12;
    }
}
