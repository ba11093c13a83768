/*
 * facetoon/detect.h - Viola-Jones face detection on OpenCV cascade XML.
 *
 * Usage:
 *     ft_detector *d;
 *     if (ft_detector_load(NULL, &d) != FT_OK) ...        // default cascade
 *     ft_detect_opts o;  ft_detect_opts_init(&o);
 *     ft_face *faces;  int n;
 *     if (ft_detect(d, img, &o, &faces, &n) == FT_OK) { ...; ft_faces_free(faces); }
 *     ft_detector_destroy(d);
 *
 * A loaded detector is immutable: one may be used from several threads at
 * once (each call allocates its own scratch memory).
 */
#ifndef FACETOON_DETECT_H
#define FACETOON_DETECT_H

#include "facetoon/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_detector ft_detector;

/* Defaults (chosen by measurement on 300-W val, see doc/bench-detect.md). */
#define FT_DETECT_OPENCV_DATA "/usr/share/opencv4"
#define FT_DETECT_DEFAULT_CASCADE \
    FT_DETECT_OPENCV_DATA "/lbpcascades/lbpcascade_frontalface_improved.xml"
#define FT_DETECT_DEFAULT_EYE_CASCADE \
    FT_DETECT_OPENCV_DATA "/haarcascades/haarcascade_eye.xml"
#define FT_DETECT_DEFAULT_SCALE 1.1f
#define FT_DETECT_DEFAULT_NEIGHBORS 3
#define FT_DETECT_DEFAULT_MIN_SIZE 30

typedef struct ft_face {
    ft_rect box;        /* face box in image coordinates */
    float score;        /* confidence; higher is better */
    int neighbors;      /* raw windows merged into this box */
    int has_eyes;       /* 1 when eye[] holds rough eye centres */
    ft_point eye[2];    /* eye[0] on the image's left, eye[1] on its right */
} ft_face;

typedef struct ft_detect_opts {
    float scale_factor; /* pyramid step, > 1 (default chosen by measurement) */
    int min_neighbors;  /* grouping threshold */
    int min_size;       /* smallest face side in pixels */
    int max_size;       /* largest face side; 0 = no limit */
    int find_eyes;      /* 1: fill ft_face.eye where found */
    int reserved[6];
} ft_detect_opts;

void ft_detect_opts_init(ft_detect_opts *o);

/* Load a cascade: path to an OpenCV cascade XML (Haar or LBP), or NULL for
 * the default cascade. Errors: FT_ERR_IO, FT_ERR_CORRUPT (malformed XML or
 * cascade), FT_ERR_UNSUPPORTED; `detail` (may be NULL, cap bytes) receives a
 * one-line explanation. *out is owned by the caller. */
FT_NODISCARD ft_status ft_detector_load(const char *path, ft_detector **out,
                                        char *detail, size_t cap);
FT_NODISCARD ft_status ft_detector_load_mem(const char *xml, size_t len,
                                            ft_detector **out, char *detail,
                                            size_t cap);
void ft_detector_destroy(ft_detector *d);   /* NULL is a no-op */

/* Paths of the default face and eye cascades (static strings). */
const char *ft_detector_default_path(void);
const char *ft_detector_default_eye_path(void);

/* Replace the eye cascade used by opts.find_eyes (ft_detector_load loads
 * FT_DETECT_DEFAULT_EYE_CASCADE when present; ft_detector_load_mem loads
 * none). Not thread-safe against concurrent ft_detect on the same detector:
 * call it before sharing d. Errors as ft_detector_load. */
FT_NODISCARD ft_status ft_detector_load_eyes(ft_detector *d, const char *path,
                                             char *detail, size_t cap);

/* Size of the face cascade's detection window (0 x 0 for NULL). */
void ft_detector_window(const ft_detector *d, int *w, int *h);

/* Detect faces. *faces (malloc'ed, free with ft_faces_free) holds *n faces,
 * largest first; *n may be 0 (then *faces is NULL). An image smaller than
 * the detection window gives 0 faces, not an error. */
FT_NODISCARD ft_status ft_detect(const ft_detector *d, const ft_image *img,
                                 const ft_detect_opts *opts, ft_face **faces,
                                 int *n);
void ft_faces_free(ft_face *faces);

#ifdef __cplusplus
}
#endif
#endif
