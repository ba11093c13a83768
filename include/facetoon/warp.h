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
 *     ft_map *m;  ft_map_create(w, h, &m);       // identity map
 *     ... write m->xy inside [roi_x0, roi_x1) x [roi_y0, roi_y1) ...
 *     ft_remap_opts ro;  ft_remap_opts_init(&ro);
 *     ft_remap(src, m, &ro, dst);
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
FT_NODISCARD ft_status ft_map_create(int width, int height, ft_map **out);
void ft_map_destroy(ft_map *m);           /* NULL is a no-op */
void ft_map_set_identity(ft_map *m);      /* resets xy and empties the ROI */
/* Grow the ROI to include the half-open rectangle (clipped to the map). */
void ft_map_roi_add(ft_map *m, int x0, int y0, int x1, int y1);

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

void ft_remap_opts_init(ft_remap_opts *o);

/* Resample src through map into dst. dst must have the map's size and the
 * source's channel count, and must not alias src. RGBA is interpolated
 * premultiplied. Errors: FT_ERR_INVALID_ARG on size/channel mismatch. */
FT_NODISCARD ft_status ft_remap(const ft_image *src, const ft_map *map,
                                const ft_remap_opts *opts, ft_image *dst);

#ifdef __cplusplus
}
#endif
#endif
