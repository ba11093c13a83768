/* ft_jpeg_stream: JPEG frames of one size that reuse the DCT coefficients
 * of the MCUs that did not change since the last frame.
 *
 * A JPEG's quantised coefficients of an MCU depend only on the MCU's own
 * pixels (no smoothing, the chroma downsampled inside the MCU, the edge
 * MCUs padded from the image's last column and row), so the coefficients of
 * the changed MCUs' bounding box, encoded by libjpeg as an image of its own
 * and read back with jpeg_read_coefficients, are the full image's there.
 * The frame is then written from the whole coefficient set with
 * jpeg_write_coefficients: libjpeg's entropy coder over every block, the
 * same bytes as ft_image_encode_jpeg (the colour conversion, downsampling
 * and DCT run only over the changed box). */
#include <stdlib.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "io_jpeg_internal.h"

struct ft_jpeg_stream {
    int quality;
    int valid;                      /* the cache holds the last frame */
    int w, h, ch;
    int mcu_w, mcu_h, mx, my;       /* MCU size (px), MCUs across / down */
    int ncomp, hs[3], vs[3];        /* components and their sampling */
    uint8_t *prev;                  /* the last frame, w * ch per row */
    long last_mcus;                 /* transformed by the last encode */
    /* The cache: a decompressor that read the first frame's coefficients
     * (jpeg_read_coefficients) and is kept open with them, patched frame
     * by frame; the compressor that writes them (as jpegtran does). */
    struct jpeg_decompress_struct d;
    ft__jpeg_err de;
    int d_live;
    jvirt_barray_ptr *arr;
    struct jpeg_compress_struct c;
    ft__jpeg_err ce;
    int c_live;
};

static ft_status ft__jpeg_stream_create_impl(int quality, ft_jpeg_stream **out)
{
    ft_jpeg_stream *s;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (quality < 1 || quality > 100)
        return FT_ERR_RANGE;
    s = ft__calloc(1, sizeof *s);
    if (!s)
        return FT_ERR_NOMEM;
    s->quality = quality;
    *out = s;
    return FT_OK;
}

ft_status ft_jpeg_stream_create(int quality, ft_jpeg_stream **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__jpeg_stream_create_impl(quality, out), seq);
}

static void ft__stream_drop(ft_jpeg_stream *s)
{
    if (s->d_live)
        jpeg_destroy_decompress(&s->d);
    if (s->c_live)
        jpeg_destroy_compress(&s->c);
    s->d_live = s->c_live = 0;
    s->arr = NULL;
    s->valid = 0;
    ft__free(s->prev);
    s->prev = NULL;
}

long ft_jpeg_stream_last_mcus(const ft_jpeg_stream *s)
{
    return s ? s->last_mcus : 0;
}

void ft_jpeg_stream_destroy(ft_jpeg_stream *s)
{
    if (!s)
        return;
    ft__stream_drop(s);
    ft__free(s);
}

static void ft__err_init(ft__jpeg_err *e, struct jpeg_error_mgr **slot)
{
    *slot = jpeg_std_error(&e->pub);
    e->pub.error_exit = ft__jpeg_error_exit;
    e->pub.emit_message = ft__jpeg_emit;
    e->pub.output_message = ft__jpeg_output_message;
    e->truncated = 0;
    e->outbuf = NULL;
    e->outlen = 0;
}

/* The cache from the first frame img and its JPEG buf (the stream's state
 * otherwise dropped). 0 on success. */
static int ft__stream_setup(ft_jpeg_stream *s, const ft_image *img, const uint8_t *buf,
                            size_t len)
{
    int ci;
    size_t n;
    ft__stream_drop(s);
    if (!ft__mul_size((size_t)img->width * img->channels, (size_t)img->height, &n))
        return -1;
    s->prev = ft__malloc(n);
    if (!s->prev)
        return -1;
    memset(&s->d, 0, sizeof s->d);
    memset(&s->c, 0, sizeof s->c);
    ft__err_init(&s->de, &s->d.err);
    ft__err_init(&s->ce, &s->c.err);
    if (setjmp(s->de.jb)) {
        ft__stream_drop(s);
        return -1;
    }
    if (setjmp(s->ce.jb)) {
        ft__stream_drop(s);
        return -1;
    }
    jpeg_create_decompress(&s->d);
    s->d_live = 1;
    jpeg_create_compress(&s->c);
    s->c_live = 1;
    jpeg_mem_src(&s->d, buf, (unsigned long)len);
    jpeg_read_header(&s->d, TRUE);
    s->arr = jpeg_read_coefficients(&s->d);
    s->ncomp = s->d.num_components;
    if (!s->arr || s->de.truncated || s->ncomp < 1 || s->ncomp > 3)
        longjmp(s->de.jb, 1);
    for (ci = 0; ci < s->ncomp; ci++) {
        s->hs[ci] = s->d.comp_info[ci].h_samp_factor;
        s->vs[ci] = s->d.comp_info[ci].v_samp_factor;
    }
    s->mcu_w = 8 * s->d.max_h_samp_factor;
    s->mcu_h = 8 * s->d.max_v_samp_factor;
    s->mx = (img->width + s->mcu_w - 1) / s->mcu_w;
    s->my = (img->height + s->mcu_h - 1) / s->mcu_h;
    /* the source is read: buf is not used again */
    s->w = img->width;
    s->h = img->height;
    s->ch = img->channels;
    return 0;
}

/* The quantised coefficients of the JPEG buf (an image whose top-left
 * MCU is MCU (mx0, my0) of the frame) into the cache. 0 on success. */
static int ft__stream_take(ft_jpeg_stream *s, const uint8_t *buf, size_t len, int mx0,
                           int my0)
{
    struct jpeg_decompress_struct d;
    ft__jpeg_err e;
    jvirt_barray_ptr *src;
    int ci;
    memset(&d, 0, sizeof d);
    ft__err_init(&e, &d.err);
    if (setjmp(e.jb)) {
        jpeg_destroy_decompress(&d);
        return -1;
    }
    if (setjmp(s->de.jb)) {   /* the cache's own decompressor */
        jpeg_destroy_decompress(&d);
        return -1;
    }
    jpeg_create_decompress(&d);
    jpeg_mem_src(&d, buf, (unsigned long)len);
    jpeg_read_header(&d, TRUE);
    if (d.num_components != s->ncomp)
        longjmp(e.jb, 1);
    src = jpeg_read_coefficients(&d);
    if (!src || e.truncated)
        longjmp(e.jb, 1);
    for (ci = 0; ci < s->ncomp; ci++) {
        const jpeg_component_info *cp = &d.comp_info[ci];
        JDIMENSION bw = cp->width_in_blocks, bh = cp->height_in_blocks, by, k;
        JDIMENSION vs = (JDIMENSION)s->vs[ci];
        int bx0 = mx0 * s->hs[ci], by0 = my0 * s->vs[ci];
        if (cp->h_samp_factor != s->hs[ci] || cp->v_samp_factor != s->vs[ci] ||
            bx0 + (int)bw > (int)s->d.comp_info[ci].width_in_blocks ||
            by0 + (int)bh > (int)s->d.comp_info[ci].height_in_blocks)
            longjmp(e.jb, 1);
        for (by = 0; by < bh; by += vs) {
            JDIMENSION rows = bh - by < vs ? bh - by : vs;
            JBLOCKARRAY from = d.mem->access_virt_barray((j_common_ptr)&d, src[ci], by, rows,
                                                         FALSE);
            JBLOCKARRAY to = s->d.mem->access_virt_barray(
                (j_common_ptr)&s->d, s->arr[ci], (JDIMENSION)by0 + by, rows, TRUE);
            for (k = 0; k < rows; k++)
                memcpy(to[k] + bx0, from[k], (size_t)bw * sizeof(JBLOCK));
        }
    }
    jpeg_destroy_decompress(&d);
    return 0;
}

/* The frame from the cache. 0 on success; the stream is dropped on a
 * failure. */
static int ft__stream_write(ft_jpeg_stream *s, uint8_t **bufp, size_t *lenp)
{
    s->ce.outbuf = NULL;
    s->ce.outlen = 0;
    if (setjmp(s->ce.jb)) {
        free(s->ce.outbuf);
        ft__stream_drop(s);
        return -1;
    }
    jpeg_mem_dest(&s->c, &s->ce.outbuf, &s->ce.outlen);
    ft__jpeg_encode_setup(&s->c, s->w, s->h, s->ch == 1, s->quality);
    jpeg_write_coefficients(&s->c, s->arr);
    jpeg_finish_compress(&s->c);
    *bufp = s->ce.outbuf;
    *lenp = s->ce.outlen;
    return 0;
}

static void ft__store_rows(ft_jpeg_stream *s, const ft_image *img, int x0, int y0, int x1,
                           int y1)
{
    size_t row = (size_t)s->w * s->ch;
    int y;
    for (y = y0; y < y1; y++)
        memcpy(s->prev + row * y + (size_t)x0 * s->ch,
               img->data + (ptrdiff_t)y * img->stride + (ptrdiff_t)x0 * s->ch,
               (size_t)(x1 - x0) * s->ch);
}

static ft_status ft__jpeg_stream_encode_impl(ft_jpeg_stream *s, const ft_image *img,
                                              uint8_t **bufp, size_t *lenp)
{
    size_t row;
    int y, mxa = 0, mya = 0, mxb = -1, myb = -1;
    ft_status st;

    if (bufp)
        *bufp = NULL;
    if (lenp)
        *lenp = 0;
    if (!s || !img || !img->data || !bufp || !lenp || img->width < 1 || img->height < 1 ||
        (img->channels != 1 && img->channels != 3 && img->channels != 4))
        return FT_ERR_INVALID_ARG;
    if (!s->valid || img->width != s->w || img->height != s->h || img->channels != s->ch) {
        /* a first frame: in full, and its coefficients kept */
        st = ft__jpeg_encode_rect(img, 0, 0, img->width, img->height, s->quality, bufp, lenp);
        if (st != FT_OK)
            return st;
        s->last_mcus = -1;   /* all: set below once the MCU size is known */
        if (ft__stream_setup(s, img, *bufp, *lenp) == 0) {
            ft__store_rows(s, img, 0, 0, img->width, img->height);
            s->valid = 1;
            s->last_mcus = (long)s->mx * s->my;
        } else {
            ft__stream_drop(s);
        }
        return FT_OK;
    }
    s->last_mcus = 0;
    /* the changed MCUs' bounding box */
    row = (size_t)s->w * s->ch;
    for (y = 0; y < s->h; y++) {
        const uint8_t *a = img->data + (ptrdiff_t)y * img->stride, *b = s->prev + row * y;
        int m;
        if (memcmp(a, b, row) == 0)
            continue;
        for (m = 0; m < s->mx; m++) {
            int x0 = m * s->mcu_w, x1 = x0 + s->mcu_w > s->w ? s->w : x0 + s->mcu_w;
            if ((mxb < 0 || m < mxa || m > mxb) &&
                memcmp(a + (size_t)x0 * s->ch, b + (size_t)x0 * s->ch,
                       (size_t)(x1 - x0) * s->ch) != 0) {
                if (mxb < 0) {
                    mxa = mxb = m;
                    mya = y / s->mcu_h;
                } else {
                    mxa = m < mxa ? m : mxa;
                    mxb = m > mxb ? m : mxb;
                }
            }
        }
        if (mxb >= 0)
            myb = y / s->mcu_h;
    }
    if (mxb >= 0) {
        int x0 = mxa * s->mcu_w, y0 = mya * s->mcu_h;
        int x1 = (mxb + 1) * s->mcu_w > s->w ? s->w : (mxb + 1) * s->mcu_w;
        int y1 = (myb + 1) * s->mcu_h > s->h ? s->h : (myb + 1) * s->mcu_h;
        uint8_t *part = NULL;
        size_t plen = 0;
        st = ft__jpeg_encode_rect(img, x0, y0, x1 - x0, y1 - y0, s->quality, &part, &plen);
        if (st != FT_OK || ft__stream_take(s, part, plen, mxa, mya) != 0) {
            free(part);
            ft__stream_drop(s);
            s->last_mcus = -1;
            return ft__jpeg_encode_rect(img, 0, 0, img->width, img->height, s->quality, bufp,
                                        lenp);
        }
        free(part);
        ft__store_rows(s, img, x0, y0, x1, y1);
        s->last_mcus = (long)(mxb - mxa + 1) * (myb - mya + 1);
    }
    if (ft__stream_write(s, bufp, lenp) != 0)
        return ft__jpeg_encode_rect(img, 0, 0, img->width, img->height, s->quality, bufp,
                                    lenp);
    return FT_OK;
}

ft_status ft_jpeg_stream_encode(ft_jpeg_stream *s, const ft_image *img, uint8_t **bufp,
                                size_t *lenp)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(img) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__fail_new(ft__jpeg_stream_encode_impl(s, img, bufp, lenp), seq);
}
