/*
 * facetoon/caricature.h - caricature maps: trapezoid mapping and Brennan
 * exaggeration of the face's difference from the mean face.
 *
 * A caricature only BUILDS a backward map (warp.h): for each output pixel,
 * where to sample the photo. It also returns where the 68 landmarks land in
 * the output, so that expression fields can be built on the caricatured face
 * and composed with it (frame map = caricature map o expression map).
 *
 * Usage:
 *     ft_landmarks face = ..., mean;          // 68 points fitted on the photo
 *     ft_shape_align_mean(model, &face, &mean);  // the model's mean, aligned
 *     ft_caricature_opts co;  ft_caricature_opts_init(&co);
 *     co.exaggerate = 1.6f;
 *     co.trapezoid = FT_TRAPEZOID_INVERTED;  co.trapezoid_amount = 0.3f;
 *     ft_map *m;
 *     if (ft_map_create(img->width, img->height, &m) != FT_OK) ...
 *     ft_landmarks out_pts;
 *     if (ft_caricature_build(&face, &mean, &co, m, &out_pts) != FT_OK) ...
 *     if (ft_remap(img, m, NULL, out_img) != FT_OK) ...
 *     ft_map_destroy(m);
 *
 * The map is the composition T o B of two parts, both identity far from the
 * face and both injective (no fold, no tear):
 *
 *  B (Brennan 1985): the landmarks move to  p' = mean + k (p - mean);  the
 *    dense map is piecewise affine over a Delaunay triangulation of the
 *    moved points plus a fixed ring of border points around the face and the
 *    frame corners (so B is the identity outside the ring). The inner-lip
 *    points 60-67 are not mesh vertices (a closed mouth has them nearly
 *    coincident); they follow the mesh. If a triangle would flip (or shrink
 *    under 15 % of its area), the displacement of its own vertices is
 *    reduced step by step until none does.
 *
 *  T (trapezoid): in the face frame (u, v) of the face rectangle (landmark
 *    box extended up over the forehead; u along the line through the eye
 *    centres, so a rolled face keeps its own axis; v towards the chin; both
 *    in face half-sizes hw, hh), each line of constant v is scaled along u by
 *    s(v), linear in v from the top edge to the bottom edge of the rectangle:
 *        upright  (narrow top):  stretch: s = 1 at the top, 1 + a at the bottom
 *                                shrink:  s = 1/(1 + a) at the top, 1 at the bottom
 *        inverted (wide top):    the same with top and bottom exchanged
 *    The backward map is closed-form: src = c + hw F_v(u) e_u + hh v e_v,
 *    F_v(u) = u + (q(v) - 1) h(u),  q = 1/s blended to 1 outside the
 *    rectangle, h(u) = u inside |u| <= 1 falling (C1 cubic) to 0 at the
 *    falloff margin; F_v is strictly increasing in u (the amount is limited
 *    where the margin to the frame edge is too short to guarantee it), so T
 *    is a bijection, and the margins end inside the frame's left and right
 *    edges, where the map is the identity.
 *
 * With exaggerate = 1 and trapezoid_amount = 0 (or FT_TRAPEZOID_NONE) the map
 * is the identity with an empty ROI: ft_remap returns the input pixel for
 * pixel. All functions are reentrant; no global state.
 */
#ifndef FACETOON_CARICATURE_H
#define FACETOON_CARICATURE_H

#include "facetoon/warp.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum ft_trapezoid_mode {
    FT_TRAPEZOID_NONE = 0,
    FT_TRAPEZOID_UPRIGHT,   /* narrow top, wide bottom: big jaw, small forehead */
    FT_TRAPEZOID_INVERTED   /* wide top, narrow bottom: small chin, big forehead */
} ft_trapezoid_mode;

/* Exaggeration limits accepted by ft_caricature_build. */
#define FT_EXAGGERATE_MIN 0.0f
#define FT_EXAGGERATE_MAX 3.0f

typedef struct ft_caricature_opts {
    float exaggerate;          /* Brennan k: 1 = none, > 1 caricature, < 1
                                  anti-caricature; [0, 3]; default 1 */
    ft_trapezoid_mode trapezoid; /* default FT_TRAPEZOID_NONE */
    float trapezoid_amount;    /* a in [0, 1]; default 0.3 (used only when
                                  trapezoid != NONE) */
    int trapezoid_shrink;      /* 0 (default): the wide side stretches;
                                  1: the narrow side shrinks */
    float falloff;             /* margin, in face half-sizes, over which both
                                  parts blend back to the identity; [0.2, 3],
                                  default 1.0 */
    int reserved[6];
} ft_caricature_opts;

FT_API void ft_caricature_opts_init(ft_caricature_opts *o);

/* Build the caricature's backward map into `map` (created by the caller with
 * the output = input image size; it is reset to the identity first and its
 * ROI set to the region that moves) and, if out_points is not NULL, the
 * positions of the 68 landmarks in the output image.
 * face: the landmarks fitted on the photo. mean_aligned: the shape model's
 * mean aligned to `face` (ft_shape_align_mean); may be NULL only when
 * exaggerate == 1. Errors: FT_ERR_INVALID_ARG (NULL map/face, non-finite
 * points, degenerate face), FT_ERR_RANGE (an option out of range),
 * FT_ERR_NOMEM. On error the map is left the identity. */
FT_API FT_NODISCARD ft_status ft_caricature_build(const ft_landmarks *face,
                                           const ft_landmarks *mean_aligned,
                                           const ft_caricature_opts *opts,
                                           ft_map *map,
                                           ft_landmarks *out_points);

/* Just the landmark motion of Brennan exaggeration (no map):
 * out = mean + k (face - mean) for every point. */
FT_API void ft_caricature_points(const ft_landmarks *face,
                          const ft_landmarks *mean_aligned, float k,
                          ft_landmarks *out);

/* Parse a trapezoid spec "none" | "upright" | "inverted", optionally with
 * "-shrink" or "-stretch", optionally followed by ":AMOUNT" (0..1), e.g.
 * "inverted-shrink:0.4". Fields not named keep their value in *o.
 * Errors: FT_ERR_INVALID_ARG (syntax), FT_ERR_RANGE (amount). */
FT_API FT_NODISCARD ft_status ft_trapezoid_parse(const char *spec,
                                          ft_caricature_opts *o);

#ifdef __cplusplus
}
#endif
#endif
