#include <string.h>

#include "facetoon/image.h"
#include "ft_internal.h"

static ft_status ft__image_create_impl(int width, int height, int channels, ft_image **out)
{
    size_t row, total;
    ft_image *im;

    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (width < 1 || height < 1 || width > FT_MAX_DIM || height > FT_MAX_DIM ||
        (channels != 1 && channels != 3 && channels != 4))
        return FT_ERR_INVALID_ARG;
    if (!ft__mul_size((size_t)width, (size_t)channels, &row) ||
        !ft__mul_size(row, (size_t)height, &total))
        return FT_ERR_TOO_LARGE;
    im = ft__calloc(1, sizeof *im);
    if (!im)
        return FT_ERR_NOMEM;
    im->data = ft__calloc(total, 1);
    if (!im->data) {
        ft__free(im);
        return FT_ERR_NOMEM;
    }
    im->width = width;
    im->height = height;
    im->channels = channels;
    im->stride = (ptrdiff_t)row;
    im->owns = 1;
    *out = im;
    return FT_OK;
}

ft_status ft_image_create(int width, int height, int channels, ft_image **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__image_create_impl(width, height, channels, out), seq);
}

void ft_image_destroy(ft_image *img)
{
    if (!img || !img->owns)
        return;
    ft__free(img->data);
    ft__free(img);
}

ft_status ft__image_check(const ft_image *img)
{
    if (!img)
        return FT_OK;   /* the caller's own NULL check answers */
    if (!img->data || img->width < 1 || img->height < 1 || img->width > FT_MAX_DIM ||
        img->height > FT_MAX_DIM || (img->channels != 1 && img->channels != 3 &&
                                     img->channels != 4) ||
        img->stride < (ptrdiff_t)img->width * img->channels)
        return ft__fail(FT_ERR_INVALID_ARG,
                        "not a valid image: %d x %d, %d channels, stride %td, %s data",
                        img->width, img->height, img->channels, img->stride,
                        img->data ? "with" : "no");
    return FT_OK;
}

ft_image ft_image_view(const ft_image *img, int x, int y, int w, int h)
{
    ft_image v;
    int x1, y1;
    memset(&v, 0, sizeof v);
    if (!img || img->width < 1 || img->height < 1)
        return v;
    /* in 64 bits: x + w may pass INT_MAX */
    x1 = (int)((long long)x + w > img->width ? img->width : (long long)x + w);
    y1 = (int)((long long)y + h > img->height ? img->height : (long long)y + h);
    x = ft__clampi(x, 0, img->width);
    y = ft__clampi(y, 0, img->height);
    x1 = ft__clampi(x1, 0, img->width);
    y1 = ft__clampi(y1, 0, img->height);
    v.width = x1 - x;
    v.height = y1 - y;
    v.channels = img->channels;
    v.stride = img->stride;
    v.data = (v.width > 0 && v.height > 0) ? ft_image_px(img, x, y) : NULL;
    if (!v.data)
        v.width = v.height = 0;
    v.owns = 0;
    return v;
}

static uint8_t ft__luma(const uint8_t *p)
{
    /* BT.601: 0.299 R + 0.587 G + 0.114 B, fixed point */
    return (uint8_t)((77 * p[0] + 150 * p[1] + 29 * p[2] + 128) >> 8);
}

static ft_status ft__image_convert_impl(const ft_image *src, int channels, ft_image **out)
{
    ft_image *dst;
    ft_status st;
    int x, y;

    if (!src || !src->data || !out)
        return FT_ERR_INVALID_ARG;
    st = ft_image_create(src->width, src->height, channels, &dst);
    if (st != FT_OK)
        return st;
    for (y = 0; y < src->height; y++) {
        const uint8_t *s = src->data + (ptrdiff_t)y * src->stride;
        uint8_t *d = dst->data + (ptrdiff_t)y * dst->stride;
        for (x = 0; x < src->width; x++, s += src->channels, d += channels) {
            uint8_t r, g, b, a = 255;
            if (src->channels == 1) {
                r = g = b = s[0];
            } else {
                r = s[0];
                g = s[1];
                b = s[2];
                if (src->channels == 4 && channels != 4) {
                    /* no alpha in the result: composited onto white */
                    r = ft__over_white(r, s[3]);
                    g = ft__over_white(g, s[3]);
                    b = ft__over_white(b, s[3]);
                } else if (src->channels == 4) {
                    a = s[3];
                }
            }
            if (channels == 1) {
                uint8_t rgb[3] = {r, g, b};
                d[0] = src->channels == 1 ? s[0] : ft__luma(rgb);
            } else {
                d[0] = r;
                d[1] = g;
                d[2] = b;
                if (channels == 4)
                    d[3] = a;
            }
        }
    }
    *out = dst;
    return FT_OK;
}

ft_status ft_image_convert(const ft_image *src, int channels, ft_image **out)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(src) != FT_OK) {
        if (out)
            *out = NULL;
        return FT_ERR_INVALID_ARG;
    }
    return ft__fail_new(ft__image_convert_impl(src, channels, out), seq);
}

static ft_status ft__image_copy_pixels_impl(const ft_image *src, ft_image *dst)
{
    int y;
    size_t row;
    if (!src || !dst || !src->data || !dst->data || src->width != dst->width ||
        src->height != dst->height || src->channels != dst->channels)
        return FT_ERR_INVALID_ARG;
    row = (size_t)src->width * (size_t)src->channels;
    for (y = 0; y < src->height; y++)
        memcpy(dst->data + (ptrdiff_t)y * dst->stride,
               src->data + (ptrdiff_t)y * src->stride, row);
    return FT_OK;
}

ft_status ft_image_copy_pixels(const ft_image *src, ft_image *dst)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(src) != FT_OK || ft__image_check(dst) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__fail_new(ft__image_copy_pixels_impl(src, dst), seq);
}
