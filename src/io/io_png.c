/* PNG decode/encode through libpng, from and to memory. */
#include <png.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "io_internal.h"

typedef struct {
    const uint8_t *buf;
    size_t len, pos;
    int truncated;
    int oom;            /* an allocation of libpng's failed */
} ft__png_src;

static void ft__png_read(png_structp png, png_bytep out, png_size_t n)
{
    ft__png_src *s = png_get_io_ptr(png);
    if (n > s->len - s->pos) {
        s->truncated = 1;
        png_error(png, "unexpected end of data");
    }
    memcpy(out, s->buf + s->pos, n);
    s->pos += n;
}

static void ft__png_error(png_structp png, png_const_charp msg)
{
    (void)msg;
    png_longjmp(png, 1);
}

static void ft__png_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg;
}

/* libpng's allocations: a failure is noted in the decoder's state (libpng
 * then raises an error, which would otherwise read as corrupt data). */
static png_voidp ft__png_malloc(png_structp png, png_alloc_size_t n)
{
    void *p = ft__malloc(n);
    if (!p) {
        int *oom = png_get_mem_ptr(png);
        if (oom)
            *oom = 1;
    }
    return p;
}

static void ft__png_free(png_structp png, png_voidp p)
{
    (void)png;
    ft__free(p);
}

ft_status ft__png_decode(const uint8_t *buf, size_t len, uint64_t max_pixels,
                         int max_side, ft_image **out, int *ow, int *oh)
{
    ft__shrink shrink;
    uint8_t *volatile rowbuf = NULL;
    png_structp png;
    png_infop info;
    ft__png_src src = {buf, len, 0, 0, 0};
    ft_image *volatile img = NULL;
    png_bytep *volatile rows = NULL;
    volatile ft_status st = FT_ERR_CORRUPT;
    png_uint_32 w, h;
    int depth, ctype, channels, y;

    *out = NULL;
    memset(&shrink, 0, sizeof shrink);
    png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, NULL, ft__png_error,
                                   ft__png_warning, &src.oom, ft__png_malloc,
                                   ft__png_free);
    if (!png)
        return FT_ERR_NOMEM;
    info = png_create_info_struct(png);
    if (!info) {
        png_destroy_read_struct(&png, NULL, NULL);
        return FT_ERR_NOMEM;
    }
    if (setjmp(png_jmpbuf(png))) {
        if (src.truncated)
            st = FT_ERR_TRUNCATED;
        else if (src.oom && st == FT_ERR_CORRUPT)
            st = FT_ERR_NOMEM;
        png_destroy_read_struct(&png, &info, NULL);
        ft_image_destroy(img);
        ft__free(rows);
        ft__free(rowbuf);
        ft__shrink_free(&shrink);
        return st;
    }
    png_set_read_fn(png, &src, ft__png_read);
    /* Dimensions beyond FT_MAX_DIM are refused in the header, before any
     * pixel buffer exists; the product is checked against max_pixels. */
    png_set_user_limits(png, 0x7fffffff, 0x7fffffff);
    png_set_chunk_malloc_max(png, (png_alloc_size_t)64 << 20);
    /* facetoon reads no text and no suggested palettes: those chunks are
     * skipped unread (their CRC checked) instead of inflated and kept.
     * libpng keeps up to 1000 of them and the malloc limit above is per
     * chunk, so 40 zTXt chunks of 60 MB each cost 2.5 GB and 20 s. The
     * chunk cache bounds whatever else is stored (unknown chunks are
     * dropped by default). */
    png_set_keep_unknown_chunks(png, PNG_HANDLE_CHUNK_NEVER,
                                (png_const_bytep)"tEXt\0zTXt\0iTXt\0sPLT\0", 4);
    png_set_chunk_cache_max(png, 32);
    png_read_info(png, info);
    png_get_IHDR(png, info, &w, &h, &depth, &ctype, NULL, NULL, NULL);
    if (w > FT_MAX_DIM || h > FT_MAX_DIM ||
        (uint64_t)w * (uint64_t)h > max_pixels) {
        st = ft__image_too_large(w, h, FT_MAX_DIM, max_pixels);
        png_longjmp(png, 1);
    }
    if (depth == 16)
        png_set_scale_16(png);
    if (ctype == PNG_COLOR_TYPE_PALETTE)
        png_set_palette_to_rgb(png);
    if (ctype == PNG_COLOR_TYPE_GRAY && depth < 8)
        png_set_expand_gray_1_2_4_to_8(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS))
        png_set_tRNS_to_alpha(png);
    /* Grey with alpha (or with a tRNS key) becomes RGBA: facetoon images
     * have 1, 3 or 4 channels. */
    if (ctype == PNG_COLOR_TYPE_GRAY_ALPHA ||
        (ctype == PNG_COLOR_TYPE_GRAY && png_get_valid(png, info, PNG_INFO_tRNS)))
        png_set_gray_to_rgb(png);
    if (ow)
        *ow = (int)w;
    if (oh)
        *oh = (int)h;
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    channels = png_get_channels(png, info);
    if ((channels != 1 && channels != 3 && channels != 4) ||
        png_get_bit_depth(png, info) != 8 ||
        png_get_rowbytes(png, info) != (png_size_t)w * (png_size_t)channels) {
        st = FT_ERR_UNSUPPORTED;
        png_longjmp(png, 1);
    }
    if (max_side > 0 && (w > (png_uint_32)max_side || h > (png_uint_32)max_side) &&
        png_get_interlace_type(png, info) == PNG_INTERLACE_NONE) {
        /* decoded row by row into the smaller image */
        ft_status cs = ft__shrink_init(&shrink, (int)w, (int)h, channels, max_side);
        if (cs != FT_OK) {
            st = cs;
            png_longjmp(png, 1);
        }
        rowbuf = ft__alloc_array(w, (size_t)channels);
        if (!rowbuf) {
            st = FT_ERR_NOMEM;
            png_longjmp(png, 1);
        }
        for (y = 0; y < (int)h; y++) {
            png_read_row(png, rowbuf, NULL);
            ft__shrink_row(&shrink, y, rowbuf);
        }
        png_read_end(png, NULL);
        png_destroy_read_struct(&png, &info, NULL);
        ft__free(rowbuf);
        *out = ft__shrink_take(&shrink);
        return FT_OK;
    }
    {
        ft_image *tmp;
        ft_status cs = ft_image_create((int)w, (int)h, channels, &tmp);
        if (cs != FT_OK) {
            st = cs;
            png_longjmp(png, 1);
        }
        img = tmp;
    }
    rows = ft__alloc_array(h, sizeof(png_bytep));
    if (!rows) {
        st = FT_ERR_NOMEM;
        png_longjmp(png, 1);
    }
    for (y = 0; y < (int)h; y++)
        rows[y] = img->data + (ptrdiff_t)y * img->stride;
    png_read_image(png, rows);
    png_read_end(png, NULL);
    png_destroy_read_struct(&png, &info, NULL);
    ft__free(rows);
    if (max_side > 0 && (w > (png_uint_32)max_side || h > (png_uint_32)max_side)) {
        /* interlaced: whole, then shrunk */
        ft_status cs = ft__shrink_init(&shrink, (int)w, (int)h, channels, max_side);
        if (cs != FT_OK) {
            ft_image_destroy(img);
            return cs;
        }
        for (y = 0; y < (int)h; y++)
            ft__shrink_row(&shrink, y, img->data + (ptrdiff_t)y * img->stride);
        ft_image_destroy(img);
        img = ft__shrink_take(&shrink);
    }
    *out = img;
    return FT_OK;
}

typedef struct {
    uint8_t *buf;
    size_t len, cap;
    int failed;
} ft__png_sink;

static void ft__png_write(png_structp png, png_bytep data, png_size_t n)
{
    ft__png_sink *s = png_get_io_ptr(png);
    if (n > s->cap - s->len) {
        size_t ncap = s->cap ? s->cap : 65536;
        uint8_t *nb;
        while (ncap - s->len < n) {
            if (ncap > SIZE_MAX / 2) {
                s->failed = 1;
                png_error(png, "too large");
            }
            ncap *= 2;
        }
        nb = realloc(s->buf, ncap);
        if (!nb) {
            s->failed = 1;
            png_error(png, "out of memory");
        }
        s->buf = nb;
        s->cap = ncap;
    }
    memcpy(s->buf + s->len, data, n);
    s->len += n;
}

static void ft__png_flush(png_structp png)
{
    (void)png;
}

static ft_status ft__image_encode_png_impl(const ft_image *img, uint8_t **bufp, size_t *lenp)
{
    png_structp png;
    png_infop info;
    ft__png_sink sink = {NULL, 0, 0, 0};
    volatile int ctype;
    int y;

    if (!img || !img->data || !bufp || !lenp || img->width < 1 ||
        img->height < 1)
        return FT_ERR_INVALID_ARG;
    *bufp = NULL;
    *lenp = 0;
    switch (img->channels) {
    case 1: ctype = PNG_COLOR_TYPE_GRAY; break;
    case 3: ctype = PNG_COLOR_TYPE_RGB; break;
    case 4: ctype = PNG_COLOR_TYPE_RGB_ALPHA; break;
    default: return FT_ERR_INVALID_ARG;
    }
    png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, ft__png_error,
                                  ft__png_warning);
    if (!png)
        return FT_ERR_NOMEM;
    info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return FT_ERR_NOMEM;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(sink.buf);
        return sink.failed ? FT_ERR_NOMEM : FT_ERR_ENCODE;
    }
    png_set_write_fn(png, &sink, ft__png_write, ft__png_flush);
    /* zlib level 1 with the UP filter: on the 512x512 sample 11 ms and 475 kB
     * against 22 ms / 456 kB (level 3, adaptive filters) and 60 ms / 424 kB
     * (level 6). Speed matters more here: frame folders write many PNGs. */
    png_set_compression_level(png, 1);
    png_set_filter(png, 0, PNG_FILTER_UP);
    png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height,
                 8, ctype, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (y = 0; y < img->height; y++)
        png_write_row(png, img->data + (ptrdiff_t)y * img->stride);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    *bufp = sink.buf;
    *lenp = sink.len;
    return FT_OK;
}

ft_status ft_image_encode_png(const ft_image *img, uint8_t **bufp, size_t *lenp)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(img) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__fail_new(ft__image_encode_png_impl(img, bufp, lenp), seq);
}
