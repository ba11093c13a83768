/* The normalised face crop: the grey source region of an image (luma,
 * box-averaged, its 2x2 levels), the crop pyramid sampled from it and each
 * level's derived images (blur, gradients, cell histograms). The SIMD
 * versions of the row kernels come from the kernel table (kernels.c). */
#include <math.h>
#include <string.h>

#include "kernels.h"

/* Luma of one image row's pixels x0 .. x0 + n - 1 (inside the image). */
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

/* Separable [1 2 1]/4 blur, edge clamped: raw -> L->img (L->mag as
 * scratch). Four pixels at a time where the compiler has vector types;
 * the same operations per pixel either way. */
#if defined(__GNUC__) || defined(__clang__)
typedef float ft__bv4 __attribute__((vector_size(16)));
#define FT__BLUR_V 4
#else
#define FT__BLUR_V 1
#endif
void ft__blur121(ft__level *L, const float *raw)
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
