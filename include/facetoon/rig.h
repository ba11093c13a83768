/*
 * facetoon/rig.h - the face rig built from 68 landmarks, the rig parameters
 * of one frame, and the elastic displacement fields that animate them.
 *
 * Usage:
 *     ft_rig rig;
 *     if (ft_rig_from_landmarks(&lm, img->width, img->height, &rig) != FT_OK) ...
 *     ft_animator *an;
 *     if (ft_animator_create(&rig, img->width, img->height, &an) != FT_OK) ...
 *     ft_rig_params p;  ft_rig_params_neutral(&p);
 *     p.eye_open[0] = p.eye_open[1] = 0.0f;         // both eyes closed
 *     if (ft_animator_render(an, img, &p, NULL, frame) != FT_OK) ...  // one backward map + remap
 *     ft_animator_destroy(an);
 *
 * Geometry (DESIGN.md section 2). Every organ has its own frame: origin,
 * unit axis `ux` along the organ (image-left to image-right) and the "up"
 * direction perpendicular to it, towards the brows. Lengths are pixels.
 *
 *  - Eye: origin at the middle of the two corners, a = half the corner
 *    distance, b = height of the upper-lid region (up to the brow), c0 and d0
 *    the photo's upper and lower openings measured from the lid landmarks
 *    (margins y = c0 (1 - x^2/a^2) and y = -d0 (1 - x^2/a^2)), e = height of
 *    the lower-lid region.
 *  - Brow: p1 the pivot (middle of the brow), p2 the head (nose end), p4 the
 *    tail, p3 = p1 moved up by the brow's thickness (the edge p1-p3 is shared
 *    by the two triangles p1 p2 p3 and p1 p3 p4).
 *  - Mouth: inner ellipse (m, n_up, n_low: the lip opening) and outer ellipse
 *    (M, N_up, N_low: the outer lip contour) with a shared centre and axis.
 *
 * The frame map is ONE backward map: the forward mouth and brow fields are
 * summed and inverted by fixed-point iteration, then the eyelid fields are
 * applied with the eyeball split (lid skin slides, the eyeball between the
 * margins is sampled unmoved), then resampled once by ft_remap.
 *
 * Thread safety: an ft_rig is plain data. An ft_animator holds a map and
 * scratch memory: use one animator per thread (creation is cheap).
 */
#ifndef FACETOON_RIG_H
#define FACETOON_RIG_H

#include "facetoon/image.h"
#include "facetoon/warp.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_eye_rig {
    ft_point center;      /* middle of the two corners */
    float ux, uy;         /* unit axis, image-left corner -> image-right corner */
    float a, b, c0, d0, e;
    /* Skew of the margins: the opening at x is c (1 + ku x / a) above and
     * d (1 + kd x / a) below, so each margin passes through both of its
     * lid landmarks; |k| <= 0.9. */
    float ku, kd;
} ft_eye_rig;

typedef struct ft_brow_rig {
    ft_point p1, p2, p3, p4;   /* pivot, head, fixed top point, tail */
    ft_point line[5];          /* the five brow landmarks, tail to head */
    float thick;               /* half thickness of the brow band */
    float reach_up;            /* falloff distance above the brow */
    float reach_down;          /* falloff distance below (stops above the lid) */
    /* The brow's arch in its own frame (origin p4, x along p4 -> p2, y up):
     * y = arc[0] + arc[1] x + arc[2] x^2 for 0 <= x <= len (least squares
     * through the five points). Distances to the brow are measured to it. */
    float ex, ey, len, arc[3];
    /* The eye's extent along the brow (brow-frame x of its corners): the
     * short falloff reach_down applies over it; beyond it (the temple and
     * the nose root) the skin below follows over reach_far. */
    float eye_x0, eye_x1, reach_far;
} ft_brow_rig;

typedef struct ft_mouth_rig {
    ft_point center;           /* centre of the inner lip corners */
    float ux, uy;              /* unit axis, corner 48 -> corner 54 */
    float m, n_up, n_low;      /* inner ellipse: half width, up/down openings */
    float M, N_up, N_low;      /* outer ellipse */
    float mid_corner;          /* "up" coordinate of the lip line at the corners */
    float mid_center;          /* "up" coordinate of the lip line at x = 0 */
    float reach_x;             /* influence ellipse: half width */
    float reach_up;            /* up to just under the nose */
    float reach_down;          /* below the chin */
} ft_mouth_rig;

typedef struct ft_rig {
    ft_eye_rig eye[2];         /* [0] image-left eye (points 36-41), [1] 42-47 */
    ft_brow_rig brow[2];       /* [0] image-left brow (17-21), [1] 22-26 */
    ft_mouth_rig mouth;
    float scale;               /* distance between the eye centres */
    ft_point up;               /* face "up" unit vector (image coordinates) */
    int width, height;         /* image the rig was built for */
    ft_landmarks lm;           /* the landmarks the rig was built from */
} ft_rig;

/* Build the rig from 68 iBUG landmarks of an image of width x height.
 * Errors: FT_ERR_INVALID_ARG (NULL, non-finite points, size < 1),
 * FT_ERR_RANGE (degenerate face: eyes closer than 4 px, corners coincide,
 * points far outside the image). */
FT_API FT_NODISCARD ft_status ft_rig_from_landmarks(const ft_landmarks *lm, int width,
                                             int height, ft_rig *out);

/* Rig parameters of one frame. ft_rig_params_neutral() gives the photo as
 * it is (a frame rendered with them equals the input pixel for pixel).
 * Units are relative, so one set of parameters fits every face size. */
typedef struct ft_rig_params {
    float eye_open[2];    /* upper-lid opening / photo's: 1 photo, 0 closed, >1 wider (eyeball-bounded) */
    float lower_lid[2];   /* lower-lid opening / photo's: 1 photo, <1 raised (AU6/AU7) */
    float brow_raise[2];  /* whole-brow shift, units of a: + up, - down */
    float brow_head[2];   /* head (p2) lift about p1, units of a: + up (AU1), - down (AU4) */
    float brow_tail[2];   /* tail (p4) lift about p1, units of a: + up (AU2) */
    float brow_in[2];     /* pull of the brow towards the nose, units of a (AU4) */
    float mouth_open;     /* extra inner-lip opening, fraction of the mouth width (AU26) */
    float mouth_width;    /* relative width change: +0.2 = 20 % wider (AU20), - narrower (AU23) */
    float corner_lift;    /* lip corners up (+, AU12) or down (-, AU15), units of M */
    float upper_lip;      /* upper-lip raise, units of M (AU9/AU10) */
    float lower_lip;      /* lower-lip depression, units of M (AU16) */
    float teeth;          /* 0..1: teeth band in a synthesised mouth cavity */
    /* In-plane head rotation, degrees, + clockwise on screen (the top of
     * the head to the image's right), |roll| <= FT_ROLL_MAX_DEG: the head
     * turns about the neck (0.3 x the eyes' distance below the chin), the
     * rotation fading out into the background and the shoulders over an
     * ellipse about the head (src/anim/roll.c). 0 = no rotation (the
     * frame is exactly that of the other parameters). */
    float roll;
    float reserved[7];
} ft_rig_params;

#define FT_ROLL_MAX_DEG 30.0f

FT_API void ft_rig_params_neutral(ft_rig_params *p);
/* out = a + w * (b - neutral): used to add an expression on top of a pose. */
FT_API void ft_rig_params_add(ft_rig_params *acc, const ft_rig_params *delta, float w);

/* ------------------------------------------------------------------ */
/* Rendering: one backward map per frame.                              */
/* ------------------------------------------------------------------ */

typedef struct ft_animator ft_animator;

typedef struct ft_render_opts {
    int threads;          /* remap threads; 0/1 = calling thread */
    int no_cavity;        /* 1: do not paint the synthesised mouth cavity */
    int fp_iters;         /* fixed-point iterations of the inversion (default 12) */
    int reserved[6];
} ft_render_opts;

FT_API void ft_render_opts_init(ft_render_opts *o);

/* An animator for frames of width x height (the rig's image size).
 * Errors: FT_ERR_INVALID_ARG, FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_animator_create(const ft_rig *rig, int width,
                                          int height, ft_animator **out);
FT_API void ft_animator_destroy(ft_animator *an);   /* NULL is a no-op */

/* The backward map of the last ft_animator_build_map/render call (owned by
 * the animator, valid until its next call). Compose caricature maps with
 * it through ft_map_compose. */
FT_API const ft_map *ft_animator_map(const ft_animator *an);

/* Build the frame's backward map for parameters p (NULL = neutral). */
FT_API FT_NODISCARD ft_status ft_animator_build_map(ft_animator *an,
                                             const ft_rig_params *p,
                                             const ft_render_opts *opts);

/* Build the map, remap src (RGB or RGBA, the animator's size) into dst
 * (same size and channels, not aliasing src), and paint the mouth cavity.
 * Equivalent to ft_animator_render_with(an, src, p, NULL, opts, dst). */
FT_API FT_NODISCARD ft_status ft_animator_render(ft_animator *an, const ft_image *src,
                                          const ft_rig_params *p,
                                          const ft_render_opts *opts,
                                          ft_image *dst);

/* Same, with a second backward map `post` (may be NULL) applied after the
 * expression map: frame(y) = src(post(expr(y))). Use it for a caricature:
 * build the rig from the caricatured landmarks, pass the caricature's
 * backward map as post; the two are composed (ft_map_compose) into one map
 * and src is resampled once. post must have the animator's size. */
FT_API FT_NODISCARD ft_status ft_animator_render_with(ft_animator *an,
                                               const ft_image *src,
                                               const ft_rig_params *p,
                                               const ft_map *post,
                                               const ft_render_opts *opts,
                                               ft_image *dst);

/* The landmarks of the rig moved the way the frame of parameters p moves
 * them (forward fields; for tests, toon overlays and caricature chains). */
FT_API void ft_animator_landmarks(const ft_animator *an, const ft_rig_params *p,
                           ft_landmarks *out);

/* Coverage (0..1) of the synthesised mouth cavity at frame pixel (x, y)
 * after the last render (0 where the frame shows the photo's pixels). */
FT_API float ft_animator_cavity(const ft_animator *an, int x, int y);

/* Resolved lid openings of eye i for parameters p (after the eyeball
 * bound): upper c1 and lower d1 in pixels. */
FT_API void ft_animator_eye_openings(const ft_animator *an, const ft_rig_params *p,
                              int eye, float *c1, float *d1);

#ifdef __cplusplus
}
#endif
#endif
