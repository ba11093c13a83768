/* ft_shape_fit_face's eye agreement and choice between boxes, for tests
 * (src/shape/fit_face.c). */
#ifndef FT_SHAPE_FIT_FACE_H
#define FT_SHAPE_FIT_FACE_H

#include "facetoon/detect.h"
#include "facetoon/shape.h"

/* Boxes fitted per face at most (the first included). */
#define FT__FACE_MAX_TRIES 8

/* How far lm's eye centres (the means of points 36-41 and 42-47) lie from
 * the detected eyes[0] (on the image's left) and eyes[1]: the two
 * distances summed, over the eyes' distance; -1 when eyes is NULL or the
 * two detected eyes coincide. */
double ft__fit_face_eye_off(const ft_landmarks *lm, const ft_point *eyes);

/* 1 when an unsure first fit's eyes agree with the detected eyes (may be
 * NULL: 0) closely enough (ft__fit_face_eye_off at most 0.3) that
 * ft_shape_fit_face keeps it without trying other boxes. */
int ft__fit_face_settled(const ft_landmarks *first, const ft_point *eyes);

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
