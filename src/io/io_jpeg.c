/* JPEG decode/encode through libjpeg-turbo (libjpeg API), EXIF orientation
 * through libexif. */
#include <limits.h>
#include <stdio.h>
#include <setjmp.h>
#include <stdlib.h>
#include <string.h>

#include <jpeglib.h>
#include <jerror.h>
#include <libexif/exif-data.h>
#include <libexif/exif-mem.h>

#include "../core/ft_internal.h"
#include "io_internal.h"
#include "io_jpeg_internal.h"

void ft__jpeg_error_exit(j_common_ptr cinfo)
{
    ft__jpeg_err *e = (ft__jpeg_err *)cinfo->err;
    longjmp(e->jb, 1);
}

void ft__jpeg_emit(j_common_ptr cinfo, int level)
{
    ft__jpeg_err *e = (ft__jpeg_err *)cinfo->err;
    /* level -1 is a warning; premature end of data is a truncated file,
     * which libjpeg would otherwise pad with grey. */
    if (level < 0) {
        if (e->pub.msg_code == JWRN_JPEG_EOF)
            e->truncated = 1;
        e->pub.num_warnings++;
    }
}

void ft__jpeg_output_message(j_common_ptr cinfo)
{
    (void)cinfo;
}

/* Scans a JPEG may have. A progressive file has about 10 (libjpeg's simple
 * progression: 10 for colour, 6 for grey), but nothing in the format stops
 * a scan from being repeated, and each one is a pass over the whole image's
 * coefficients: 20000 repeats of a 33-byte scan in a 1.5 MB file took 45 s
 * (libjpeg-turbo's djpeg has -maxscans for this). 100 is ten times what an
 * encoder writes and costs a tenth of the 1000 first chosen (1.7 s on an
 * 8192 x 8192 file of repeated scans). */
#define FT__JPEG_MAX_SCANS 100

/* libjpeg's progress monitor, called as it reads the input (for a
 * progressive file, once per row of MCUs of each scan and at each scan's
 * start): stops the decoding once the scans are too many. */
static void ft__jpeg_progress(j_common_ptr cinfo)
{
    ft__jpeg_err *e = (ft__jpeg_err *)cinfo->err;
    if (cinfo->is_decompressor &&
        ((j_decompress_ptr)cinfo)->input_scan_number > FT__JPEG_MAX_SCANS) {
        e->too_many_scans = 1;
        longjmp(e->jb, 1);
    }
}

/* libexif drops entries silently when an allocation fails; its allocator
 * hooks take no context, so a failure is noted in a per-thread flag that
 * ft__exif_orientation resets and reads around each parse. */
static _Thread_local int ft__exif_oom;

static void *ft__exif_alloc(ExifLong n)
{
    void *p = ft__calloc(n, 1);
    if (!p)
        ft__exif_oom = 1;
    return p;
}

static void *ft__exif_realloc(void *p, ExifLong n)
{
    void *q = ft__realloc(p, n);
    if (!q)
        ft__exif_oom = 1;
    return q;
}

static void ft__exif_free(void *p)
{
    ft__free(p);
}

int ft__exif_orientation(const uint8_t *app1, size_t len)
{
    ExifMem *mem;
    ExifData *ed;
    ExifEntry *e;
    int o = 1;

    if (!app1 || len < 6 || len > 0xFFFF || memcmp(app1, "Exif\0\0", 6) != 0)
        return 1;
    ft__exif_oom = 0;
    mem = exif_mem_new(ft__exif_alloc, ft__exif_realloc, ft__exif_free);
    if (!mem)
        return -1;
    ed = exif_data_new_mem(mem);
    exif_mem_unref(mem);
    if (!ed)
        return -1;
    exif_data_load_data(ed, app1, (unsigned int)len);
    e = exif_data_get_entry(ed, EXIF_TAG_ORIENTATION);
    if (e && e->format == EXIF_FORMAT_SHORT && e->components >= 1 && e->data &&
        e->size >= 2) {
        o = exif_get_short(e->data, exif_data_get_byte_order(ed));
        if (o < 1 || o > 8)
            o = 1;
    }
    exif_data_unref(ed);
    return ft__exif_oom ? -1 : o;
}

ft_status ft__apply_orientation(const ft_image *src, int o, ft_image **out)
{
    /* Orientation tags: 1 normal, 2 mirror H, 3 rotate 180, 4 mirror V,
     * 5 transpose, 6 rotate 90 CW, 7 transverse, 8 rotate 90 CCW.
     * For each destination pixel (x, y) find the stored pixel. */
    int swap = o >= 5;
    int dw = swap ? src->height : src->width;
    int dh = swap ? src->width : src->height;
    int x, y, c, ch = src->channels;
    ft_image *dst;
    ft_status st = ft_image_create(dw, dh, ch, &dst);
    if (st != FT_OK)
        return st;
    for (y = 0; y < dh; y++) {
        uint8_t *d = dst->data + (ptrdiff_t)y * dst->stride;
        for (x = 0; x < dw; x++, d += ch) {
            int sx, sy;
            switch (o) {
            case 2: sx = src->width - 1 - x; sy = y; break;
            case 3: sx = src->width - 1 - x; sy = src->height - 1 - y; break;
            case 4: sx = x; sy = src->height - 1 - y; break;
            case 5: sx = y; sy = x; break;
            case 6: sx = y; sy = src->height - 1 - x; break;
            case 7: sx = src->width - 1 - y; sy = src->height - 1 - x; break;
            case 8: sx = src->width - 1 - y; sy = x; break;
            default: sx = x; sy = y; break;
            }
            {
                const uint8_t *s = ft_image_px(src, sx, sy);
                for (c = 0; c < ch; c++)
                    d[c] = s[c];
            }
        }
    }
    *out = dst;
    return FT_OK;
}

long ft__jpeg_memory_limit(const struct jpeg_decompress_struct *cinfo,
                           uint64_t max_pixels)
{
    uint64_t comps = cinfo->num_components > 0 ? (uint64_t)cinfo->num_components : 1;
    uint64_t pad = 32 * ((uint64_t)cinfo->image_width + cinfo->image_height) + 1024;
    uint64_t need;
    if (max_pixels > ((uint64_t)1 << 48))
        return LONG_MAX;
    need = (max_pixels + pad) * comps * sizeof(JCOEF) + ((uint64_t)64 << 20);
    return need > (uint64_t)LONG_MAX ? LONG_MAX : (long)need;
}

ft_status ft__jpeg_decode_error(j_decompress_ptr cinfo)
{
    ft__jpeg_err *e = (ft__jpeg_err *)cinfo->err;
    int code = e->pub.msg_code, m = e->pub.msg_parm.i[0];
    if (e->too_many_scans)
        return ft__fail(FT_ERR_UNSUPPORTED, "JPEG with more than %d scans (a "
                        "progressive one has about 10)", FT__JPEG_MAX_SCANS);
    if (e->truncated || code == JERR_INPUT_EMPTY || code == JERR_INPUT_EOF)
        return FT_ERR_TRUNCATED;
    switch (code) {
    case JERR_OUT_OF_MEMORY:
        return FT_ERR_NOMEM;
    case JERR_IMAGE_TOO_BIG:
        /* a side over libjpeg's JPEG_MAX_DIMENSION, raised with the header */
        if (cinfo->image_width > JPEG_MAX_DIMENSION ||
            cinfo->image_height > JPEG_MAX_DIMENSION)
            return ft__image_too_large(cinfo->image_width, cinfo->image_height,
                                       JPEG_MAX_DIMENSION, UINT64_MAX);
        return FT_ERR_TOO_LARGE;
    case JERR_NO_BACKING_STORE: {
        /* a buffer over max_memory_to_use, which libjpeg would keep on disk */
        long lim = cinfo->mem->max_memory_to_use;
        int mb = lim >= (1L << 20);
        return ft__fail(FT_ERR_TOO_LARGE, "JPEG needs more than the decoder's "
                        "%ld %s memory limit", mb ? lim >> 20 : lim >> 10, mb ? "MB" : "KB");
    }
    case JERR_BAD_PRECISION:
        return ft__fail(FT_ERR_UNSUPPORTED, "%d-bit JPEG is not supported",
                        cinfo->data_precision);
    case JERR_SOF_UNSUPPORTED:
        /* SOF3/7/11/15 lossless, 5/6/13/14 hierarchical (differential) */
        if (m == 0xC3 || m == 0xC7 || m == 0xCB || m == 0xCF)
            return ft__fail(FT_ERR_UNSUPPORTED, "lossless JPEG is not supported");
        if (m == 0xC5 || m == 0xC6 || m == 0xCD || m == 0xCE)
            return ft__fail(FT_ERR_UNSUPPORTED, "hierarchical JPEG is not supported");
        return ft__fail(FT_ERR_UNSUPPORTED, "JPEG process (SOF marker 0x%02X) is not "
                        "supported", m);
    case JERR_ARITH_NOTIMPL:
        return ft__fail(FT_ERR_UNSUPPORTED, "arithmetic-coded JPEG is not supported");
    case JERR_CONVERSION_NOTIMPL:
        return ft__fail(FT_ERR_UNSUPPORTED, "JPEG with %d colour components is not "
                        "supported", cinfo->num_components);
    case JERR_NOT_COMPILED:
    case JERR_NOTIMPL:
        return ft__fail(FT_ERR_UNSUPPORTED, "JPEG uses a feature libjpeg does not "
                        "support here");
    default:
        return FT_ERR_CORRUPT;
    }
}

ft_status ft__jpeg_decode(const uint8_t *buf, size_t len, uint64_t max_pixels,
                          int apply_orientation, int max_side, ft_image **out,
                          int *ow, int *oh)
{
    ft__shrink shrink;
    int volatile shrinking = 0;
    struct jpeg_decompress_struct cinfo;
    struct jpeg_progress_mgr progress;
    ft__jpeg_err jerr;
    ft_image *volatile img = NULL;
    volatile ft_status st = FT_ERR_CORRUPT;
    volatile int orientation = 1;
    int channels;
    int volatile cmyk = 0;
    uint8_t *volatile cmyk_row = NULL;
    uint8_t *volatile rowbuf = NULL;

    *out = NULL;
    memset(&shrink, 0, sizeof shrink);
    memset(&cinfo, 0, sizeof cinfo);
    cinfo.err = jpeg_std_error(&jerr.pub);
    jerr.pub.error_exit = ft__jpeg_error_exit;
    jerr.pub.emit_message = ft__jpeg_emit;
    jerr.pub.output_message = ft__jpeg_output_message;
    jerr.truncated = 0;
    jerr.too_many_scans = 0;
    if (setjmp(jerr.jb)) {
        if (st == FT_ERR_CORRUPT) /* libjpeg's error (ours set st first) */
            st = ft__jpeg_decode_error(&cinfo);
        jpeg_destroy_decompress(&cinfo);
        ft_image_destroy(img);
        ft__free(cmyk_row);
        ft__free(rowbuf);
        ft__shrink_free(&shrink);
        return st;
    }
    jpeg_create_decompress(&cinfo);
    /* every read of the input (the header, the scans, shrunk or not) */
    memset(&progress, 0, sizeof progress);
    progress.progress_monitor = ft__jpeg_progress;
    cinfo.progress = &progress;
    jpeg_mem_src(&cinfo, buf, (unsigned long)len);
    if (apply_orientation)
        jpeg_save_markers(&cinfo, JPEG_APP0 + 1, 0xFFFF);
    jpeg_read_header(&cinfo, TRUE);
    if (jerr.truncated) {
        st = FT_ERR_TRUNCATED;
        longjmp(jerr.jb, 1);
    }
    if (cinfo.image_width > FT_MAX_DIM || cinfo.image_height > FT_MAX_DIM ||
        (uint64_t)cinfo.image_width * cinfo.image_height > max_pixels) {
        st = ft__image_too_large(cinfo.image_width, cinfo.image_height, FT_MAX_DIM,
                                 max_pixels);
        longjmp(jerr.jb, 1);
    }
    cinfo.mem->max_memory_to_use = ft__jpeg_memory_limit(&cinfo, max_pixels);
    if (apply_orientation) {
        jpeg_saved_marker_ptr m;
        for (m = cinfo.marker_list; m; m = m->next)
            if (m->marker == JPEG_APP0 + 1 && m->data_length >= 6 &&
                memcmp(m->data, "Exif\0\0", 6) == 0) {
                orientation = ft__exif_orientation(m->data, m->data_length);
                if (orientation < 0) {
                    st = FT_ERR_NOMEM;
                    longjmp(jerr.jb, 1);
                }
                break;
            }
    }
    if (cinfo.jpeg_color_space == JCS_GRAYSCALE) {
        cinfo.out_color_space = JCS_GRAYSCALE;
        channels = 1;
    } else if (cinfo.jpeg_color_space == JCS_CMYK ||
               cinfo.jpeg_color_space == JCS_YCCK) {
        /* libjpeg-turbo decodes CMYK (and YCCK to CMYK); RGB is ours */
        cinfo.out_color_space = JCS_CMYK;
        cmyk = 1;
        channels = 3;
    } else {
        cinfo.out_color_space = JCS_RGB;
        channels = 3;
    }
    if (max_side > 0 &&
        (cinfo.image_width > (JDIMENSION)max_side ||
         cinfo.image_height > (JDIMENSION)max_side)) {
        /* the DCT scales by 1/2, 1/4 or 1/8 for free; the rest is an area
         * average of the rows as they come */
        unsigned longer = cinfo.image_width > cinfo.image_height
                              ? cinfo.image_width : cinfo.image_height, d = 8;
        while (d > 1 && (longer + d - 1) / d < (unsigned)max_side)
            d /= 2;
        cinfo.scale_num = 1;
        cinfo.scale_denom = d;
        shrinking = 1;
    }
    jpeg_start_decompress(&cinfo);
    if (cmyk) {
        if (cinfo.output_components != 4) {
            st = ft__fail(FT_ERR_UNSUPPORTED, "CMYK JPEG decoded to %d components",
                          cinfo.output_components);
            longjmp(jerr.jb, 1);
        }
        cmyk_row = ft__alloc_array((size_t)cinfo.output_width, 4);
        if (!cmyk_row) {
            st = FT_ERR_NOMEM;
            longjmp(jerr.jb, 1);
        }
    } else if (cinfo.output_components != channels) {
        st = ft__fail(FT_ERR_UNSUPPORTED, "JPEG decoded to %d components, not %d",
                      cinfo.output_components, channels);
        longjmp(jerr.jb, 1);
    }
    if (shrinking) {
        ft_status cs = ft__shrink_init(&shrink, (int)cinfo.output_width,
                                       (int)cinfo.output_height, channels,
                                       max_side);
        if (cs == FT_OK && !(rowbuf = ft__alloc_array(cinfo.output_width, 4)))
            cs = FT_ERR_NOMEM;
        if (cs != FT_OK) {
            st = cs;
            longjmp(jerr.jb, 1);
        }
    } else {
        ft_image *tmp;
        ft_status cs = ft_image_create((int)cinfo.output_width,
                                       (int)cinfo.output_height, channels, &tmp);
        if (cs != FT_OK) {
            st = cs;
            longjmp(jerr.jb, 1);
        }
        img = tmp;
    }
    while (cinfo.output_scanline < cinfo.output_height) {
        int yrow = (int)cinfo.output_scanline;
        uint8_t *dst = shrinking ? rowbuf
                                 : img->data + (ptrdiff_t)cinfo.output_scanline * img->stride;
        JSAMPROW row = cmyk ? cmyk_row : dst;
        jpeg_read_scanlines(&cinfo, &row, 1);
        if (cmyk) {
            /* Adobe writes CMYK inverted (0 = full ink): R = C K / 255;
             * without its marker, R = (255 - C)(255 - K) / 255 */
            unsigned x, inv = cinfo.saw_Adobe_marker ? 0u : 255u;
            for (x = 0; x < cinfo.output_width; x++) {
                const uint8_t *q = cmyk_row + 4 * x;
                unsigned k = q[3] ^ inv, c;
                for (c = 0; c < 3; c++)
                    dst[3 * x + c] = (uint8_t)(((q[c] ^ inv) * k + 127) / 255);
            }
        }
        if (jerr.truncated) {
            st = FT_ERR_TRUNCATED;
            longjmp(jerr.jb, 1);
        }
        if (shrinking)
            ft__shrink_row(&shrink, yrow, rowbuf);
    }
    jpeg_finish_decompress(&cinfo);
    if (jerr.truncated) {
        st = FT_ERR_TRUNCATED;
        longjmp(jerr.jb, 1);
    }
    if (ow)
        *ow = (int)(orientation >= 5 ? cinfo.image_height : cinfo.image_width);
    if (oh)
        *oh = (int)(orientation >= 5 ? cinfo.image_width : cinfo.image_height);
    jpeg_destroy_decompress(&cinfo);
    ft__free(cmyk_row);
    cmyk_row = NULL;
    ft__free(rowbuf);
    rowbuf = NULL;
    if (shrinking)
        img = ft__shrink_take(&shrink);
    if (orientation != 1) {
        ft_image *rot;
        ft_status rs = ft__apply_orientation(img, orientation, &rot);
        ft_image_destroy(img);
        if (rs != FT_OK)
            return rs;
        *out = rot;
        return FT_OK;
    }
    *out = img;
    return FT_OK;
}

void ft__jpeg_encode_setup(struct jpeg_compress_struct *cinfo, int width, int height,
                           int grey, int quality)
{
    cinfo->image_width = (JDIMENSION)width;
    cinfo->image_height = (JDIMENSION)height;
    cinfo->input_components = grey ? 1 : 3;
    cinfo->in_color_space = grey ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_set_defaults(cinfo);
    jpeg_set_quality(cinfo, quality, TRUE);
    if (quality >= 90 && cinfo->num_components == 3) {
        /* High quality: keep full-resolution chroma (4:4:4), as most tools
         * do; 4:2:0 visibly smears coloured edges. */
        int ci;
        for (ci = 0; ci < 3; ci++) {
            cinfo->comp_info[ci].h_samp_factor = 1;
            cinfo->comp_info[ci].v_samp_factor = 1;
        }
    }
}

ft_status ft__jpeg_encode_rect(const ft_image *img, int x0, int y0, int w, int h,
                               int quality, uint8_t **bufp, size_t *lenp)
{
    struct jpeg_compress_struct cinfo;
    ft__jpeg_err jerr;
    uint8_t *volatile row = NULL;
    int x;

    *bufp = NULL;
    *lenp = 0;
    memset(&cinfo, 0, sizeof cinfo);
    cinfo.err = jpeg_std_error(&jerr.pub);
    jerr.pub.error_exit = ft__jpeg_error_exit;
    jerr.pub.emit_message = ft__jpeg_emit;
    jerr.pub.output_message = ft__jpeg_output_message;
    jerr.truncated = 0;
    jerr.outbuf = NULL;
    jerr.outlen = 0;
    if (setjmp(jerr.jb)) {
        jpeg_destroy_compress(&cinfo);
        free(jerr.outbuf);
        ft__free(row);
        return FT_ERR_ENCODE;
    }
    jpeg_create_compress(&cinfo);
    jpeg_mem_dest(&cinfo, &jerr.outbuf, &jerr.outlen);
    ft__jpeg_encode_setup(&cinfo, w, h, img->channels == 1, quality);
    if (img->channels == 4) {
        row = ft__alloc_array((size_t)w, 3);
        if (!row)
            longjmp(jerr.jb, 1);
    }
    jpeg_start_compress(&cinfo, TRUE);
    while (cinfo.next_scanline < cinfo.image_height) {
        const uint8_t *s = img->data + (ptrdiff_t)(y0 + (int)cinfo.next_scanline) * img->stride +
                           (ptrdiff_t)x0 * img->channels;
        JSAMPROW r;
        if (img->channels == 4) {
            for (x = 0; x < w; x++) {
                row[3 * x] = s[4 * x];
                row[3 * x + 1] = s[4 * x + 1];
                row[3 * x + 2] = s[4 * x + 2];
            }
            r = row;
        } else {
            r = (JSAMPROW)s;
        }
        jpeg_write_scanlines(&cinfo, &r, 1);
    }
    jpeg_finish_compress(&cinfo);
    jpeg_destroy_compress(&cinfo);
    ft__free(row);
    *bufp = jerr.outbuf;
    *lenp = jerr.outlen;
    return FT_OK;
}

static ft_status ft__image_encode_jpeg_impl(const ft_image *img, int quality, uint8_t **bufp,
                                            size_t *lenp)
{
    if (!img || !img->data || !bufp || !lenp || img->width < 1 ||
        img->height < 1 || (img->channels != 1 && img->channels != 3 &&
                            img->channels != 4))
        return FT_ERR_INVALID_ARG;
    if (quality < 1 || quality > 100)
        return FT_ERR_RANGE;
    return ft__jpeg_encode_rect(img, 0, 0, img->width, img->height, quality, bufp, lenp);
}

ft_status ft_image_encode_jpeg(const ft_image *img, int quality, uint8_t **bufp,
                               size_t *lenp)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(img) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__fail_new(ft__image_encode_jpeg_impl(img, quality, bufp, lenp), seq);
}
