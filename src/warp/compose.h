/* Composition of a closed-form backward mapping with a map (compose.c):
 * private to the library; for modules whose last stage is a formula (the
 * caricature's trapezoid) rather than a stored map. Maps stored on both
 * sides compose with ft_map_compose (facetoon/warp.h). */
#ifndef FT_WARP_COMPOSE_H
#define FT_WARP_COMPOSE_H

#include "facetoon/warp.h"

/* A backward mapping: destination pixel (x, y) -> source point (sx, sy). */
typedef void (*ft__back_fn)(const void *ctx, double x, double y, double *sx,
                            double *sy);

/* out = second o back on the half-open box [x0, x1) x [y0, y1) (clipped
 * to out): for each of its pixels z = back(x, y), and out.xy = z plus
 * second's displacement (xy minus the pixel position) sampled bilinearly
 * at z in double precision, z clamped to the map; the sum is rounded to
 * float once. Outside the box out takes second's values. second may be
 * NULL (the identity: out.xy = z in the box). out's ROI grows by the box
 * and second's ROI; out must be the identity outside those, and must not
 * be second. Errors: FT_ERR_INVALID_ARG (NULL out or back, size mismatch,
 * aliasing). */
ft_status ft__map_compose_back(ft__back_fn back, const void *ctx,
                               const ft_map *second, int x0, int y0, int x1,
                               int y1, ft_map *out);

#endif
