/* ft_image_resize: area average when shrinking, bilinear when growing. */
#include <math.h>

#include "core/ft_internal.h"
#include "pipeline_internal.h"

/* Area average: output pixel (x, y) is the mean of the input pixels whose
 * index falls in [x / s, (x + 1) / s) (at least one). */
static void ft__shrink(const ft_image *src, double s, ft_image *dst)
{
    int w = src->width, h = src->height, nw = dst->width, nh = dst->height;
    int ch = src->channels, x, y, c;
    for (y = 0; y < nh; y++) {
        int y0 = (int)floor(y / s), y1 = (int)floor((y + 1) / s);
        if (y1 <= y0) y1 = y0 + 1;
        if (y1 > h) y1 = h;
        for (x = 0; x < nw; x++) {
            int x0 = (int)floor(x / s), x1 = (int)floor((x + 1) / s), xx, yy;
            unsigned long acc[4] = {0, 0, 0, 0}, n;
            if (x1 <= x0) x1 = x0 + 1;
            if (x1 > w) x1 = w;
            for (yy = y0; yy < y1; yy++)
                for (xx = x0; xx < x1; xx++) {
                    const uint8_t *p = ft_image_px(src, xx, yy);
                    for (c = 0; c < ch; c++)
                        acc[c] += p[c];
                }
            n = (unsigned long)(x1 - x0) * (unsigned long)(y1 - y0);
            for (c = 0; c < ch; c++)
                ft_image_px(dst, x, y)[c] = (uint8_t)((acc[c] + n / 2) / n);
        }
    }
}

/* Bilinear: a backward map through the pixel centres, one remap. */
static ft_status ft__grow(const ft_image *src, double s, ft_image *dst)
{
    int nw = dst->width, nh = dst->height, x, y;
    ft_map *m = NULL;
    ft_status st = ft_map_create(nw, nh, &m);
    if (st != FT_OK)
        return st;
    for (y = 0; y < nh; y++)
        for (x = 0; x < nw; x++) {
            m->xy[((size_t)y * nw + x) * 2] = (float)((x + 0.5) / s - 0.5);
            m->xy[((size_t)y * nw + x) * 2 + 1] = (float)((y + 0.5) / s - 0.5);
        }
    ft_map_roi_add(m, 0, 0, nw, nh);
    st = ft_remap(src, m, NULL, dst);
    ft_map_destroy(m);
    return st;
}

static ft_status ft__image_resize_impl(const ft_image *img, int size, ft_image **out,
                          ft_landmarks *lm)
{
    ft_image *dst = NULL;
    int w, h, longer, nw, nh, i;
    double s;
    ft_status st;

    if (out)
        *out = NULL;
    if (!img || !img->data || !out || size < 1 || size > FT_MAX_DIM)
        return FT_ERR_INVALID_ARG;
    w = img->width;
    h = img->height;
    longer = w >= h ? w : h;
    if (size == longer)
        return ft_image_convert(img, img->channels, out);
    s = (double)size / (double)longer;
    nw = (int)lround(w * s);
    nh = (int)lround(h * s);
    if (nw < 1) nw = 1;
    if (nh < 1) nh = 1;
    st = ft_image_create(nw, nh, img->channels, &dst);
    if (st != FT_OK)
        return st;
    if (s < 1.0) {
        ft__shrink(img, s, dst);
    } else {
        st = ft__grow(img, s, dst);
        if (st != FT_OK) {
            ft_image_destroy(dst);
            return st;
        }
    }
    if (lm)
        for (i = 0; i < FT_NLANDMARKS; i++) {
            lm->pt[i].x = (float)((lm->pt[i].x + 0.5) * s - 0.5);
            lm->pt[i].y = (float)((lm->pt[i].y + 0.5) * s - 0.5);
        }
    *out = dst;
    return FT_OK;
}

ft_status ft_image_resize(const ft_image *img, int size, ft_image **out,
                          ft_landmarks *lm)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(img) != FT_OK) {
        if (out)
            *out = NULL;
        return FT_ERR_INVALID_ARG;
    }
    return ft__fail_new(ft__image_resize_impl(img, size, out, lm), seq);
}
