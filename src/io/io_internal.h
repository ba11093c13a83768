/* Private interface of the image I/O backends. */
#ifndef FT_IO_INTERNAL_H
#define FT_IO_INTERNAL_H

#include "facetoon/image.h"

/* max_side > 0: the output is area-averaged as it is decoded so that its
 * longer side is at most max_side (shrink.c); *ow / *oh (may be NULL)
 * receive the full, upright size. */
ft_status ft__png_decode(const uint8_t *buf, size_t len, uint64_t max_pixels,
                         int max_side, ft_image **out, int *ow, int *oh);
ft_status ft__jpeg_decode(const uint8_t *buf, size_t len, uint64_t max_pixels,
                          int apply_orientation, int max_side, ft_image **out,
                          int *ow, int *oh);

/* FT_ERR_TOO_LARGE for a w x h image, its detail set: a side over max_side
 * (FT_MAX_DIM; libjpeg's own 65500), else more than max_pixels. */
ft_status ft__image_too_large(uint64_t w, uint64_t h, uint64_t max_side,
                              uint64_t max_pixels);

/* Row-by-row area-average downscaler (shrink.c). */
typedef struct {
    int w, h, ch, nw, nh;
    double s;
    ft_image *out;
    uint64_t *acc;   /* nw * ch sums of the current output row (an output
                        pixel may cover more than 2^32 / 255 inputs) */
    int *x0;         /* nw + 1 column starts */
    int oy, rows;
} ft__shrink;
void ft__shrink_size(int w, int h, int max_side, int *nw, int *nh);
ft_status ft__shrink_init(ft__shrink *k, int w, int h, int ch, int max_side);
void ft__shrink_row(ft__shrink *k, int y, const uint8_t *row);
ft_image *ft__shrink_take(ft__shrink *k);
void ft__shrink_free(ft__shrink *k);

/* EXIF orientation (1..8) from the payload of an APP1 "Exif" marker; 1 when
 * absent or unreadable, -1 when an allocation failed. */
int ft__exif_orientation(const uint8_t *app1, size_t len);

/* New image: src transformed by EXIF orientation 1..8. */
ft_status ft__apply_orientation(const ft_image *src, int orientation,
                                ft_image **out);

#endif
