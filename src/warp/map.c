/* Backward maps and the reference remap. */
#include <math.h>
#include <string.h>

#include "facetoon/warp.h"
#include "../core/ft_internal.h"
#include "core/parallel.h"

static ft_status ft__map_create_impl(int width, int height, ft_map **out)
{
    ft_map *m;
    size_t n;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (width < 1 || height < 1 || width > FT_MAX_DIM || height > FT_MAX_DIM)
        return FT_ERR_INVALID_ARG;
    if (!ft__mul_size((size_t)width * 2, (size_t)height, &n))
        return FT_ERR_TOO_LARGE;
    m = ft__calloc(1, sizeof *m);
    if (!m)
        return FT_ERR_NOMEM;
    m->xy = ft__alloc_array(n, sizeof(float));
    if (!m->xy) {
        ft__free(m);
        return FT_ERR_NOMEM;
    }
    m->width = width;
    m->height = height;
    m->owns = 1;
    ft_map_set_identity(m);
    *out = m;
    return FT_OK;
}

ft_status ft_map_create(int width, int height, ft_map **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__map_create_impl(width, height, out), seq);
}

void ft_map_destroy(ft_map *m)
{
    if (!m || !m->owns)
        return;
    ft__free(m->xy);
    ft__free(m);
}

void ft_map_set_identity(ft_map *m)
{
    int x, y;
    if (!m || !m->xy)
        return;
    for (y = 0; y < m->height; y++) {
        float *p = m->xy + (size_t)y * m->width * 2;
        for (x = 0; x < m->width; x++) {
            p[2 * x] = (float)x;
            p[2 * x + 1] = (float)y;
        }
    }
    m->roi_x0 = m->roi_y0 = m->roi_x1 = m->roi_y1 = 0;
}

void ft_map_roi_add(ft_map *m, int x0, int y0, int x1, int y1)
{
    if (!m)
        return;
    x0 = ft__clampi(x0, 0, m->width);
    x1 = ft__clampi(x1, 0, m->width);
    y0 = ft__clampi(y0, 0, m->height);
    y1 = ft__clampi(y1, 0, m->height);
    if (x1 <= x0 || y1 <= y0)
        return;
    if (m->roi_x1 <= m->roi_x0 || m->roi_y1 <= m->roi_y0) {
        m->roi_x0 = x0;
        m->roi_y0 = y0;
        m->roi_x1 = x1;
        m->roi_y1 = y1;
        return;
    }
    if (x0 < m->roi_x0) m->roi_x0 = x0;
    if (y0 < m->roi_y0) m->roi_y0 = y0;
    if (x1 > m->roi_x1) m->roi_x1 = x1;
    if (y1 > m->roi_y1) m->roi_y1 = y1;
}

void ft_remap_opts_init(ft_remap_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->interp = FT_INTERP_BILINEAR;
    o->extend = FT_EXTEND_CLAMP;
    o->background[3] = 255;
    o->threads = 1;
}

/* Fetch one source pixel with the extend rule, premultiplied for RGBA. */
static void ft__fetch(const ft_image *src, int x, int y, const ft_remap_opts *o,
                      float *px)
{
    int c, ch = src->channels;
    const uint8_t *s;
    if (x < 0 || y < 0 || x >= src->width || y >= src->height) {
        if (o->extend == FT_EXTEND_BACKGROUND) {
            for (c = 0; c < ch; c++)
                px[c] = o->background[c];
            if (ch == 4)
                for (c = 0; c < 3; c++)
                    px[c] *= px[3] / 255.0f;
            return;
        }
        x = ft__clampi(x, 0, src->width - 1);
        y = ft__clampi(y, 0, src->height - 1);
    }
    s = ft_image_px(src, x, y);
    for (c = 0; c < ch; c++)
        px[c] = s[c];
    if (ch == 4)
        for (c = 0; c < 3; c++)
            px[c] *= px[3] / 255.0f;
}

/* One pixel through the float formula (edges, RGBA, non-finite). */
static void ft__remap_px_slow(const ft_image *src, const ft_remap_opts *opts,
                              float sx, float sy, uint8_t *d)
{
    int c, ch = src->channels;
    float acc[4] = {0, 0, 0, 0};
    if (!isfinite(sx) || !isfinite(sy)) {
        sx = -1e6f;
        sy = -1e6f;
    }
    sx = ft__clampf(sx, -2.0f, (float)src->width + 1.0f);
    sy = ft__clampf(sy, -2.0f, (float)src->height + 1.0f);
    if (opts->interp == FT_INTERP_NEAREST) {
        ft__fetch(src, (int)floorf(sx + 0.5f), (int)floorf(sy + 0.5f), opts, acc);
    } else {
        int x0 = (int)floorf(sx), y0 = (int)floorf(sy);
        float fx = sx - x0, fy = sy - y0, q[4][4];
        ft__fetch(src, x0, y0, opts, q[0]);
        ft__fetch(src, x0 + 1, y0, opts, q[1]);
        ft__fetch(src, x0, y0 + 1, opts, q[2]);
        ft__fetch(src, x0 + 1, y0 + 1, opts, q[3]);
        for (c = 0; c < ch; c++)
            acc[c] = (q[0][c] * (1 - fx) + q[1][c] * fx) * (1 - fy) +
                     (q[2][c] * (1 - fx) + q[3][c] * fx) * fy;
    }
    if (ch == 4 && acc[3] > 0.0f)
        for (c = 0; c < 3; c++)
            acc[c] = acc[c] * 255.0f / acc[3];
    for (c = 0; c < ch; c++)
        d[c] = (uint8_t)ft__clampf(acc[c] + 0.5f, 0.0f, 255.0f);
}

/* ft_remap's arguments: images as ft__image_check wants them (a public
 * ft_image may be filled in by hand), the map's size, opts' enums */
static ft_status ft__remap_args(const ft_image *src, const ft_map *map,
                                const ft_remap_opts *opts, const ft_image *dst)
{
    if (!src || !map || !dst || !map->xy)
        return FT_ERR_INVALID_ARG;
    if (ft__image_check(src) != FT_OK || ft__image_check(dst) != FT_OK)
        return FT_ERR_INVALID_ARG;
    if (dst->width != map->width || dst->height != map->height ||
        dst->channels != src->channels || src->data == dst->data)
        return FT_ERR_INVALID_ARG;
    if (opts && opts->interp != FT_INTERP_BILINEAR && opts->interp != FT_INTERP_NEAREST)
        return ft__fail(FT_ERR_INVALID_ARG, "interp %d is neither FT_INTERP_BILINEAR "
                        "nor FT_INTERP_NEAREST", (int)opts->interp);
    if (opts && opts->extend != FT_EXTEND_CLAMP && opts->extend != FT_EXTEND_BACKGROUND)
        return ft__fail(FT_ERR_INVALID_ARG, "extend %d is neither FT_EXTEND_CLAMP nor "
                        "FT_EXTEND_BACKGROUND", (int)opts->extend);
    return FT_OK;
}

static ft_status ft__remap_reference_impl(const ft_image *src, const ft_map *map,
                             const ft_remap_opts *opts, ft_image *dst)
{
    ft_remap_opts def;
    int x, y, ch;
    size_t row;
    ft_status st;

    st = ft__remap_args(src, map, opts, dst);
    if (st != FT_OK)
        return st;
    if (!opts) {
        ft_remap_opts_init(&def);
        opts = &def;
    }
    ch = src->channels;
    row = (size_t)dst->width * (size_t)ch;
    for (y = 0; y < dst->height; y++) {
        uint8_t *d = dst->data + (ptrdiff_t)y * dst->stride;
        int in_rows = y >= map->roi_y0 && y < map->roi_y1;
        if (!in_rows && y < src->height && dst->width <= src->width) {
            memcpy(d, src->data + (ptrdiff_t)y * src->stride, row);
            continue;
        }
        for (x = 0; x < dst->width; x++, d += ch) {
            const float *p = map->xy + ((size_t)y * map->width + x) * 2;
            ft__remap_px_slow(src, opts, p[0], p[1], d);
        }
    }
    return FT_OK;
}

ft_status ft_remap_reference(const ft_image *src, const ft_map *map,
                             const ft_remap_opts *opts, ft_image *dst)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__remap_reference_impl(src, map, opts, dst), seq);
}

void ft_map_reset_roi(ft_map *m)
{
    int x, y;
    int x0, x1, y0, y1;
    if (!m || !m->xy)
        return;
    /* the ROI is a public field: clipped to the map */
    x0 = m->roi_x0 < 0 ? 0 : m->roi_x0;
    y0 = m->roi_y0 < 0 ? 0 : m->roi_y0;
    x1 = m->roi_x1 > m->width ? m->width : m->roi_x1;
    y1 = m->roi_y1 > m->height ? m->height : m->roi_y1;
    for (y = y0; y < y1; y++) {
        float *p = m->xy + ((size_t)y * m->width) * 2;
        for (x = x0; x < x1; x++) {
            p[2 * x] = (float)x;
            p[2 * x + 1] = (float)y;
        }
    }
    m->roi_x0 = m->roi_y0 = m->roi_x1 = m->roi_y1 = 0;
}

static ft_status ft__map_compose_impl(const ft_map *first, const ft_map *second, ft_map *out)
{
    int x, y, x0, y0, x1, y1, w, h;
    if (!first || !second || !out || !first->xy || !second->xy || !out->xy ||
        out == first || out == second || first->width != second->width ||
        first->height != second->height || out->width != first->width ||
        out->height != first->height)
        return FT_ERR_INVALID_ARG;
    w = first->width;
    h = first->height;
    ft_map_reset_roi(out);
    x0 = first->roi_x0; y0 = first->roi_y0; x1 = first->roi_x1; y1 = first->roi_y1;
    ft_map_roi_add(out, x0, y0, x1, y1);
    ft_map_roi_add(out, second->roi_x0, second->roi_y0, second->roi_x1,
                   second->roi_y1);
    for (y = out->roi_y0; y < out->roi_y1; y++) {
        const float *pf = first->xy + ((size_t)y * w) * 2;
        float *po = out->xy + ((size_t)y * w) * 2;
        for (x = out->roi_x0; x < out->roi_x1; x++) {
            float fx = pf[2 * x], fy = pf[2 * x + 1], tx, ty;
            int ix, iy;
            const float *q00, *q01, *q10, *q11;
            if (!isfinite(fx) || !isfinite(fy)) {
                po[2 * x] = fx;
                po[2 * x + 1] = fy;
                continue;
            }
            /* Outside the second map it continues as the identity. */
            if (fx < 0.0f || fy < 0.0f || fx > (float)(w - 1) || fy > (float)(h - 1)) {
                float cx = ft__clampf(fx, 0.0f, (float)(w - 1));
                float cy = ft__clampf(fy, 0.0f, (float)(h - 1));
                ix = (int)floorf(cx + 0.5f);
                iy = (int)floorf(cy + 0.5f);
                q00 = second->xy + ((size_t)iy * w + ix) * 2;
                po[2 * x] = q00[0] + (fx - (float)ix);
                po[2 * x + 1] = q00[1] + (fy - (float)iy);
                continue;
            }
            ix = (int)fx;
            iy = (int)fy;
            if (ix > w - 2) ix = w > 1 ? w - 2 : 0;
            if (iy > h - 2) iy = h > 1 ? h - 2 : 0;
            tx = fx - (float)ix;
            ty = fy - (float)iy;
            q00 = second->xy + ((size_t)iy * w + ix) * 2;
            q01 = w > 1 ? q00 + 2 : q00;
            q10 = h > 1 ? q00 + (size_t)w * 2 : q00;
            q11 = w > 1 ? q10 + 2 : q10;
            po[2 * x] = (q00[0] * (1 - tx) + q01[0] * tx) * (1 - ty) +
                        (q10[0] * (1 - tx) + q11[0] * tx) * ty;
            po[2 * x + 1] = (q00[1] * (1 - tx) + q01[1] * tx) * (1 - ty) +
                            (q10[1] * (1 - tx) + q11[1] * tx) * ty;
        }
    }
    return FT_OK;
}

ft_status ft_map_compose(const ft_map *first, const ft_map *second, ft_map *out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__map_compose_impl(first, second, out), seq);
}

/* ------------------------------------------------------------------ */
/* Fast remap: ROI only, 8-bit fixed-point bilinear, optional threads.  */
/* ------------------------------------------------------------------ */


static void ft__remap_row(const ft_image *src, const ft_map *map,
                          const ft_remap_opts *opts, ft_image *dst, int y,
                          int x0, int x1)
{
    const float *p = map->xy + ((size_t)y * map->width + x0) * 2;
    uint8_t *d = dst->data + (ptrdiff_t)y * dst->stride + (ptrdiff_t)x0 * dst->channels;
    const int ch = src->channels, sw = src->width, sh = src->height;
    const float xmax = (float)(sw - 1), ymax = (float)(sh - 1);
    const int fast = ch != 4 && opts->interp == FT_INTERP_BILINEAR;
    const ptrdiff_t st = src->stride;
    int x;
    for (x = x0; x < x1; x++, p += 2, d += ch) {
        float sx = p[0], sy = p[1];
        if (fast && sx >= 0.0f && sy >= 0.0f && sx < xmax && sy < ymax) {
            int X = (int)(sx * 256.0f + 0.5f), Y = (int)(sy * 256.0f + 0.5f);
            int ix = X >> 8, iy = Y >> 8;
            unsigned fx = (unsigned)(X & 255), fy = (unsigned)(Y & 255);
            const uint8_t *s0, *s1;
            if (ix > sw - 2) { ix = sw - 2; fx = 256; }
            if (iy > sh - 2) { iy = sh - 2; fy = 256; }
            s0 = src->data + (ptrdiff_t)iy * st + (ptrdiff_t)ix * ch;
            s1 = s0 + st;
            if (ch == 3) {
                unsigned gx = 256 - fx, gy = 256 - fy;
                unsigned t0 = s0[0] * gx + s0[3] * fx, b0 = s1[0] * gx + s1[3] * fx;
                unsigned t1 = s0[1] * gx + s0[4] * fx, b1 = s1[1] * gx + s1[4] * fx;
                unsigned t2 = s0[2] * gx + s0[5] * fx, b2 = s1[2] * gx + s1[5] * fx;
                d[0] = (uint8_t)((t0 * gy + b0 * fy + 32768u) >> 16);
                d[1] = (uint8_t)((t1 * gy + b1 * fy + 32768u) >> 16);
                d[2] = (uint8_t)((t2 * gy + b2 * fy + 32768u) >> 16);
            } else {
                unsigned gx = 256 - fx, gy = 256 - fy;
                unsigned t0 = s0[0] * gx + s0[1] * fx, b0 = s1[0] * gx + s1[1] * fx;
                d[0] = (uint8_t)((t0 * gy + b0 * fy + 32768u) >> 16);
            }
        } else {
            ft__remap_px_slow(src, opts, sx, sy, d);
        }
    }
}

/* Rows [y0, y1): ROI columns resampled, the rest copied. */
static void ft__remap_rows(const ft_image *src, const ft_map *map,
                           const ft_remap_opts *opts, ft_image *dst, int y0,
                           int y1, int roi_rows)
{
    const int ch = src->channels, w = dst->width;
    const int can_copy = src->width >= dst->width;
    int y;
    for (y = y0; y < y1; y++) {
        uint8_t *d = dst->data + (ptrdiff_t)y * dst->stride;
        int in = roi_rows && y >= map->roi_y0 && y < map->roi_y1;
        int rx0 = in ? map->roi_x0 : w, rx1 = in ? map->roi_x1 : w;
        /* the ROI is a public field: one set outside the map is clipped */
        rx0 = rx0 < 0 ? 0 : (rx0 > w ? w : rx0);
        rx1 = rx1 < rx0 ? rx0 : (rx1 > w ? w : rx1);
        if (can_copy && y < src->height) {
            const uint8_t *s = src->data + (ptrdiff_t)y * src->stride;
            if (rx0 > 0)
                memcpy(d, s, (size_t)rx0 * ch);
            if (rx1 < w)
                memcpy(d + (size_t)rx1 * ch, s + (size_t)rx1 * ch,
                       (size_t)(w - rx1) * ch);
            if (rx1 > rx0)
                ft__remap_row(src, map, opts, dst, y, rx0, rx1);
        } else {
            /* The source is smaller than the map: outside the ROI the map is
             * the identity, resampled with the extend rule. */
            ft__remap_row(src, map, opts, dst, y, 0, w);
        }
    }
}

typedef struct {
    const ft_image *src;
    const ft_map *map;
    const ft_remap_opts *opts;
    ft_image *dst;
    int h, ntasks;
} ft__remap_ctx;

/* Task k: rows [h k / n, h (k + 1) / n) (ROI columns resampled, the rest
 * copied); every row's pixels are the same whichever task writes them. */
static void ft__remap_task(void *arg, int k)
{
    const ft__remap_ctx *c = arg;
    int y0 = (int)((long)c->h * k / c->ntasks);
    int y1 = (int)((long)c->h * (k + 1) / c->ntasks);
    ft__remap_rows(c->src, c->map, c->opts, c->dst, y0, y1, 1);
}

#define FT__REMAP_MAX_THREADS 64

static ft_status ft__remap_impl(const ft_image *src, const ft_map *map,
                   const ft_remap_opts *opts, ft_image *dst)
{
    ft_remap_opts def;
    ft__remap_ctx c;
    int nt;
    ft_status st;

    st = ft__remap_args(src, map, opts, dst);
    if (st != FT_OK)
        return st;
    if (!opts) {
        ft_remap_opts_init(&def);
        opts = &def;
    }
    /* all rows, the copied ones too, in bands of >= 8 rows: 4 bands per
     * thread, taken as threads free up (the face's rows cost more) */
    nt = ft__clampi(opts->threads, 1, FT__REMAP_MAX_THREADS);
    c.src = src;
    c.map = map;
    c.opts = opts;
    c.dst = dst;
    c.h = dst->height;
    c.ntasks = nt == 1 ? 1 : ft__clampi(c.h / 8, 1, 4 * nt);
    ft__parallel_for(c.ntasks, nt, ft__remap_task, &c);
    return FT_OK;
}

ft_status ft_remap(const ft_image *src, const ft_map *map,
                   const ft_remap_opts *opts, ft_image *dst)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__remap_impl(src, map, opts, dst), seq);
}

static void ft__sample_field(const float *f, int w, int h, float x, float y,
                             float *dx, float *dy)
{
    ft__bl_cell q = ft__bl_cell_at(x, y, w, h);
    int ix = q.x0, iy = q.y0, jx = q.x1, jy = q.y1;
    float tx = q.fx, ty = q.fy;
    const float *a, *b, *c, *d;
    a = f + ((size_t)iy * w + ix) * 2;
    b = f + ((size_t)iy * w + jx) * 2;
    c = f + ((size_t)jy * w + ix) * 2;
    d = f + ((size_t)jy * w + jx) * 2;
    *dx = (a[0] * (1 - tx) + b[0] * tx) * (1 - ty) + (c[0] * (1 - tx) + d[0] * tx) * ty;
    *dy = (a[1] * (1 - tx) + b[1] * tx) * (1 - ty) + (c[1] * (1 - tx) + d[1] * tx) * ty;
}

static ft_status ft__map_invert_forward_impl(const float *fwd, int width, int height, int x0,
                                int y0, int x1, int y1, int iters, ft_map *out,
                                long *unconverged)
{
    long bad = 0;
    int x, y, it;
    if (unconverged)
        *unconverged = 0;
    if (!fwd || !out || !out->xy || out->width != width || out->height != height ||
        iters < 1 || iters > 100)
        return FT_ERR_INVALID_ARG;
    ft_map_reset_roi(out);
    x0 = ft__clampi(x0, 0, width);
    x1 = ft__clampi(x1, 0, width);
    y0 = ft__clampi(y0, 0, height);
    y1 = ft__clampi(y1, 0, height);
    if (x1 <= x0 || y1 <= y0)
        return FT_OK;
    for (y = y0; y < y1; y++)
        for (x = x0; x < x1; x++) {
            float X = (float)x, Y = (float)y, dx, dy, r = 0.0f;
            for (it = 0; it < iters; it++) {
                float nx, ny;
                ft__sample_field(fwd, width, height, X, Y, &dx, &dy);
                nx = (float)x - dx;
                ny = (float)y - dy;
                r = fabsf(nx - X) + fabsf(ny - Y);
                X = nx;
                Y = ny;
                if (r < 1e-3f)
                    break;
            }
            ft__sample_field(fwd, width, height, X, Y, &dx, &dy);
            if (!isfinite(X) || !isfinite(Y) ||
                fabsf(X + dx - (float)x) + fabsf(Y + dy - (float)y) > 0.01f)
                bad++;
            out->xy[((size_t)y * width + x) * 2] = X;
            out->xy[((size_t)y * width + x) * 2 + 1] = Y;
        }
    ft_map_roi_add(out, x0, y0, x1, y1);
    if (unconverged)
        *unconverged = bad;
    return FT_OK;
}

ft_status ft_map_invert_forward(const float *fwd, int width, int height, int x0,
                                int y0, int x1, int y1, int iters, ft_map *out,
                                long *unconverged)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__map_invert_forward_impl(fwd, width, height, x0, y0, x1, y1, iters, out, unconverged), seq);
}
