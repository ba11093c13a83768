/*
 * facetoon/warp.h - the one backward-mapping warp primitive.
 *
 * Every animation (eyes, mouth, brows) and every caricature only BUILDS a
 * map; composition, inversion and resampling happen here, once per frame.
 *
 * The rule, for every destination pixel (x, y):
 *
 *     dst[x, y] = interp(src, map.xy[y][x])        inside the map's ROI
 *     dst[x, y] = src[x, y]                        outside it
 *
 * where map.xy holds SOURCE coordinates (0-based, pixel centres at integer
 * positions). The ROI says where the map may differ from the identity; it
 * lets a frame whose animation touches only the face copy the rest.
 *
 * Usage:
 *     ft_map *m;
 *     if (ft_map_create(w, h, &m) != FT_OK) ...  // identity map
 *     ... write m->xy inside [roi_x0, roi_x1) x [roi_y0, roi_y1) ...
 *     ft_remap_opts ro;  ft_remap_opts_init(&ro);
 *     if (ft_remap(src, m, &ro, dst) != FT_OK) ...
 *     ft_map_destroy(m);
 */
#ifndef FACETOON_WARP_H
#define FACETOON_WARP_H

#include "facetoon/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_map {
    int width, height;
    float *xy;        /* 2 * width * height floats: (sx, sy) per pixel, row-major */
    /* Region where the map may differ from the identity, half-open. Outside
     * it xy is the identity and ft_remap copies the source pixel. */
    int roi_x0, roi_y0, roi_x1, roi_y1;
    int owns;
} ft_map;

/* New identity map (xy = pixel position everywhere, empty ROI). */
FT_API FT_NODISCARD ft_status ft_map_create(int width, int height, ft_map **out);
FT_API void ft_map_destroy(ft_map *m);           /* NULL is a no-op */
FT_API void ft_map_set_identity(ft_map *m);      /* resets xy and empties the ROI */
/* Grow the ROI to include the half-open rectangle (clipped to the map). */
FT_API void ft_map_roi_add(ft_map *m, int x0, int y0, int x1, int y1);
/* Reset only the ROI to the identity and empty it: O(ROI), so one map can
 * be reused frame after frame when only a face region changes. */
FT_API void ft_map_reset_roi(ft_map *m);

/* Composition of two backward maps of the same size:
 *     out.xy[y] = second.xy( first.xy[y] )     (second sampled bilinearly)
 * i.e. a frame resampled through out equals resampling through second then
 * through first (frame = src o second o first). Typical use: first = the
 * expression map (in the caricature's domain), second = the caricature map.
 * out must not be first or second. out's ROI = union of the inputs' ROIs.
 * Errors: FT_ERR_INVALID_ARG (NULL, size mismatch, aliasing). */
FT_API FT_NODISCARD ft_status ft_map_compose(const ft_map *first, const ft_map *second,
                                      ft_map *out);

/* Backward map from a FORWARD displacement field. fwd holds 2 * width *
 * height floats (dx, dy) per source pixel: the photo point X moves to
 * X + fwd(X). For every output pixel y of the half-open rectangle
 * [x0, x1) x [y0, y1) the map gets the X with X + fwd(X) = y, found by the
 * fixed-point iteration X <- y - fwd(X) (fwd sampled bilinearly, clamped at
 * the edges) for at most `iters` steps (1..100); outside the rectangle the
 * map is reset to the identity. The iteration converges where the field is
 * a contraction (|grad fwd| < 1, i.e. the forward warp does not fold).
 * *unconverged (may be NULL) receives the number of pixels whose residual
 * stayed above 0.01 px. out must have the field's size. Errors:
 * FT_ERR_INVALID_ARG. (The expression fields of rig.h use their own closed
 * forms and this same iteration, with Newton steps where it stalls.) */
FT_API FT_NODISCARD ft_status ft_map_invert_forward(const float *fwd, int width,
                                             int height, int x0, int y0,
                                             int x1, int y1, int iters,
                                             ft_map *out, long *unconverged);

typedef enum ft_interp {
    FT_INTERP_BILINEAR = 0,
    FT_INTERP_NEAREST
} ft_interp;

typedef enum ft_extend {
    FT_EXTEND_CLAMP = 0,     /* samples outside the source repeat the edge */
    FT_EXTEND_BACKGROUND     /* samples outside the source take background */
} ft_extend;

typedef struct ft_remap_opts {
    ft_interp interp;
    ft_extend extend;
    uint8_t background[4];   /* in the source's channel layout */
    int threads;             /* worker threads; 0 or 1 = calling thread only */
    int reserved[6];
} ft_remap_opts;

FT_API void ft_remap_opts_init(ft_remap_opts *o);

/* Resample src through map into dst. dst must have the map's size and the
 * source's channel count, and must not alias src. RGBA is interpolated
 * premultiplied. Errors: FT_ERR_INVALID_ARG on size/channel mismatch,
 * FT_ERR_NOMEM (worker threads could not start: the rows are then done on
 * the calling thread, so this is never returned for that reason).
 *
 * Grey and RGB use 8-bit fixed-point bilinear weights (result within 1 of
 * the float formula; an integer source position returns the source pixel
 * exactly); only the ROI is resampled, the rest is copied; opts->threads
 * workers share the ROI rows. Non-finite map entries take the extend rule
 * of a far-away sample. */
FT_API FT_NODISCARD ft_status ft_remap(const ft_image *src, const ft_map *map,
                                const ft_remap_opts *opts, ft_image *dst);

/* The plain float reference of ft_remap (one thread, every pixel of the
 * ROI through the float formula). Same contract; for tests and benches. */
FT_API FT_NODISCARD ft_status ft_remap_reference(const ft_image *src, const ft_map *map,
                                          const ft_remap_opts *opts,
                                          ft_image *dst);

#ifdef __cplusplus
}
#endif
#endif
