/*
 * facetoon/image.h - the one image type, views, and PNG/JPEG I/O.
 *
 * Usage:
 *     ft_image *img = NULL;
 *     ft_load_opts lo;
 *     ft_load_opts_init(&lo);
 *     lo.max_pixels = 40000000;            // optional, default 100 MP
 *     if (ft_image_load("face.jpg", &lo, &img) != FT_OK) ...;
 *     ft_image crop = ft_image_view(img, 10, 10, 64, 64);   // no copy
 *     if (ft_image_save_png(&crop, "crop.png") != FT_OK) ...
 *     ft_image_destroy(img);
 *
 * Pixels are 8-bit, interleaved: 1 channel = grey, 3 = RGB, 4 = RGBA with
 * straight (not premultiplied) alpha. Rows are `stride` BYTES apart (stride
 * >= width * channels). A view points into another image's pixels and does
 * not own them: never pass a view to ft_image_destroy.
 */
#ifndef FACETOON_IMAGE_H
#define FACETOON_IMAGE_H

#include "facetoon/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_image {
    int width, height;
    int channels;      /* 1 grey, 3 RGB, 4 RGBA (straight alpha) */
    ptrdiff_t stride;  /* bytes from one row to the next */
    uint8_t *data;     /* first pixel of the first row */
    int owns;          /* 1 when ft_image_destroy frees data and struct */
} ft_image;

/* Pointer to pixel (x, y); no bounds check. */
static inline uint8_t *ft_image_px(const ft_image *im, int x, int y)
{
    return im->data + (ptrdiff_t)y * im->stride + (ptrdiff_t)x * im->channels;
}

/* Allocate a zeroed image (stride = width * channels). Fails with
 * FT_ERR_INVALID_ARG for width/height < 1, > FT_MAX_DIM or channels not in
 * {1,3,4}, FT_ERR_NOMEM when allocation fails. *out is owned by the caller. */
FT_API FT_NODISCARD ft_status ft_image_create(int width, int height, int channels,
                                       ft_image **out);

/* Frees an image made by ft_image_create/ft_image_load/ft_image_convert.
 * NULL is a no-op. A view (owns == 0) is never freed. */
FT_API void ft_image_destroy(ft_image *img);

/* A non-owning view of a rectangle of img, clipped to img. */
FT_API ft_image ft_image_view(const ft_image *img, int x, int y, int w, int h);

/* New image with the same pixels converted to `channels` (1, 3 or 4): grey
 * uses BT.601 luma; RGBA to grey or RGB is composited onto white (what a
 * viewer shows: a transparent background becomes white, not the colours
 * hidden under it), and alpha is set opaque where none was. */
FT_API FT_NODISCARD ft_status ft_image_convert(const ft_image *src, int channels,
                                        ft_image **out);

/* Copy pixels between images of equal size and channels. */
FT_API ft_status ft_image_copy_pixels(const ft_image *src, ft_image *dst);

typedef struct ft_load_opts {
    uint64_t max_pixels;  /* refuse images with more pixels; 0 = default */
    int no_orientation;   /* 1: ignore the EXIF orientation of JPEGs */
    int max_side;         /* > 0: decode shrunk (area average) so the longer
                             side is at most max_side; rows are averaged as
                             they are decoded (JPEG: DCT scaling first), so
                             the full-size image never exists. 0 = full */
    int reserved[5];
} ft_load_opts;

FT_API void ft_load_opts_init(ft_load_opts *o);

typedef enum ft_file_format {
    FT_FORMAT_UNKNOWN = 0,
    FT_FORMAT_PNG,
    FT_FORMAT_JPEG
} ft_file_format;

/* Format from the leading bytes (magic numbers), never from a file name. */
FT_API ft_file_format ft_detect_format(const uint8_t *buf, size_t len);

/* Decode a PNG or JPEG from memory or from a file. The output has 1, 3 or 4
 * channels of 8 bits: 16-bit PNG is reduced, palette expanded, grey+alpha
 * becomes RGBA. JPEG EXIF orientation is applied (unless disabled). The
 * header's size is checked against max_pixels and the side limit
 * (FT_MAX_DIM; 65500 for JPEG) before pixels are allocated
 * (FT_ERR_TOO_LARGE, the detail saying which and the size).
 * Errors: FT_ERR_IO (cannot open/read), FT_ERR_EMPTY, FT_ERR_FORMAT,
 * FT_ERR_TRUNCATED, FT_ERR_CORRUPT, FT_ERR_TOO_LARGE, FT_ERR_NOMEM,
 * FT_ERR_UNSUPPORTED (a JPEG that is 12-bit, lossless, hierarchical or of
 * more than 1000 scans: a progressive one has about 10); ft_last_error()
 * says which. Text chunks of a PNG (tEXt, zTXt, iTXt) are not read.
 * opts may be NULL. *out is owned by the caller. */
FT_API FT_NODISCARD ft_status ft_image_load_mem(const uint8_t *buf, size_t len,
                                         const ft_load_opts *opts,
                                         ft_image **out);
/* ft_image_load / _sized read a file ("-": standard input): one that does
 * not start as a PNG or a JPEG is refused from its first bytes
 * (FT_ERR_FORMAT) before the rest is read, so a device or a stream of
 * something else costs one small read; one over 2 GB is refused from its
 * size (FT_ERR_TOO_LARGE, "file larger than the 2 GB limit"). Standard
 * input and FIFOs are read as they come.
 * ft_image_load_sized also gives the photo's full (upright) size, which
 * differs from the image's when opts->max_side shrank it (full_w / full_h
 * may be NULL). */
FT_API FT_NODISCARD ft_status ft_image_load_sized(const char *path,
                                                  const ft_load_opts *opts,
                                                  ft_image **out, int *full_w,
                                                  int *full_h);
FT_API FT_NODISCARD ft_status ft_image_load(const char *path,
                                     const ft_load_opts *opts,
                                     ft_image **out);

/* Encode to memory; release *buf with ft_free. quality 1..100 (JPEG). */
FT_API FT_NODISCARD ft_status ft_image_encode_png(const ft_image *img,
                                           uint8_t **buf, size_t *len);
FT_API FT_NODISCARD ft_status ft_image_encode_jpeg(const ft_image *img, int quality,
                                            uint8_t **buf, size_t *len);

/* JPEG frames of a sequence (a live preview): ft_jpeg_stream_encode gives
 * the same bytes as ft_image_encode_jpeg(img, quality), but reuses the DCT
 * coefficients of the MCUs (16x16 px below quality 90, 8x8 from 90 and for
 * grey) that are unchanged since the stream's last frame, so a frame that
 * changes in a small region costs little more than the entropy coding. A
 * frame of another size starts over. Release *buf with ft_free. Errors as
 * ft_image_encode_jpeg; create: FT_ERR_RANGE (quality), FT_ERR_NOMEM. */
typedef struct ft_jpeg_stream ft_jpeg_stream;
FT_API FT_NODISCARD ft_status ft_jpeg_stream_create(int quality, ft_jpeg_stream **out);
FT_API FT_NODISCARD ft_status ft_jpeg_stream_encode(ft_jpeg_stream *s, const ft_image *img,
                                             uint8_t **buf, size_t *len);
FT_API void ft_jpeg_stream_destroy(ft_jpeg_stream *s);
/* The MCUs the last ft_jpeg_stream_encode transformed (all of them for a
 * first frame, 0 for an unchanged one). */
FT_API long ft_jpeg_stream_last_mcus(const ft_jpeg_stream *s);

/* Save atomically: the data goes to a temporary file next to `path` that is
 * renamed over it only when complete, so a failed write leaves no partial
 * file (and an existing file untouched). JPEG drops alpha. */
FT_API FT_NODISCARD ft_status ft_image_save_png(const ft_image *img, const char *path);
FT_API FT_NODISCARD ft_status ft_image_save_jpeg(const ft_image *img, int quality,
                                          const char *path);

/* Write a buffer to `path` atomically (temp file + fsync + rename); "-"
 * writes to stdout. Used by every writer of the project. */
FT_API FT_NODISCARD ft_status ft_write_file_atomic(const char *path,
                                            const void *buf, size_t len);

/* Read a whole file into a buffer (release it with ft_free), refusing files over max_bytes
 * (FT_ERR_TOO_LARGE, "file larger than the N MB limit"; a regular file from
 * its size, before it is read, into one buffer of that size; a stream, such
 * as "-" for standard input, once it has given more). Empty files give
 * FT_ERR_EMPTY. */
FT_API FT_NODISCARD ft_status ft_read_file(const char *path, size_t max_bytes,
                                    uint8_t **buf, size_t *len);

#ifdef __cplusplus
}
#endif
#endif
