/* ft_shape_fit_face's choice between boxes, for tests (src/shape/fit_face.c). */
#ifndef FT_SHAPE_FIT_FACE_H
#define FT_SHAPE_FIT_FACE_H

#include "facetoon/detect.h"
#include "facetoon/shape.h"

/* Boxes fitted per face at most (the first included). */
#define FT__FACE_MAX_TRIES 8

/* The choice ft_shape_fit_face makes once its first fit (out, from face,
 * with mirrored disagreement `spread`) is unsure: each of cand[0..n) that
 * overlaps face's box and is not nearly one already fitted is fitted with
 * opts (its own angle; no eyes), and the fit that disagrees least replaces
 * out when below FT__FACE_GAIN x spread. *used (may be NULL): the face
 * whose box out came from. Errors: FT_ERR_NOMEM. */
ft_status ft__fit_face_pick(const ft_shape_model *m, const ft_image *img,
                            const ft_face *face, double spread,
                            const ft_face *cand, int n, const ft_fit_opts *opts,
                            ft_landmarks *out, ft_face *used);

#endif
