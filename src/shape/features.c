/* Geometry helpers, the normalised face crop + pyramid, and the profile
 * descriptors. Training and fitting both go through these functions, so
 * what is measured at fit time is exactly what was modelled. */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <string.h>

#include "shape_internal.h"

/* The AVX2 kernels here (grey conversion, crop sampling, a level's
 * gradient histograms, the descriptor and the Mahalanobis distance) run
 * where the CPU has AVX2 + FMA and the sizes allow (8 bins, lengths a
 * multiple of 8), the portable code elsewhere; the two differ only in float
 * rounding (tests/test_shape_kernels.c). The CPU is asked once: ft__kern()
 * is the table of the kernels it runs, filled on first use (NULL entries:
 * the portable code). */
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
} ft__shape_kernels;

static const ft__shape_kernels *ft__kern(void);
#ifdef FT__AVX2
__attribute__((target("avx2,fma"))) static inline float ft__hsum8(__m256 v)
{
    __m128 s = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
    s = _mm_add_ps(s, _mm_movehl_ps(s, s));
    s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 1));
    return _mm_cvtss_f32(s);
}

#endif

/* eyes W1 > brows W2 > contour W3 > mouth W4, nose W5 (DESIGN.md 1). */
const float ft__default_weights[5] = {1.0f, 0.6f, 0.3f, 0.25f, 0.2f};

int ft_shape_component(int i)
{
    if (i < 0 || i >= FT__SM_NPTS)
        return -1;
    if (i <= 16)
        return FT_COMP_CONTOUR;
    if (i <= 26)
        return FT_COMP_BROWS;
    if (i <= 35)
        return FT_COMP_NOSE;
    if (i <= 47)
        return FT_COMP_EYES;
    return FT_COMP_MOUTH;
}

int ft_shape_mirror_index(int i)
{
    static const signed char mirror[FT__SM_NPTS] = {
        16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0, /* jaw */
        26, 25, 24, 23, 22, 21, 20, 19, 18, 17,                   /* brows */
        27, 28, 29, 30, 35, 34, 33, 32, 31,                       /* nose */
        45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40,           /* eyes */
        54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55,           /* outer lip */
        64, 63, 62, 61, 60, 67, 66, 65};                          /* inner lip */
    if (i < 0 || i >= FT__SM_NPTS)
        return -1;
    return mirror[i];
}

ft__sim ft__sim_inverse(const ft__sim *t)
{
    ft__sim r;
    double d = t->a * t->a + t->b * t->b;
    if (d <= 0) {
        r.a = 1; r.b = 0; r.tx = 0; r.ty = 0;
        return r;
    }
    r.a = t->a / d;
    r.b = -t->b / d;
    r.tx = -(r.a * t->tx - r.b * t->ty);
    r.ty = -(r.b * t->tx + r.a * t->ty);
    return r;
}

ft__sim ft__sim_compose(const ft__sim *o, const ft__sim *i)
{
    ft__sim r;
    r.a = o->a * i->a - o->b * i->b;
    r.b = o->b * i->a + o->a * i->b;
    ft__sim_apply(o, i->tx, i->ty, &r.tx, &r.ty);
    return r;
}

ft__sim ft__sim_fit(const double *src, const double *dst, const double *w,
                    int n)
{
    double sw = 0, sx = 0, sy = 0, dx = 0, dy = 0, num_a = 0, num_b = 0,
           den = 0;
    ft__sim t = {1, 0, 0, 0};
    int i;
    for (i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        sw += wi;
        sx += wi * src[2 * i];
        sy += wi * src[2 * i + 1];
        dx += wi * dst[2 * i];
        dy += wi * dst[2 * i + 1];
    }
    if (sw <= 0)
        return t;
    sx /= sw; sy /= sw; dx /= sw; dy /= sw;
    for (i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        double x = src[2 * i] - sx, y = src[2 * i + 1] - sy;
        double X = dst[2 * i] - dx, Y = dst[2 * i + 1] - dy;
        num_a += wi * (x * X + y * Y);
        num_b += wi * (x * Y - y * X);
        den += wi * (x * x + y * y);
    }
    if (den <= 0)
        return t;
    t.a = num_a / den;
    t.b = num_b / den;
    t.tx = dx - (t.a * sx - t.b * sy);
    t.ty = dy - (t.b * sx + t.a * sy);
    return t;
}

double ft__shape_normalise(double *s, double *cx, double *cy)
{
    double mx = 0, my = 0, r = 0;
    int i;
    for (i = 0; i < FT__SM_NPTS; i++) {
        mx += s[2 * i];
        my += s[2 * i + 1];
    }
    mx /= FT__SM_NPTS;
    my /= FT__SM_NPTS;
    for (i = 0; i < FT__SM_NPTS; i++) {
        s[2 * i] -= mx;
        s[2 * i + 1] -= my;
        r += s[2 * i] * s[2 * i] + s[2 * i + 1] * s[2 * i + 1];
    }
    r = sqrt(r / FT__SM_NPTS);
    if (cx) *cx = mx;
    if (cy) *cy = my;
    if (!(r > 1e-9))
        return 0;
    for (i = 0; i < FT__SM_DIM; i++)
        s[i] /= r;
    return r;
}

/* ---- crop and pyramid -------------------------------------------------- */

ft__sim ft__crop_for_shape(const ft_shape_model *m, const double *pts)
{
    double src[FT__SM_DIM], hx, hy;
    ft__sim s, t;
    int i;
    for (i = 0; i < FT__SM_DIM; i++)
        src[i] = m->mean[i];
    s = ft__sim_fit(src, pts, NULL, FT__SM_NPTS);
    /* the mean has unit RMS radius: scale |s| = shape radius in pixels */
    t.a = s.a / m->crop_scale;
    t.b = s.b / m->crop_scale;
    t.tx = 0;
    t.ty = 0;
    ft__sim_apply(&t, (m->crop_size - 1) * 0.5, (m->crop_size - 1) * 0.5, &hx, &hy);
    t.tx = s.tx - hx;
    t.ty = s.ty - hy;
    return t;
}

/* Luma of one image row's pixels x0 .. x0 + n - 1 (inside the image). */
#ifdef FT__AVX2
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
#endif

static void ft__grey_row(const ft_image *img, int x0, int y, int n, float *out)
{
    const uint8_t *p = ft_image_px(img, x0, y);
    int k = 0, c = img->channels;
    if (c < 3) {
        for (k = 0; k < n; k++)
            out[k] = p[(size_t)k * c];
        return;
    }
    if (ft__kern()->grey_row)
        k = ft__kern()->grey_row(p, c, n, out);
    for (p += (size_t)k * c; k < n; k++, p += c)
        out[k] = 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
}

ft_status ft__src_build(const ft_image *img, const ft__sim *t, int crop_size,
                        int levels, ft__src *s)
{
    double sc = hypot(t->a, t->b), xs[4], ys[4], x0, y0, x1, y1, mx, my;
    size_t total = 0, off = 0;
    int k, u, v, f, l;
    float *row;
    memset(s, 0, sizeof *s);
    if (levels < 1 || levels > FT__SM_MAX_LEVELS)
        return FT_ERR_INVALID_ARG;
    f = sc >= 2 ? (int)floor(sc) : 1;
    if (f > 64)
        f = 64;
    for (k = 0; k < 4; k++)
        ft__sim_apply(t, (k & 1) ? crop_size - 1 : 0, (k & 2) ? crop_size - 1 : 0,
                      &xs[k], &ys[k]);
    x0 = x1 = xs[0];
    y0 = y1 = ys[0];
    for (k = 1; k < 4; k++) {
        x0 = xs[k] < x0 ? xs[k] : x0;
        x1 = xs[k] > x1 ? xs[k] : x1;
        y0 = ys[k] < y0 ? ys[k] : y0;
        y1 = ys[k] > y1 ? ys[k] : y1;
    }
    mx = 0.25 * (x1 - x0) + 2 * f;
    my = 0.25 * (y1 - y0) + 2 * f;
    x0 = floor(x0 - mx);
    y0 = floor(y0 - my);
    x1 = ceil(x1 + mx);
    y1 = ceil(y1 + my);
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > img->width - 1) x1 = img->width - 1;
    if (y1 > img->height - 1) y1 = img->height - 1;
    if (x1 < x0) { x0 = x1 = (x0 < img->width - 1 ? x0 : img->width - 1); }
    if (y1 < y0) { y0 = y1 = (y0 < img->height - 1 ? y0 : img->height - 1); }
    s->n = levels;
    s->f = f;
    s->x0 = x0;
    s->y0 = y0;
    for (l = 0; l < levels; l++) {
        int pw = l ? s->w[l - 1] : (int)((x1 - x0 + 1) / f);
        int ph = l ? s->h[l - 1] : (int)((y1 - y0 + 1) / f);
        s->w[l] = l ? pw / 2 : pw;
        s->h[l] = l ? ph / 2 : ph;
        if (s->w[l] < 1) s->w[l] = 1;
        if (s->h[l] < 1) s->h[l] = 1;
        total += (size_t)s->w[l] * (size_t)s->h[l];
    }
    /* + one image row of luma */
    total += (size_t)f * (size_t)s->w[0];
    s->block = ft__alloc_array(total, sizeof(float));
    if (!s->block)
        return FT_ERR_NOMEM;
    for (l = 0; l < levels; l++) {
        s->px[l] = s->block + off;
        off += (size_t)s->w[l] * (size_t)s->h[l];
    }
    row = s->block + off;
    /* level 0: f x f box means of the image (the region lies inside it,
     * and w f, h f never run past x1, y1) */
    for (v = 0; v < s->h[0]; v++) {
        float *o = s->px[0] + (size_t)v * s->w[0];
        int j;
        if (f == 1) {
            ft__grey_row(img, (int)x0, (int)y0 + v, s->w[0], o);
            continue;
        }
        for (u = 0; u < s->w[0]; u++)
            o[u] = 0;
        for (j = 0; j < f; j++) {
            ft__grey_row(img, (int)x0, (int)y0 + v * f + j, f * s->w[0], row);
            for (u = 0; u < s->w[0]; u++) {
                const float *r = row + (size_t)u * f;
                float acc = 0;
                int i;
                for (i = 0; i < f; i++)
                    acc += r[i];
                o[u] += acc;
            }
        }
        if (f > 1)
            for (u = 0; u < s->w[0]; u++)
                o[u] *= 1.0f / (float)(f * f);
    }
    /* level l: 2 x 2 means of level l - 1 (edge clamped) */
    for (l = 1; l < levels; l++) {
        int pw = s->w[l - 1], ph = s->h[l - 1];
        for (v = 0; v < s->h[l]; v++) {
            const float *r0 = s->px[l - 1] + (size_t)(2 * v < ph ? 2 * v : ph - 1) * pw;
            const float *r1 = s->px[l - 1] + (size_t)(2 * v + 1 < ph ? 2 * v + 1 : ph - 1) * pw;
            float *o = s->px[l] + (size_t)v * s->w[l];
            for (u = 0; u < s->w[l]; u++) {
                int a = 2 * u < pw ? 2 * u : pw - 1, b = 2 * u + 1 < pw ? 2 * u + 1 : pw - 1;
                o[u] = 0.25f * (r0[a] + r0[b] + r1[a] + r1[b]);
            }
        }
    }
    return FT_OK;
}

void ft__src_free(ft__src *s)
{
    if (s) {
        ft__free(s->block);
        s->block = NULL;
    }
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

/* Separable [1 2 1]/4 blur, edge clamped: raw -> L->img (L->mag as
 * scratch). Four pixels at a time where the compiler has vector types;
 * the same operations per pixel either way. */
#if defined(__GNUC__) || defined(__clang__)
typedef float ft__bv4 __attribute__((vector_size(16)));
#define FT__BLUR_V 4
#else
#define FT__BLUR_V 1
#endif
static void ft__blur121(ft__level *L, const float *raw)
{
    const int w = L->w, h = L->h;
    int x, y;
    for (y = 0; y < h; y++) {
        const float *r = raw + (size_t)y * w;
        float *o = L->mag + (size_t)y * w;
        if (w == 1) {
            o[0] = r[0];
            continue;
        }
        o[0] = 0.75f * r[0] + 0.25f * r[1];
        x = 1;
#if FT__BLUR_V > 1
        for (; x + 4 < w; x += 4) {
            ft__bv4 a, b, c;
            memcpy(&a, r + x - 1, sizeof a);
            memcpy(&b, r + x + 1, sizeof b);
            memcpy(&c, r + x, sizeof c);
            a = 0.25f * (a + b) + 0.5f * c;
            memcpy(o + x, &a, sizeof a);
        }
#endif
        for (; x < w - 1; x++)
            o[x] = 0.25f * (r[x - 1] + r[x + 1]) + 0.5f * r[x];
        o[w - 1] = 0.25f * r[w - 2] + 0.75f * r[w - 1];
    }
    for (y = 0; y < h; y++) {
        const float *u = L->mag + (size_t)(y > 0 ? y - 1 : 0) * w;
        const float *c = L->mag + (size_t)y * w;
        const float *d = L->mag + (size_t)(y < h - 1 ? y + 1 : h - 1) * w;
        float *o = L->img + (size_t)y * w;
        x = 0;
#if FT__BLUR_V > 1
        for (; x + 4 <= w; x += 4) {
            ft__bv4 a, b, m;
            memcpy(&a, u + x, sizeof a);
            memcpy(&b, d + x, sizeof b);
            memcpy(&m, c + x, sizeof m);
            a = 0.25f * (a + b) + 0.5f * m;
            memcpy(o + x, &a, sizeof a);
        }
#endif
        for (; x < w; x++)
            o[x] = 0.25f * (u[x] + d[x]) + 0.5f * c[x];
    }
}

#ifdef FT__AVX2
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
#endif

/* Blur, gradients and cell histograms of one level from its raw image;
 * hsum is scratch for (w h + 2 w) bins floats (horizontal cell sums, one
 * row of pixel histograms, one row of running vertical sums). */
static void ft__level_derive(const ft_shape_model *m, ft__level *L,
                             const float *raw, float *hsum)
{
    ft__level_derive_ex(m, L, raw, hsum, 0);
}

void ft__level_derive_ex(const ft_shape_model *m, ft__level *L, const float *raw,
                         float *hsum, int portable)
{
    int w = L->w, h = L->h, x, y, j, k;
    /* cells for [x0, x1] x [y0, y1]; pixels up to xb, yb feed them */
    const int x0 = L->rx0, x1 = L->rx1, y0 = L->ry0, y1 = L->ry1;
    const int xb = x1 + m->patch_cell_px - 1 < w ? x1 + m->patch_cell_px - 1 : w - 1;
    const int yb = y1 + m->patch_cell_px - 1 < h ? y1 + m->patch_cell_px - 1 : h - 1;
    int nb = m->patch_bins, cp = m->patch_cell_px;
    float bins = (float)nb;
    float *rowh = hsum + (size_t)w * h * nb; /* one row of pixel histograms */
    float *acc = rowh + (size_t)w * nb;       /* w * nb running sums */
    if (nb == 8 && !portable && ft__kern()->level_derive8) {
        ft__kern()->level_derive8(m, L, raw, hsum);
        return;
    }
    ft__blur121(L, raw);
    /* gradients, orientation bins, and per row the soft pixel histograms
     * summed over cp pixels to the right (positions past the right edge
     * repeat the last pixel) */
    for (y = y0; y <= yb; y++) {
        const float *u = L->img + (size_t)(y > 0 ? y - 1 : 0) * w;
        const float *c = L->img + (size_t)y * w;
        const float *d = L->img + (size_t)(y < h - 1 ? y + 1 : h - 1) * w;
        float *out = hsum + (size_t)y * w * nb;
        float run[FT__SM_MAX_DESC];
        memset(rowh + (size_t)x0 * nb, 0, (size_t)(xb - x0 + 1) * nb * sizeof *rowh);
        for (x = x0; x <= xb; x++) {
            float mg, fr, bpos = ft__grad_bin(u, c, d, x, w, bins, &mg);
            int b0, b1;
            L->mag[(size_t)y * w + x] = mg;
            L->ori[(size_t)y * w + x] = bpos;
            b0 = (int)bpos;
            if (b0 >= nb)
                b0 = nb - 1;
            fr = bpos - (float)b0;
            b1 = b0 + 1 == nb ? 0 : b0 + 1;
            rowh[(size_t)x * nb + b0] += mg * (1 - fr);
            rowh[(size_t)x * nb + b1] += mg * fr;
        }
        for (j = 0; j < nb; j++)
            run[j] = 0;
        for (k = 0; k < cp; k++) {
            const float *src = rowh + (size_t)(x0 + k < xb ? x0 + k : xb) * nb;
            for (j = 0; j < nb; j++)
                run[j] += src[j];
        }
        for (x = x0; x <= x1; x++) {
            const float *add = rowh + (size_t)(x + cp < xb ? x + cp : xb) * nb;
            const float *sub = rowh + (size_t)x * nb;
            for (j = 0; j < nb; j++) {
                out[(size_t)x * nb + j] = run[j];
                run[j] += add[j] - sub[j];
            }
        }
    }
    /* vertical sums over cp rows downwards, row by row */
    {
        size_t rw = (size_t)w * nb, i, i0 = (size_t)x0 * nb, i1 = (size_t)(x1 + 1) * nb;
        memset(acc + i0, 0, (i1 - i0) * sizeof *acc);
        for (k = 0; k < cp; k++) {
            const float *src = hsum + (size_t)(y0 + k < yb ? y0 + k : yb) * rw;
            for (i = i0; i < i1; i++)
                acc[i] += src[i];
        }
        for (y = y0; y <= y1; y++) {
            const float *add = hsum + (size_t)(y + cp < yb ? y + cp : yb) * rw;
            const float *sub = hsum + (size_t)y * rw;
            float *out = L->cells + (size_t)y * rw;
            for (i = i0; i < i1; i++) {
                out[i] = acc[i];
                acc[i] += add[i] - sub[i];
            }
        }
    }
}

/* Bilinear samples of source level l along one crop row: source
 * coordinates (x, y) + k (dx, dy), k = 0..n-1, edge clamped. */
#ifdef FT__AVX2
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
#endif

static void ft__sample_row(const ft__src *src, int l, double x, double y,
                           double dx, double dy, int n, float *out)
{
    const float *im = src->px[l];
    const int sw = src->w[l], sh = src->h[l];
    int k = 0;
    if ((size_t)sw * (size_t)sh < ((size_t)1 << 30) && ft__kern()->sample_row) {
        /* the inside usually starts at the first pixel: the source holds
         * the crop with margins */
        k = ft__kern()->sample_row(im, sw, sh, x, y, dx, dy, n, out);
        x += k * dx;
        y += k * dy;
    }
    for (; k < n; k++, x += dx, y += dy) {
        int x0, y0, x1, y1;
        float fx, fy, top, bot;
        if (x >= 0 && y >= 0 && x < sw - 1 && y < sh - 1) {
            /* inside: truncation is floor, no clamping */
            x0 = (int)x;
            y0 = (int)y;
            fx = (float)(x - x0);
            fy = (float)(y - y0);
            x1 = x0 + 1;
            y1 = y0 + 1;
        } else if (!(x > -1e6 && x < 1e6 && y > -1e6 && y < 1e6)) {
            out[k] = 0;
            continue;
        } else {
            x0 = (int)floor(x);
            y0 = (int)floor(y);
            fx = (float)(x - x0);
            fy = (float)(y - y0);
            if (x0 < 0) { x0 = 0; fx = 0; }
            if (y0 < 0) { y0 = 0; fy = 0; }
            if (x0 >= sw - 1) { x0 = sw - 1; fx = 0; }
            if (y0 >= sh - 1) { y0 = sh - 1; fy = 0; }
            x1 = x0 + 1 < sw ? x0 + 1 : x0;
            y1 = y0 + 1 < sh ? y0 + 1 : y0;
        }
        top = im[(size_t)y0 * sw + x0] + (im[(size_t)y0 * sw + x1] - im[(size_t)y0 * sw + x0]) * fx;
        bot = im[(size_t)y1 * sw + x0] + (im[(size_t)y1 * sw + x1] - im[(size_t)y1 * sw + x0]) * fx;
        out[k] = top + (bot - top) * fy;
    }
}

ft_status ft__pyr_build(const ft_shape_model *m, const ft__src *src,
                        const ft__sim *t, int flip, int lo, int hi,
                        const int *roi, ft__pyr *p)
{
    int n = m->n_levels, C = m->crop_size, nb = m->patch_bins, l, y;
    size_t total = 0, off = 0, need;
    float *raw, *scratch;
    memset(p, 0, sizeof *p);
    if (hi > n - 1)
        hi = n - 1;
    if (lo < 0)
        lo = 0;
    if (hi >= src->n)
        return FT_ERR_INVALID_ARG;
    for (l = lo; l <= hi; l++) {
        int s = C >> l;
        total += (size_t)s * (size_t)s * (3 + (size_t)nb);
    }
    /* raw level + horizontal cell sums of the largest derived level + one
     * row of pixel histograms + one row of vertical sums */
    need = (size_t)(C >> lo) * (size_t)(C >> lo) * (1 + (size_t)nb) +
           2 * (size_t)(C >> lo) * nb;
    p->block = ft__alloc_array(total + need, sizeof(float));
    if (!p->block)
        return FT_ERR_NOMEM;
    p->n = n;
    for (l = 0; l < n; l++) {
        int s = C >> l;
        size_t np = (size_t)s * (size_t)s;
        p->lv[l].w = s;
        p->lv[l].h = s;
        p->lv[l].rx0 = p->lv[l].ry0 = 0;
        p->lv[l].rx1 = p->lv[l].ry1 = s - 1;
        if (roi && l == lo) {
            p->lv[l].rx0 = ft__clampi(roi[0], 0, s - 1);
            p->lv[l].ry0 = ft__clampi(roi[1], 0, s - 1);
            p->lv[l].rx1 = ft__clampi(roi[2], p->lv[l].rx0, s - 1);
            p->lv[l].ry1 = ft__clampi(roi[3], p->lv[l].ry0, s - 1);
        }
        if (l < lo || l > hi)
            continue;
        p->lv[l].img = p->block + off; off += np;
        p->lv[l].mag = p->block + off; off += np;
        p->lv[l].ori = p->block + off; off += np;
        p->lv[l].cells = p->block + off; off += np * (size_t)nb;
    }
    raw = p->block + off;
    off += (size_t)(C >> lo) * (size_t)(C >> lo);
    scratch = p->block + off;
    for (l = lo; l <= hi; l++) {
        /* level l >= 1 is the 2 x 2 mean of a level l - 1 crop sampled from
         * source level l - 1; level 0 samples source level 0. Level-j pixel
         * (x, y) is level-0 crop point ((x + .5) 2^j - .5, ..) (mirrored:
         * x -> C - 1 - x), image point t(.), and source level-j point
         * (. - x0 - (F - 1) / 2) / F with F = f 2^j. */
        const int mean2 = l > 0; /* a 2 x 2 mean of a finer crop */
        int w = C >> l, j = mean2 ? l - 1 : 0, ws = C >> j, sl = 1 << j, x;
        double F = (double)src->f * sl, inv = 1.0 / F;
        double ox = src->x0 + 0.5 * (F - 1), oy = src->y0 + 0.5 * (F - 1);
        double a = t->a * sl * inv, b = t->b * sl * inv;
        for (y = 0; y < w; y++) {
            int r, nr = mean2 ? 2 : 1;
            for (r = 0; r < nr; r++) {
                /* mean2: two rows of the finer crop into scratch */
                int yy = mean2 ? 2 * y + r : y;
                double sx, sy, X0 = flip ? C - 1 - (0.5 * sl - 0.5) : 0.5 * sl - 0.5;
                ft__sim_apply(t, X0, (yy + 0.5) * sl - 0.5, &sx, &sy);
                ft__sample_row(src, j, (sx - ox) * inv, (sy - oy) * inv,
                               flip ? -a : a, flip ? -b : b, ws,
                               mean2 ? scratch + (size_t)r * ws : raw + (size_t)y * ws);
            }
            if (mean2) {
                const float *fine = scratch;
                for (x = 0; x < w; x++)
                    raw[(size_t)y * w + x] =
                        0.25f * (fine[2 * x] + fine[2 * x + 1] +
                                 fine[ws + 2 * x] + fine[ws + 2 * x + 1]);
            }
        }
        ft__level_derive(m, &p->lv[l], raw, scratch);
    }
    return FT_OK;
}

void ft__pyr_free(ft__pyr *p)
{
    if (p) {
        ft__free(p->block);
        p->block = NULL;
    }
}

/* ---- descriptors ------------------------------------------------------- */

void ft__contour_normal(const double *s, int i, double *nx, double *ny)
{
    int a = i > 0 ? i - 1 : i, b = i < 16 ? i + 1 : i;
    double tx = s[2 * b] - s[2 * a], ty = s[2 * b + 1] - s[2 * a + 1];
    double n = sqrt(tx * tx + ty * ty);
    if (!(n > 1e-9)) {
        *nx = 1;
        *ny = 0;
        return;
    }
    /* tangent rotated by +90 degrees */
    *nx = -ty / n;
    *ny = tx / n;
}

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

#ifdef FT__AVX2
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

#endif

/* the profiles the SIMD distance kernel is instantiated for */
static int ft__dist2d72r12_ok(int dim, int rank)
{
    return dim == 72 && rank == 12;
}

#ifdef FT__AVX2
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
#endif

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

/* ---- the kernel table --------------------------------------------------- */

static ft__shape_kernels ft__kern_table;
static pthread_once_t ft__kern_once = PTHREAD_ONCE_INIT;
static const ft__shape_kernels *_Atomic ft__kern_ready; /* set once filled */

static void ft__kern_fill(void)
{
#ifdef FT__AVX2
    if (ft__have_avx2()) {
        ft__kern_table.grey_row = ft__grey_row_avx2;
        ft__kern_table.level_derive8 = ft__level_derive8_avx2;
        ft__kern_table.sample_row = ft__sample_row_avx2;
        ft__kern_table.desc2d8 = ft__desc2d8_avx2;
        ft__kern_table.dist2d72r12 = ft__dist2d72r12_avx2;
    }
#endif
}

static const ft__shape_kernels *ft__kern(void)
{
    /* after the first call a load, not a call into libc */
    const ft__shape_kernels *k =
        atomic_load_explicit(&ft__kern_ready, memory_order_acquire);
    if (k)
        return k;
    pthread_once(&ft__kern_once, ft__kern_fill);
    atomic_store_explicit(&ft__kern_ready, &ft__kern_table, memory_order_release);
    return &ft__kern_table;
}
