/* Private to the toon module: the strokes with the flat layer's layers. */
#ifndef FT_TOON_INTERNAL_H
#define FT_TOON_INTERNAL_H

#include "facetoon/toon.h"

/* ft_toon_draw_face; with fill / inkm (the flat layer's palette colours,
 * 3 bytes per pixel, and ink coverage 0..8, packed img->width per row; both
 * or neither), the flat layer's own lines are first taken out inside the
 * inner face (the jaw pulled in, up to above the brows), where the strokes
 * draw the features instead. */
ft_status ft__toon_draw_face(const ft_toon_opts *opts, const ft_landmarks *moved,
                             const float *eye_open, ft_image *img,
                             const uint8_t *fill, const uint8_t *inkm);

#endif
