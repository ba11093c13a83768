/* Cartoon rendering, the flat layer: half-resolution iterated separable
 * bilateral smoothing (an edge-preserving filter that leaves piecewise
 * smooth colour), colour quantisation in CIELAB through a 32x32x32 table
 * (lightness in hard bands, chroma in coarse steps, so a region is one
 * palette colour), and line art from the smoothed luma: Canny (Sobel,
 * non-maximum suppression, two thresholds) with a bounded hysteresis and
 * fragment test (an edge pixel is kept when, within a box of radius R
 * around it, its 8-connected chain of candidates holds a strong pixel and at
 * least min_frag pixels), so only long significant edges are inked.
 *
 * Every stage has a finite support and integer (or fixed, deterministic
 * float) arithmetic, so a region of the output can be rendered from a window
 * of the input that extends it by ft_toon_support() pixels, bit-identical to
 * a full render. The frame cache of ft_toon_render relies on that.
 *
 * Fixed-point conventions:
 *   colour table       5 bits per channel in, 8-bit palette colour out
 *   ink coverage       0..8 (eighths), so a line over a fill adds at most
 *                      8 colours per fill colour
 */
#include <math.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "facetoon/toon.h"
#include "../core/ft_internal.h"
#include "toon_internal.h"

#define FT__TOON_MAX_R 4            /* bilateral radius, half-res pixels */
#define FT__TOON_TILE 16            /* frame-cache tile side */
#define FT__TOON_FILL_R 8           /* hysteresis / fragment box radius, half-res */
#define FT__TOON_MIN_FRAG 8         /* half-res edge pixels a kept line reaches */
#define FT__TOON_LUT (32 * 32 * 32) /* colour table cells */

/* Derived tables for one set of options. */
typedef struct ft__toon_params {
    int r, iters;
    float sk[2 * FT__TOON_MAX_R + 1];   /* spatial weights */
    float range_a;                      /* biweight: 1 / T^2 */
    uint8_t lut[FT__TOON_LUT * 3];      /* 5-bit RGB cell -> palette colour */
    int lines;                          /* 0: no line pass */
    float hi2, lo2;                     /* squared gradient thresholds */
    uint8_t ink_a[256];                 /* upsampled edge mask -> 0..8 */
    uint8_t ink_rgb[3];
    int support;
} ft__toon_params;

/* Scratch buffers, grown on demand. */
typedef struct ft__toon_scratch {
    uint8_t *half_a, *half_b;       /* hw * hh * 3, hw * hh * 4 */
    float *gmag;                    /* hw * hh squared gradient */
    uint8_t *dir, *cand, *edge;     /* hw * hh */
    int *stamp, *queue, stamp_id;   /* (2 FILL_R + 1)^2 */
    float *fpl;                     /* 8 planes of hw * hh: R G B Y twice */
    float *fpad;                    /* 4 padded rows */
    uint8_t *pad;                   /* (hw + 2r) * 3 */
    int32_t *acc;                   /* hw * 3 */
    int32_t *wsum;                  /* hw */
    uint16_t *ink;                  /* one output row of 256 (no ink) */
    uint16_t *vt;                   /* 3 planes of a vertically blended row */
    uint16_t *hrow;                 /* horizontally upsampled row */
    uint8_t *orow;                  /* 3 planes of one output row */
    size_t cap_half, cap_row;
} ft__toon_scratch;

/* The line pass's intermediate half-res planes: squared gradient, its
 * direction (0..3), non-maximum-suppressed candidates (0, 1 weak, 2 strong). */
typedef struct ft__edge_bufs {
    float *gmag;
    uint8_t *dir, *cand;
} ft__edge_bufs;

/* The stage cache of ft_toon_render: every stage's half-res output over
 * the whole last frame, so a new frame recomputes each stage only over the
 * box its changed input can reach (a stage's output outside it is the
 * cached one, and equal to what a full render gives). Kept for frames of
 * at most FT__TOON_STAGE_MAX pixels (about 28 bytes per pixel). */
#define FT__TOON_STAGE_MAX (1500L * 1500L)

typedef struct ft__toon_stages {
    int hw, hh;                     /* half-res frame size */
    uint8_t *half;                  /* the 2x2 downsampling, 3 per pixel */
    float *pl;                      /* 1 + 2 iters sets of 4 float planes: the
                                       downsampling's, then each pass's */
    uint8_t *planes;                /* smoothed colour (3 planes) + edge mask */
    ft__edge_bufs eb;
} ft__toon_stages;

struct ft_toon {
    ft_toon_opts opts;
    ft__toon_params *params;
    ft__toon_scratch scratch;
    ft__toon_stages *stages;        /* NULL: each frame from a window */
    uint8_t *prev_in, *prev_out;    /* packed, width * channels per row */
    uint8_t *fill, *inkm;           /* the last frame's palette colours (3 per
                                       pixel) and ink coverage (0..8) */
    int pw, ph, pch, has_prev;
    long last_pixels;
};

/* ------------------------------------------------------------------------ */
/* Options and presets                                                       */
/* ------------------------------------------------------------------------ */

/* The presets, "toon" (the defaults) first: smoothing radius, iterations
 * and range sigma; lightness bands and their sharpness; saturation; line
 * width, strength, high threshold and low/high ratio; chroma step; face
 * stroke width; ink colour. */
typedef struct ft__toon_preset {
    const char *name;
    int radius, iters;
    float sigma_color;
    int levels;
    float quant_sharpness, saturation;
    float line_sigma, line_strength, line_threshold, line_sharpness;
    float chroma_step, stroke_width;
    int ink;
} ft__toon_preset;

static const ft__toon_preset ft__toon_presets[] = {
    {"toon", 3, 3, 22.0f, 5, 10.0f, 1.15f, 1.0f, 1.0f, 12.0f, 0.5f, 16.0f, 1.0f, 0x0E0A09},
    {"comic", 3, 3, 26.0f, 4, 10.0f, 1.4f, 1.25f, 1.0f, 10.0f, 0.45f, 18.0f, 1.4f, 0x0C0A0A},
    {"soft", 2, 2, 18.0f, 8, 2.5f, 1.05f, 0.8f, 0.5f, 11.0f, 0.5f, 0.0f, 0.75f, 0x3C2A24},
    {"poster", 3, 4, 30.0f, 4, 10.0f, 1.25f, 1.0f, 1.0f, 14.0f, 0.5f, 20.0f, 1.1f, 0x101018},
    {"sketch", 2, 2, 20.0f, 3, 3.0f, 0.3f, 1.0f, 1.0f, 8.0f, 0.4f, 0.0f, 0.9f, 0x2A2826},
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
    o->chroma_step = p->chroma_step;
    o->stroke_width = p->stroke_width;
    o->ink_color = p->ink;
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

static ft_status ft__toon_preset_impl(const char *name, ft_toon_opts *o)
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

ft_status ft_toon_preset(const char *name, ft_toon_opts *o)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__toon_preset_impl(name, o), seq);
}

static int ft__in(float v, float lo, float hi)
{
    return isfinite(v) && v >= lo && v <= hi;
}

static ft_status ft__toon_opts_check_impl(const ft_toon_opts *o)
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
        !ft__in(o->line_threshold, 1.0f, 255.0f) ||
        !ft__in(o->line_sharpness, 0.1f, 1.0f) ||
        !(o->chroma_step == 0.0f || ft__in(o->chroma_step, 2.0f, 64.0f)) ||
        !ft__in(o->stroke_width, 0.0f, 3.0f) ||
        o->ink_color < 0 || o->ink_color > 0xFFFFFF)
        return FT_ERR_RANGE;
    return FT_OK;
}

ft_status ft_toon_opts_check(const ft_toon_opts *o)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__toon_opts_check_impl(o), seq);
}

int ft_toon_support(const ft_toon_opts *o)
{
    int half;
    if (!o || ft_toon_opts_check(o) != FT_OK)
        return 0;
    /* half-res chain: iters * r bilateral; for the lines the Sobel and the
     * non-maximum suppression (2) and the hysteresis / fragment box; 1 for
     * the bilinear upsampling; x2 and the 2x2 block of the downsampling */
    half = o->smooth_iters * o->smooth_radius + 1;
    if (o->line_strength > 0.0f)
        half += 2 + FT__TOON_FILL_R;
    return 2 * half + 1;
}

/* sRGB <-> linear, CIELAB (D65). */
static double ft__srgb_lin(double c)
{
    c /= 255.0;
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

static double ft__lin_srgb(double v)
{
    v = v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
    return v * 255.0;
}

static double ft__lab_f(double t)
{
    const double e = 6.0 / 29.0;
    return t > e * e * e ? cbrt(t) : t / (3.0 * e * e) + 4.0 / 29.0;
}

static double ft__lab_finv(double t)
{
    const double e = 6.0 / 29.0;
    return t > e ? t * t * t : 3.0 * e * e * (t - 4.0 / 29.0);
}

/* Quantised lightness: band centres of `levels` bands over 0..100, with
 * steps of tanh sharpness (hard at 10), clamped to [34, 97]: fills stay
 * well lighter than the ink (the darkest fill has luma ~80) and highlights stay
 * near white. levels 0: unchanged. */
static double ft__quant_l(const ft_toon_opts *o, double L)
{
    double d, u, lo, f, s, beta;
    if (o->levels < 2)
        return L;
    d = 100.0 / o->levels;
    u = L / d - 0.5;
    if (u <= 0.0)
        L = 0.5 * d;
    else if (u >= o->levels - 1)
        L = (o->levels - 0.5) * d;
    else {
        lo = floor(u);
        f = u - lo;
        beta = 0.5 * o->quant_sharpness * o->quant_sharpness;
        if (beta < 1e-3)
            s = f;
        else
            s = 0.5 + 0.5 * tanh(beta * (f - 0.5)) / tanh(beta * 0.5);
        L = (lo + 0.5 + s) * d;
    }
    return L < 34.0 ? 34.0 : (L > 97.0 ? 97.0 : L);
}

static void ft__toon_params_make(const ft_toon_opts *o, ft__toon_params *p)
{
    int k, ri, gi, bi, m;
    double sc = o->smooth_sigma_color, lin[32];
    float w;

    p->r = o->smooth_radius;
    p->iters = o->smooth_iters;
    for (k = -p->r; k <= p->r; k++) {
        /* spatial sigma = radius / 2 (kernel ends at 2 sigma) */
        double ss = p->r / 2.0;
        p->sk[k + p->r] = (float)exp(-0.5 * k * k / (ss * ss));
    }
    /* range kernel on luma: Tukey biweight (1 - d^2/T^2)^2, T = 2.5 sigma */
    p->range_a = (float)(1.0 / (2.5 * sc * 2.5 * sc));

    /* colour table: the centre of each 5-bit cell to CIELAB, lightness in
     * bands, chroma rounded to chroma_step and scaled by the saturation,
     * back to sRGB */
    for (k = 0; k < 32; k++)
        lin[k] = ft__srgb_lin(k * 8 + 4);
    for (ri = 0; ri < 32; ri++)
        for (gi = 0; gi < 32; gi++)
            for (bi = 0; bi < 32; bi++) {
                double R = lin[ri], G = lin[gi], B = lin[bi];
                double X = (0.4124 * R + 0.3576 * G + 0.1805 * B) / 0.95047;
                double Y = 0.2126 * R + 0.7152 * G + 0.0722 * B;
                double Z = (0.0193 * R + 0.1192 * G + 0.9505 * B) / 1.08883;
                double fx = ft__lab_f(X), fy = ft__lab_f(Y), fz = ft__lab_f(Z);
                double L = 116.0 * fy - 16.0, a = 500.0 * (fx - fy), b = 200.0 * (fy - fz);
                double rgb[3];
                uint8_t *q = p->lut + 3 * ((ri << 10) | (gi << 5) | bi);
                int c;
                if (o->chroma_step > 0.0f) {
                    a = o->chroma_step * floor(a / o->chroma_step + 0.5);
                    b = o->chroma_step * floor(b / o->chroma_step + 0.5);
                }
                a *= o->saturation;
                b *= o->saturation;
                L = ft__quant_l(o, L);
                fy = (L + 16.0) / 116.0;
                fx = fy + a / 500.0;
                fz = fy - b / 200.0;
                X = 0.95047 * ft__lab_finv(fx);
                Y = ft__lab_finv(fy);
                Z = 1.08883 * ft__lab_finv(fz);
                rgb[0] = 3.2406 * X - 1.5372 * Y - 0.4986 * Z;
                rgb[1] = -0.9689 * X + 1.8758 * Y + 0.0415 * Z;
                rgb[2] = 0.0557 * X - 0.2040 * Y + 1.0570 * Z;
                for (c = 0; c < 3; c++) {
                    double v = ft__lin_srgb(rgb[c] < 0.0 ? 0.0 : (rgb[c] > 1.0 ? 1.0 : rgb[c]));
                    q[c] = (uint8_t)floor(v + 0.5);
                }
            }

    /* lines: thresholds on (Sobel / 8)^2; the upsampled 0/255 edge mask m
     * becomes ink coverage in eighths: full from m * width >= 160, none
     * below 100 (a 1-px half-res chain gives a 2 px line without a soft
     * halo, and diagonal chains stay connected but no thicker: a thick or
     * haloed line reads as a blot, and breaks into specks along dark fills) */
    p->lines = o->line_strength > 0.0f;
    p->hi2 = o->line_threshold * o->line_threshold;
    p->lo2 = p->hi2 * o->line_sharpness * o->line_sharpness;
    for (m = 0; m < 256; m++) {
        w = ((float)m * o->line_sigma - 100.0f) / 60.0f;
        w = w < 0.0f ? 0.0f : (w > 1.0f ? 1.0f : w);
        p->ink_a[m] = (uint8_t)floorf(w * o->line_strength * 8.0f + 0.5f);
    }
    p->ink_rgb[0] = (uint8_t)(o->ink_color >> 16);
    p->ink_rgb[1] = (uint8_t)(o->ink_color >> 8);
    p->ink_rgb[2] = (uint8_t)o->ink_color;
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
    ft__free(s->gmag);
    ft__free(s->dir);
    ft__free(s->cand);
    ft__free(s->edge);
    ft__free(s->stamp);
    ft__free(s->queue);
    ft__free(s->pad);
    ft__free(s->acc);
    ft__free(s->wsum);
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

/* Make room for a window of ww x wh full-res pixels (with_half 0: only the
 * row buffers and the walk's box, for the stage cache's renders). */
static ft_status ft__scratch_reserve(ft__toon_scratch *s, int ww, int wh, int with_half)
{
    size_t hw = (size_t)(ww + 1) / 2, hh = (size_t)(wh + 1) / 2, nh, np;
    const size_t box = (2 * FT__TOON_FILL_R + 1) * (2 * FT__TOON_FILL_R + 1);
    if (!ft__mul_size(hw, hh * 3, &nh))
        return FT_ERR_TOO_LARGE;
    np = nh / 3;
    if (with_half && nh > s->cap_half) {
        if (!ft__grow((void **)&s->half_a, nh, 1) ||
            !ft__grow((void **)&s->half_b, np, 4) ||
            !ft__grow((void **)&s->fpl, np, 8 * sizeof(float)) ||
            !ft__grow((void **)&s->gmag, np, sizeof(float)) ||
            !ft__grow((void **)&s->dir, np, 1) ||
            !ft__grow((void **)&s->cand, np, 1) ||
            !ft__grow((void **)&s->edge, np, 1))
            return FT_ERR_NOMEM;
        s->cap_half = nh;
    }
    if (!s->stamp) {
        if (!ft__grow((void **)&s->stamp, box, sizeof(int)) ||
            !ft__grow((void **)&s->queue, box, sizeof(int)))
            return FT_ERR_NOMEM;
        memset(s->stamp, 0, box * sizeof(int));
        s->stamp_id = 0;
    }
    if ((size_t)ww + 2 * FT__TOON_MAX_R + 4 > s->cap_row) {
        size_t n = (size_t)ww + 2 * FT__TOON_MAX_R + 4, i;
        if (!ft__grow((void **)&s->pad, n, 3) ||
            !ft__grow((void **)&s->fpad, n, 4 * sizeof(float)) ||
            !ft__grow((void **)&s->acc, n, 3 * sizeof(int32_t)) ||
            !ft__grow((void **)&s->wsum, n, sizeof(int32_t)) ||
            !ft__grow((void **)&s->ink, n, sizeof(uint16_t)) ||
            !ft__grow((void **)&s->vt, n, 4 * sizeof(uint16_t)) ||
            !ft__grow((void **)&s->hrow, n, sizeof(uint16_t)) ||
            !ft__grow((void **)&s->orow, n, 4))
            return FT_ERR_NOMEM;
        for (i = 0; i < n; i++)
            s->ink[i] = 256;
        s->cap_row = n;
    }
    return FT_OK;
}

/* ------------------------------------------------------------------------ */
/* Stages                                                                    */
/* ------------------------------------------------------------------------ */

static inline int ft__luma(int r, int g, int b)
{
    return (77 * r + 150 * g + 29 * b + 128) >> 8;
}

/* A box of half-res pixels, [x0, x1) x [y0, y1): where a stage is
 * computed. Every stage below computes its output over a box b of the
 * hw x hh half-res window (clamping its taps at the window's edges, never at
 * b's), so a box gives the same values there as the whole window does. */
typedef struct ft__box {
    int x0, y0, x1, y1;
} ft__box;

/* b grown by gx columns and gy rows on each side, inside hw x hh. */
static ft__box ft__box_grow(ft__box b, int gx, int gy, int hw, int hh)
{
    b.x0 = b.x0 - gx < 0 ? 0 : b.x0 - gx;
    b.y0 = b.y0 - gy < 0 ? 0 : b.y0 - gy;
    b.x1 = b.x1 + gx > hw ? hw : b.x1 + gx;
    b.y1 = b.y1 + gy > hh ? hh : b.y1 + gy;
    return b;
}

/* Grow the box *acc (empty when x0 >= x1) to hold pixel (x, y). */
static inline void ft__box_add(ft__box *acc, int x, int y)
{
    if (acc->x0 >= acc->x1) {
        acc->x0 = x;
        acc->y0 = y;
        acc->x1 = x + 1;
        acc->y1 = y + 1;
        return;
    }
    acc->x0 = x < acc->x0 ? x : acc->x0;
    acc->y0 = y < acc->y0 ? y : acc->y0;
    acc->x1 = x + 1 > acc->x1 ? x + 1 : acc->x1;
    acc->y1 = y + 1 > acc->y1 ? y + 1 : acc->y1;
}

/* 2x2 box downsampling of the window into half (hw x hh x 3), over b. */
static void ft__downsample(const ft_image *src, int wx0, int wy0, int ww, int wh,
                           uint8_t *half, int hw, const ft__box *bx)
{
    int i, j;
    int xl = wx0 + ww - 1, yl = wy0 + wh - 1;
    for (j = bx->y0; j < bx->y1; j++) {
        int y0 = wy0 + 2 * j, y1 = y0 + 1 > yl ? yl : y0 + 1;
        uint8_t *o = half + (size_t)j * hw * 3;
        const uint8_t *r0 = src->data + (ptrdiff_t)y0 * src->stride;
        const uint8_t *r1 = src->data + (ptrdiff_t)y1 * src->stride;
        int ch = src->channels;
        for (i = bx->x0; i < bx->x1; i++) {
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

/* Horizontal pass, planes in[0..3] -> out[0..3] (hw x hh), over b. */
static void ft__bilateral_h(const ft__toon_params *p, ft__toon_scratch *s,
                            float *const *in, float *const *out, int hw,
                            const ft__box *b)
{
    int r = p->r, y, k, c, n = b->x1 - b->x0, stride = n + 2 * r;
    int xs = b->x0 - r, xe = b->x1 + r, m0, m1;
    const float *tp[4][2 * FT__TOON_MAX_R + 1];
    if (n <= 0)
        return;
    for (c = 0; c < 4; c++)
        for (k = 0; k <= 2 * r; k++)
            tp[c][k] = s->fpad + (size_t)c * stride + k;
    /* the padded row: columns xs .. xe-1, clamped to the window */
    m0 = xs < 0 ? 0 : xs;
    m1 = xe > hw ? hw : xe;
    for (y = b->y0; y < b->y1; y++) {
        size_t o = (size_t)y * hw;
        for (c = 0; c < 4; c++) {
            const float *row = in[c] + o;
            float *pad = s->fpad + (size_t)c * stride;
            for (k = 0; k < m0 - xs; k++)
                pad[k] = row[0];
            memcpy(pad + k, row + m0, (size_t)(m1 - m0) * sizeof(float));
            for (k += m1 - m0; k < stride; k++)
                pad[k] = row[hw - 1];
        }
        o += (size_t)b->x0;
        ft__bil_row(p, tp[0], tp[1], tp[2], tp[3], in[3] + o, n, out[0] + o,
                    out[1] + o, out[2] + o, out[3] + o);
    }
}

/* Vertical pass, planes in -> out, over b. */
static void ft__bilateral_v(const ft__toon_params *p, float *const *in,
                            float *const *out, int hw, int hh, const ft__box *b)
{
    int r = p->r, y, k, c, n = b->x1 - b->x0;
    const float *tp[4][2 * FT__TOON_MAX_R + 1];
    if (n <= 0)
        return;
    for (y = b->y0; y < b->y1; y++) {
        size_t o = (size_t)y * hw + (size_t)b->x0;
        for (k = -r; k <= r; k++) {
            size_t ro = (size_t)ft__clampi(y + k, 0, hh - 1) * hw + (size_t)b->x0;
            for (c = 0; c < 4; c++)
                tp[c][k + r] = in[c] + ro;
        }
        ft__bil_row(p, tp[0], tp[1], tp[2], tp[3], in[3] + o, n, out[0] + o,
                    out[1] + o, out[2] + o, out[3] + o);
    }
}

/* Interleaved 8-bit half-res image (hw per row) <-> float planes R, G, B,
 * Y, over b. */
static void ft__to_planes(const uint8_t *half, int hw, const ft__box *b, float *const *pl)
{
    int x, y;
    for (y = b->y0; y < b->y1; y++)
        for (x = b->x0; x < b->x1; x++) {
            size_t i = (size_t)y * hw + x;
            float r = half[3 * i], g = half[3 * i + 1], bl = half[3 * i + 2];
            pl[0][i] = r;
            pl[1][i] = g;
            pl[2][i] = bl;
            pl[3][i] = (0.299f * r + 0.587f * g) + 0.114f * bl;
        }
}

/* The smoothed planes -> the first three 8-bit planes of `planes` (np
 * pixels each; the 4th, the edge mask, is written by ft__edges), over b;
 * chg (or NULL) grows to hold every pixel whose value changed. */
static void ft__from_planes(float *const *pl, int hw, size_t np, const ft__box *b,
                            uint8_t *planes, ft__box *chg)
{
    int x, y, c;
    for (c = 0; c < 3; c++)
        for (y = b->y0; y < b->y1; y++)
            for (x = b->x0; x < b->x1; x++) {
                size_t i = (size_t)y * hw + x;
                float v = pl[c][i] + 0.5f;
                uint8_t q = (uint8_t)(v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v));
                if (chg && planes[np * c + i] != q)
                    ft__box_add(chg, x, y);
                planes[np * c + i] = q;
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

/* Line art on the smoothed half-res luma Y (hw x hh, clamped at the window
 * edge): Sobel gradient (/8: luma levels per half-res pixel), non-maximum
 * suppression across the edge, candidates at >= lo (weak) and >= hi
 * (strong); then an edge pixel is kept (255 in the 4th plane of `out`)
 * when a breadth-first walk over 8-connected candidates inside the box of
 * radius FILL_R around it finds a strong pixel and at least MIN_FRAG
 * pixels: a bounded hysteresis that also drops short fragments and keeps
 * every output pixel a function of a finite neighbourhood. */
static void ft__edges(const ft__toon_params *p, ft__toon_scratch *s,
                      const float *Y, int hw, int hh, const ft__edge_bufs *eb,
                      const ft__box *bg, const ft__box *bc, const ft__box *be,
                      uint8_t *out, ft__box *chg)
{
    const int R = FT__TOON_FILL_R, side = 2 * R + 1;
    float *gmag = eb->gmag;
    uint8_t *dir = eb->dir, *cand = eb->cand;
    ft__box cc = {0, 0, 0, 0}, walk;
    int x, y;
    for (y = bg->y0; y < bg->y1; y++) {
        const float *u = Y + (size_t)ft__clampi(y - 1, 0, hh - 1) * hw;
        const float *c = Y + (size_t)y * hw;
        const float *d = Y + (size_t)ft__clampi(y + 1, 0, hh - 1) * hw;
        for (x = bg->x0; x < bg->x1; x++) {
            int xl = x > 0 ? x - 1 : 0, xr = x + 1 < hw ? x + 1 : hw - 1;
            float gx = ((u[xr] + 2.0f * c[xr]) + d[xr]) - ((u[xl] + 2.0f * c[xl]) + d[xl]);
            float gy = ((d[xl] + 2.0f * d[x]) + d[xr]) - ((u[xl] + 2.0f * u[x]) + u[xr]);
            float ax, ay;
            size_t o = (size_t)y * hw + x;
            gx *= 0.125f;
            gy *= 0.125f;
            gmag[o] = gx * gx + gy * gy;
            ax = fabsf(gx);
            ay = fabsf(gy);
            dir[o] = (uint8_t)(ay <= 0.41421356f * ax   ? 0
                                  : ax <= 0.41421356f * ay ? 2
                                  : (gx > 0.0f) == (gy > 0.0f) ? 1
                                                               : 3);
        }
    }
    for (y = bc->y0; y < bc->y1; y++)
        for (x = bc->x0; x < bc->x1; x++) {
            size_t o = (size_t)y * hw + x;
            float m = gmag[o], m1, m2;
            int dx = 1, dy = 0;
            uint8_t nc;
            if (m < p->lo2) {
                if (!be && cand[o])
                    ft__box_add(&cc, x, y);
                cand[o] = 0;
                continue;
            }
            switch (dir[o]) {
            case 0: dx = 1; dy = 0; break;
            case 1: dx = 1; dy = 1; break;
            case 2: dx = 0; dy = 1; break;
            default: dx = 1; dy = -1; break;
            }
            m1 = gmag[(size_t)ft__clampi(y + dy, 0, hh - 1) * hw + ft__clampi(x + dx, 0, hw - 1)];
            m2 = gmag[(size_t)ft__clampi(y - dy, 0, hh - 1) * hw + ft__clampi(x - dx, 0, hw - 1)];
            nc = (uint8_t)(m > m1 && m >= m2 ? (m >= p->hi2 ? 2 : 1) : 0);
            if (!be && cand[o] != nc)
                ft__box_add(&cc, x, y);
            cand[o] = nc;
        }
    /* be NULL: the walks only where a changed candidate is in reach */
    if (!be) {
        if (cc.x0 >= cc.x1)
            return;
        walk = ft__box_grow(cc, R, R, hw, hh);
        be = &walk;
    }
    for (y = be->y0; y < be->y1; y++)
        for (x = be->x0; x < be->x1; x++) {
            size_t o = (size_t)y * hw + x;
            int head = 0, tail = 0, count = 0, strong = 0, id, lx0, lx1, ly0, ly1;
            ptrdiff_t cbo;
            if (!cand[o]) {
                if (chg && out[o])
                    ft__box_add(chg, x, y);
                out[o] = 0;
                continue;
            }
            if (++s->stamp_id == 0x7FFFFFFF) {
                memset(s->stamp, 0, (size_t)side * side * sizeof(int));
                s->stamp_id = 1;
            }
            id = s->stamp_id;
            s->stamp[R * side + R] = id;
            s->queue[tail++] = R * side + R;
            /* the walk's box: inside the radius and inside the window */
            lx0 = x < R ? R - x : 0;
            lx1 = hw - x + R < side ? hw - x + R : side;
            ly0 = y < R ? R - y : 0;
            ly1 = hh - y + R < side ? hh - y + R : side;
            cbo = (ptrdiff_t)(y - R) * hw + (x - R);
            while (head < tail && !(count >= FT__TOON_MIN_FRAG && strong)) {
                int q = s->queue[head++], qx = q % side, qy = q / side, k;
                count++;
                strong |= cand[cbo + (ptrdiff_t)qy * hw + qx] == 2;
                for (k = 0; k < 8; k++) {
                    static const int8_t ox[8] = {-1, 0, 1, -1, 1, -1, 0, 1};
                    static const int8_t oy[8] = {-1, -1, -1, 0, 0, 1, 1, 1};
                    int nx = qx + ox[k], ny = qy + oy[k];
                    if (nx < lx0 || nx >= lx1 || ny < ly0 || ny >= ly1 ||
                        s->stamp[ny * side + nx] == id ||
                        !cand[cbo + (ptrdiff_t)ny * hw + nx])
                        continue;
                    s->stamp[ny * side + nx] = id;
                    s->queue[tail++] = ny * side + nx;
                }
            }
            head = count >= FT__TOON_MIN_FRAG && strong ? 255 : 0;
            if (chg && out[o] != head)
                ft__box_add(chg, x, y);
            out[o] = (uint8_t)head;
        }
}

/* The flat layer's output over the region [rx0, rx1) x [ry0, ry1) of dst
 * from the half-res planes of the window at (wx0, wy0) (hw x hh; planes: 3
 * smoothed colour planes and the edge mask, np = hw * hh each): bilinear x2
 * upsampling, the palette colour and the ink; fill / inkm (or NULL) get the
 * palette colours and ink coverage. */
static void ft__compose(const ft_image *src, ft_image *dst, const ft__toon_params *p,
                        ft__toon_scratch *s, const uint8_t *planes, int hw, int hh,
                        int wx0, int wy0, int rx0, int ry0, int rx1, int ry1,
                        uint8_t *fill, uint8_t *inkm)
{
    int W = src->width, x, y, c, ch = src->channels, nplanes = p->lines ? 4 : 3;
    size_t np = (size_t)hw * hh;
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
        {
            int lxs = rx0 - wx0, n = rx1 - rx0, ia = lxs >> 1;
            int K = ((lxs + n - 1) >> 1) - ia + 1, k;
            size_t cap = s->cap_row;
            uint8_t *o[4];
            for (c = 0; c < nplanes; c++) {
                const uint8_t *qa = planes + np * c + (size_t)ja * hw;
                const uint8_t *qb = planes + np * c + (size_t)jb * hw;
                uint16_t *vt = s->vt + cap * c;
                /* vertical taps (3/4 + 1/4, x4) of columns ia-1 .. ia+K,
                 * clamped to the window */
                int kin = hw - (ia - 1) < K + 2 ? hw - (ia - 1) : K + 2;
                k = 0;
                if (ia - 1 < 0) {   /* column -1: clamped to 0 */
                    vt[0] = (uint16_t)(wa * qa[0] + wb * qb[0]);
                    k = 1;
                }
#ifdef __SSE2__
                {
                    const __m128i z = _mm_setzero_si128();
                    const __m128i va = _mm_set1_epi16((short)wa), vb = _mm_set1_epi16((short)wb);
                    for (; k + 8 <= kin; k += 8) {
                        __m128i a = _mm_loadl_epi64((const __m128i *)(qa + ia - 1 + k));
                        __m128i b = _mm_loadl_epi64((const __m128i *)(qb + ia - 1 + k));
                        a = _mm_mullo_epi16(_mm_unpacklo_epi8(a, z), va);
                        b = _mm_mullo_epi16(_mm_unpacklo_epi8(b, z), vb);
                        _mm_storeu_si128((__m128i *)(vt + k), _mm_add_epi16(a, b));
                    }
                }
#endif
                for (; k < kin; k++)
                    vt[k] = (uint16_t)(wa * qa[ia - 1 + k] + wb * qb[ia - 1 + k]);
                for (; k < K + 2; k++)   /* past the window's last column */
                    vt[k] = (uint16_t)(wa * qa[hw - 1] + wb * qb[hw - 1]);
                o[c] = s->orow + cap * c;
                ft__upsample_row(vt, K, lxs & 1, s->ink, n, s->hrow, o[c]);
            }
            /* palette colour of the smooth colour, then the ink */
            {
                uint8_t *frow = fill ? fill + ((size_t)y * W + rx0) * 3 : NULL;
                uint8_t *krow = fill ? inkm + (size_t)y * W + rx0 : NULL;
                const uint8_t *o0 = o[0], *o1 = o[1], *o2 = o[2], *o3 = o[3];
                uint8_t *t = d + (ptrdiff_t)rx0 * ch;
                for (x = 0; x < n; x++, t += ch) {
                    const uint8_t *q = p->lut + 3 * (((o0[x] >> 3) << 10) |
                                                     ((o1[x] >> 3) << 5) | (o2[x] >> 3));
                    int a = p->lines ? p->ink_a[o3[x]] : 0;
                    uint8_t v[3];
                    if (!a) {
                        v[0] = q[0];
                        v[1] = q[1];
                        v[2] = q[2];
                    } else {
                        for (c = 0; c < 3; c++)
                            v[c] = (uint8_t)((q[c] * (8 - a) + p->ink_rgb[c] * a + 4) >> 3);
                    }
                    if (frow) {
                        frow[3 * x] = q[0];
                        frow[3 * x + 1] = q[1];
                        frow[3 * x + 2] = q[2];
                        krow[x] = (uint8_t)a;
                    }
                    if (ch == 1) {
                        t[0] = (uint8_t)ft__luma(v[0], v[1], v[2]);
                    } else {
                        t[0] = v[0];
                        t[1] = v[1];
                        t[2] = v[2];
                        if (ch == 4)
                            t[3] = srow[(ptrdiff_t)(rx0 + x) * 4 + 3];
                    }
                }
            }
        }
    }
}

/* Render dst over the region [rx0, rx1) x [ry0, ry1) from a window around
 * it (the region grown by the support): every stage over the whole window. */
static ft_status ft__render_region(const ft_image *src, ft_image *dst,
                                   const ft__toon_params *p,
                                   ft__toon_scratch *s, int rx0, int ry0,
                                   int rx1, int ry1, uint8_t *fill, uint8_t *inkm)
{
    int W = src->width, H = src->height, A = p->support + 1;
    int wx0, wy0, wx1, wy1, ww, wh, hw, hh, it, c;
    size_t np;
    float *pa[4], *pb[4];
    ft__box all;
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
    st = ft__scratch_reserve(s, ww, wh, 1);
    if (st != FT_OK)
        return st;
    np = (size_t)hw * hh;
    all.x0 = all.y0 = 0;
    all.x1 = hw;
    all.y1 = hh;

    /* colour: downsample, smooth; lines from the smoothed luma */
    ft__downsample(src, wx0, wy0, ww, wh, s->half_a, hw, &all);
    for (c = 0; c < 4; c++) {
        pa[c] = s->fpl + np * c;
        pb[c] = s->fpl + np * (4 + c);
    }
    ft__to_planes(s->half_a, hw, &all, pa);
    for (it = 0; it < p->iters; it++) {
        ft__bilateral_h(p, s, pa, pb, hw, &all);
        ft__bilateral_v(p, pb, pa, hw, hh, &all);
    }
    ft__from_planes(pa, hw, np, &all, s->half_b, NULL);
    if (p->lines) {
        ft__edge_bufs eb = {s->gmag, s->dir, s->cand};
        ft__edges(p, s, pa[3], hw, hh, &eb, &all, &all, &all, s->half_b + 3 * np, NULL);
    }
    ft__compose(src, dst, p, s, s->half_b, hw, hh, wx0, wy0, rx0, ry0, rx1, ry1, fill,
                inkm);
    return FT_OK;
}

static void ft__stages_free(ft__toon_stages *g)
{
    if (!g)
        return;
    ft__free(g->half);
    ft__free(g->pl);
    ft__free(g->planes);
    ft__free(g->eb.gmag);
    ft__free(g->eb.dir);
    ft__free(g->eb.cand);
    ft__free(g);
}

/* A stage cache for W x H frames; NULL when the frames are larger than
 * FT__TOON_STAGE_MAX or out of memory (the renders then use windows). */
static ft__toon_stages *ft__stages_new(const ft__toon_params *p, int W, int H)
{
    ft__toon_stages *g;
    size_t np, sets = 1 + 2 * (size_t)p->iters;
    if ((long)W * H > FT__TOON_STAGE_MAX)
        return NULL;
    g = ft__calloc(1, sizeof *g);
    if (!g)
        return NULL;
    g->hw = (W + 1) / 2;
    g->hh = (H + 1) / 2;
    np = (size_t)g->hw * g->hh;
    g->half = ft__alloc_array(np, 3);
    g->pl = ft__alloc_array(np * sets, 4 * sizeof(float));
    g->planes = ft__alloc_array(np, 4);
    g->eb.gmag = ft__alloc_array(np, sizeof(float));
    g->eb.dir = ft__alloc_array(np, 1);
    g->eb.cand = ft__alloc_array(np, 1);
    if (!g->half || !g->pl || !g->planes || !g->eb.gmag || !g->eb.dir || !g->eb.cand) {
        ft__stages_free(g);
        return NULL;
    }
    return g;
}

/* Recompute the cached stages of frame src over what a change of the
 * downsampling inside the half-res box d can reach: each stage over its
 * input's box grown by its own support (the bilateral passes by r along
 * their axis, the Sobel and the non-maximum suppression by 1), the walks
 * around the candidates that changed (by FILL_R). full: every stage over
 * everything (a first frame). *changed: the box of the 8-bit planes that
 * changed (empty, x0 >= x1, when none did). */
static void ft__stages_update(const ft__toon_params *p, ft__toon_scratch *s,
                              ft__toon_stages *g, const ft_image *src, ft__box d, int full,
                              ft__box *changed)
{
    ft__box chg = {0, 0, 0, 0};
    int hw = g->hw, hh = g->hh, it, c;
    size_t np = (size_t)hw * hh;
    float *in[4], *o[4];
    ft__downsample(src, 0, 0, src->width, src->height, g->half, hw, &d);
    for (c = 0; c < 4; c++)
        in[c] = g->pl + np * c;
    ft__to_planes(g->half, hw, &d, in);
    for (it = 0; it < 2 * p->iters; it++) {
        for (c = 0; c < 4; c++)
            o[c] = g->pl + np * (4 * (size_t)(it + 1) + c);
        if (it & 1) {
            d = ft__box_grow(d, 0, p->r, hw, hh);
            ft__bilateral_v(p, in, o, hw, hh, &d);
        } else {
            d = ft__box_grow(d, p->r, 0, hw, hh);
            ft__bilateral_h(p, s, in, o, hw, &d);
        }
        for (c = 0; c < 4; c++)
            in[c] = o[c];
    }
    ft__from_planes(in, hw, np, &d, g->planes, full ? NULL : &chg);
    if (p->lines) {
        ft__box bg = ft__box_grow(d, 1, 1, hw, hh), bc = ft__box_grow(bg, 1, 1, hw, hh);
        ft__box be = ft__box_grow(bc, FT__TOON_FILL_R, FT__TOON_FILL_R, hw, hh);
        ft__edges(p, s, in[3], hw, hh, &g->eb, &bg, &bc, full ? &be : NULL,
                  g->planes + 3 * np, full ? NULL : &chg);
    }
    *changed = full ? d : chg;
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

static ft_status ft__toon_apply_impl(const ft_image *src, const ft_toon_opts *opts,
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
                           src->height, NULL, NULL);
    ft_toon_destroy(t);
    return st;
}

ft_status ft_toon_apply(const ft_image *src, const ft_toon_opts *opts,
                        ft_image *dst)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(src) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__fail_new(ft__toon_apply_impl(src, opts, dst), seq);
}

/* ------------------------------------------------------------------------ */
/* Renderer with a frame cache                                               */
/* ------------------------------------------------------------------------ */

static ft_status ft__toon_create_impl(const ft_toon_opts *opts, ft_toon **out)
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

ft_status ft_toon_create(const ft_toon_opts *opts, ft_toon **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__toon_create_impl(opts, out), seq);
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
    ft__stages_free(t->stages);
    ft__free(t->prev_in);
    ft__free(t->prev_out);
    ft__free(t->fill);
    ft__free(t->inkm);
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

static ft_status ft__toon_render_impl(ft_toon *t, const ft_image *src, ft_image *dst)
{
    int W, H, ch, tw, th, tx, ty, y, any = 0;
    int bx0 = 0, by0 = 0, bx1 = 0, by1 = 0, dil;
    size_t row, n;
    ft__toon_stages *g;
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
        uint8_t *f = ft__alloc_array((size_t)W * H, 3), *k = ft__alloc_array((size_t)W * H, 1);
        if (!a || !b || !f || !k) {
            ft__free(a);
            ft__free(b);
            ft__free(f);
            ft__free(k);
            return FT_ERR_NOMEM;
        }
        /* the stage cache: the last one when it fits, else a new one */
        g = t->stages && t->stages->hw == (W + 1) / 2 && t->stages->hh == (H + 1) / 2
                ? t->stages
                : ft__stages_new(t->params, W, H);
        if (g != t->stages) {
            ft__stages_free(t->stages);
            t->stages = g;
        }
        if (g) {
            ft__box all = {0, 0, g->hw, g->hh}, changed;
            st = ft__scratch_reserve(&t->scratch, W, H, 0);
            if (st == FT_OK) {
                ft__stages_update(t->params, &t->scratch, g, src, all, 1, &changed);
                ft__compose(src, dst, t->params, &t->scratch, g->planes, g->hw, g->hh, 0, 0,
                            0, 0, W, H, f, k);
            }
        } else {
            st = ft__render_region(src, dst, t->params, &t->scratch, 0, 0, W, H, f, k);
        }
        if (st != FT_OK) {
            ft__free(a);
            ft__free(b);
            ft__free(f);
            ft__free(k);
            return st;
        }
        ft__free(t->prev_in);
        ft__free(t->prev_out);
        ft__free(t->fill);
        ft__free(t->inkm);
        t->prev_in = a;
        t->prev_out = b;
        t->fill = f;
        t->inkm = k;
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
    if (t->stages) {
        /* the changed tiles' half-res pixels through the cached stages;
         * the output over what the changed planes reach through the x2
         * upsampling (a full-res pixel reads half-res pixels x/2 - 1 ..
         * x/2 + 1) */
        ft__box d, ch_box;
        int ox0, oy0, ox1, oy1;
        g = t->stages;
        d.x0 = bx0 >> 1;
        d.y0 = by0 >> 1;
        d.x1 = ((bx1 - 1) >> 1) + 1;
        d.y1 = ((by1 - 1) >> 1) + 1;
        ft__stages_update(t->params, &t->scratch, g, src, d, 0, &ch_box);
        ox0 = oy0 = ox1 = oy1 = 0;   /* empty: the planes came out as they were */
        if (ch_box.x0 < ch_box.x1) {
            ox0 = 2 * ch_box.x0 - 2 < 0 ? 0 : 2 * ch_box.x0 - 2;
            oy0 = 2 * ch_box.y0 - 2 < 0 ? 0 : 2 * ch_box.y0 - 2;
            ox1 = 2 * ch_box.x1 + 2 > W ? W : 2 * ch_box.x1 + 2;
            oy1 = 2 * ch_box.y1 + 2 > H ? H : 2 * ch_box.y1 + 2;
        }
        if (ch == 4) {   /* the output's alpha is the input's: the changed tiles too */
            if (ox1 <= ox0) {
                ox0 = bx0;
                oy0 = by0;
                ox1 = bx1;
                oy1 = by1;
            } else {
                ox0 = ox0 < bx0 ? ox0 : bx0;
                oy0 = oy0 < by0 ? oy0 : by0;
                ox1 = ox1 > bx1 ? ox1 : bx1;
                oy1 = oy1 > by1 ? oy1 : by1;
            }
        }
        if (ox1 > ox0)
            ft__compose(src, dst, t->params, &t->scratch, g->planes, g->hw, g->hh, 0, 0, ox0,
                        oy0, ox1, oy1, t->fill, t->inkm);
        t->last_pixels = (long)(ox1 - ox0) * (oy1 - oy0);
        for (y = by0; y < by1; y++)
            memcpy(t->prev_in + row * y + (size_t)bx0 * ch,
                   src->data + (ptrdiff_t)y * src->stride + (ptrdiff_t)bx0 * ch,
                   (size_t)(bx1 - bx0) * ch);
        for (y = oy0; y < oy1; y++)
            memcpy(t->prev_out + row * y + (size_t)ox0 * ch,
                   dst->data + (ptrdiff_t)y * dst->stride + (ptrdiff_t)ox0 * ch,
                   (size_t)(ox1 - ox0) * ch);
        return FT_OK;
    }
    dil = t->params->support;
    bx0 = bx0 - dil < 0 ? 0 : bx0 - dil;
    by0 = by0 - dil < 0 ? 0 : by0 - dil;
    bx1 = bx1 + dil > W ? W : bx1 + dil;
    by1 = by1 + dil > H ? H : by1 + dil;
    st = ft__render_region(src, dst, t->params, &t->scratch, bx0, by0, bx1, by1, t->fill,
                           t->inkm);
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

ft_status ft_toon_render(ft_toon *t, const ft_image *src, ft_image *dst)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__toon_render_impl(t, src, dst), seq);
}


static ft_status ft__toon_render_face_impl(ft_toon *t, const ft_image *src,
                              const ft_landmarks *moved, const float *eye_open,
                              ft_image *dst)
{
    ft_status st;
    if (!t || !moved || !dst || (dst->channels != 3 && dst->channels != 4))
        return FT_ERR_INVALID_ARG;
    st = ft_toon_render(t, src, dst);
    if (st != FT_OK)
        return st;
    return ft__toon_draw_face(&t->opts, moved, eye_open, dst, t->fill, t->inkm);
}

ft_status ft_toon_render_face(ft_toon *t, const ft_image *src,
                              const ft_landmarks *moved, const float *eye_open,
                              ft_image *dst)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__toon_render_face_impl(t, src, moved, eye_open, dst), seq);
}
