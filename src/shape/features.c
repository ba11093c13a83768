/* Geometry helpers, the normalised face crop + pyramid, and the profile
 * descriptors. Training and fitting both go through these functions, so
 * what is measured at fit time is exactly what was modelled. */
#include <math.h>
#include <string.h>

#include "shape_internal.h"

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

static float ft__grey_at(const ft_image *img, int x, int y)
{
    const uint8_t *p;
    x = ft__clampi(x, 0, img->width - 1);
    y = ft__clampi(y, 0, img->height - 1);
    p = ft_image_px(img, x, y);
    if (img->channels < 3)
        return p[0];
    return 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
}

ft_status ft__src_build(const ft_image *img, const ft__sim *t, int crop_size,
                        ft__src *s)
{
    double sc = hypot(t->a, t->b), xs[4], ys[4], x0, y0, x1, y1, mx, my;
    int k, u, v, f;
    memset(s, 0, sizeof *s);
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
    mx = 0.5 * (x1 - x0) + 2 * f;
    my = 0.5 * (y1 - y0) + 2 * f;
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
    s->f = f;
    s->x0 = x0;
    s->y0 = y0;
    s->w = (int)((x1 - x0 + 1) / f);
    s->h = (int)((y1 - y0 + 1) / f);
    if (s->w < 1) s->w = 1;
    if (s->h < 1) s->h = 1;
    s->px = ft__alloc_array((size_t)s->w * (size_t)s->h, sizeof(float));
    if (!s->px)
        return FT_ERR_NOMEM;
    for (v = 0; v < s->h; v++)
        for (u = 0; u < s->w; u++) {
            int bx = (int)x0 + u * f, by = (int)y0 + v * f, i, j;
            float acc = 0;
            if (f == 1) {
                s->px[v * s->w + u] = ft__grey_at(img, bx, by);
                continue;
            }
            for (j = 0; j < f; j++)
                for (i = 0; i < f; i++)
                    acc += ft__grey_at(img, bx + i, by + j);
            s->px[v * s->w + u] = acc / (float)(f * f);
        }
    return FT_OK;
}

void ft__src_free(ft__src *s)
{
    if (s) {
        ft__free(s->px);
        s->px = NULL;
    }
}

static float ft__bilinear_src(const ft__src *s, double x, double y)
{
    int x0, y0, x1, y1;
    double fx, fy;
    const float *im = s->px;
    /* image -> source coordinates */
    x = (x - s->x0 - 0.5 * (s->f - 1)) / s->f;
    y = (y - s->y0 - 0.5 * (s->f - 1)) / s->f;
    if (!(x > -1e6 && x < 1e6 && y > -1e6 && y < 1e6))
        return 0;
    x0 = (int)floor(x);
    y0 = (int)floor(y);
    fx = x - x0;
    fy = y - y0;
    if (x0 < 0) { x0 = 0; fx = 0; }
    if (y0 < 0) { y0 = 0; fy = 0; }
    if (x0 >= s->w - 1) { x0 = s->w - 1; fx = 0; }
    if (y0 >= s->h - 1) { y0 = s->h - 1; fy = 0; }
    x1 = x0 + 1 < s->w ? x0 + 1 : x0;
    y1 = y0 + 1 < s->h ? y0 + 1 : y0;
    return (float)((im[y0 * s->w + x0] * (1 - fx) + im[y0 * s->w + x1] * fx) * (1 - fy) +
                   (im[y1 * s->w + x0] * (1 - fx) + im[y1 * s->w + x1] * fx) * fy);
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

static void ft__level_derive(const ft_shape_model *m, ft__level *L,
                             float *raw, float *hist)
{
    int w = L->w, h = L->h, x, y;
    float bins = (float)m->patch_bins;
    /* separable [1 2 1]/4 blur, edge clamped: raw -> img (tmp in mag) */
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int xl = x > 0 ? x - 1 : 0, xr = x < w - 1 ? x + 1 : w - 1;
            L->mag[y * w + x] = 0.25f * (raw[y * w + xl] + raw[y * w + xr]) +
                                0.5f * raw[y * w + x];
        }
    for (y = 0; y < h; y++) {
        int yu = y > 0 ? y - 1 : 0, yd = y < h - 1 ? y + 1 : h - 1;
        for (x = 0; x < w; x++)
            L->img[y * w + x] = 0.25f * (L->mag[yu * w + x] + L->mag[yd * w + x]) +
                                0.5f * L->mag[y * w + x];
    }
    for (y = 0; y < h; y++) {
        int yu = y > 0 ? y - 1 : 0, yd = y < h - 1 ? y + 1 : h - 1;
        for (x = 0; x < w; x++) {
            int xl = x > 0 ? x - 1 : 0, xr = x < w - 1 ? x + 1 : w - 1;
            float gx = 0.5f * (L->img[y * w + xr] - L->img[y * w + xl]);
            float gy = 0.5f * (L->img[yd * w + x] - L->img[yu * w + x]);
            float o = ft__atan2f(gy, gx); /* -pi..pi */
            float b = (o + 3.14159265f) * (bins / 6.2831853f);
            if (b >= bins) b -= bins;
            if (b < 0) b = 0;
            L->mag[y * w + x] = sqrtf(gx * gx + gy * gy);
            L->ori[y * w + x] = b;
        }
    }
    /* per-pixel soft histograms, then cp x cp box sums (edge clamped) */
    {
        int nb = m->patch_bins, cp = m->patch_cell_px, k, j;
        size_t np = (size_t)w * (size_t)h;
        memset(hist, 0, np * (size_t)nb * sizeof *hist);
        for (k = 0; k < w * h; k++) {
            float mg = L->mag[k], o = L->ori[k];
            int b0 = (int)o, b1;
            float fr;
            if (b0 >= nb)
                b0 = nb - 1;
            fr = o - (float)b0;
            b1 = b0 + 1 == nb ? 0 : b0 + 1;
            hist[(size_t)k * nb + b0] += mg * (1 - fr);
            hist[(size_t)k * nb + b1] += mg * fr;
        }
        /* horizontal sums into cells: running window of cp pixels,
         * positions past the right edge repeat the last pixel */
        for (y = 0; y < h; y++) {
            float acc[FT__SM_MAX_DESC];
            const float *row = hist + (size_t)y * w * nb;
            float *out = L->cells + (size_t)y * w * nb;
            for (j = 0; j < nb; j++)
                acc[j] = 0;
            for (k = 0; k < cp; k++) {
                const float *src = row + (size_t)(k < w ? k : w - 1) * nb;
                for (j = 0; j < nb; j++)
                    acc[j] += src[j];
            }
            for (x = 0; x < w; x++) {
                const float *add = row + (size_t)(x + cp < w ? x + cp : w - 1) * nb;
                const float *sub = row + (size_t)x * nb;
                for (j = 0; j < nb; j++) {
                    out[(size_t)x * nb + j] = acc[j];
                    acc[j] += add[j] - sub[j];
                }
            }
        }
        /* vertical sums back into hist, same scheme */
        for (x = 0; x < w; x++) {
            float acc[FT__SM_MAX_DESC];
            for (j = 0; j < nb; j++)
                acc[j] = 0;
            for (k = 0; k < cp; k++) {
                const float *src = L->cells + ((size_t)(k < h ? k : h - 1) * w + x) * nb;
                for (j = 0; j < nb; j++)
                    acc[j] += src[j];
            }
            for (y = 0; y < h; y++) {
                const float *add = L->cells + ((size_t)(y + cp < h ? y + cp : h - 1) * w + x) * nb;
                const float *sub = L->cells + ((size_t)y * w + x) * nb;
                float *out = hist + ((size_t)y * w + x) * nb;
                for (j = 0; j < nb; j++) {
                    out[j] = acc[j];
                    acc[j] += add[j] - sub[j];
                }
            }
        }
        memcpy(L->cells, hist, np * (size_t)nb * sizeof *hist);
    }
}

ft_status ft__pyr_build(const ft_shape_model *m, const ft__src *src,
                        const ft__sim *t, int flip, int lo, int hi, ft__pyr *p)
{
    int n = m->n_levels, C = m->crop_size, l, x, y;
    size_t total = 0, off = 0;
    float *raw, *hist;
    memset(p, 0, sizeof *p);
    for (l = 0; l < n; l++) {
        int s = C >> l;
        total += (size_t)s * (size_t)s * (3 + (size_t)m->patch_bins);
    }
    /* raw scratch + one level of per-pixel histograms */
    total += (size_t)C * (size_t)C * (1 + (size_t)m->patch_bins);
    p->block = ft__alloc_array(total, sizeof(float));
    if (!p->block)
        return FT_ERR_NOMEM;
    p->n = n;
    for (l = 0; l < n; l++) {
        int s = C >> l;
        size_t np = (size_t)s * (size_t)s;
        p->lv[l].w = s;
        p->lv[l].h = s;
        p->lv[l].img = p->block + off; off += np;
        p->lv[l].mag = p->block + off; off += np;
        p->lv[l].ori = p->block + off; off += np;
        p->lv[l].cells = p->block + off; off += np * (size_t)m->patch_bins;
    }
    raw = p->block + off;
    off += (size_t)C * (size_t)C;
    hist = p->block + off;
    for (y = 0; y < C; y++)
        for (x = 0; x < C; x++) {
            double sx, sy;
            int cx = flip ? C - 1 - x : x;
            ft__sim_apply(t, (double)cx, (double)y, &sx, &sy);
            raw[y * C + x] = ft__bilinear_src(src, sx, sy);
        }
    for (l = 0; l < n; l++) {
        ft__level *L = &p->lv[l];
        if (l > 0) {
            /* 2x2 mean of the previous level's raw image, in place */
            int pw = p->lv[l - 1].w;
            for (y = 0; y < L->h; y++)
                for (x = 0; x < L->w; x++) {
                    const float *r0 = raw + (2 * y) * pw + 2 * x;
                    raw[y * L->w + x] =
                        0.25f * (r0[0] + r0[1] + r0[pw] + r0[pw + 1]);
                }
        }
        if (l >= lo && l <= hi)
            ft__level_derive(m, L, raw, hist);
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

void ft__desc2d(const ft_shape_model *m, const ft__level *L, int u, int v,
                float *out)
{
    int nc = m->patch_cells, cp = m->patch_cell_px, nb = m->patch_bins;
    int d = nc * nc * nb, half = nc * cp / 2, cy, cx, j;
    float s = 0;
    for (cy = 0; cy < nc; cy++) {
        int y = ft__clampi(v - half + cy * cp, 0, L->h - 1);
        for (cx = 0; cx < nc; cx++) {
            int x = ft__clampi(u - half + cx * cp, 0, L->w - 1);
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
