/*
 * facetoon/toon.h - cartoon rendering of a frame.
 *
 * The toon pass has two layers.
 *  - The flat layer (ft_toon_apply / ft_toon_render): edge-preserving
 *    smoothing (iterated separable bilateral filter on a half-resolution
 *    copy; range weight = Tukey biweight of the luma difference), then
 *    colour quantisation in CIELAB through a 32x32x32 table: lightness in
 *    `levels` hard bands (skin falls in two or three; the top band keeps the
 *    highlights; fills never get as dark as the ink), chroma rounded to
 *    chroma_step, so each cel region is one flat palette colour. Line art:
 *    Canny on the smoothed luma (Sobel, non-maximum suppression, hysteresis
 *    between line_sharpness * line_threshold and line_threshold) where an
 *    edge is kept only when its chain is long (a bounded walk finds a strong
 *    pixel and >= 8 half-res pixels within 8 of it): textured areas such as
 *    hair become tone blocks with a few strands, not speckle. Ink coverage
 *    is quantised to eighths.
 *  - The face strokes (ft_toon_draw_face, ft_toon_render_face): drawn with
 *    Cairo from the landmarks AFTER the rig moved them, antialiased and of
 *    varying width: upper lids heavier than lower, iris + pupil + catchlight
 *    clipped by the lids, brows as filled tapered shapes, lip outline and
 *    mouth line, a nose hint and the jaw line. A closed eye is drawn as a
 *    lash curve, an open mouth as its inner outline, and the mouth line
 *    bends with the moved corners (a smile), whatever the warp did to the
 *    texture underneath.
 *
 * Usage (one frame):
 *     ft_toon_opts to;
 *     if (ft_toon_preset("comic", &to) != FT_OK) ...  // or ft_toon_opts_init(&to)
 *     if (ft_toon_apply(img, &to, out) != FT_OK) ...   // out: same size and channels
 *
 * Usage (animation, with the frame cache):
 *     ft_toon *t;
 *     if (ft_toon_create(&to, &t) != FT_OK) ...
 *     for each frame: if (ft_toon_render(t, frame, out) != FT_OK) ...
 *     // or, with the face strokes from the rig's moved landmarks:
 *     for each frame: if (ft_toon_render_face(t, frame, &moved, p.eye_open, out) != FT_OK) ...
 *     ft_toon_destroy(t);
 *
 * Locality and stability: every flat-layer filter has a finite support, so
 * an output pixel depends only on the input within ft_toon_support(opts)
 * pixels (41 for the default). The
 * result is deterministic (fixed-point integers, and IEEE single floats in a
 * fixed order in the bilateral, which needs the -ffp-contract=off that ISO C
 * mode implies; the SSE2 paths and their scalar twins give the same bits; no
 * threads, no randomness): the same input gives the same output bit for
 * bit, and a change farther than the support does not alter a pixel.
 * ft_toon_render uses that: it keeps the previous input and output and
 * every stage's half-resolution result, and recomputes each stage only
 * where its own input changed, with output identical to a full render, so
 * a still background never flickers (frames up to 1500x1500 pixels; the
 * cache costs about 28 bytes per pixel; larger frames re-render the
 * changed tiles' neighbourhood instead).
 * ft_toon_render_face adds the strokes over that (they depend only on the
 * landmarks and the flat layer under them), so pixels away from moving
 * landmarks and changed input stay identical from frame to frame.
 * Alpha (RGBA) is passed through unchanged; grey images are rendered as grey.
 */
#ifndef FACETOON_TOON_H
#define FACETOON_TOON_H

#include "facetoon/image.h"
#include "facetoon/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_toon_opts {
    /* Edge-preserving smoothing (on the half-resolution copy). */
    int smooth_radius;        /* 1..4 half-res pixels per pass; default 3 */
    int smooth_iters;         /* 0..4 H+V bilateral iterations; default 3 */
    float smooth_sigma_color; /* range scale on 0..255 luma; default 22 */
    /* Colour quantisation in CIELAB. */
    int levels;               /* 0 (off) or 2..32 lightness bands; default 5 */
    float quant_sharpness;    /* steepness of the band steps, 0..10: 0 = a
                                 smooth ramp, 10 = hard steps; default 10 */
    float saturation;         /* chroma gain 0..3; default 1.15 */
    /* Line art (Canny with bounded hysteresis on the smoothed luma). */
    float line_sigma;         /* line width factor 0.5..3; default 1 (~2 px) */
    float line_strength;      /* ink opacity 0 (no lines) .. 1; default 1 */
    float line_threshold;     /* strong-edge gradient, luma levels per
                                 half-res pixel, 1..255; default 12 */
    float line_sharpness;     /* weak/strong threshold ratio 0.1..1; default 0.5 */
    float chroma_step;        /* CIELAB a/b step, 0 (continuous) or 2..64;
                                 default 16 */
    float stroke_width;       /* face strokes' width factor 0 (none) .. 3;
                                 default 1 */
    int ink_color;            /* 0xRRGGBB of lines and strokes */
    int reserved[3];
} ft_toon_opts;

/* Defaults = preset "toon". */
FT_API void ft_toon_opts_init(ft_toon_opts *o);

/* Named presets: "toon" (default), "comic" (flat colours, bold lines),
 * "soft" (gentle shading, thin lines), "poster" (few flat levels, faint lines),
 * "sketch" (pale colours, strong pencil lines). Case-sensitive.
 * Errors: FT_ERR_INVALID_ARG for an unknown name (o unchanged). */
FT_API FT_NODISCARD ft_status ft_toon_preset(const char *name, ft_toon_opts *o);
/* Name of preset i (0-based), NULL past the last: for help texts. */
FT_API const char *ft_toon_preset_name(int i);

/* Check an options struct: FT_OK or FT_ERR_RANGE. */
FT_API ft_status ft_toon_opts_check(const ft_toon_opts *o);

/* Radius in full-resolution pixels beyond which input changes cannot reach
 * an output pixel. */
FT_API int ft_toon_support(const ft_toon_opts *o);

/* One-shot render of src into dst (same width, height, channels; dst may
 * not alias src). Errors: FT_ERR_INVALID_ARG, FT_ERR_RANGE, FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_toon_apply(const ft_image *src,
                                     const ft_toon_opts *opts, ft_image *dst);

/* A renderer with a frame cache. One object must not be used by two threads
 * at once; use one per thread (they share nothing). */
typedef struct ft_toon ft_toon;

FT_API FT_NODISCARD ft_status ft_toon_create(const ft_toon_opts *opts, ft_toon **out);
FT_API void ft_toon_destroy(ft_toon *t);        /* NULL is a no-op */
/* Forget the cached frame (the next render is a full one). */
FT_API void ft_toon_reset(ft_toon *t);

/* Render src into dst like ft_toon_apply, reusing the previous frame's
 * output where the input did not change (frames of a different size or
 * channel count just render in full). */
FT_API FT_NODISCARD ft_status ft_toon_render(ft_toon *t, const ft_image *src,
                                      ft_image *dst);

/* The face strokes of the 68 landmarks `moved` (frame coordinates, as the
 * rig moved them: ft_animator_landmarks) drawn over img (RGB or RGBA, in
 * place; alpha kept) with the options' ink colour and stroke width.
 * eye_open (may be NULL): the rig's eye_open[2] (1 = as photographed, 0 =
 * closed); an eye is drawn closed (a lash curve) when its value is below
 * 0.2 or, with NULL, when its lid landmarks nearly meet. Deterministic;
 * touches only pixels near the strokes (stroke coverage in eighths).
 * Errors: FT_ERR_INVALID_ARG (NULL, grey image, non-finite points),
 * FT_ERR_RANGE (options), FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_toon_draw_face(const ft_toon_opts *opts,
                                                const ft_landmarks *moved,
                                                const float *eye_open, ft_image *img);

/* One animation frame with strokes: the flat layer through the frame cache
 * (ft_toon_render), then ft_toon_draw_face on top (dst must be RGB or
 * RGBA). The strokes move only with their landmarks; pixels away from them
 * and from changed input are identical from frame to frame. */
FT_API FT_NODISCARD ft_status ft_toon_render_face(ft_toon *t, const ft_image *src,
                                                  const ft_landmarks *moved,
                                                  const float *eye_open,
                                                  ft_image *dst);

/* Pixels re-rendered by the last ft_toon_render (for benchmarks/tests). */
FT_API long ft_toon_last_rendered_pixels(const ft_toon *t);

#ifdef __cplusplus
}
#endif
#endif
