/*
 * facetoon/pipeline.h - photo in, animation out: the whole job behind one
 * object (what `facetoon render`, `animate`, `demo`, `serve` and `drive`
 * are built on).
 *
 * Usage (a looping GIF of the largest face in a photo):
 *     ft_pipeline_opts po;  ft_pipeline_opts_init(&po);
 *     ft_pipeline *pl;
 *     if (ft_pipeline_create(img, &po, &pl) != FT_OK)
 *         puts(ft_last_error());        // "no face found", ...
 *     ft_timeline *tl;
 *     if (ft_timeline_create_default(&mix, 3.0f, 25, 1, 1, &tl) != FT_OK) ...
 *     ft_anim_opts ao;  ft_anim_opts_init(&ao);  ao.format = FT_ANIM_GIF;
 *     if (ft_pipeline_run(pl, tl, &ao, "out.gif", NULL, NULL) != FT_OK)
 *         puts(ft_last_error());
 *     ft_timeline_destroy(tl);
 *     ft_pipeline_destroy(pl);
 *
 * Stages, in order: (1) the photo is converted to RGB; (2) the landmarks
 * come from opts->landmarks when given, else from the detector (face
 * opts->face_index, largest first) and the shape model; (3) the photo and
 * its landmarks are resized so the longer side is opts->size (0 = kept);
 * (4) the caricature map (opts->caricature) moves the landmarks the rig is
 * built on; (5) per frame: the rig's expression map composed with the
 * caricature map, one remap, then the style (opts->style), whose frame
 * cache keeps still regions identical from frame to frame.
 *
 * Errors: every function returns an ft_status and on failure sets the
 * calling thread's one-line English detail, ft_last_error() (core.h).
 *
 * Threading: one pipeline is used by one thread at a time; distinct
 * pipelines are independent. The model and detector given in the options
 * are only read (share one between many pipelines).
 */
#ifndef FACETOON_PIPELINE_H
#define FACETOON_PIPELINE_H

#include "facetoon/image.h"
#include "facetoon/landmarks.h"
#include "facetoon/detect.h"
#include "facetoon/shape.h"
#include "facetoon/rig.h"
#include "facetoon/expr.h"
#include "facetoon/caricature.h"
#include "facetoon/toon.h"
#include "facetoon/encode.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_pipeline ft_pipeline;

typedef struct ft_pipeline_opts {
    /* Landmarks. */
    const ft_landmarks *landmarks; /* given points on the input photo, or
                                      NULL: detect + fit */
    int face_index;                /* which detected face, 0 = largest; a
                                      non-zero index searches every size */
    const ft_shape_model *model;   /* NULL: load model_path or the shipped
                                      model (when needed); when given, it
                                      must outlive the pipeline */
    const char *model_path;        /* NULL: the shipped / installed model */
    const ft_detector *detector;   /* NULL: the default cascades */
    /* Working size: the longer side of the frames, 0 = the photo's own. */
    int size;
    /* Caricature (exaggerate 1 and no trapezoid = none). */
    ft_caricature_opts caricature;
    /* Style: "photo" (no cartoon pass) or a toon preset name ("toon",
     * "comic", "soft", "poster", "sketch"); default "toon". Copied. */
    const char *style;
    /* Remap threads per frame, 0/1 = the calling thread. */
    int threads;
    /* Controls over every frame of ft_pipeline_run, on top of the
     * timeline's (ft_rig_params_apply_controls): eye opening multiplier
     * (default 1), extra mouth opening (0), brow raise (0). Frames of
     * ft_pipeline_render take their parameters as given. */
    float eyes, mouth, brows;
    /* Landmark fit method (shape.h): FT_FIT_AUTO (0, the model's best),
     * FT_FIT_ERT or FT_FIT_ASM. */
    ft_fit_method fit_method;
    int reserved[7];
} ft_pipeline_opts;

FT_API void ft_pipeline_opts_init(ft_pipeline_opts *o);

/* Run stages 1-4 on img (grey, RGB or RGBA; not kept). *out is owned by
 * the caller (ft_pipeline_destroy); NULL on failure.
 * Errors: FT_ERR_INVALID_ARG (NULL, unknown style, face_index < 0),
 * FT_ERR_NO_FACE (no face, or fewer faces than face_index + 1),
 * FT_ERR_RANGE (given landmarks outside the image or degenerate),
 * FT_ERR_IO / FT_ERR_FORMAT / FT_ERR_VERSION (model or cascade files),
 * FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_pipeline_create(const ft_image *img,
                                          const ft_pipeline_opts *opts,
                                          ft_pipeline **out);
FT_API void ft_pipeline_destroy(ft_pipeline *pl);   /* NULL is a no-op */

/* Frame size (after the resize). */
FT_API int ft_pipeline_width(const ft_pipeline *pl);
FT_API int ft_pipeline_height(const ft_pipeline *pl);
/* The landmarks and face box on the working-size photo (box: the
 * detector's, or the landmarks' bounding box when they were given). */
FT_API void ft_pipeline_landmarks(const ft_pipeline *pl, ft_landmarks *out);
FT_API void ft_pipeline_box(const ft_pipeline *pl, ft_rect *out);
/* The working-size RGB photo (owned by pl). */
FT_API const ft_image *ft_pipeline_image(const ft_pipeline *pl);

/* Replace the landmarks (working-size coordinates): the caricature and the
 * rig are rebuilt; the style's frame cache is reset.
 * Errors: FT_ERR_RANGE (outside the image or degenerate), FT_ERR_NOMEM;
 * on failure the pipeline keeps its previous landmarks. */
FT_API FT_NODISCARD ft_status ft_pipeline_set_landmarks(ft_pipeline *pl,
                                                 const ft_landmarks *lm);
/* Change the caricature or the style (style NULL = keep). Errors:
 * FT_ERR_INVALID_ARG (unknown style), FT_ERR_RANGE, FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_pipeline_set_caricature(ft_pipeline *pl,
                                                  const ft_caricature_opts *c);
FT_API FT_NODISCARD ft_status ft_pipeline_set_style(ft_pipeline *pl,
                                             const char *style);

/* Render one frame for rig parameters p (NULL = neutral) into a new RGB
 * image *out (caller destroys). moved (may be NULL) receives the landmarks
 * as the frame shows them. */
FT_API FT_NODISCARD ft_status ft_pipeline_render(ft_pipeline *pl,
                                          const ft_rig_params *p,
                                          ft_image **out,
                                          ft_landmarks *moved);
/* The same into dst, an RGB image of the pipeline's size the caller keeps
 * across frames (no allocation per frame). Errors: FT_ERR_INVALID_ARG (no
 * dst, or not ft_pipeline_width x ft_pipeline_height x 3). */
FT_API FT_NODISCARD ft_status ft_pipeline_render_into(ft_pipeline *pl,
                                               const ft_rig_params *p,
                                               ft_image *dst,
                                               ft_landmarks *moved);

/* Progress: called after each frame with (frames done, frames in all);
 * return non-zero to cancel (ft_pipeline_run then returns FT_ERR_CANCELLED
 * and writes nothing). */
typedef int (*ft_progress_fn)(void *user, int done, int total);

/* Render every frame of tl and write them with a writer made from ao to
 * path (as ft_anim_writer_finish: "-" = stdout where the format allows;
 * nothing appears at path unless the whole run succeeds). progress may be
 * NULL. Errors: those of ft_pipeline_render and of the writer,
 * FT_ERR_CANCELLED. */
FT_API FT_NODISCARD ft_status ft_pipeline_run(ft_pipeline *pl, const ft_timeline *tl,
                                       const ft_anim_opts *ao, const char *path,
                                       ft_progress_fn progress, void *user);

/* Resize img so its longer side is `size` (area average when shrinking,
 * bilinear when growing; pixel centres map as p' = (p + 0.5) s - 0.5) into
 * a new image *out; lm (may be NULL) is moved the same way in place.
 * size equal to the longer side gives a copy. Errors: FT_ERR_INVALID_ARG
 * (size < 1 or > FT_MAX_DIM), FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_image_resize(const ft_image *img, int size,
                                       ft_image **out, ft_landmarks *lm);

#ifdef __cplusplus
}
#endif
#endif
