/* Backward maps and the reference remap. */
#include <math.h>
#include <string.h>

#include "facetoon/warp.h"
#include "../core/ft_internal.h"

ft_status ft_map_create(int width, int height, ft_map **out)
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

ft_status ft_remap(const ft_image *src, const ft_map *map,
                   const ft_remap_opts *opts, ft_image *dst)
{
    ft_remap_opts def;
    int x, y, c, ch;
    size_t row;

    if (!src || !map || !dst || !src->data || !dst->data || !map->xy ||
        dst->width != map->width || dst->height != map->height ||
        dst->channels != src->channels || src->data == dst->data)
        return FT_ERR_INVALID_ARG;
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
            float sx = p[0], sy = p[1], acc[4] = {0, 0, 0, 0};
            if (!isfinite(sx) || !isfinite(sy)) {
                sx = -1e6f;
                sy = -1e6f;
            }
            sx = ft__clampf(sx, -2.0f, (float)src->width + 1.0f);
            sy = ft__clampf(sy, -2.0f, (float)src->height + 1.0f);
            if (opts->interp == FT_INTERP_NEAREST) {
                ft__fetch(src, (int)floorf(sx + 0.5f), (int)floorf(sy + 0.5f),
                          opts, acc);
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
    }
    return FT_OK;
}
