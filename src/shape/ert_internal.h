/* Private parts of the regression-cascade landmark stage (Kazemi & Sullivan
 * 2014, "One millisecond face alignment with an ensemble of regression
 * trees"): the cascade held by a shape model, its file section, the fit and
 * the training. Not installed.
 *
 * Frame: the shape model's mean (unit RMS radius, centred) is the reference.
 * At each stage the similarity T that maps the mean onto the current shape
 * places the stage's feature points (anchor landmark + offset in mean
 * units, turned and scaled by T) in the image; their grey values, box
 * filtered to the shape's scale, feed the trees. Every tree splits on the
 * difference of two feature values against a threshold; its leaves hold a
 * correction in the stage's basis (n_basis coefficients, int16 times the
 * stage's leaf_scale). The sum over the stage's trees, mapped through the
 * basis (136 x n_basis, the component weights folded in) and through T's
 * rotation and scale, moves the shape. */
#ifndef FT_ERT_INTERNAL_H
#define FT_ERT_INTERNAL_H

#include <math.h>

#include "shape_internal.h"

#define FT__ERT_TAG 0x31545245u /* "ERT1" little-endian: format version 3 */
#define FT__ERT_TAG2 0x32545245u /* "ERT2": version 4, per-stage flags */
#define FT__ERT_TAG3 0x33545245u /* "ERT3": version 7, int8 leaves */
#define FT__ERT_TAG4 0x34545245u /* "ERT4": version 8, the chroma feature
                                    count after the header (the tags
                                    order as their versions) */
#define FT__ERT_TAG5 0x35545245u /* "ERT5": version 9, then the count of
                                    last stages run again */
#define FT__ERT_QMAX 127         /* version 7 leaf: int8 -127..127 times a
                                    multiplier 1..255 per tree and basis
                                    coefficient */
#define FT__ERT_RESTART 1u       /* stage flag: restart from the mean */
#define FT__ERT_PTS1 2u          /* stage 0's flag (version 7): trained on
                                    points whose top-left pixel centre is
                                    (1, 1) (300-W's .pts): mirrored as such */
#define FT__ERT_MAX_STAGES 32
#define FT__ERT_MAX_DEPTH 8
#define FT__ERT_MAX_FEAT 2048
#define FT__ERT_MAX_TREES 4096
#define FT__ERT_MAX_STARTS 9

typedef struct ft__ert_stage {
    int n_trees;
    float leaf_scale;   /* leaf coefficient = int16 value * leaf_scale */
    unsigned flags;     /* FT__ERT_RESTART: before this stage the shape is
                           replaced by the mean in its pose (the similarity
                           of the mean onto it): the stages before found the
                           pose, the stages from here on were trained on
                           starts in that pose */
    uint8_t *anchor;    /* n_feat landmark indices */
    float *off;         /* 2 n_feat offsets from the anchor, mean units */
    float *basis;       /* n_basis x FT__SM_DIM, row k = basis vector k */
    uint16_t *fa, *fb;  /* n_trees x n_split feature pairs */
    float *thr;         /* n_trees x n_split thresholds on value(fa) - value(fb) */
    int16_t *leaf;      /* n_trees x n_leaf x n_basis */
} ft__ert_stage;

typedef struct ft__ert {
    int n_stages;
    int depth;          /* n_split = 2^depth - 1, n_leaf = 2^depth */
    int n_feat;         /* feature points per stage */
    int n_basis;
    float radius_px;    /* box filter: f = shape RMS radius / radius_px px */
    int n_starts;       /* starts per fit (results: coordinate-wise median) */
    float start_shift;  /* extra starts shifted by this x RMS radius */
    int n_chroma;       /* the last n_chroma feature points of every stage
                           read the chroma plane (ft__ert_sample_chroma),
                           the others the luma; 0 before version 8 */
    int n_again;        /* the fit's refinement (ft__ertc_apply) runs the
                           last n_again stages (0..n_stages) a second time
                           from the refined shape: a component cascade
                           after every part's first run, the face's
                           cascade before them; 0 before version 9 */
    ft__ert_stage *st;
    void *block;        /* every stage's arrays (ft__ert_alloc_stages) */
    /* a component cascade (ert_comp.h): the frame (the similarity of the
     * mean's points), the feature anchors and the moves on the points with
     * part[i] != 0 only; 0: the whole face */
    int has_part;
    unsigned char part[FT__SM_NPTS];
    /* where its points put the top-left pixel's centre: (origin, origin);
     * 1 for a cascade trained on 300-W's 1-based .pts (FT__ERT_PTS1), 0
     * for files before it. The mirrored passes mirror about that axis. */
    int origin;
} ft__ert;

/* The similarity mapping the mean (xy interleaved doubles) onto shape: over
 * every point, or over e's part. */
ft__sim ft__ert_frame(const ft__ert *e, const double *mean, const double *shape);

/* The chroma the cascades read: R - G + 128 of a pixel, clamped to
 * 0..255 (lips and skin, the caruncle and the sclera differ in it where
 * the luma hardly does), 128 for a grey image. ft__ert_chroma_plane makes
 * a training face's 1-channel plane of it (*out NULL for a 1-channel
 * image); ft__ert_sample_chroma reads it from the photo itself, as
 * ft__ert_sample reads the luma (a sample of the plane with
 * ft__ert_sample gives the same float). */
ft_status ft__ert_chroma_plane(const ft_image *img, ft_image **out);
float ft__ert_sample_chroma(const ft_image *img, double x, double y, int f, int flip);

/* The cascade of a model (NULL when it has none). */
const ft__ert *ft__model_ert(const ft_shape_model *m);

/* Allocate the stage arrays for the sizes in *e (n_stages, depth, n_feat,
 * n_basis and every st[i].n_trees; e->st must be allocated); free all. */
ft_status ft__ert_alloc_stages(ft__ert *e);
void ft__ert_free(ft__ert *e);

/* File section (doc/model-format.md): encode for a model file of
 * `version` (4 to 6: "ERT2", int16 leaves; 7: "ERT3", the leaves as int8
 * times a multiplier per tree and coefficient, ft__ert_quantize's values)
 * into a malloc'ed buffer whose length is a multiple of 4; decode and
 * validate the bytes [buf, buf + len) of a model file of `version` (3:
 * "ERT1" without stage flags, 4 to 6: "ERT2", 7: "ERT3")
 * (FT_ERR_TRUNCATED, FT_ERR_CORRUPT, FT_ERR_NOMEM). */
ft_status ft__ert_encode(const ft__ert *e, int version, uint8_t **buf, size_t *len);
/* The leaves rounded in place to what a version 7 file holds: per tree
 * and coefficient, values an int8 times one multiplier 1..255 represents
 * exactly stay; the others become the nearest multiples of ceil(M / 127)
 * (M their largest magnitude). Rounded leaves stay as they are, so a
 * model re-encodes to the same bytes. */
void ft__ert_quantize(ft__ert *e);
ft_status ft__ert_decode(const uint8_t *buf, size_t len, int version,
                         ft__ert **out, char *detail, size_t cap);
/* Room that several cascades' arrays are carved from (the components',
 * so that their few MB share huge pages): ft__ert_decode_in takes a
 * cascade's arrays from it while it has room, else a block of their own.
 * The pool's block outlives the cascades carved from it. */
typedef struct ft__ert_pool {
    uint8_t *base;
    size_t cap, used;
} ft__ert_pool;
ft_status ft__ert_decode_in(const uint8_t *buf, size_t len, int version,
                            ft__ert_pool *pool, ft__ert **out, char *detail, size_t cap);
/* The section's sizes against its length only (nothing allocated): run
 * before the checksum so that a cut file reads as truncated. used NULL:
 * the section must fill len; else bytes may follow (version 6: the
 * component section) and *used gets the section's length. */
ft_status ft__ert_check_size(const uint8_t *buf, size_t len, int version,
                             size_t *used, char *detail, size_t cap);

/* Grey value (BT.601 luma, 0..255) at image point (x, y) of img, bilinear,
 * averaged over f x f taps one image pixel apart (at most 4 x 4, spread
 * over the f x f area); clamped at the border. flip: the image is read
 * mirrored (x -> width - 1 - x). */
float ft__ert_sample(const ft_image *img, double x, double y, int f, int flip);

/* shape := the mean mapped onto shape by their similarity (in place) */
void ft__ert_realign(const ft_shape_model *m, double *shape);
/* o := s seen in the image w pixels wide mirrored about its vertical axis
 * (x -> w - 1 + 2 origin - x for points whose top-left pixel centre is
 * (origin, origin), every point swapped with its mirror partner); an
 * involution, o != s. The fit's mirrored pass and training's mirrored
 * faces (ert_fit.c). */
void ft__ert_flip(const double *s, int w, int origin, double *o);

/* Run the cascade from one start shape (image coordinates, xy interleaved)
 * in place. flip as ft__ert_sample (the shape is then in mirrored image
 * coordinates). Used by the fit and by training's evaluation. */
void ft__ert_run(const ft_shape_model *m, const ft__ert *e, const ft_image *img,
                 int flip, int n_stages, double *shape);
/* ... only its last n stages (0: nothing; the box filter chosen from the
 * shape given, as ft__ert_run does) */
void ft__ert_run_last(const ft_shape_model *m, const ft__ert *e, const ft_image *img,
                      int flip, int n, double *shape);

/* The start of a fit from a box: the mean placed by the model's box prior
 * for `kind` (as the ASM's start), turned by angle_deg about the box
 * centre. */
void ft__ert_box_start(const ft_shape_model *m, const ft_rect *box, int kind,
                       double angle_deg, double *shape);

/* Passes of a fit from a box: the cascade runs from the box start, its
 * result restarts as the mean in the pose found, and the cascade runs
 * again (the detector's start is poor in roll and scale; the second pass
 * starts close to the face's pose). doc/bench-shape.md measures 1-3. */
#define FT__ERT_PASSES 2

#define FT__ERT_MAX_ALT 8

/* FT_FIT_AUTO: where the last pass's mirrored and unmirrored runs
 * disagree (mean point distance over the eye-corner distance) by more
 * than FT__ERT_ASM_REFINE (a quarter of the held-out training faces from
 * the detector) the ASM refines the cascade's points from its coarsest
 * level (no global search), one mirrored pass runs from the ASM's result,
 * and that fit is kept with its eye points moved FT__ERT_ASM_EYES of the
 * way to the ASM's. doc/bench-shape-fit.md. */
#define FT__ERT_ASM_REFINE 0.025f
/* ... and where the re-fit still disagrees by more than FT__ERT_LOST (one
 * face in fifteen with the 10 x 500 cascade: mostly a detection of part of
 * the face; held-out 0.0465 at 0.04, 0.0425 at 0.03, 0.0425 at 0.02 for
 * twice the time: doc/bench-shape-fit.md) the fit
 * runs again from the box start scaled by FT__ERT_LOST_SCALES, each
 * re-fitted by the ASM the same way, and the one whose ASM search ended
 * with the lowest match cost is kept. */
#define FT__ERT_LOST 0.03f
#define FT__ERT_LOST_SCALES {1.5f, 2.2f, 3.0f}
#define FT__ERT_ASM_EYES 0.5f
/* With the model's component cascades (ert_comp.h) FT_FIT_AUTO re-fits
 * only above FT__ERT_COMP_REFINE, without the eye blend (within 0.0001
 * either way), and the components then refine the kept fit:
 * doc/bench-shape-fit.md. Fourth session's model: held-out 0.0409 at 0.03
 * and 0.035, 0.0410 at 0.04. Fifth session's (origin 1, larger
 * components; 301 held-out fits): 0.035 -> 0.045 keeps the faces below
 * 0.1 NME (+0.00002, se 0.00008; all faces +0.0019, se 0.0019, 11 faces
 * change) for 22% fewer instructions per fit (15.7 M -> 12.2 M); 0.06 is
 * worse (+0.0003 / +0.0065). */
#define FT__ERT_COMP_REFINE 0.045f
/* The face's cascade's second run in the component refinement
 * (ft__ert.n_again, ft__ertc_apply): its last 4 stages of 10, chosen on
 * the held-out split with the components' second runs (those with 2 and 6
 * stages gained less; doc/bench-shape.md, fourteenth session). Set by
 * training with components (ft_shape_train_opts.second_pass). */
#define FT__ERT_AGAIN_FACE 4
#define FT__ERT_COMP_EYES 0.0f

/* A configured fit (the measured variants: doc/bench-shape-fit.md). */
typedef struct ft__ert_cfg {
    int passes;   /* whole cascade runs; each after the first starts as
                     the mean in the pose the one before found */
    int n_starts; /* the last pass's unmirrored run: the median of this
                     many runs from shifted starts (ft__ert_multi) */
    float start_shift;
    int mirror;   /* 0: the image only; 1: the last pass also runs on the
                     mirrored image (start and result mirrored with the
                     point permutation), the two averaged; 2: every pass */
    float retry;  /* with mirror: a disagreement above this re-fits from
                     the alternative starts, the fit that disagrees least
                     is kept (0: never) */
    int realign;  /* the restart between passes: the mean aligned to the
                     shape's points 0: all, 1: 17-67 (no jaw), 2: 27-47 */
    unsigned refine; /* components fitted again from their own pose:
                        bit 0 eyes, 1 mouth, 2 brows, 3 nose */
    float asm_retry; /* see ft__ert_fit_box_cfg (0: never) */
    int asm_passes, asm_pick;
    float asm_refine;        /* a disagreement above this (and not above
                                asm_retry) re-fits the same way from the
                                ASM refining the cascade's points
                                (ft__asm_fit_from) instead (0: never) */
    float asm_blend;         /* ... the kept ASM-started fit's points of the
                                components in asm_blend_mask (bits
                                FT_COMP_*) moved this far to the ASM's */
    unsigned asm_blend_mask;
    unsigned asm_unweighted;
    int asm_refine_level;    /* the refinement's first pyramid level (< 0:
                                ft_shape_fit_from's) */
    int asm_refine_global;   /* ... with the ASM's global search there */
    int asm_iters;           /* the re-fit's ASM iterations per level at
                                most (0: the options') */
    float lost;              /* a disagreement above this (> asm_refine)
                                also fits from the box start scaled by
                                lost_scale[0..n_lost), each re-fitted, and
                                keeps the lowest ASM match cost (0: never) */
    int n_lost;
    float lost_scale[4];
    int lost_first;          /* 1: lost judged by the disagreement before
                                the re-fit, 0: by the kept fit's */ /* the re-fit's ASM with all component weights
                                1: bit 0 refining, bit 1 from the box */
    int n_alt;
    float alt[FT__ERT_MAX_ALT][4]; /* start moves: turn (degrees), scale,
                                      shift x, y (x RMS radius) */
    int comp;                /* the model's component cascades refine the
                                final fit (ft__ertc_apply) this many times
                                (FT_FIT_AUTO: 1) */
    unsigned comp_skip;      /* ... with these part flags ignored (0) */
} ft__ert_cfg;

/* The defaults: FT__ERT_PASSES passes, the last one mirrored, one start,
 * no re-tries (asm_retry 0; the ASM-retry settings ready for it). */
void ft__ert_cfg_init(ft__ert_cfg *c);

/* Fit from `start` (image coordinates) with *c into out; *spread (may be
 * NULL) gets the last pass's mirrored/unmirrored disagreement
 * (ft__ert_disagree), 0 without a mirrored run. */
void ft__ert_fit_cfg(const ft_shape_model *m, const ft__ert *e,
                     const ft_image *img, const double *start,
                     const ft__ert_cfg *c, double *out, double *spread);

/* Mean point distance of two shapes over their mean outer-eye-corner
 * distance. */
double ft__ert_disagree(const double *a, const double *b);

/* The ASM (fit.c) from a box as ft_shape_fit starts it, run from its
 * coarsest level down to last_level only (0: every level, without
 * ft_shape_fit's re-tries); out in image coordinates. Errors as
 * ft_shape_fit. */
ft_status ft__asm_fit_levels(const ft_shape_model *m, const ft_image *img,
                             const ft_rect *box, const ft_point *eyes,
                             const ft_fit_opts *opts, int last_level,
                             ft_landmarks *out);

/* ft_shape_fit_from without the error bookkeeping (opts may be NULL),
 * from pyramid level first_level (< 0: ft_shape_fit_from's, one above the
 * finest); global (from the coarsest level only): with ft_shape_fit's
 * global search of scale, shift and roll there; *cost (may be NULL) the
 * final match cost. */
ft_status ft__asm_fit_from(const ft_shape_model *m, const ft_image *img,
                           const ft_landmarks *start, const ft_fit_opts *opts,
                           int first_level, int global, ft_landmarks *out,
                           double *cost);

/* ft_shape_fit's ASM path (arguments already checked; opts complete). */
ft_status ft__asm_fit_box(const ft_shape_model *m, const ft_image *img,
                          const ft_rect *box, const ft_point *eyes,
                          const ft_fit_opts *o, ft_landmarks *out);

/* A fit from a box (eyes may be NULL) with *c: the cascade from the box
 * start (ft__ert_fit_cfg); then, with c->mirror, when its mirrored runs
 * disagree by more than c->asm_retry (> 0) the ASM from the box
 * (ft__asm_fit_box), else when by more than c->asm_refine (> 0) the ASM
 * refining the cascade's points (ft__asm_fit_from), and the cascade from
 * the ASM's result (c->asm_passes passes); c->asm_pick 0 keeps the fit
 * whose mirrored runs disagree less, 1 the ASM-started one, 2 their
 * average, and a kept ASM-started fit gets c->asm_blend. out: image
 * coordinates; *spread (may be NULL) the kept fit's disagreement. An ASM
 * that cannot fit leaves the cascade's fit (FT_ERR_NOMEM is returned). */
ft_status ft__ert_fit_box_cfg(const ft_shape_model *m, const ft_image *img,
                              const ft_rect *box, const ft_point *eyes,
                              const ft_fit_opts *o, const ft__ert_cfg *c,
                              double *out, double *spread);

/* ft_shape_fit's regression path (arguments already checked). */
ft_status ft__ert_fit_box(const ft_shape_model *m, const ft_image *img,
                          const ft_rect *box, const ft_point *eyes,
                          const ft_fit_opts *o, ft_landmarks *out);
/* ... and *spread (may be NULL) the kept fit's mirrored disagreement, as
 * ft__ert_fit_box_cfg's (the confidence ft_shape_fit_face ranks boxes by). */
ft_status ft__ert_fit_box_spread(const ft_shape_model *m, const ft_image *img,
                                 const ft_rect *box, const ft_point *eyes,
                                 const ft_fit_opts *o, ft_landmarks *out,
                                 double *spread);

/* ft_shape_fit with *spread (may be NULL): the cascade's mirrored
 * disagreement (ft__ert_fit_box_spread), -1 when the fit is the ASM. */
ft_status ft__shape_fit_spread(const ft_shape_model *m, const ft_image *img,
                               const ft_rect *box, const ft_point *eyes,
                               const ft_fit_opts *opts, ft_landmarks *out,
                               double *spread);

/* 1 when the fit (tracking 0) or ft_shape_track (1) should use the cascade
 * for these options; sets *st to FT_ERR_UNSUPPORTED when FT_FIT_ERT is
 * asked of a model without one. */
int ft__ert_wanted(const ft_shape_model *m, const ft_fit_opts *o, int tracking,
                   ft_status *st);

/* Training. One face: a grey image (owned by the caller until
 * ft__ert_train returns), its points and, when the detector found it, its
 * box and angle (the start is then ft__ert_box_start's, with the model's
 * FT_BOX_DETECTOR prior). */
typedef struct ft__ert_face {
    ft_image *grey;
    ft_image *chroma;   /* ft__ert_chroma_plane of the photo; NULL for a
                           grey photo (its chroma reads 128 everywhere) */
    double gt[FT__SM_DIM];
    int has_box;        /* the detector found it: box, angle */
    ft_rect box;
    float angle;
    /* a closed-eye variant's points before the closing (ert_closed.c);
     * NULL for every other face */
    const double *open;
} ft__ert_face;

/* Destroy a training face's images (grey, chroma) and clear them. */
void ft__ert_face_free_planes(ft__ert_face *f);

typedef struct ft__ert_train_opts {
    /* NULL: the whole face; else the part (points with part[i] != 0) a
     * component cascade is trained for (ft__ert_train_samples) */
    const unsigned char *part;
    float radius_px;        /* box filter: shape RMS radius / radius_px px
                               (the whole face: 40) */
    float box_pad;          /* the uniform feature points' box: the part's
                               points' box padded by this x its larger side
                               (the whole face: 0.1 of each side) */
    int n_stages, n_trees, depth, n_feat, n_basis, n_cand, oversample;
    float shrink, lambda;   /* learning rate; split pair prior exp(-d / lambda) */
    int mirror;
    int pts_origin;         /* the points' top-left pixel centre is
                               (pts_origin, pts_origin): the mirrored faces'
                               axis; the whole face's cascade stores it
                               (FT__ERT_PTS1); 0 by default */
    int use_weights;        /* component weights on the residuals */
    float local_frac;       /* share of each stage's feature points placed
                               around the landmarks (the rest: uniform in
                               the mean's box) */
    double local_r0, local_r1; /* their disc radius on the first and the
                               last stage (mean units; geometric between) */
    float shape_starts;     /* sampled starts carry this much (0..1) of
                               another face's shape instead of the mean */
    unsigned restart_mask;  /* bit s: FT__ERT_RESTART on stage s (s >= 1) */
    int n_aug;              /* synthetic variants of each face (0: none):
                               the face warped by a random affine map with
                               its points, relit, blurred and noised
                               (ert_train.c); each gives aug_oversample
                               starts per orientation, sampled like the
                               face's own (no detector start) */
    int aug_oversample;
    float aug_amount;       /* 1: the amounts of ert_train.c's
                               ft__aug_params; scales every one of them */
    int n_chroma;           /* of the n_feat feature points, this many (the
                               last) read the chroma plane (0: none) */
    int n_again;            /* ft__ert.n_again of the cascade: its last
                               n_again stages (all when fewer) run again in
                               the fit's refinement (0: none, the default);
                               the fit only, training is the same */
    float leaf_reg;         /* leaves and split scores regularised as
                               sum / (n + leaf_reg) for n samples (0: the
                               plain mean) */
    unsigned seed;
    int threads;
    void (*progress)(void *user, int done, int total);
    void *user;
} ft__ert_train_opts;

void ft__ert_train_opts_init(ft__ert_train_opts *o);

/* Synthetic variant `index` of a face (ft__ert_train_opts.n_aug; variant
 * v of face f is index f n_aug + v) drawn from the stream of `seed` and
 * index alone: src's image warped by a random affine map into a new grey
 * image (dst->grey, the caller's) with src's points moved the same way
 * (dst->gt), then relit, blurred and noised; amount scales every random
 * amount (0: the face only moved into the variant's canvas). mean: the
 * model's mean shape (xy doubles); origin: the points' top-left pixel
 * centre is (origin, origin) (ft__ert_train_opts.pts_origin). FT_ERR_NOMEM. */
ft_status ft__ert_aug_face(const ft__ert_face *src, const double *mean, double amount,
                           int origin, unsigned seed, int index, ft__ert_face *dst);

/* Variants of one face at most (ft__ert_train_opts.n_aug). */
#define FT__AUG_MAX 16

/* *all := faces[0..n) followed by the variants 0 .. n_aug - 1 of each
 * (index f n_aug + v, face-major; n_aug 0: the faces alone), made on
 * `threads` threads (the same bytes for any count); the variants' grey
 * images are made here, and ft__ert_aug_free releases them with the array.
 * FT_ERR_NOMEM (*all NULL). */
ft_status ft__ert_aug_make(const ft__ert_face *faces, int n, int n_aug,
                           double amount, int origin, unsigned seed,
                           int threads, const double *mean, ft__ert_face **all);
void ft__ert_aug_free(ft__ert_face *all, int n, int n_aug);

ft_status ft__ert_train(const ft_shape_model *m, const ft__ert_face *faces,
                        int n, const ft__ert_train_opts *o, ft__ert **out,
                        char *detail, size_t cap);

/* ---- random numbers (splitmix64: the same stream on every machine) ---- */

typedef struct ft__rng {
    uint64_t s;
} ft__rng;

static inline uint64_t ft__rng_next(ft__rng *r)
{
    uint64_t z = (r->s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

static inline double ft__rng_uniform(ft__rng *r) /* [0, 1) */
{
    return (double)(ft__rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

static inline int ft__rng_int(ft__rng *r, int n)
{
    return (int)(ft__rng_uniform(r) * n);
}

/* A stream of its own for item `index` of a seed's training, apart from
 * every other (tag: the use's constant): the same numbers whatever the
 * order or thread the items are made in (the synthetic and closed-eye
 * variants, the components' per-sample shares). */
static inline ft__rng ft__rng_at(uint64_t tag, unsigned seed, int index)
{
    ft__rng r;
    r.s = (tag * 1000003ull + seed) ^ ((uint64_t)(index + 1) * 0xD1B54A32D192ED03ull);
    (void)ft__rng_next(&r);
    return r;
}

static inline double ft__rng_gauss(ft__rng *r)
{
    double u = ft__rng_uniform(r), v = ft__rng_uniform(r);
    if (u < 1e-300)
        u = 1e-300;
    return sqrt(-2 * log(u)) * cos(6.283185307179586 * v);
}

/* One training start: face, orientation (the image read mirrored), box
 * filter, current and true shape (image coordinates of the orientation). */
typedef struct ft__ert_start {
    int face, flip, f;
    double cur[FT__SM_DIM];
    double gt[FT__SM_DIM];
} ft__ert_start;

/* The stages of a cascade trained from the given starts (smp[0..ns) is
 * moved along): the gradient boosting of ft__ert_train, for the whole face
 * or (o->part) one component. *rng: the random stream's state, advanced. */
ft_status ft__ert_train_samples(const ft_shape_model *m, const ft__ert_face *faces,
                                const ft__ert_train_opts *o, ft__ert_start *smp,
                                int ns, uint64_t *rng, ft__ert **out,
                                char *detail, size_t cap);
/* A sample's box filter for a cascade of filter radius radius_px (as the
 * fit's). */
int ft__ert_filter_for(const ft__ert *e, const ft_shape_model *m,
                       const double *shape);

#endif
