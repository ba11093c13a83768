/*
 * facetoon/shape.h - Active Shape Model: 68 landmarks with component weights.
 *
 * Usage:
 *     ft_shape_model *m;
 *     if (ft_shape_model_load(NULL, &m, NULL, 0) != FT_OK) ...   // shipped model
 *     ft_fit_opts fo;  ft_fit_opts_init(&fo);
 *     ft_landmarks lm;
 *     ft_shape_fit(m, img, &face_box, NULL, &fo, &lm);
 *     ft_shape_model_destroy(m);
 *
 * A loaded model is immutable and may be shared between threads.
 */
#ifndef FACETOON_SHAPE_H
#define FACETOON_SHAPE_H

#include "facetoon/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_shape_model ft_shape_model;

/* Load a model file, or the shipped default when path is NULL.
 * Errors: FT_ERR_IO, FT_ERR_FORMAT (not a model), FT_ERR_VERSION,
 * FT_ERR_TRUNCATED, FT_ERR_CORRUPT; detail (may be NULL) says more. */
FT_NODISCARD ft_status ft_shape_model_load(const char *path,
                                           ft_shape_model **out, char *detail,
                                           size_t cap);
FT_NODISCARD ft_status ft_shape_model_load_mem(const uint8_t *buf, size_t len,
                                               ft_shape_model **out,
                                               char *detail, size_t cap);
void ft_shape_model_destroy(ft_shape_model *m);   /* NULL is a no-op */

/* The model's mean shape, in the model's normalised frame (centred on the
 * origin, unit scale). Align it to a face with ft_shape_align_mean. */
void ft_shape_model_mean(const ft_shape_model *m, ft_landmarks *mean);

/* The mean shape aligned (weighted similarity transform) to `face`. */
void ft_shape_align_mean(const ft_shape_model *m, const ft_landmarks *face,
                         ft_landmarks *aligned);

typedef struct ft_fit_opts {
    int use_weights;      /* 1 (default): component weights W1..W5 */
    float weights[5];     /* eyes, brows, contour, mouth, nose */
    int max_iters;        /* per pyramid level */
    int reserved[6];
} ft_fit_opts;

void ft_fit_opts_init(ft_fit_opts *o);

/* Fit the model in img starting from a face box (eyes optional, may be
 * NULL: eye[0] image-left, eye[1] image-right). Errors: FT_ERR_RANGE when
 * the box lies outside the image. */
FT_NODISCARD ft_status ft_shape_fit(const ft_shape_model *m, const ft_image *img,
                                    const ft_rect *box, const ft_point *eyes,
                                    const ft_fit_opts *opts, ft_landmarks *out);

/* Refine from given points (for user-corrected landmarks). */
FT_NODISCARD ft_status ft_shape_fit_from(const ft_shape_model *m,
                                         const ft_image *img,
                                         const ft_landmarks *start,
                                         const ft_fit_opts *opts,
                                         ft_landmarks *out);

#ifdef __cplusplus
}
#endif
#endif
