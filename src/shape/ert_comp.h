/* Component refinement cascades (format version 6): after the whole-face
 * fit, each component (the eye, the mouth, ...) is refined by a small
 * regression cascade of its own. Such a cascade is an ft__ert whose part
 * (ert_internal.h) is the component's points: the frame of every stage is
 * the similarity of the mean's component points onto the current ones, so
 * its feature points (anchored on the component's points, offsets in
 * units of the component, box filter radius_px finer than the face's)
 * sample the component at its own scale, and its moves touch the
 * component's points only. Trained on the true component shapes perturbed
 * as the whole-face fit leaves them (ert_comp_train.c), fitted after it
 * (ert_comp_fit.c), stored after the face's cascade (ert_comp_model.c,
 * doc/model-format.md). Not installed. */
#ifndef FT_ERT_COMP_H
#define FT_ERT_COMP_H

#include "ert_internal.h"

#define FT__ERTC_TAG 0x31435245u /* "ERC1" little-endian */
#define FT__ERTC_MAX 8

/* part flags */
#define FT__ERTC_TWIN 1u /* also fitted to the mirror partners of its
                            points, on the mirrored image (one eye model
                            for both eyes) */
#define FT__ERTC_AVG 2u  /* also run on the mirrored image (points and
                            image mirrored), the two averaged (a
                            mirror-symmetric part: the mouth) */
#define FT__ERTC_PTS1 4u /* (version 7) trained on points whose top-left
                            pixel centre is (1, 1), as 300-W's .pts: the
                            mirror of x in an image w pixels wide is
                            w + 1 - x (else w - 1 - x) */
#define FT__ERTC_SKIP_AGAIN 256u /* not a part flag: in the skip of
                            ft__ertc_apply_flags, no second runs */

typedef struct ft__ertc_part {
    unsigned flags;     /* FT__ERTC_* */
    ft__ert *e;         /* e->has_part, e->part: the points */
} ft__ertc_part;

typedef struct ft__ertc {
    int n;
    ft__ertc_part p[FT__ERTC_MAX];
    void *block;        /* the parts' arrays (ft__ert_pool), when decoded */
} ft__ertc;

void ft__ertc_free(ft__ertc *c);

/* The section (after the face's cascade section of a version 6 or 7
 * file; its cascades in that version's form): encode into a malloc'ed
 * buffer (length a multiple of 4; c NULL: the empty section of version 7);
 * decode and validate [buf, buf + len) exactly (*out NULL for an empty
 * section); the sizes alone (before the checksum, nothing allocated).
 * Errors FT_ERR_TRUNCATED, FT_ERR_CORRUPT, FT_ERR_NOMEM. */
ft_status ft__ertc_encode(const ft__ertc *c, int version, uint8_t **buf,
                          size_t *len);
ft_status ft__ertc_decode(const uint8_t *buf, size_t len, int version,
                          ft__ertc **out, char *detail, size_t cap);
ft_status ft__ertc_check_size(const uint8_t *buf, size_t len, int version,
                              char *detail, size_t cap);


/* The model's component cascades (NULL: none). */
const ft__ertc *ft__model_ertc(const ft_shape_model *m);

/* Refine shape (image coordinates, a whole-face fit, in place) with every
 * component cascade of c (nothing when c is NULL): first the last
 * m->ert->n_again stages of the face's cascade once more (unmirrored),
 * then every part from that shape, each writing its part's points (and
 * with FT__ERTC_TWIN its mirror partners'), then every part whose cascade
 * has n_again > 0 its last n_again stages again from the shape the first
 * runs gave, with the same flags (the second runs: doc/bench-shape.md,
 * fourteenth session). */
void ft__ertc_apply(const ft_shape_model *m, const ft__ertc *c,
                    const ft_image *img, double *shape);
/* ... with the parts' flags in skip ignored, and with
 * FT__ERTC_SKIP_AGAIN in skip no second runs (measurement variants). */
void ft__ertc_apply_flags(const ft_shape_model *m, const ft__ertc *c,
                          const ft_image *img, unsigned skip, double *shape);

/* Components to train (bits of ft__ertc_train_opts.which; default eye,
 * mouth, brow, nose and jaw half: held-out doc/bench-shape-fit.md) */
enum {
    FT__ERTC_EYE = 1u,        /* points 36-41 (and, twin, 42-47) */
    FT__ERTC_EYE_BROW = 2u,   /* 17-21 + 36-41 (twin 22-26 + 42-47) */
    FT__ERTC_MOUTH = 4u,      /* 48-67, averaged with its mirror run */
    FT__ERTC_BROW = 8u,       /* 17-21 (twin 22-26) */
    FT__ERTC_NOSE = 16u,      /* 27-35, averaged */
    FT__ERTC_JAW = 32u        /* 0-7 (twin 9-16) */
};

/* How the training starts are perturbed from the true component shape
 * (the residuals the whole-face fit leaves, measured on held-out faces:
 * doc/bench-shape-fit.md): translation along the face's x and y (x the
 * component's RMS radius),
 * log scale and angle (radians) standard deviations of the component's
 * similarity, and the shape residual: the difference of two other faces'
 * aligned component shapes times shape_k. */
typedef struct ft__ertc_perturb {
    float shift_x, shift_y, log_scale, angle, shape_k;
    /* and the start's points pulled toward the mean's (in the part's
     * frame) by a share uniform in [0, pull): the component at fit time
     * starts from the face cascade's points, whose errors lean toward the
     * mean shape (an open mouth found part closed); the share is drawn
     * from a hash of the seed and the sample's index, so the random
     * stream, and with pull 0 the bytes, are those without it */
    float pull;
} ft__ertc_perturb;

/* The size of one component's cascade: stages, trees per stage, basis
 * vectors (at most twice the part's points). */
typedef struct ft__ertc_size {
    int n_stages, n_trees, n_basis;
    int n_chroma;       /* chroma feature points per stage, after the n_feat
                           luma ones (ft__ert.n_chroma) */
    int n_again;        /* the fit's second run: the last n_again stages
                           (ft__ert.n_again; all when fewer) */
} ft__ertc_size;

typedef struct ft__ertc_train_opts {
    unsigned which;     /* FT__ERTC_* bits */
    ft__ertc_size size[6]; /* by component bit 0..5 */
    int depth, n_feat, oversample;
    float radius_px;    /* box filter radius (the face's cascade: 40) */
    ft__ertc_perturb perturb[6]; /* by component bit 0..5 */
    float spread;       /* every perturbation's spread times this (1) */
    /* the boosting of each component (ft__ert_train_opts; defaults as the
     * fourth session chose them): the local feature discs' radius on the
     * first and last stage and the split pair prior's lambda, each x the
     * part's RMS radius (mean units; 1.5, 0.4, 1), the share of local
     * features (0.5), the learning rate (0.1), candidate splits per node
     * (20), the uniform features' box padding x its larger side (0.3) */
    double local_r0, local_r1, lambda;
    float local_frac, shrink, box_pad;
    int n_cand;
    /* synthetic variants of each face (ft__ert_aug_make: the face warped
     * with its points, relit, blurred, noised; 0: none) for the components
     * of aug_which (FT__ERTC_* bits), the starts of each variant per
     * orientation, their amount (1: the face cascade's) */
    int n_aug, aug_oversample;
    unsigned aug_which;
    float aug_amount;
    /* closed-eye variants of each face (ft__ert_closed_make; 0: none) for
     * the components of closed_which, their starts per orientation, and
     * the pull of those starts toward the face's open eye: a share
     * uniform in [0, closed_pull) */
    int n_closed, closed_oversample;
    unsigned closed_which;
    float closed_pull;
    int mirror, use_weights, threads;
    int pts_origin;     /* 1: the points' top-left pixel centre is (1, 1)
                           (300-W): mirrored as such (FT__ERTC_PTS1); 0:
                           (0, 0) */
    unsigned seed;      /* a stream of its own (not the face cascade's) */
    void (*progress)(void *user, int done, int total);
    void *user;
} ft__ertc_train_opts;

/* ft__ertc_train_opts_init's aug_which (2 variants of 5 starts each) */
#define FT__ERTC_AUG_DEFAULT                                                  \
    (FT__ERTC_EYE | FT__ERTC_MOUTH | FT__ERTC_BROW | FT__ERTC_NOSE | FT__ERTC_JAW)

void ft__ertc_train_opts_init(ft__ertc_train_opts *o);
/* The shipped configuration's second runs: n_again of every component's
 * size (ft__ertc_train_opts_init leaves them 0; train-shape sets them
 * unless --no-second-pass) */
void ft__ertc_second_runs(ft__ertc_train_opts *o);

/* Closed-eye variants (ert_closed.c): face[0..n) with their open shapes
 * (face[i].open points into open[i]). */
typedef struct ft__ert_closed {
    ft__ert_face *face;
    double (*open)[FT__SM_DIM];
    int n;
} ft__ert_closed;

/* Variant `index` of src (variant v of face f is index f n_closed + v)
 * from the stream of seed and index alone: src's grey image with each
 * eye's upper lid closed to a random opening by the rig's lid fields
 * (rig.h), its points moved by them (dst->gt), open := src's points.
 * A face the rig refuses gets no variant: FT_OK with dst->grey NULL.
 * FT_ERR_NOMEM. */
ft_status ft__ert_closed_face(const ft__ert_face *src, unsigned seed, int index,
                              ft__ert_face *dst, double *open);
/* n_closed variants of each of faces[0..n) on `threads` threads (the same
 * bytes for any count), face-major, those the rig refuses left out;
 * ft__ert_closed_free releases them. FT_ERR_NOMEM (*out empty). */
ft_status ft__ert_closed_make(const ft__ert_face *faces, int n, int n_closed,
                              unsigned seed, int threads, ft__ert_closed *out);
void ft__ert_closed_free(ft__ert_closed *c);

/* Train the components of o->which on the faces (grey images and true
 * points; boxes unused) for model m (its mean; the cascade unused). */
ft_status ft__ertc_train(const ft_shape_model *m, const ft__ert_face *faces,
                         int n, const ft__ertc_train_opts *o, ft__ertc **out,
                         char *detail, size_t cap);

#endif
