/* Format dispatch, whole-file reads and atomic writes. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <inttypes.h>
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

/* A pixel count in a message: "400 MP" from a million on, else plain. */
static void ft__pixels_text(uint64_t n, char *buf, size_t cap)
{
    if (n >= 1000000)
        snprintf(buf, cap, "%g MP", (double)n / 1e6);
    else
        snprintf(buf, cap, "%" PRIu64, n);
}

ft_status ft__image_too_large(uint64_t w, uint64_t h, uint64_t max_side,
                              uint64_t max_pixels)
{
    char px[32], lim[32];
    if (w > max_side || h > max_side)
        return ft__fail(FT_ERR_TOO_LARGE, "image is %" PRIu64 " x %" PRIu64
                        " pixels, a side over the side limit of %" PRIu64,
                        w, h, max_side);
    ft__pixels_text(w * h, px, sizeof px);
    ft__pixels_text(max_pixels, lim, sizeof lim);
    return ft__fail(FT_ERR_TOO_LARGE, "image is %" PRIu64 " x %" PRIu64
                    " pixels (%s), over the pixel limit of %s", w, h, px, lim);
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

/* "2 GB", "1 MB", "64 KB" or "10 bytes": a size limit in a message. */
static void ft__size_text(size_t n, char *buf, size_t cap)
{
    if (n >= ((size_t)1 << 30) && n % ((size_t)1 << 30) == 0)
        snprintf(buf, cap, "%zu GB", n >> 30);
    else if (n >= ((size_t)1 << 20) && n % ((size_t)1 << 20) == 0)
        snprintf(buf, cap, "%zu MB", n >> 20);
    else if (n >= 1024 && n % 1024 == 0)
        snprintf(buf, cap, "%zu KB", n >> 10);
    else
        snprintf(buf, cap, "%zu bytes", n);
}

static ft_status ft__too_big(size_t max_bytes)
{
    char lim[32];
    ft__size_text(max_bytes, lim, sizeof lim);
    return ft__fail(FT_ERR_TOO_LARGE, "file larger than the %s limit", lim);
}

/* Its first bytes: FT_OK when they start a PNG or a JPEG. */
static ft_status ft__image_sniff(const uint8_t *head, size_t n)
{
    return ft_detect_format(head, n) != FT_FORMAT_UNKNOWN ? FT_OK : FT_ERR_FORMAT;
}

/* The first bytes sniff is given (when it is set): a file shorter than this
 * is left whole to the decoder, which tells truncated from unknown. */
#define FT__SNIFF_LEN 8

/* ft_read_file, with sniff (may be NULL) judging the first FT__SNIFF_LEN
 * bytes before anything else is read or allocated, so that a stream or a
 * large file that is not what the caller reads costs one small read. A
 * regular file's buffer is allocated once, at its size (fstat), and one
 * over max_bytes is refused before it is read; streams (standard input, a
 * FIFO, a device) have no size and grow the buffer as they come. */
static ft_status ft__read_file_sniff(const char *path, size_t max_bytes,
                                     ft_status (*sniff)(const uint8_t *, size_t),
                                     uint8_t **bufp, size_t *lenp)
{
    FILE *f;
    struct stat sb;
    uint8_t head[FT__SNIFF_LEN], *buf = NULL;
    size_t len = 0, cap = 0, n;
    int in;
    ft_status st = FT_OK;

    if (!path || !bufp || !lenp || max_bytes == SIZE_MAX)
        return FT_ERR_INVALID_ARG;
    *bufp = NULL;
    *lenp = 0;
    in = strcmp(path, "-") == 0;
    f = in ? stdin : fopen(path, "rb");
    if (!f)
        return ft__fail(FT_ERR_IO, "cannot open %s: %s", path, strerror(errno));
    if (fstat(fileno(f), &sb) == 0 && S_ISREG(sb.st_mode) && sb.st_size > 0) {
        /* what is left from the current offset (standard input may be a
         * file read partly); the size is a first guess only, a file that
         * grows while it is read is read on */
        off_t at = lseek(fileno(f), 0, SEEK_CUR);
        uint64_t left = (uint64_t)sb.st_size;
        if (at > 0)
            left = at < sb.st_size ? left - (uint64_t)at : 0;
        if (left > max_bytes) {
            st = ft__too_big(max_bytes);
            goto done;
        }
        if (left > 0)
            cap = (size_t)left + 1; /* + 1: the end is seen without a regrowth */
    }
    n = fread(head, 1, sizeof head, f);
    if (ferror(f))
        goto failed;
    if (n == sizeof head && sniff && (st = sniff(head, n)) != FT_OK)
        goto done;
    if (n < sizeof head)
        cap = n; /* all there is */
    else if (cap < sizeof head)
        cap = max_bytes < 65536 ? max_bytes + 1 : 65536;
    if (cap < n)
        cap = n;
    if (cap > 0) {
        buf = ft__malloc(cap);
        if (!buf) {
            st = FT_ERR_NOMEM;
            goto done;
        }
        memcpy(buf, head, n);
        len = n;
    }
    /* a full head: there may be more (a short read is the end) */
    while (n > 0 && len >= sizeof head) {
        if (len == cap) {
            size_t ncap = cap <= max_bytes / 2 ? cap * 2 : max_bytes + 1;
            uint8_t *nb;
            if (len > max_bytes)
                break;
            nb = ft__realloc(buf, ncap);
            if (!nb) {
                st = FT_ERR_NOMEM;
                goto done;
            }
            buf = nb;
            cap = ncap;
        }
        n = fread(buf + len, 1, cap - len, f);
        len += n;
        if (ferror(f))
            goto failed;
    }
    if (len > max_bytes)
        st = ft__too_big(max_bytes);
    else if (len == 0)
        st = FT_ERR_EMPTY;
    goto done;
failed:
    st = ft__fail(FT_ERR_IO, "cannot read %s: %s", in ? "standard input" : path,
                  strerror(errno));
done:
    if (!in)
        fclose(f);
    if (st != FT_OK) {
        ft__free(buf);
        return st;
    }
    *bufp = buf;
    *lenp = len;
    return FT_OK;
}

static ft_status ft__read_file_impl(const char *path, size_t max_bytes, uint8_t **bufp,
                       size_t *lenp)
{
    return ft__read_file_sniff(path, max_bytes, NULL, bufp, lenp);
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
    /* not a PNG or a JPEG (a device, a stream, a large file of something
     * else): refused from its first bytes, before the rest is read */
    st = ft__read_file_sniff(path, FT__MAX_FILE_BYTES, ft__image_sniff, &buf, &len);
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
