/* Private parts of the shape module: the model struct, the normalised face
 * crop and its pyramid, the profile descriptors shared by training and
 * fitting, and small geometry helpers. Not installed. */
#ifndef FT_SHAPE_INTERNAL_H
#define FT_SHAPE_INTERNAL_H

#include "facetoon/shape.h"
#include "../core/ft_internal.h"

/* 2: the pyramid levels sample a box-filtered source pyramid (version 1
 * profiles were measured on other images and are refused); 3: an optional
 * regression-cascade section follows the profiles (version 2 files are
 * read as ASM-only models) */
#define FT__SM_VERSION 9      /* 9: cascades whose last stages run a second
                                 time in the fit's refinement
                                 (ft__ert.n_again); a model without them is
                                 written as version 8 (chroma feature
                                 points) or 7, an ASM-only model as
                                 version 5 */
#define FT__SM_VERSION_AGAIN 9
#define FT__SM_VERSION_CHROMA 8 /* 8: cascades whose feature points read
                                   the chroma too (ft__ert.n_chroma) */
#define FT__SM_VERSION_Q8 7   /* 7: int8 leaves (a multiplier per tree and
                                 coefficient), the component section
                                 (possibly empty) after the cascade */
#define FT__SM_VERSION_COMP 6 /* 6: component cascades after the cascade
                                 (ert_comp.h), int16 leaves: read */
#define FT__SM_VERSION_XXH 5  /* 5: the checksum is XXH3-64 (8 bytes) */
#define FT__SM_VERSION_FNV 4  /* the FNV-1a checksum (4 bytes): read */
#define FT__SM_VERSION_ERT1 3 /* the cascade without stage flags: read */
#define FT__SM_VERSION_ASM_ONLY 2
#define FT__SM_NPTS FT_NLANDMARKS
#define FT__SM_DIM (2 * FT__SM_NPTS)
#define FT__SM_MAX_LEVELS 4
#define FT__SM_MAX_DESC 256
#define FT__SM_MAX_PRIORS 4
#define FT__SM_MAX_BYTES ((size_t)32 << 20)

/* Header flags. */
#define FT__SM_FLAG_CONTOUR_2D 1u /* contour: 2D descriptors above level 0 */

/* Profile kinds. */
#define FT__PROF_1D 0   /* gradient profile along the normal, full inverse cov */
#define FT__PROF_2D 1   /* 2D gradient-orientation patch, low-rank inverse cov */

/* One landmark's profile model at one level. Mahalanobis distance:
 *   1D: (g - mean)^T icov (g - mean)
 *   2D: sum_k (v_k . e)^2 / lambda_k + (|e|^2 - sum_k (v_k . e)^2) / resid
 *       with e = g - mean: the inverse of the covariance V L V^T +
 *       resid (I - V V^T) (the r leading eigenpairs plus an isotropic rest). */
typedef struct ft__profile {
    int kind;
    int dim;
    int rank;          /* 2D only */
    float *mean;       /* dim */
    float *icov;       /* 1D: dim * dim */
    float *evec;       /* 2D: rank * dim, row k = eigenvector k */
    float *ieval;      /* 2D: rank, 1 / lambda_k */
    float iresid;      /* 2D: 1 / resid */
} ft__profile;

typedef struct ft__box_prior {
    ft_box_kind kind;  /* FT_BOX_* */
    float dx, dy;      /* shape centroid - box centre, in box widths/heights */
    float scale;       /* shape RMS radius / box width */
} ft__box_prior;

struct ft_shape_model {
    int flags;         /* FT__SM_FLAG_* */
    int n_modes;
    int n_levels;
    int crop_size;     /* level-0 crop side in pixels */
    float crop_scale;  /* RMS radius of the shape in the level-0 crop */
    int prof_half;     /* 1D profile: 2*prof_half+1 values */
    int patch_cells;   /* 2D: cells per side */
    int patch_cell_px; /* 2D: cell side in level pixels */
    int patch_bins;    /* 2D: orientation bins per cell */
    int patch_rank;    /* 2D: eigenpairs kept per profile */
    float variance_kept;
    int n_train;
    float mean[FT__SM_DIM];     /* unit RMS radius, centred */
    float *evals;               /* n_modes */
    float *modes;               /* n_modes * FT__SM_DIM, row k = mode k */
    int n_priors;
    ft__box_prior priors[FT__SM_MAX_PRIORS];
    ft__profile *prof;          /* n_levels * FT__SM_NPTS, [level][point] */
    struct ft__ert *ert;        /* regression cascade (ert_internal.h) or NULL */
    struct ft__ertc *comp;      /* its component cascades (ert_comp.h) or NULL */
    int file_version;           /* format version of the file it was loaded
                                   from; 0: made in memory */
};

/* Similarity transform: x' = a x - b y + tx, y' = b x + a y + ty. */
typedef struct ft__sim {
    double a, b, tx, ty;
} ft__sim;

static inline void ft__sim_apply(const ft__sim *t, double x, double y,
                                 double *ox, double *oy)
{
    *ox = t->a * x - t->b * y + t->tx;
    *oy = t->b * x + t->a * y + t->ty;
}

ft__sim ft__sim_inverse(const ft__sim *t);
ft__sim ft__sim_compose(const ft__sim *outer, const ft__sim *inner);
/* Weighted least-squares similarity mapping src (n points, xy interleaved)
 * onto dst; w may be NULL (all 1). */
ft__sim ft__sim_fit(const double *src, const double *dst, const double *w,
                    int n);

/* Normalise a 68-point shape (xy interleaved) to centroid 0 and RMS radius 1;
 * returns the RMS radius (0 for a degenerate shape), centroid in cx, cy. */
double ft__shape_normalise(double *s, double *cx, double *cy);

/* A pyramid of the normalised grey face crop with its derived images. */
typedef struct ft__level {
    int w, h;
    float *img;        /* blurred intensity */
    float *mag;        /* gradient magnitude */
    float *ori;        /* gradient orientation bin position in [0, bins) */
    float *cells;      /* w*h*bins: orientation histogram of the cell whose
                          top-left pixel is (x, y), bins contiguous; only
                          for (x, y) in [rx0, rx1] x [ry0, ry1] */
    int rx0, ry0, rx1, ry1;
} ft__level;

typedef struct ft__pyr {
    int n;
    ft__level lv[FT__SM_MAX_LEVELS];
    float *block;
} ft__pyr;

/* Grey source for the crops: the region of an image around a crop,
 * converted to float luma and, when the crop shrinks the image by 2x or
 * more, box-averaged by an integer factor f first (no aliasing from photos
 * far larger than the crop); then 2x2 means for each further level, so
 * that pyramid level l samples source level l. Pixel (u, v) of source
 * level l is centred on image point (x0 + u F + (F - 1) / 2, y0 + v F +
 * (F - 1) / 2), F = f 2^l. */
typedef struct ft__src {
    int n, f;
    int w[FT__SM_MAX_LEVELS], h[FT__SM_MAX_LEVELS];
    double x0, y0;
    float *px[FT__SM_MAX_LEVELS];
    float *block;
} ft__src;

/* Build `levels` source levels for crops near crop->image transform t (the
 * region holds the crop with a margin of a quarter of its size each side:
 * enough for the roll hypotheses and the re-crops of a fit). */
ft_status ft__src_build(const ft_image *img, const ft__sim *t, int crop_size,
                        int levels, ft__src *s);
void ft__src_free(ft__src *s);

/* Build levels lo..hi of the pyramid of the crop_size square grey crop
 * seen through crop->image transform t, mirrored horizontally when flip:
 * level l (side crop_size >> l) samples source level l bilinearly (edge
 * clamped), then gets its derived images (blur, gradients, cell
 * histograms); the other levels have only their sizes. roi (x0, y0, x1,
 * y1 in level lo, or NULL for all of it) limits level lo's cell
 * histograms to that rectangle, and the descriptors clamp their cells to
 * it. Returns FT_ERR_NOMEM on failure. */
ft_status ft__pyr_build(const ft_shape_model *m, const ft__src *src,
                        const ft__sim *t, int flip, int lo, int hi,
                        const int *roi, ft__pyr *p);
void ft__pyr_free(ft__pyr *p);

/* Level-0 crop coordinate <-> level-l coordinate (pixel centres). */
static inline double ft__to_level(double x0, int l)
{
    return (x0 + 0.5) / (double)(1 << l) - 0.5;
}
static inline double ft__from_level(double xl, int l)
{
    return (xl + 0.5) * (double)(1 << l) - 0.5;
}

/* Crop -> image transform that shows `pts` (image coordinates) upright at
 * the model's crop scale, centred (unweighted similarity of the mean). */
ft__sim ft__crop_for_shape(const struct ft_shape_model *m, const double *pts);

/* Unit normal of point i of a shape in level coordinates (contour only). */
void ft__contour_normal(const double *s, int i, double *nx, double *ny);

/* 1 when point i uses a 1D normal profile at level l: contour points,
 * at every level, or only at level 0 with FT__SM_FLAG_CONTOUR_2D. */
static inline int ft__is_1d(const struct ft_shape_model *m, int l, int i)
{
    return i <= 16 && (l == 0 || !(m->flags & FT__SM_FLAG_CONTOUR_2D));
}

/* Descriptor length of point i. */
int ft__desc_dim(const ft_shape_model *m, int l, int i);

/* 1D: sample the normal strip of 2*(half+search+1)+1 intensities centred on
 * (x, y) along (nx, ny); profile at offset o (-search..search) is then built
 * by ft__prof1d_at. */
void ft__strip_sample(const ft__level *L, double x, double y, double nx,
                      double ny, int len, float *strip);
void ft__prof1d_at(const float *strip, int half, int centre, float *out);

/* 2D: descriptor of the patch centred on integer pixel (u, v) of a level. */
void ft__desc2d(const ft_shape_model *m, const ft__level *L, int u, int v,
                float *out);

/* Mahalanobis distance of descriptor g under profile p. */
float ft__prof_dist(const ft__profile *p, const float *g);

/* The portable code of ft__prof_dist, ft__desc2d and a level's derived
 * images (blur, gradients, cell histograms of L->w x L->h raw pixels; hsum
 * is scratch for (w h + 2 w) bins floats), which the SIMD kernels must
 * match up to float rounding (tests/test_shape_kernels.c). portable 0
 * lets ft__level_derive_ex pick the SIMD kernel. */
float ft__prof_dist_portable(const ft__profile *p, const float *g);
void ft__desc2d_portable(const ft_shape_model *m, const ft__level *L, int u,
                         int v, float *out);
void ft__level_derive_ex(const ft_shape_model *m, ft__level *L, const float *raw,
                         float *hsum, int portable);

/* The fastest kernels this CPU runs for the model's 2D profiles: the
 * Mahalanobis distance (ft__prof_dist or an AVX2 one, for 2D profiles only)
 * and the descriptor (ft__desc2d or an AVX2 one); picked once per fit. */
typedef float (*ft__dist_fn)(const ft__profile *p, const float *g);
typedef void (*ft__desc_fn)(const ft_shape_model *m, const ft__level *L, int u,
                            int v, float *out);
void ft__pick_kernels2d(const ft_shape_model *m, ft__dist_fn *dist,
                        ft__desc_fn *desc);

/* Allocate an empty model's arrays for the sizes set in *m (n_modes,
 * n_levels, dims); used by the loader and by training. */
ft_status ft__model_alloc(ft_shape_model *m);

/* ft_shape_model_encode in a given format version (malloc'ed buffer):
 * 7 (what ft_shape_model_encode writes for a model with a cascade), 6
 * (the cascade and the components with int16 leaves; the model must have
 * both) or 5 (int16 leaves, no components: they are left out). The older
 * forms are for the tests of the loader's older versions and for
 * measuring what the quantised leaves change. FT_ERR_INVALID_ARG for
 * another version or a model version 6 cannot hold. */
ft_status ft__shape_model_encode_version(const ft_shape_model *m, int version,
                                         uint8_t **buf, size_t *len);

/* Default component weights (eyes, brows, contour, mouth, nose). */
extern const float ft__default_weights[5];

/* The file checksums (src/shape/model_sum.c): FNV-1a 32 (versions 2-4),
 * XXH3-64 (version 5). */
uint32_t ft__sm_fnv1a(const uint8_t *p, size_t n);
uint64_t ft__sm_xxh3(const uint8_t *p, size_t n);
/* Bytes of the checksum that ends a file of this format version. */
#define FT__SM_SUM_BYTES(version) ((version) >= 5 ? 8u : 4u)

#endif
