/* Format dispatch, whole-file reads and atomic writes. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../core/ft_internal.h"
#include "io_internal.h"
#include "facetoon/output.h"

/* Largest encoded file we read: generous for a 100 MP PNG. */
#define FT__MAX_FILE_BYTES ((size_t)1 << 31)

void ft_load_opts_init(ft_load_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->max_pixels = FT_DEFAULT_MAX_PIXELS;
}

ft_file_format ft_detect_format(const uint8_t *buf, size_t len)
{
    static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (!buf)
        return FT_FORMAT_UNKNOWN;
    if (len >= 8 && memcmp(buf, png_sig, 8) == 0)
        return FT_FORMAT_PNG;
    if (len >= 3 && buf[0] == 0xFF && buf[1] == 0xD8 && buf[2] == 0xFF)
        return FT_FORMAT_JPEG;
    return FT_FORMAT_UNKNOWN;
}

static ft_status ft__load_mem(const uint8_t *buf, size_t len,
                              const ft_load_opts *opts, ft_image **out,
                              int *fw, int *fh)
{
    ft_load_opts def;
    uint64_t maxpx;

    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!buf && len)
        return FT_ERR_INVALID_ARG;
    if (!opts) {
        ft_load_opts_init(&def);
        opts = &def;
    }
    maxpx = opts->max_pixels ? opts->max_pixels : FT_DEFAULT_MAX_PIXELS;
    if (len == 0)
        return FT_ERR_EMPTY;
    switch (ft_detect_format(buf, len)) {
    case FT_FORMAT_PNG:
        return ft__png_decode(buf, len, maxpx, opts->max_side, out, fw, fh);
    case FT_FORMAT_JPEG:
        return ft__jpeg_decode(buf, len, maxpx, !opts->no_orientation,
                               opts->max_side, out, fw, fh);
    default:
        /* A prefix of a signature is a truncated file, not another format. */
        if (len < 8 && (memcmp(buf, "\x89PNG\r\n\x1a\n", len) == 0 ||
                        (len < 3 && memcmp(buf, "\xFF\xD8\xFF", len) == 0)))
            return FT_ERR_TRUNCATED;
        return FT_ERR_FORMAT;
    }
}

static ft_status ft__image_load_mem_impl(const uint8_t *buf, size_t len,
                            const ft_load_opts *opts, ft_image **out)
{
    return ft__load_mem(buf, len, opts, out, NULL, NULL);
}

ft_status ft_image_load_mem(const uint8_t *buf, size_t len,
                            const ft_load_opts *opts, ft_image **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__image_load_mem_impl(buf, len, opts, out), seq);
}

static ft_status ft__read_file_impl(const char *path, size_t max_bytes, uint8_t **bufp,
                       size_t *lenp)
{
    FILE *f;
    uint8_t *buf = NULL;
    size_t len = 0, cap = 0;

    if (!path || !bufp || !lenp)
        return FT_ERR_INVALID_ARG;
    *bufp = NULL;
    *lenp = 0;
    f = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
    if (!f)
        return ft__fail(FT_ERR_IO, "cannot open %s: %s", path, strerror(errno));
    for (;;) {
        size_t n;
        if (len == cap) {
            size_t ncap = cap ? cap * 2 : 65536;
            uint8_t *nb;
            if (cap >= max_bytes) {
                ft__free(buf);
                if (f != stdin)
                    fclose(f);
                return FT_ERR_TOO_LARGE;
            }
            if (ncap > max_bytes)
                ncap = max_bytes;
            nb = ft__realloc(buf, ncap);
            if (!nb) {
                ft__free(buf);
                if (f != stdin)
                    fclose(f);
                return FT_ERR_NOMEM;
            }
            buf = nb;
            cap = ncap;
        }
        n = fread(buf + len, 1, cap - len, f);
        len += n;
        if (n == 0) {
            int err = ferror(f), e = errno, in = f == stdin;
            if (!in)
                fclose(f);
            if (err) {
                ft__free(buf);
                return ft__fail(FT_ERR_IO, "cannot read %s: %s",
                                in ? "standard input" : path, strerror(e));
            }
            break;
        }
    }
    if (len == 0) {
        ft__free(buf);
        return FT_ERR_EMPTY;
    }
    *bufp = buf;
    *lenp = len;
    return FT_OK;
}

ft_status ft_read_file(const char *path, size_t max_bytes, uint8_t **bufp,
                       size_t *lenp)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__read_file_impl(path, max_bytes, bufp, lenp), seq);
}

static ft_status ft__image_load_impl(const char *path, const ft_load_opts *opts,
                        ft_image **out)
{
    return ft_image_load_sized(path, opts, out, NULL, NULL);
}

ft_status ft_image_load(const char *path, const ft_load_opts *opts,
                        ft_image **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__image_load_impl(path, opts, out), seq);
}

static ft_status ft__image_load_sized_impl(const char *path, const ft_load_opts *opts,
                              ft_image **out, int *full_w, int *full_h)
{
    int fw = 0, fh = 0;
    uint8_t *buf;
    size_t len;
    ft_status st;

    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    st = ft_read_file(path, FT__MAX_FILE_BYTES, &buf, &len);
    if (st != FT_OK)
        return st;
    st = ft__load_mem(buf, len, opts, out, &fw, &fh);
    ft__free(buf);
    if (st == FT_OK) {
        if (full_w)
            *full_w = fw ? fw : (*out)->width;
        if (full_h)
            *full_h = fh ? fh : (*out)->height;
    }
    return st;
}

ft_status ft_image_load_sized(const char *path, const ft_load_opts *opts,
                              ft_image **out, int *full_w, int *full_h)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__image_load_sized_impl(path, opts, out, full_w, full_h), seq);
}

static ft_status ft__write_file_atomic_impl(const char *path, const void *buf, size_t len)
{
    ft_output *o;
    ft_status st;

    if (!path || (!buf && len))
        return FT_ERR_INVALID_ARG;
    st = ft_output_open(path, FT_OUTPUT_FILE, &o);
    if (st != FT_OK)
        return st;
    st = ft_output_write(o, buf, len);
    if (st != FT_OK) {
        ft_output_abort(o);
        return st;
    }
    return ft_output_commit(o);
}

ft_status ft_write_file_atomic(const char *path, const void *buf, size_t len)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__write_file_atomic_impl(path, buf, len), seq);
}

static ft_status ft__save_encoded(ft_status st, uint8_t *buf, size_t len,
                                  const char *path)
{
    if (st == FT_OK)
        st = ft_write_file_atomic(path, buf, len);
    free(buf);
    return st;
}

static ft_status ft__image_save_png_impl(const ft_image *img, const char *path)
{
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_status st = ft_image_encode_png(img, &buf, &len);
    return ft__save_encoded(st, buf, len, path);
}

ft_status ft_image_save_png(const ft_image *img, const char *path)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__image_save_png_impl(img, path), seq);
}

static ft_status ft__image_save_jpeg_impl(const ft_image *img, int quality, const char *path)
{
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_status st = ft_image_encode_jpeg(img, quality, &buf, &len);
    return ft__save_encoded(st, buf, len, path);
}

ft_status ft_image_save_jpeg(const ft_image *img, int quality, const char *path)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__image_save_jpeg_impl(img, quality, path), seq);
}
