/* Private interface of the image I/O backends. */
#ifndef FT_IO_INTERNAL_H
#define FT_IO_INTERNAL_H

#include "facetoon/image.h"

ft_status ft__png_decode(const uint8_t *buf, size_t len, uint64_t max_pixels,
                         ft_image **out);
ft_status ft__jpeg_decode(const uint8_t *buf, size_t len, uint64_t max_pixels,
                          int apply_orientation, ft_image **out);

/* EXIF orientation (1..8) from the payload of an APP1 "Exif" marker; 1 when
 * absent or unreadable, -1 when an allocation failed. */
int ft__exif_orientation(const uint8_t *app1, size_t len);

/* New image: src transformed by EXIF orientation 1..8. */
ft_status ft__apply_orientation(const ft_image *src, int orientation,
                                ft_image **out);

#endif
