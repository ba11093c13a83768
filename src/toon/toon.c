/* Cartoon rendering: half-resolution iterated separable bilateral smoothing,
 * soft luminance quantisation, XDoG line art on full-resolution luma.
 *
 * Every stage has a finite support and integer (or fixed, deterministic
 * float) arithmetic, so a region of the output can be rendered from a window
 * of the input that extends it by ft_toon_support() pixels, bit-identical to
 * a full render. The frame cache of ft_toon_render relies on that.
 *
 * Fixed-point conventions:
 *   bilateral weights  Q12 (spatial * range, 4096 = 1)
 *   Gaussian kernels   Q14, luma after the horizontal pass in 8.8 (uint16)
 *   ink multiplier     Q8 (256 = no ink)
 */
#include <math.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "facetoon/toon.h"
#include "../core/ft_internal.h"

#define FT__TOON_MAX_R 4            /* bilateral radius, half-res pixels */
#define FT__TOON_MAX_G 16           /* Gaussian radius, full-res pixels */
#define FT__TOON_INK_HALF 4096      /* ink LUT: D/16 in [-4096, 4095] */
#define FT__TOON_TILE 16            /* frame-cache tile side */

/* Derived tables for one set of options. */
typedef struct ft__toon_params {
    int r, iters;
    float sk[2 * FT__TOON_MAX_R + 1];   /* spatial weights */
    float range_a;                      /* biweight: 1 / T^2 */
    uint8_t yq[256];                /* quantised luma */
    int sat_q8;                     /* saturation, Q8 */
    int g1r, g2r;                   /* Gaussian radii */
    /* Gaussians: Q8 for the horizontal pass on 8-bit luma (8.8 result),
     * Q16 for the vertical pass (high half of 16 x 16 products) */
    uint16_t g1h[2 * FT__TOON_MAX_G + 1], g2h[2 * FT__TOON_MAX_G + 1];
    uint16_t g1v[2 * FT__TOON_MAX_G + 1], g2v[2 * FT__TOON_MAX_G + 1];
    int lines;                      /* 0: no line pass */
    uint16_t ink16[2 * FT__TOON_INK_HALF]; /* Q8 multiplier, 256 = none */
    int support;
} ft__toon_params;

/* Scratch buffers, grown on demand. */
typedef struct ft__toon_scratch {
    uint8_t *half_a, *half_b;       /* hw * hh * 3 */
    float *fpl;                     /* 8 planes of hw * hh: R G B Y twice */
    float *fpad;                    /* 4 padded rows */
    uint8_t *pad;                   /* (hw + 2r) * 3 */
    int32_t *acc;                   /* hw * 3 */
    int32_t *wsum;                  /* hw */
    uint8_t *luma;                  /* ww * wh */
    uint16_t *h1, *h2;              /* ww * wh */
    uint16_t *ink;                  /* one output row, Q8 */
    uint16_t *vt;                   /* 3 planes of a vertically blended row */
    uint16_t *hrow;                 /* horizontally upsampled row */
    uint8_t *orow;                  /* 3 planes of one output row */
    size_t cap_half, cap_row, cap_full;
} ft__toon_scratch;

struct ft_toon {
    ft_toon_opts opts;
    ft__toon_params *params;
    ft__toon_scratch scratch;
    uint8_t *prev_in, *prev_out;    /* packed, width * channels per row */
    int pw, ph, pch, has_prev;
    long last_pixels;
};

/* ------------------------------------------------------------------------ */
/* Options and presets                                                       */
/* ------------------------------------------------------------------------ */

/* The presets, "toon" (the defaults) first: smoothing radius, iterations
 * and range sigma; quantisation levels and sharpness; saturation; line
 * sigma, strength, threshold and sharpness. */
typedef struct ft__toon_preset {
    const char *name;
    int radius, iters;
    float sigma_color;
    int levels;
    float quant_sharpness, saturation;
    float line_sigma, line_strength, line_threshold, line_sharpness;
} ft__toon_preset;

static const ft__toon_preset ft__toon_presets[] = {
    {"toon", 2, 2, 24.0f, 6, 3.0f, 1.15f, 1.0f, 0.9f, 6.0f, 0.6f},
    {"comic", 3, 3, 28.0f, 5, 4.0f, 1.35f, 1.2f, 1.0f, 7.0f, 0.9f},
    {"soft", 2, 2, 18.0f, 10, 1.5f, 1.05f, 0.8f, 0.55f, 8.0f, 0.4f},
    {"poster", 3, 3, 32.0f, 4, 10.0f, 1.5f, 1.0f, 0.6f, 10.0f, 0.5f},
    {"sketch", 2, 1, 20.0f, 3, 2.0f, 0.35f, 1.1f, 1.0f, 2.5f, 0.5f},
};
#define FT__TOON_NPRESETS ((int)(sizeof ft__toon_presets / sizeof *ft__toon_presets))

static void ft__toon_apply(const ft__toon_preset *p, ft_toon_opts *o)
{
    memset(o, 0, sizeof *o);
    o->smooth_radius = p->radius;
    o->smooth_iters = p->iters;
    o->smooth_sigma_color = p->sigma_color;
    o->levels = p->levels;
    o->quant_sharpness = p->quant_sharpness;
    o->saturation = p->saturation;
    o->line_sigma = p->line_sigma;
    o->line_strength = p->line_strength;
    o->line_threshold = p->line_threshold;
    o->line_sharpness = p->line_sharpness;
}

void ft_toon_opts_init(ft_toon_opts *o)
{
    if (o)
        ft__toon_apply(&ft__toon_presets[0], o);
}

const char *ft_toon_preset_name(int i)
{
    return i >= 0 && i < FT__TOON_NPRESETS ? ft__toon_presets[i].name : NULL;
}

ft_status ft_toon_preset(const char *name, ft_toon_opts *o)
{
    int i;
    if (!name || !o)
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < FT__TOON_NPRESETS; i++)
        if (strcmp(name, ft__toon_presets[i].name) == 0) {
            ft__toon_apply(&ft__toon_presets[i], o);
            return FT_OK;
        }
    return FT_ERR_INVALID_ARG;
}

static int ft__in(float v, float lo, float hi)
{
    return isfinite(v) && v >= lo && v <= hi;
}

ft_status ft_toon_opts_check(const ft_toon_opts *o)
{
    if (!o)
        return FT_ERR_INVALID_ARG;
    if (o->smooth_radius < 1 || o->smooth_radius > FT__TOON_MAX_R ||
        o->smooth_iters < 0 || o->smooth_iters > 4 ||
        !ft__in(o->smooth_sigma_color, 1.0f, 255.0f) ||
        (o->levels != 0 && (o->levels < 2 || o->levels > 32)) ||
        !ft__in(o->quant_sharpness, 0.0f, 10.0f) ||
        !ft__in(o->saturation, 0.0f, 3.0f) ||
        !ft__in(o->line_sigma, 0.5f, 3.0f) ||
        !ft__in(o->line_strength, 0.0f, 1.0f) ||
        !ft__in(o->line_threshold, 0.0f, 255.0f) ||
        !ft__in(o->line_sharpness, 0.01f, 10.0f))
        return FT_ERR_RANGE;
    return FT_OK;
}

static int ft__gauss_radius(float sigma)
{
    int r = (int)ceilf(3.0f * sigma);
    return r > FT__TOON_MAX_G ? FT__TOON_MAX_G : r;
}

int ft_toon_support(const ft_toon_opts *o)
{
    int s_smooth, s_line = 0;
    if (!o || ft_toon_opts_check(o) != FT_OK)
        return 0;
    /* half-res chain: iters * r bilateral, 1 for the bilinear upsampling,
     * and the 2x2 block of the downsampling */
    s_smooth = 2 * (o->smooth_iters * o->smooth_radius + 1) + 1;
    if (o->line_strength > 0.0f)
        s_line = ft__gauss_radius(1.6f * o->line_sigma);
    return s_smooth > s_line ? s_smooth : s_line;
}

/* Sampled Gaussian in fixed point with `one` = unit gain; the rounding
 * remainder goes to the centre so the weights sum to exactly `one` (Q8) or
 * to at most `one` - 1 (Q16, which must fit 16 bits). */
static void ft__gauss_kernel(float sigma, int r, int one, uint16_t *k)
{
    double w[2 * FT__TOON_MAX_G + 1], sum = 0;
    int i, total = 0;
    for (i = -r; i <= r; i++) {
        w[i + r] = exp(-0.5 * (double)(i * i) / ((double)sigma * sigma));
        sum += w[i + r];
    }
    for (i = 0; i <= 2 * r; i++) {
        k[i] = (uint16_t)floor(w[i] / sum * one + 0.5);
        total += k[i];
    }
    if (one > 65535)
        one = 65535;
    k[r] = (uint16_t)(k[r] + one - total);
}

static void ft__toon_params_make(const ft_toon_opts *o, ft__toon_params *p)
{
    int k, d, y;
    double sc = o->smooth_sigma_color;

    p->r = o->smooth_radius;
    p->iters = o->smooth_iters;
    for (k = -p->r; k <= p->r; k++) {
        /* spatial sigma = radius / 2 (kernel ends at 2 sigma) */
        double ss = p->r / 2.0;
        p->sk[k + p->r] = (float)exp(-0.5 * k * k / (ss * ss));
    }
    /* range kernel on luma: Tukey biweight (1 - d^2/T^2)^2, T = 2.5 sigma */
    p->range_a = (float)(1.0 / (2.5 * sc * 2.5 * sc));
    for (y = 0; y < 256; y++) {
        double v = y;
        if (o->levels >= 2) {
            double delta = 255.0 / (o->levels - 1), t = y / delta;
            double lo = floor(t), f = t - lo, s;
            double beta = 0.5 * o->quant_sharpness * o->quant_sharpness;
            if (lo >= o->levels - 1) {
                lo = o->levels - 1;
                f = 0;
            }
            if (beta < 1e-3)
                s = f;
            else
                s = 0.5 + 0.5 * tanh(beta * (f - 0.5)) / tanh(beta * 0.5);
            v = (lo + s) * delta;
        }
        p->yq[y] = (uint8_t)ft__clampf((float)floor(v + 0.5), 0.0f, 255.0f);
    }
    p->sat_q8 = (int)floorf(o->saturation * 256.0f + 0.5f);

    p->lines = o->line_strength > 0.0f;
    p->g1r = ft__gauss_radius(o->line_sigma);
    p->g2r = ft__gauss_radius(1.6f * o->line_sigma);
    ft__gauss_kernel(o->line_sigma, p->g1r, 256, p->g1h);
    ft__gauss_kernel(1.6f * o->line_sigma, p->g2r, 256, p->g2h);
    ft__gauss_kernel(o->line_sigma, p->g1r, 65536, p->g1v);
    ft__gauss_kernel(1.6f * o->line_sigma, p->g2r, 65536, p->g2v);
    for (d = 0; d < 2 * FT__TOON_INK_HALF; d++) {
        /* D = G1 - G2 in luma units; ink on the dark side of edges */
        double dv = (d - FT__TOON_INK_HALF) / 16.0, m = 1.0;
        if (dv < -o->line_threshold)
            m = 1.0 + o->line_strength *
                          tanh(o->line_sharpness * (dv + o->line_threshold));
        p->ink16[d] = (uint16_t)floor(m * 256.0 + 0.5);
    }
    p->support = ft_toon_support(o);
}

/* ------------------------------------------------------------------------ */
/* Scratch                                                                   */
/* ------------------------------------------------------------------------ */

static void ft__scratch_free(ft__toon_scratch *s)
{
    ft__free(s->half_a);
    ft__free(s->fpl);
    ft__free(s->fpad);
    ft__free(s->half_b);
    ft__free(s->pad);
    ft__free(s->acc);
    ft__free(s->wsum);
    ft__free(s->luma);
    ft__free(s->h1);
    ft__free(s->h2);
    ft__free(s->ink);
    ft__free(s->vt);
    ft__free(s->hrow);
    ft__free(s->orow);
    memset(s, 0, sizeof *s);
}

static int ft__grow(void **p, size_t n, size_t size)
{
    void *q = ft__alloc_array(n ? n : 1, size);
    if (!q)
        return 0;
    ft__free(*p);
    *p = q;
    return 1;
}

/* Make room for a window of ww x wh full-res pixels. */
static ft_status ft__scratch_reserve(ft__toon_scratch *s, int ww, int wh, int r)
{
    size_t hw = (size_t)(ww + 1) / 2, hh = (size_t)(wh + 1) / 2, nh, nf;
    if (!ft__mul_size(hw, hh * 3, &nh) || !ft__mul_size((size_t)ww, (size_t)wh, &nf))
        return FT_ERR_TOO_LARGE;
    if (nh > s->cap_half) {
        if (!ft__grow((void **)&s->half_a, nh, 1) ||
            !ft__grow((void **)&s->half_b, nh, 1) ||
            !ft__grow((void **)&s->fpl, nh / 3 * 8, sizeof(float)))
            return FT_ERR_NOMEM;
        s->cap_half = nh;
    }
    if ((size_t)ww + 2 * FT__TOON_MAX_G + 2 > s->cap_row) {
        size_t n = (size_t)ww + 2 * FT__TOON_MAX_G + 2;
        if (!ft__grow((void **)&s->pad, n, 3) ||
            !ft__grow((void **)&s->fpad, n, 4 * sizeof(float)) ||
            !ft__grow((void **)&s->acc, n, 3 * sizeof(int32_t)) ||
            !ft__grow((void **)&s->wsum, n, sizeof(int32_t)) ||
            !ft__grow((void **)&s->ink, n, sizeof(uint16_t)) ||
            !ft__grow((void **)&s->vt, n, 3 * sizeof(uint16_t)) ||
            !ft__grow((void **)&s->hrow, n, sizeof(uint16_t)) ||
            !ft__grow((void **)&s->orow, n, 3))
            return FT_ERR_NOMEM;
        s->cap_row = n;
    }
    if (nf > s->cap_full) {
        if (!ft__grow((void **)&s->luma, nf, 1) ||
            !ft__grow((void **)&s->h1, nf, sizeof(uint16_t)) ||
            !ft__grow((void **)&s->h2, nf, sizeof(uint16_t)))
            return FT_ERR_NOMEM;
        s->cap_full = nf;
    }
    (void)r;
    return FT_OK;
}

/* ------------------------------------------------------------------------ */
/* Stages                                                                    */
/* ------------------------------------------------------------------------ */

static inline int ft__luma(int r, int g, int b)
{
    return (77 * r + 150 * g + 29 * b + 128) >> 8;
}

/* 2x2 box downsampling of the window into half (hw x hh x 3). */
static void ft__downsample(const ft_image *src, int wx0, int wy0, int ww, int wh,
                           uint8_t *half, int hw, int hh)
{
    int i, j;
    int xl = wx0 + ww - 1, yl = wy0 + wh - 1;
    for (j = 0; j < hh; j++) {
        int y0 = wy0 + 2 * j, y1 = y0 + 1 > yl ? yl : y0 + 1;
        uint8_t *o = half + (size_t)j * hw * 3;
        const uint8_t *r0 = src->data + (ptrdiff_t)y0 * src->stride;
        const uint8_t *r1 = src->data + (ptrdiff_t)y1 * src->stride;
        int ch = src->channels;
        for (i = 0; i < hw; i++) {
            int x0 = wx0 + 2 * i, x1 = x0 + 1 > xl ? xl : x0 + 1;
            const uint8_t *a = r0 + x0 * ch, *b = r0 + x1 * ch;
            const uint8_t *c = r1 + x0 * ch, *d = r1 + x1 * ch;
            if (ch >= 3) {
                o[3 * i] = (uint8_t)((a[0] + b[0] + c[0] + d[0] + 2) >> 2);
                o[3 * i + 1] = (uint8_t)((a[1] + b[1] + c[1] + d[1] + 2) >> 2);
                o[3 * i + 2] = (uint8_t)((a[2] + b[2] + c[2] + d[2] + 2) >> 2);
            } else {
                uint8_t v = (uint8_t)((a[0] + b[0] + c[0] + d[0] + 2) >> 2);
                o[3 * i] = o[3 * i + 1] = o[3 * i + 2] = v;
            }
        }
    }
}

/* Iterated separable bilateral filter in float planes (R, G, B, Y). The
 * range weight is the Tukey biweight of the luma difference, computed (not
 * looked up) so that 4 pixels go through SSE at once; the scalar path does
 * the same IEEE single operations in the same order, so both give the same
 * bits. One output row from 2r+1 taps: t*[k] point at the tap's samples
 * for x = 0. */
static void ft__bil_row(const ft__toon_params *p, const float *const *tr,
                        const float *const *tg, const float *const *tb,
                        const float *const *ty, const float *yc, int n,
                        float *oR, float *oG, float *oB, float *oY)
{
    int x = 0, k, nk = 2 * p->r + 1;
    const float a = p->range_a;
#ifdef __SSE2__
    {
        const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps();
        const __m128 va = _mm_set1_ps(a);
        const __m128 c0 = _mm_set1_ps(0.299f), c1 = _mm_set1_ps(0.587f),
                     c2 = _mm_set1_ps(0.114f);
        for (; x + 4 <= n; x += 4) {
            __m128 c = _mm_loadu_ps(yc + x), ws = zero, ar = zero, ag = zero, ab = zero;
            __m128 inv, r, g, b;
            for (k = 0; k < nk; k++) {
                __m128 d = _mm_sub_ps(_mm_loadu_ps(ty[k] + x), c);
                __m128 t = _mm_max_ps(_mm_sub_ps(one, _mm_mul_ps(_mm_mul_ps(d, d), va)), zero);
                __m128 w = _mm_mul_ps(_mm_mul_ps(t, t), _mm_set1_ps(p->sk[k]));
                ws = _mm_add_ps(ws, w);
                ar = _mm_add_ps(ar, _mm_mul_ps(w, _mm_loadu_ps(tr[k] + x)));
                ag = _mm_add_ps(ag, _mm_mul_ps(w, _mm_loadu_ps(tg[k] + x)));
                ab = _mm_add_ps(ab, _mm_mul_ps(w, _mm_loadu_ps(tb[k] + x)));
            }
            inv = _mm_div_ps(one, ws);
            r = _mm_mul_ps(ar, inv);
            g = _mm_mul_ps(ag, inv);
            b = _mm_mul_ps(ab, inv);
            _mm_storeu_ps(oR + x, r);
            _mm_storeu_ps(oG + x, g);
            _mm_storeu_ps(oB + x, b);
            _mm_storeu_ps(oY + x, _mm_add_ps(_mm_add_ps(_mm_mul_ps(c0, r), _mm_mul_ps(c1, g)),
                                             _mm_mul_ps(c2, b)));
        }
    }
#endif
    for (; x < n; x++) {
        float c = yc[x], ws = 0.0f, ar = 0.0f, ag = 0.0f, ab = 0.0f, inv, r, g, b;
        for (k = 0; k < nk; k++) {
            float d = ty[k][x] - c, t = 1.0f - (d * d) * a, w;
            t = t > 0.0f ? t : 0.0f;
            w = (t * t) * p->sk[k];
            ws = ws + w;
            ar = ar + w * tr[k][x];
            ag = ag + w * tg[k][x];
            ab = ab + w * tb[k][x];
        }
        inv = 1.0f / ws;
        r = ar * inv;
        g = ag * inv;
        b = ab * inv;
        oR[x] = r;
        oG[x] = g;
        oB[x] = b;
        oY[x] = (0.299f * r + 0.587f * g) + 0.114f * b;
    }
}

/* Horizontal pass, planes in[0..3] -> out[0..3] (hw x hh). */
static void ft__bilateral_h(const ft__toon_params *p, ft__toon_scratch *s,
                            float *const *in, float *const *out, int hw, int hh)
{
    int r = p->r, x, y, k, c, stride = hw + 2 * r;
    const float *tp[4][2 * FT__TOON_MAX_R + 1];
    for (c = 0; c < 4; c++)
        for (k = 0; k <= 2 * r; k++)
            tp[c][k] = s->fpad + (size_t)c * stride + k;
    for (y = 0; y < hh; y++) {
        size_t o = (size_t)y * hw;
        for (c = 0; c < 4; c++) {
            const float *row = in[c] + o;
            float *pad = s->fpad + (size_t)c * stride;
            for (x = 0; x < r; x++) {
                pad[x] = row[0];
                pad[r + hw + x] = row[hw - 1];
            }
            memcpy(pad + r, row, (size_t)hw * sizeof(float));
        }
        ft__bil_row(p, tp[0], tp[1], tp[2], tp[3], in[3] + o, hw, out[0] + o,
                    out[1] + o, out[2] + o, out[3] + o);
    }
}

/* Vertical pass, planes in -> out. */
static void ft__bilateral_v(const ft__toon_params *p, float *const *in,
                            float *const *out, int hw, int hh)
{
    int r = p->r, y, k, c;
    const float *tp[4][2 * FT__TOON_MAX_R + 1];
    for (y = 0; y < hh; y++) {
        size_t o = (size_t)y * hw;
        for (k = -r; k <= r; k++) {
            size_t ro = (size_t)ft__clampi(y + k, 0, hh - 1) * hw;
            for (c = 0; c < 4; c++)
                tp[c][k + r] = in[c] + ro;
        }
        ft__bil_row(p, tp[0], tp[1], tp[2], tp[3], in[3] + o, hw, out[0] + o,
                    out[1] + o, out[2] + o, out[3] + o);
    }
}

/* Interleaved 8-bit half-res image <-> float planes R, G, B, Y. */
static void ft__to_planes(const uint8_t *half, size_t n, float *const *pl)
{
    size_t i;
    for (i = 0; i < n; i++) {
        float r = half[3 * i], g = half[3 * i + 1], b = half[3 * i + 2];
        pl[0][i] = r;
        pl[1][i] = g;
        pl[2][i] = b;
        pl[3][i] = (0.299f * r + 0.587f * g) + 0.114f * b;
    }
}

static void ft__from_planes(float *const *pl, size_t n, uint8_t *half)
{
    size_t i;
    int c;
    for (i = 0; i < n; i++)
        for (c = 0; c < 3; c++) {
            float v = pl[c][i] + 0.5f;
            half[3 * i + c] = (uint8_t)(v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v));
        }
}

/* Quantise luma and apply saturation, in place on the half-res image. */
/* Quantise luma and apply saturation: interleaved half -> three planes. */
static void ft__quantise(const ft__toon_params *p, const uint8_t *half, size_t n,
                         uint8_t *planes)
{
    size_t i;
    int sat = p->sat_q8, c;
    for (i = 0; i < n; i++) {
        const uint8_t *q = half + 3 * i;
        int y = ft__luma(q[0], q[1], q[2]), yq = p->yq[y];
        for (c = 0; c < 3; c++) {
            int v = yq + ((sat * (q[c] - y)) >> 8);
            planes[n * c + i] = (uint8_t)(v < 0 ? 0 : (v > 255 ? 255 : v));
        }
    }
}

/* One output row of one plane: x2 bilinear upsampling along the row of the
 * vertically blended half-res values vt[0..K+1] (vt[k + 1] = column ia + k,
 * 4x scale), then the ink; out[x] for x in [0, n), the first output being
 * the odd sample of column ia when `odd`. tmp: 2K scratch. */
static void ft__upsample_row(const uint16_t *vt, int K, int odd, const uint16_t *ink,
                             int n, uint16_t *tmp, uint8_t *out)
{
    int k = 0, x = 0;
    const uint16_t *t = tmp + odd;
#ifdef __SSE2__
    {
        const __m128i eight = _mm_set1_epi16(8);
        for (; k + 8 <= K; k += 8) {
            __m128i L = _mm_loadu_si128((const __m128i *)(vt + k));
            __m128i C = _mm_loadu_si128((const __m128i *)(vt + k + 1));
            __m128i R = _mm_loadu_si128((const __m128i *)(vt + k + 2));
            __m128i C3 = _mm_add_epi16(C, _mm_add_epi16(C, C));
            __m128i ev = _mm_srli_epi16(_mm_add_epi16(_mm_add_epi16(L, C3), eight), 4);
            __m128i od = _mm_srli_epi16(_mm_add_epi16(_mm_add_epi16(C3, R), eight), 4);
            _mm_storeu_si128((__m128i *)(tmp + 2 * k), _mm_unpacklo_epi16(ev, od));
            _mm_storeu_si128((__m128i *)(tmp + 2 * k + 8), _mm_unpackhi_epi16(ev, od));
        }
    }
#endif
    for (; k < K; k++) {
        tmp[2 * k] = (uint16_t)((vt[k] + 3 * vt[k + 1] + 8) >> 4);
        tmp[2 * k + 1] = (uint16_t)((3 * vt[k + 1] + vt[k + 2] + 8) >> 4);
    }
#ifdef __SSE2__
    {
        const __m128i r128 = _mm_set1_epi16(128);
        for (; x + 8 <= n; x += 8) {
            __m128i v = _mm_loadu_si128((const __m128i *)(t + x));
            __m128i w = _mm_loadu_si128((const __m128i *)(ink + x));
            v = _mm_srli_epi16(_mm_add_epi16(_mm_mullo_epi16(v, w), r128), 8);
            _mm_storel_epi64((__m128i *)(out + x), _mm_packus_epi16(v, v));
        }
    }
#endif
    for (; x < n; x++)
        out[x] = (uint8_t)((t[x] * ink[x] + 128) >> 8); /* ink 256: unchanged */
}

/* Luma of the window rows [ly0, ly1) (window-relative), all window columns. */
static void ft__window_luma(const ft_image *src, int wx0, int wy0, int ww,
                            int ly0, int ly1, uint8_t *luma)
{
    int x, y, ch = src->channels;
    for (y = ly0; y < ly1; y++) {
        const uint8_t *s = src->data + (ptrdiff_t)(wy0 + y) * src->stride +
                           (ptrdiff_t)wx0 * ch;
        uint8_t *o = luma + (size_t)y * ww;
        if (ch == 1) {
            memcpy(o, s, (size_t)ww);
            continue;
        }
        for (x = 0; x < ww; x++, s += ch)
            o[x] = (uint8_t)ft__luma(s[0], s[1], s[2]);
    }
}

/* Horizontal Gaussians (both kernels) of luma rows [ly0, ly1), columns
 * [lx0, lx1) (window-relative), clamped at the window edge, into h1/h2 in
 * 8.8 fixed point: h = sum k_i * Y (Q8 kernel, exact in 16 bits). */
static void ft__gauss_h2(const ft__toon_params *p, ft__toon_scratch *s, int ww,
                         int ly0, int ly1, int lx0, int lx1)
{
    int x, y, i, R = p->g2r, n = lx1 - lx0;
    for (y = ly0; y < ly1; y++) {
        const uint8_t *row = s->luma + (size_t)y * ww;
        uint8_t *pad = s->pad; /* pad[R + j] = row[lx0 + j], clamped */
        uint16_t *o1 = s->h1 + (size_t)y * ww + lx0, *o2 = s->h2 + (size_t)y * ww + lx0;
        const uint8_t *c;
        for (x = -R; x < n + R; x++)
            pad[x + R] = row[ft__clampi(lx0 + x, 0, ww - 1)];
        x = 0;
#ifdef __SSE2__
        {
            const __m128i z = _mm_setzero_si128();
            for (; x + 8 <= n; x += 8) {
                __m128i a1 = z, a2 = z;
                c = pad + R + x;
                for (i = -p->g1r; i <= p->g1r; i++) {
                    __m128i v = _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)(c + i)), z);
                    a1 = _mm_add_epi16(a1, _mm_mullo_epi16(v, _mm_set1_epi16((short)p->g1h[i + p->g1r])));
                }
                for (i = -R; i <= R; i++) {
                    __m128i v = _mm_unpacklo_epi8(_mm_loadl_epi64((const __m128i *)(c + i)), z);
                    a2 = _mm_add_epi16(a2, _mm_mullo_epi16(v, _mm_set1_epi16((short)p->g2h[i + R])));
                }
                _mm_storeu_si128((__m128i *)(o1 + x), a1);
                _mm_storeu_si128((__m128i *)(o2 + x), a2);
            }
        }
#endif
        for (; x < n; x++) {
            unsigned a1 = 0, a2 = 0;
            c = pad + R + x;
            for (i = -p->g1r; i <= p->g1r; i++)
                a1 += (unsigned)p->g1h[i + p->g1r] * c[i];
            for (i = -R; i <= R; i++)
                a2 += (unsigned)p->g2h[i + R] * c[i];
            o1[x] = (uint16_t)a1;
            o2[x] = (uint16_t)a2;
        }
    }
}

/* Vertical Gaussians of h1/h2 at window row ly, columns [lx0, lx0 + n),
 * then the XDoG ink of G1 - G2 into ink[0..n). Each tap adds the high half
 * of h * k (Q16), identically in the SIMD and the scalar path. */
static void ft__gauss_v_ink(const ft__toon_params *p, ft__toon_scratch *s, int ww,
                            int wh, int ly, int lx0, int n)
{
    const uint16_t *r1[2 * FT__TOON_MAX_G + 1], *r2[2 * FT__TOON_MAX_G + 1];
    int i, x;
    for (i = -p->g1r; i <= p->g1r; i++)
        r1[i + p->g1r] = s->h1 + (size_t)ft__clampi(ly + i, 0, wh - 1) * ww + lx0;
    for (i = -p->g2r; i <= p->g2r; i++)
        r2[i + p->g2r] = s->h2 + (size_t)ft__clampi(ly + i, 0, wh - 1) * ww + lx0;
    x = 0;
#ifdef __SSE2__
    {
        int16_t d[8];
        int j;
        for (; x + 8 <= n; x += 8) {
            __m128i a1 = _mm_setzero_si128(), a2 = _mm_setzero_si128();
            for (i = 0; i <= 2 * p->g1r; i++)
                a1 = _mm_add_epi16(a1, _mm_mulhi_epu16(_mm_loadu_si128((const __m128i *)(r1[i] + x)),
                                                       _mm_set1_epi16((short)p->g1v[i])));
            for (i = 0; i <= 2 * p->g2r; i++)
                a2 = _mm_add_epi16(a2, _mm_mulhi_epu16(_mm_loadu_si128((const __m128i *)(r2[i] + x)),
                                                       _mm_set1_epi16((short)p->g2v[i])));
            /* G1 - G2 in 8.8, then luma/16 units */
            _mm_storeu_si128((__m128i *)d, _mm_srai_epi16(_mm_sub_epi16(_mm_srli_epi16(a1, 1),
                                                                        _mm_srli_epi16(a2, 1)), 3));
            for (j = 0; j < 8; j++)
                s->ink[x + j] = p->ink16[d[j] + FT__TOON_INK_HALF];
        }
    }
#endif
    for (; x < n; x++) {
        unsigned a1 = 0, a2 = 0;
        int dd;
        for (i = 0; i <= 2 * p->g1r; i++)
            a1 = (a1 + (((unsigned)r1[i][x] * p->g1v[i]) >> 16)) & 0xFFFF;
        for (i = 0; i <= 2 * p->g2r; i++)
            a2 = (a2 + (((unsigned)r2[i][x] * p->g2v[i]) >> 16)) & 0xFFFF;
        dd = ((int)(a1 >> 1) - (int)(a2 >> 1)) >> 3;
        s->ink[x] = p->ink16[dd + FT__TOON_INK_HALF];
    }
}

/* Render dst over the region [rx0, rx1) x [ry0, ry1). */
static ft_status ft__render_region(const ft_image *src, ft_image *dst,
                                   const ft__toon_params *p,
                                   ft__toon_scratch *s, int rx0, int ry0,
                                   int rx1, int ry1)
{
    int W = src->width, H = src->height, A = p->support + 1;
    int wx0, wy0, wx1, wy1, ww, wh, hw, hh, it, x, y;
    int ch = src->channels;
    ft_status st;

    wx0 = (rx0 - A > 0 ? rx0 - A : 0) & ~1;
    wy0 = (ry0 - A > 0 ? ry0 - A : 0) & ~1;
    wx1 = rx1 + A < W ? rx1 + A : W;
    wy1 = ry1 + A < H ? ry1 + A : H;
    if (((wx1 - wx0) & 1) && wx1 < W)
        wx1++;
    if (((wy1 - wy0) & 1) && wy1 < H)
        wy1++;
    ww = wx1 - wx0;
    wh = wy1 - wy0;
    hw = (ww + 1) / 2;
    hh = (wh + 1) / 2;
    st = ft__scratch_reserve(s, ww, wh, p->r);
    if (st != FT_OK)
        return st;

    /* colour: downsample, smooth, quantise */
    ft__downsample(src, wx0, wy0, ww, wh, s->half_a, hw, hh);
    if (p->iters > 0) {
        size_t np = (size_t)hw * hh;
        float *pa[4], *pb[4];
        int c;
        for (c = 0; c < 4; c++) {
            pa[c] = s->fpl + np * c;
            pb[c] = s->fpl + np * (4 + c);
        }
        ft__to_planes(s->half_a, np, pa);
        for (it = 0; it < p->iters; it++) {
            ft__bilateral_h(p, s, pa, pb, hw, hh);
            ft__bilateral_v(p, pb, pa, hw, hh);
        }
        ft__from_planes(pa, np, s->half_a);
    }
    ft__quantise(p, s->half_a, (size_t)hw * hh, s->half_b);

    /* lines: horizontal Gaussians over the rows the vertical pass needs */
    if (p->lines) {
        int ly0 = ry0 - wy0 - p->g2r, ly1 = ry1 - wy0 + p->g2r;
        ly0 = ly0 < 0 ? 0 : ly0;
        ly1 = ly1 > wh ? wh : ly1;
        ft__window_luma(src, wx0, wy0, ww, ly0, ly1, s->luma);
        ft__gauss_h2(p, s, ww, ly0, ly1, rx0 - wx0, rx1 - wx0);
    }

    for (y = ry0; y < ry1; y++) {
        int ly = y - wy0, j = ly >> 1, ja, jb, wa, wb;
        uint8_t *d = dst->data + (ptrdiff_t)y * dst->stride;
        const uint8_t *srow = src->data + (ptrdiff_t)y * src->stride;
        /* vertical upsampling taps: 3/4 on j, 1/4 on the neighbour */
        if (ly & 1) {
            ja = j;
            jb = j + 1 < hh ? j + 1 : hh - 1;
            wa = 3;
            wb = 1;
        } else {
            ja = j - 1 < 0 ? 0 : j - 1;
            jb = j;
            wa = 1;
            wb = 3;
        }
        if (p->lines)
            ft__gauss_v_ink(p, s, ww, wh, ly, rx0 - wx0, rx1 - rx0);
        else
            for (x = 0; x < rx1 - rx0; x++)
                s->ink[x] = 256;

        {
            int lxs = rx0 - wx0, n = rx1 - rx0, ia = lxs >> 1;
            int K = ((lxs + n - 1) >> 1) - ia + 1, k, c;
            size_t np = (size_t)hw * hh, cap = s->cap_row;
            uint8_t *o[3];
            for (c = 0; c < 3; c++) {
                const uint8_t *pa = s->half_b + np * c + (size_t)ja * hw;
                const uint8_t *pb = s->half_b + np * c + (size_t)jb * hw;
                uint16_t *vt = s->vt + cap * c;
                /* vertical taps (3/4 + 1/4, x4) of columns ia-1 .. ia+K,
                 * clamped to the window */
                for (k = 0; k < K + 2; k++) {
                    int i = ft__clampi(ia - 1 + k, 0, hw - 1);
                    vt[k] = (uint16_t)(wa * pa[i] + wb * pb[i]);
                }
                o[c] = s->orow + cap * c;
                ft__upsample_row(vt, K, lxs & 1, s->ink, n, s->hrow, o[c]);
            }
            if (ch == 3) {
                uint8_t *q = d + (ptrdiff_t)rx0 * 3;
                for (x = 0; x < n; x++, q += 3) {
                    q[0] = o[0][x];
                    q[1] = o[1][x];
                    q[2] = o[2][x];
                }
            } else if (ch == 1) {
                for (x = 0; x < n; x++)
                    d[rx0 + x] = (uint8_t)ft__luma(o[0][x], o[1][x], o[2][x]);
            } else {
                uint8_t *q = d + (ptrdiff_t)rx0 * 4;
                const uint8_t *al = srow + (ptrdiff_t)rx0 * 4 + 3;
                for (x = 0; x < n; x++, q += 4) {
                    q[0] = o[0][x];
                    q[1] = o[1][x];
                    q[2] = o[2][x];
                    q[3] = al[4 * x];
                }
            }
        }
    }
    return FT_OK;
}

static ft_status ft__check_images(const ft_image *src, const ft_image *dst)
{
    if (!src || !dst || !src->data || !dst->data || src->width < 1 ||
        src->height < 1 || src->width != dst->width ||
        src->height != dst->height || src->channels != dst->channels ||
        (src->channels != 1 && src->channels != 3 && src->channels != 4) ||
        src->data == dst->data)
        return FT_ERR_INVALID_ARG;
    return FT_OK;
}

ft_status ft_toon_apply(const ft_image *src, const ft_toon_opts *opts,
                        ft_image *dst)
{
    ft_toon *t;
    ft_status st = ft__check_images(src, dst);
    if (st != FT_OK)
        return st;
    st = ft_toon_create(opts, &t);
    if (st != FT_OK)
        return st;
    st = ft__render_region(src, dst, t->params, &t->scratch, 0, 0, src->width,
                           src->height);
    ft_toon_destroy(t);
    return st;
}

/* ------------------------------------------------------------------------ */
/* Renderer with a frame cache                                               */
/* ------------------------------------------------------------------------ */

ft_status ft_toon_create(const ft_toon_opts *opts, ft_toon **out)
{
    ft_toon *t;
    ft_toon_opts def;
    ft_status st;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!opts) {
        ft_toon_opts_init(&def);
        opts = &def;
    }
    st = ft_toon_opts_check(opts);
    if (st != FT_OK)
        return st;
    t = ft__calloc(1, sizeof *t);
    if (!t)
        return FT_ERR_NOMEM;
    t->params = ft__malloc(sizeof *t->params);
    if (!t->params) {
        ft__free(t);
        return FT_ERR_NOMEM;
    }
    t->opts = *opts;
    ft__toon_params_make(opts, t->params);
    *out = t;
    return FT_OK;
}

void ft_toon_reset(ft_toon *t)
{
    if (t)
        t->has_prev = 0;
}

void ft_toon_destroy(ft_toon *t)
{
    if (!t)
        return;
    ft__scratch_free(&t->scratch);
    ft__free(t->prev_in);
    ft__free(t->prev_out);
    ft__free(t->params);
    ft__free(t);
}

long ft_toon_last_rendered_pixels(const ft_toon *t)
{
    return t ? t->last_pixels : 0;
}

static void ft__store(const ft_image *im, uint8_t *buf)
{
    int y;
    size_t row = (size_t)im->width * im->channels;
    for (y = 0; y < im->height; y++)
        memcpy(buf + row * y, im->data + (ptrdiff_t)y * im->stride, row);
}

ft_status ft_toon_render(ft_toon *t, const ft_image *src, ft_image *dst)
{
    int W, H, ch, tw, th, tx, ty, y, any = 0;
    int bx0 = 0, by0 = 0, bx1 = 0, by1 = 0, dil;
    size_t row, n;
    ft_status st;

    if (!t)
        return FT_ERR_INVALID_ARG;
    st = ft__check_images(src, dst);
    if (st != FT_OK)
        return st;
    W = src->width;
    H = src->height;
    ch = src->channels;
    row = (size_t)W * ch;
    if (!ft__mul_size(row, (size_t)H, &n))
        return FT_ERR_TOO_LARGE;

    if (!t->has_prev || t->pw != W || t->ph != H || t->pch != ch) {
        uint8_t *a = ft__alloc_array(n, 1), *b = ft__alloc_array(n, 1);
        if (!a || !b) {
            ft__free(a);
            ft__free(b);
            return FT_ERR_NOMEM;
        }
        st = ft__render_region(src, dst, t->params, &t->scratch, 0, 0, W, H);
        if (st != FT_OK) {
            ft__free(a);
            ft__free(b);
            return st;
        }
        ft__free(t->prev_in);
        ft__free(t->prev_out);
        t->prev_in = a;
        t->prev_out = b;
        ft__store(src, a);
        ft__store(dst, b);
        t->pw = W;
        t->ph = H;
        t->pch = ch;
        t->has_prev = 1;
        t->last_pixels = (long)W * H;
        return FT_OK;
    }

    /* changed tiles -> bounding box, grown by the support */
    tw = (W + FT__TOON_TILE - 1) / FT__TOON_TILE;
    th = (H + FT__TOON_TILE - 1) / FT__TOON_TILE;
    for (ty = 0; ty < th; ty++) {
        int y0 = ty * FT__TOON_TILE, y1 = y0 + FT__TOON_TILE;
        y1 = y1 > H ? H : y1;
        for (tx = 0; tx < tw; tx++) {
            int x0 = tx * FT__TOON_TILE, x1 = x0 + FT__TOON_TILE, changed = 0;
            x1 = x1 > W ? W : x1;
            for (y = y0; y < y1 && !changed; y++)
                changed = memcmp(src->data + (ptrdiff_t)y * src->stride +
                                     (ptrdiff_t)x0 * ch,
                                 t->prev_in + row * y + (size_t)x0 * ch,
                                 (size_t)(x1 - x0) * ch) != 0;
            if (!changed)
                continue;
            if (!any) {
                bx0 = x0;
                by0 = y0;
                bx1 = x1;
                by1 = y1;
                any = 1;
            } else {
                bx0 = x0 < bx0 ? x0 : bx0;
                by0 = y0 < by0 ? y0 : by0;
                bx1 = x1 > bx1 ? x1 : bx1;
                by1 = y1 > by1 ? y1 : by1;
            }
        }
    }
    for (y = 0; y < H; y++)
        memcpy(dst->data + (ptrdiff_t)y * dst->stride, t->prev_out + row * y, row);
    t->last_pixels = 0;
    if (!any)
        return FT_OK;
    dil = t->params->support;
    bx0 = bx0 - dil < 0 ? 0 : bx0 - dil;
    by0 = by0 - dil < 0 ? 0 : by0 - dil;
    bx1 = bx1 + dil > W ? W : bx1 + dil;
    by1 = by1 + dil > H ? H : by1 + dil;
    st = ft__render_region(src, dst, t->params, &t->scratch, bx0, by0, bx1, by1);
    if (st != FT_OK) {
        t->has_prev = 0;
        return st;
    }
    t->last_pixels = (long)(bx1 - bx0) * (by1 - by0);
    for (y = by0; y < by1; y++) {
        memcpy(t->prev_in + row * y + (size_t)bx0 * ch,
               src->data + (ptrdiff_t)y * src->stride + (ptrdiff_t)bx0 * ch,
               (size_t)(bx1 - bx0) * ch);
        memcpy(t->prev_out + row * y + (size_t)bx0 * ch,
               dst->data + (ptrdiff_t)y * dst->stride + (ptrdiff_t)bx0 * ch,
               (size_t)(bx1 - bx0) * ch);
    }
    return FT_OK;
}
