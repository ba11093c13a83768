/*
 * facetoon/shape.h - 68 landmarks with component weights: the Active Shape
 * Model and a cascade of regression-tree ensembles (ft_fit_opts.method).
 *
 * Usage:
 *     ft_shape_model *m;
 *     if (ft_shape_model_load(NULL, &m) != FT_OK) puts(ft_last_error());  // shipped model
 *     ft_fit_opts fo;  ft_fit_opts_init(&fo);
 *     ft_landmarks lm;
 *     if (ft_shape_fit(m, img, &face_box, NULL, &fo, &lm) != FT_OK) ...
 *     ft_shape_model_destroy(m);
 *
 * A loaded model is immutable and may be shared between threads: every fit
 * allocates its own scratch memory (about 2 MB) and keeps no state.
 *
 * The fit (DESIGN.md section 1): the face is resampled into an upright,
 * normalised crop and a 3-level pyramid; from a box, a global search of
 * scale, shift and roll (+-20 degrees) places the mean shape; then on each
 * level, coarse to fine, every landmark searches its profile model (1D
 * gradient profile along the contour normal, 2D orientation-histogram patch
 * inside the face; Mahalanobis distance), and the model is fitted to the
 * suggestions by a weighted similarity alignment and a weighted, regularised
 * least-squares projection onto the PCA shape space with |b_k| <= 3
 * sqrt(lambda_k). The component weights (eyes > brows > contour > mouth >
 * nose), scaled by each point's match quality, act in both steps.
 * The regression cascade (FT_FIT_ERT; Kazemi & Sullivan 2014): from the
 * mean placed by the box prior (turned by opts->angle), 10 stages each
 * read 400 grey values at points anchored to the current shape and move
 * it by the sum of its depth-4 trees' leaves (component-weighted
 * residuals in training); the result restarts as the mean in the pose
 * found and the cascade runs again (the detector's start is poor in roll
 * and scale); the second pass runs on the mirrored image too (start and
 * result mirrored with the point permutation) and the two are averaged.
 * FT_FIT_AUTO adds: where those two runs disagree (one face in four),
 * the ASM's search refines the cascade's points from its coarsest level
 * (no global search), one mirrored pass runs from the ASM's result, and
 * that fit is kept with its eye points half way to the ASM's; where it
 * still disagrees (one in twenty-five, mostly a box on part of the face)
 * the fit runs again from the box start at 1.5, 2.2 and 3 times the size
 * and keeps the one the ASM matches best. Eyes are not used. Figures: BENCHMARKS.md,
 * doc/bench-shape-fit.md.
 * Model file format: doc/model-format.md.
 */
#ifndef FACETOON_SHAPE_H
#define FACETOON_SHAPE_H

#include "facetoon/detect.h"
#include "facetoon/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_shape_model ft_shape_model;

/* Load a model file, or the shipped default when path is NULL.
 * Errors: FT_ERR_IO, FT_ERR_FORMAT (not a model), FT_ERR_VERSION,
 * FT_ERR_TRUNCATED, FT_ERR_CORRUPT; ft_last_error() says more. */
FT_API FT_NODISCARD ft_status ft_shape_model_load(const char *path,
                                           ft_shape_model **out);
FT_API FT_NODISCARD ft_status ft_shape_model_load_mem(const uint8_t *buf, size_t len,
                                               ft_shape_model **out);
FT_API void ft_shape_model_destroy(ft_shape_model *m);   /* NULL is a no-op */

/* The model's mean shape, in the model's normalised frame (centred on the
 * origin, unit scale). Align it to a face with ft_shape_align_mean. */
FT_API void ft_shape_model_mean(const ft_shape_model *m, ft_landmarks *mean);

/* The mean shape aligned (weighted similarity transform) to `face`. */
FT_API void ft_shape_align_mean(const ft_shape_model *m, const ft_landmarks *face,
                         ft_landmarks *aligned);

/* Which face-box convention ft_shape_fit's box follows: the model holds
 * one learned box-to-shape prior per convention. */
typedef enum ft_box_kind {
    FT_BOX_DETECTOR = 0, /* boxes from ft_detect (facetoon's detector) */
    FT_BOX_300W = 1      /* the official 300-W detector boxes */
} ft_box_kind;

/* Component indices of ft_fit_opts.weights. */
enum { FT_COMP_EYES = 0, FT_COMP_BROWS, FT_COMP_CONTOUR, FT_COMP_MOUTH,
       FT_COMP_NOSE };

/* Fitting methods (ft_fit_opts.method). */
typedef enum ft_fit_method {
    FT_FIT_AUTO = 0, /* default: the best measured method when the model
                        carries a cascade (else the ASM): for ft_shape_fit
                        the cascade, re-fitted from the ASM's result where
                        it is unsure (about 3x the time of FT_FIT_ERT on
                        average, up to 20x), from either box kind, then
                        the eyes, mouth, brows, nose and jaw halves
                        refined by the model's component cascades when it
                        has them (format versions 6 to 9; version 9: with
                        the second runs of the cascades' last stages the
                        file names, doc/model-format.md); for
                        ft_shape_track the cascade, then the component
                        cascades: doc/bench-shape-fit.md */
    FT_FIT_ERT = 1,  /* cascade of regression-tree ensembles (Kazemi &
                        Sullivan 2014) alone; FT_ERR_UNSUPPORTED for a
                        model without a cascade */
    FT_FIT_ASM = 2   /* the Active Shape Model search described above */
} ft_fit_method;

typedef struct ft_fit_opts {
    int use_weights;      /* 1 (default): component weights W1..W5 (ASM) */
    float weights[5];     /* eyes, brows, contour, mouth, nose (> 0) (ASM) */
    int max_iters;        /* per pyramid level (default 8, 1..50) (ASM) */
    ft_box_kind box_kind; /* FT_BOX_DETECTOR (default) or FT_BOX_300W */
    ft_fit_method method; /* default FT_FIT_AUTO */
    float angle;          /* in-plane roll of the face in degrees as the
                             detector found it (ft_face.angle; 0 default):
                             the fit starts rotated by it */
    int reserved[3];
} ft_fit_opts;

FT_API void ft_fit_opts_init(ft_fit_opts *o);

/* Fit the model in img starting from a face box (eyes optional, may be
 * NULL: eye[0] image-left, eye[1] image-right; used for the start when they
 * agree with the box). opts may be NULL (defaults). The box follows the
 * convention opts->box_kind says. A fit that ends with a poor match (far
 * above a good fit's) is run again from other placements in the box, and
 * the best-matching result is kept: rare, but such a call takes up to
 * four times as long. Errors: FT_ERR_RANGE when the box is
 * smaller than 4 px, not finite, or less than half inside the image;
 * FT_ERR_INVALID_ARG for NULL arguments or bad options; FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_shape_fit(const ft_shape_model *m, const ft_image *img,
                                    const ft_rect *box, const ft_point *eyes,
                                    const ft_fit_opts *opts, ft_landmarks *out);

/* The method ft_shape_fit runs from a box for this model and these options
 * (NULL: the defaults): FT_FIT_ERT or FT_FIT_ASM, never FT_FIT_AUTO. Only
 * the ASM uses ft_shape_fit's eyes, so a caller whose fit is FT_FIT_ERT
 * can leave ft_detect_opts.find_eyes at 0 (the eye scan costs about as
 * much as the face scan). FT_FIT_ERT asked of a model without a cascade
 * gives FT_FIT_ERT (that fit fails with FT_ERR_UNSUPPORTED). */
FT_API ft_fit_method ft_shape_fit_method(const ft_shape_model *m,
                                         const ft_fit_opts *opts);

/* Refine from given points (for user-corrected landmarks): starts one
 * level above the finest, without the global search. FT_ERR_RANGE when a
 * point is not finite or lies far outside the image. */
FT_API FT_NODISCARD ft_status ft_shape_fit_from(const ft_shape_model *m,
                                         const ft_image *img,
                                         const ft_landmarks *start,
                                         const ft_fit_opts *opts,
                                         ft_landmarks *out);

/* Fit a face that ft_detect found: ft_shape_fit from face's box (as a
 * detector box, turned by face->angle; face->eye when has_eyes), then,
 * when the fit is the default (FT_FIT_AUTO with a cascade) and it ends
 * unsure of the face (its mirrored runs still disagree by more than 0.03
 * of the eye-corner distance: mostly a box on part of the face, or on a
 * false detection next to it), det (may be NULL: no check) finds the eyes
 * in face's box (face->eye when has_eyes, else ft_detect_eyes) and keeps
 * the fit when its eye centres lie within 0.3 of the eyes' distance of
 * them (the two distances summed). Else it runs every detection pass
 * (ft_detect_opts.every_pass, from 0.7 x face's size or the large faces'
 * bound, whichever is smaller; pyramid step 1.2), each other box that
 * overlaps face's is fitted the same way (one of several nearly equal
 * boxes), and the fit whose mirrored runs agree best is kept if they
 * agree clearly better (below 0.8 x the first fit's disagreement). *used
 * (may be NULL) receives the face whose box the kept fit started from
 * (face itself when nothing was better). Held-out training faces:
 * BENCHMARKS.md (issue 18, detector box). Costs nothing more where the
 * first fit is sure (about 19 faces in 20); else the eye search and, where
 * the eyes disagree or are not found, the passes and up to a few more
 * fits. Errors as ft_shape_fit and ft_detect. */
FT_API FT_NODISCARD ft_status ft_shape_fit_face(const ft_shape_model *m,
                                                const ft_detector *det,
                                                const ft_image *img,
                                                const ft_face *face,
                                                const ft_fit_opts *opts,
                                                ft_landmarks *out, ft_face *used);

/* Track a face in a video frame from the previous frame's landmarks
 * (prev, image coordinates): the fit starts from prev (no detector box).
 * *confidence (may be NULL) receives 0..1: how well the frame's points
 * agree with a face where prev was; below FT_TRACK_REDETECT the caller
 * should run the detector again and restart with ft_shape_fit. With
 * FT_FIT_ERT / FT_FIT_AUTO and a cascade the regression runs from prev's
 * pose (FT_FIT_AUTO: then the component cascades, when the model has
 * them); with FT_FIT_ASM it is ft_shape_fit_from. Errors as
 * ft_shape_fit_from. */
#define FT_TRACK_REDETECT 0.5f
FT_API FT_NODISCARD ft_status ft_shape_track(const ft_shape_model *m,
                                             const ft_image *img,
                                             const ft_landmarks *prev,
                                             const ft_fit_opts *opts,
                                             ft_landmarks *out, float *confidence);

/* Component (FT_COMP_*) of landmark i (0..67) in the iBUG scheme; -1 when
 * i is out of range. */
FT_API int ft_shape_component(int i);

/* Index of the mirror partner of landmark i (left/right swap); -1 when out
 * of range. */
FT_API int ft_shape_mirror_index(int i);

/* Facts about a loaded model. */
typedef struct ft_shape_model_info {
    int version;        /* file format version */
    int n_points;       /* 68 */
    int n_modes;        /* shape modes kept by the PCA */
    int n_levels;       /* pyramid levels of the profile models */
    int crop_size;      /* side of the normalised face crop, pixels */
    float variance_kept;/* fraction of shape variance the modes explain */
    int n_train;        /* training shapes (mirrors included) */
    int ert_stages;     /* regression cascade: stages (0: none), */
    int ert_trees;      /* ... trees per stage, */
    int ert_depth;      /* ... tree depth */
} ft_shape_model_info;

FT_API void ft_shape_model_get_info(const ft_shape_model *m, ft_shape_model_info *info);

/* Serialise a model to the versioned little-endian file format
 * (doc/model-format.md); release *buf with ft_free. */
FT_API FT_NODISCARD ft_status ft_shape_model_encode(const ft_shape_model *m,
                                             uint8_t **buf, size_t *len);
/* Encode and write atomically. */
FT_API FT_NODISCARD ft_status ft_shape_model_save(const ft_shape_model *m,
                                           const char *path);

/* Path of the default model that ft_shape_model_load(NULL, ...) would read
 * (source tree first, then the installed data folder); NULL when absent. */
FT_API const char *ft_shape_default_model_path(void);

/* Training from a folder of NAME.jpg/.png + NAME.pts (iBUG, 0-based) with an
 * optional index.csv holding 300-W detector boxes (det_x0..det_y1). */
typedef struct ft_shape_train_opts {
    float variance;     /* PCA variance to keep, default 0.98 */
    int n_levels;       /* pyramid levels, default 3 (1..4) */
    int mirror;         /* 1 (default): add the mirrored faces */
    int max_faces;      /* 0 = all */
    const char *detector_cascade; /* NULL: default cascade; used to learn the
                                     FT_BOX_DETECTOR prior when it loads */
    int use_detector;   /* 1 (default): try the detector for that prior */
    int contour_2d;     /* 1 (default): contour points use 2D descriptors on
                           the coarse levels, 1D normal profiles on level 0;
                           0: 1D profiles on every level */
    /* progress callback (may be NULL): done of total faces, then done of
     * total trees of the cascade */
    void (*progress)(void *user, int done, int total);
    void *user;
    /* regression cascade (FT_FIT_ERT), trained after the ASM from the
     * starts facetoon's detector gives on the training photos */
    int cascade;        /* 1 (default): train it; 0: ASM only */
    unsigned seed;      /* random stream of the cascade (default 1): the same
                           seed and thread count give the same bytes */
    int ert_stages;     /* cascade stages (default 10, 1..32) */
    int ert_trees;      /* trees per stage (default 500) */
    int ert_depth;      /* tree depth (default 4, 1..7) */
    int ert_oversample; /* starts per face and orientation (default 20) */
    int ert_weights;    /* 1 (default): component weights on the residuals */
    int threads;        /* worker threads (default 2, 1..8) */
    unsigned ert_restart; /* bit s (1..31): before cascade stage s the shape
                             restarts as the mean in its current pose, and
                             the stages from s on train on such starts
                             (default 0: none; measured worse than restarts
                             at fit time only, doc/bench-shape.md) */
    int ert_local;      /* percent (0..100, default 50) of each stage's
                           feature points sampled around the landmarks,
                           the rest uniform over the face */
    int ert_shape_starts; /* 1 (default): the sampled training starts carry
                             other faces' shapes; 0: the mean shape */
    int components;     /* 1 (default, with the cascade): also train the
                           component refinement cascades (one eye model for
                           both eyes, the mouth, one brow model, the nose,
                           one jaw-half model) that FT_FIT_AUTO runs after
                           the cascade (format version 7); 0: none */
    int pts_origin;     /* where the .pts points put the centre of the
                           top-left pixel: 1 (default) at (1, 1), as the
                           iBUG 300-W annotations (measured: their mirrored
                           faces line up so); 0 at (0, 0), facetoon's own
                           convention. The cascade and the component
                           cascades mirror their training faces and their
                           fit's mirrored passes by it (the model keeps it:
                           doc/model-format.md); the ASM does not use it */
    int ert_augment;    /* synthetic variants of each face for the cascade
                           (default 0, 0..16): warped by a random affine map
                           with its points, relit, blurred, noised */
    int ert_augment_starts; /* starts per variant and orientation (default 5,
                               1..100) */
    float ert_augment_amount; /* scale of the variants' random amounts
                                 (default 1, 0..3) */
    float ert_leaf_reg; /* cascade leaves and split scores as sum / (n +
                           this) over a node's n samples (default 0: mean) */
    int closed_eyes;    /* closed-eye variants of each face for the eye
                           component cascade (default 2, 0..16): the face
                           with its eyes closed part way by the rig's lid
                           fields, its points moved with them, so that the
                           fit follows a blink and a shut eye */
    int chroma;         /* 1 (default): the mouth's and the jaw halves'
                           component cascades also read the photo's chroma
                           (R - G) at 100 feature points of their own: lips
                           and skin, skin and background differ in it where
                           their brightness hardly does; the model is then
                           written as format version 8. 0: the luma only
                           (version 7) */
    int ert_chroma;     /* chroma feature points per stage of the face's
                           cascade, besides its luma ones (default 0,
                           0..1024; any: format version 8) */
    int second_pass;    /* 1 (default): with components, the fit's
                           refinement runs the last stages of the face's
                           cascade and of every component cascade a second
                           time from the refined shape (how many: chosen on
                           held-out faces; it costs fit time, not training
                           time or file size); the model is then written
                           as format version 9. 0: none (also for the
                           base's cascade of ft_shape_train_components) */
    /* a face not trained on (may be NULL): called once per skipped file,
     * on the calling thread, with user: an unreadable NAME.pts or a .pts
     * with no NAME.jpg, .png or .jpeg beside it (in name order once the
     * folder is listed, and only when a face is left: else FT_ERR_EMPTY's
     * detail names the first), an image that does not load (when it is
     * read); file is its path in dir, why one line. The training goes on
     * with the others */
    void (*skip)(void *user, const char *file, const char *why);
} ft_shape_train_opts;

FT_API void ft_shape_train_opts_init(ft_shape_train_opts *o);

/* Train only the component refinement cascades (opts->components on,
 * opts->seed, threads, mirror, ert_weights, pts_origin, closed_eyes, chroma,
 * second_pass (for the components and the base's cascade), max_faces,
 * progress used) from the faces of dir onto a copy of base, whose ASM and
 * cascade are kept as they are (the cascade's leaves as format 7 rounds
 * them, for a base read from an older file; base must have a cascade:
 * else FT_ERR_INVALID_ARG). The same
 * faces and seed give the components ft_shape_train gives, byte for byte.
 * Errors as ft_shape_train. */
FT_API FT_NODISCARD ft_status ft_shape_train_components(const char *dir,
                                                 const ft_shape_train_opts *opts,
                                                 const ft_shape_model *base,
                                                 ft_shape_model **out);

/* Train a model. Errors: FT_ERR_IO (folder unreadable), FT_ERR_EMPTY (no
 * usable faces), FT_ERR_NOMEM, FT_ERR_INTERNAL (LAPACK failure);
 * ft_last_error() says more. *out is owned by the caller. */
FT_API FT_NODISCARD ft_status ft_shape_train(const char *dir,
                                      const ft_shape_train_opts *opts,
                                      ft_shape_model **out);

#ifdef __cplusplus
}
#endif
#endif
