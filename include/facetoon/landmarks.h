/*
 * facetoon/landmarks.h - 68-point landmark files: iBUG .pts and JSON.
 *
 * .pts:  version: 1 / n_points: 68 / { / 68 lines "x y" / }   (0-based)
 * JSON:  {"faces":[{"box":[x,y,w,h],"points":[[x,y],...68]}, ...]}
 *
 * Usage:
 *     ft_landmarks lm;  ft_rect box;
 *     if (ft_landmarks_load("face.pts", 0, &lm, &box) != FT_OK) ...
 */
#ifndef FACETOON_LANDMARKS_H
#define FACETOON_LANDMARKS_H

#include "facetoon/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Largest landmark file accepted. */
#define FT_LANDMARKS_MAX_BYTES ((size_t)4 << 20)

/* Parse a .pts or JSON document (chosen by content: JSON starts with '{').
 * face_index picks a face of a JSON file (0 = first); .pts holds one face.
 * box (may be NULL) gets the JSON box, or the points' bounding box.
 * Errors: FT_ERR_EMPTY, FT_ERR_CORRUPT (syntax, wrong count), FT_ERR_RANGE
 * (NaN, inf or |coordinate| > 1e6; face_index past the last face). */
FT_API FT_NODISCARD ft_status ft_landmarks_parse(const char *buf, size_t len,
                                          int face_index, ft_landmarks *out,
                                          ft_rect *box);
FT_API FT_NODISCARD ft_status ft_landmarks_load(const char *path, int face_index,
                                         ft_landmarks *out, ft_rect *box);

/* FT_OK when every point lies inside the image (with a margin of `margin`
 * pixels outside it tolerated), FT_ERR_RANGE otherwise. */
FT_API ft_status ft_landmarks_check(const ft_landmarks *lm, int width, int height,
                             float margin);

/* Bounding box of the points. */
FT_API ft_rect ft_landmarks_bbox(const ft_landmarks *lm);

/* The two eye centres: eye[0] the mean of points 36-41 (the eye on the
 * image's left in a frontal face), eye[1] of points 42-47 (summed in
 * double, then rounded). */
FT_API void ft_landmarks_eye_centres(const ft_landmarks *lm, ft_point eye[2]);

/* Format as .pts text or as the JSON document for n faces (boxes may be
 * NULL). *out is NUL-terminated; release it with ft_free. A point or box
 * value that is not finite or lies past 1e6 (what the parsers read back)
 * is FT_ERR_RANGE, nothing written. */
FT_API FT_NODISCARD ft_status ft_landmarks_format_pts(const ft_landmarks *lm,
                                               char **out);
FT_API FT_NODISCARD ft_status ft_landmarks_format_json(const ft_landmarks *lms,
                                                const ft_rect *boxes, int n,
                                                char **out);

#ifdef __cplusplus
}
#endif
#endif
