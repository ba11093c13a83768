/*
 * facetoon/toon.h - cartoon rendering of a frame.
 *
 * The toon pass = edge-preserving smoothing (iterated separable bilateral
 * filter on a half-resolution copy; range weight = Tukey biweight of the
 * luma difference, zero beyond 2.5 smooth_sigma_color), soft luminance
 * quantisation (Winnemoeller et al. 2006, "Real-time video abstraction"),
 * and dark line art by XDoG (Winnemoeller 2011; G(sigma) - G(1.6 sigma) on
 * the full-resolution luma, ink on the dark side of edges), bilinear x2
 * upsampling of the colour, ink multiplied in.
 *
 * Usage (one frame):
 *     ft_toon_opts to;
 *     ft_toon_preset("comic", &to);          // or ft_toon_opts_init(&to)
 *     ft_toon_apply(img, &to, out);          // out: same size and channels
 *
 * Usage (animation, with the frame cache):
 *     ft_toon *t;  ft_toon_create(&to, &t);
 *     for each frame: ft_toon_render(t, frame, out);
 *     ft_toon_destroy(t);
 *
 * Locality and stability: every filter has a finite support, so an output
 * pixel depends only on the input within ft_toon_support(opts) pixels. The
 * result is deterministic (fixed-point integers, and IEEE single floats in a
 * fixed order in the bilateral, which needs the -ffp-contract=off that ISO C
 * mode implies; the SSE2 paths and their scalar twins give the same bits; no
 * threads, no randomness): the same input gives the same output bit for
 * bit, and a change farther than the support does not alter a pixel.
 * ft_toon_render uses that: it keeps the previous input and output
 * and re-renders only the tiles whose neighbourhood changed, with output
 * identical to a full render, so a still background never flickers.
 * Alpha (RGBA) is passed through unchanged; grey images are rendered as grey.
 */
#ifndef FACETOON_TOON_H
#define FACETOON_TOON_H

#include "facetoon/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_toon_opts {
    /* Edge-preserving smoothing (on the half-resolution copy). */
    int smooth_radius;        /* 1..4 half-res pixels per pass; default 2 */
    int smooth_iters;         /* 0..4 H+V bilateral iterations; default 2 */
    float smooth_sigma_color; /* range scale on 0..255 luma; default 24 */
    /* Colour quantisation of luminance. */
    int levels;               /* 0 (off) or 2..32 levels; default 6 */
    float quant_sharpness;    /* steepness of the soft steps, 0..10: 0 = a
                                 smooth ramp, 10 = hard steps; default 3 */
    float saturation;         /* chroma gain 0..3; default 1.15 */
    /* Line art (XDoG on full-resolution luma). */
    float line_sigma;         /* inner Gaussian sigma 0.5..3 px; default 1.0 */
    float line_strength;      /* 0 (no lines) .. 1 (black); default 0.9 */
    float line_threshold;     /* XDoG epsilon on 0..255; default 6 */
    float line_sharpness;     /* XDoG phi, 0.01..10; default 0.6 */
    int reserved[6];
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

/* Pixels re-rendered by the last ft_toon_render (for benchmarks/tests). */
FT_API long ft_toon_last_rendered_pixels(const ft_toon *t);

#ifdef __cplusplus
}
#endif
#endif
