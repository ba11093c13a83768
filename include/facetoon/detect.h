/*
 * facetoon/detect.h - Viola-Jones face detection on OpenCV cascade XML.
 *
 * Usage:
 *     ft_detector *d;
 *     if (ft_detector_load(NULL, &d) != FT_OK) ... // default; ft_last_error() says why
 *     ft_detect_opts o;  ft_detect_opts_init(&o);
 *     ft_face *faces;  int n;
 *     if (ft_detect(d, img, &o, &faces, &n) == FT_OK) { ...; ft_faces_free(faces); }
 *     ft_detector_destroy(d);
 *
 * What ft_detect does: gray (BT.601) + histogram equalisation, then OpenCV
 * 4's CascadeClassifier::detectMultiScale on the cascade: a multi-scale scan
 * of the rescaled image (integral, squared and, if needed, tilted integral
 * images; variance normalisation over the window's inner rect; stage
 * thresholds; step 2 below scale 2, 1 above, one extra step after a
 * first-stage reject), then groupRectangles(minNeighbors, eps 0.2). With
 * opts.fallback = 0, opts.rel_support = 0 and an explicit min_size the boxes
 * agree with OpenCV's on >= 99% of faces (doc/bench-detect.md). The
 * defaults add a large-faces-first search, a relative-support filter and
 * fallback passes, measured to reach recall 0.99 on 300-W.
 *
 * Cascades: OpenCV's "new" XML format (opencv_traincascade, opencv-data):
 * BOOST stages of stumps or small trees over Haar (<= 3 rects, optionally
 * tilted) or LBP (maxCatCount 256) features. The pre-2.4 format is refused
 * with FT_ERR_UNSUPPORTED. Loader limits: 64 MB of XML, windows <= 256 px,
 * 4096 stages, 10^6 weak classifiers and features, 1024 nodes per tree.
 *
 * Threads: detection only reads the detector. ft_detect, ft_detect_eyes,
 * ft_detector_window and what calls them (ft_shape_fit_face, the pipeline,
 * the driver) may run on several threads at once with one detector (each
 * call allocates its own scratch memory; the default detector's second
 * and eye cascades are parsed on first use under a lock of its own).
 * ft_detector_load_eyes changes the detector: call it before the detector
 * is shared, before anything searches for eyes with it. Once a detection
 * has (ft_detect with find_eyes, ft_detect_eyes), the eye cascade is fixed
 * and ft_detector_load_eyes fails (it would free a cascade that another
 * thread may be scanning). ft_detector_destroy comes after every other
 * call on the detector has returned.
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
#define FT_DETECT_SECOND_CASCADE \
    FT_DETECT_OPENCV_DATA "/haarcascades/haarcascade_frontalface_default.xml"
#define FT_DETECT_DEFAULT_EYE_CASCADE \
    FT_DETECT_OPENCV_DATA "/haarcascades/haarcascade_eye.xml"
#define FT_DETECT_DEFAULT_SCALE 1.1f
#define FT_DETECT_DEFAULT_NEIGHBORS 1
#define FT_DETECT_DEFAULT_MIN_SIZE 0   /* 0 = automatic, see min_size */
#define FT_DETECT_AUTO_MIN_FRAC 0.3f   /* automatic search: large faces... */
#define FT_DETECT_AUTO_MIN_FRAC2 0.08f /* ...then, if none, down to this */
#define FT_DETECT_DEFAULT_REL_SUPPORT 0.3f
#define FT_DETECT_KEEP_SUPPORT 12 /* groups this large pass rel_support */
#define FT_DETECT_FALLBACK_ANGLE 20
#define FT_DETECT_FALLBACK_PAD 0.2f  /* border added, x min(width, height) */

typedef struct ft_face {
    ft_rect box;        /* face box in image coordinates (whole pixels for
                         * upright scans; may reach past the image border
                         * when found by the padded fallback) */
    float score;        /* confidence, higher is better: the number of raw
                         * windows merged into the box (= neighbors) */
    int neighbors;      /* raw windows merged into this box */
    int has_eyes;       /* 1 when eye[] holds rough eye centres */
    ft_point eye[2];    /* eye[0] on the image's left, eye[1] on its right */
    float angle;        /* in-plane rotation of the face in degrees, as
                         * found: 0, or +-FT_DETECT_FALLBACK_ANGLE from the
                         * rotated fallback; positive = the head's top
                         * leans to the image's right (clockwise on
                         * screen). box is axis-aligned around the centre */
} ft_face;

typedef struct ft_detect_opts {
    float scale_factor; /* pyramid step, in (1, 4] (default 1.1) */
    int min_neighbors;  /* groupRectangles threshold: keep groups of more
                         * than this many windows; 0 = raw windows */
    int min_size;       /* smallest face side in pixels. 0 (default) =
                         * automatic, for portraits: faces from
                         * FT_DETECT_AUTO_MIN_FRAC x the image's shorter
                         * side up are searched first, and only if none
                         * is found those down to FT_DETECT_AUTO_MIN_FRAC2
                         * x side (so small background faces are not
                         * reported next to a large one). Set it to scan
                         * every size from min_size in one pass. */
    int max_size;       /* largest face side; 0 = no limit */
    int find_eyes;      /* 1: fill ft_face.eye where found (eye cascade in
                         * each upper half of the box; ~80% of frontal
                         * faces get both eyes, error ~0.06 x eye distance) */
    /* Recovery when the plain scan finds nothing (default 1), in this
     * order until a face is found: copies rotated by +FT_DETECT_FALLBACK_ANGLE
     * and -FT_DETECT_FALLBACK_ANGLE degrees (tilted heads; ft_face.angle
     * says which), a copy with replicated borders (faces cut by the frame;
     * boxes may then extend past the image), then the default detector's
     * second cascade. 0 = OpenCV's plain detectMultiScale. */
    int fallback;
    /* Drop faces supported by fewer than rel_support x the windows of the
     * best-supported face (default FT_DETECT_DEFAULT_REL_SUPPORT; 0 keeps
     * every group, as OpenCV does), unless at least
     * FT_DETECT_KEEP_SUPPORT windows support them: a small face next to a
     * large one has far fewer windows than it (26 against 103 in
     * tests/test_detect_data.c), while the groups the filter removed on
     * 824 faces300w photos had 2 or 3. */
    float rel_support;
    /* 1: every pass runs whatever the earlier ones found (upright, rotated
     * by +-FT_DETECT_FALLBACK_ANGLE, the second cascade, then the padded
     * copy, equalised locally (CLAHE) for faces in shadow next to a bright
     * background and scanned at a step of at most the default's), each from
     * min_size (0: automatic, from FT_DETECT_AUTO_MIN_FRAC x the shorter
     * side) only, and every face of every pass is listed (the same face may
     * come back from several passes; where min_size spans two detection
     * windows or more the passes read a block average of the image, its
     * boxes mapped back): candidates for a caller that checks each
     * (ft_shape_fit_face), not a face list. Default 0. */
    int every_pass;
    int reserved[3];
} ft_detect_opts;

FT_API void ft_detect_opts_init(ft_detect_opts *o);

/* Load a cascade: path to an OpenCV cascade XML (Haar or LBP), or NULL for
 * the default cascade. The default detector also holds a second face
 * cascade (FT_DETECT_SECOND_CASCADE, when installed) that opts.fallback
 * tries when the first finds nothing; its boxes are converted to the first
 * cascade's box geometry (measured on 300-W), so every box of one detector
 * frames a face the same way. The second and the eye cascade are parsed on
 * first use (the first detection that falls back or asks for eyes; safe
 * from several threads), so loading costs only the first cascade. Errors: FT_ERR_IO, FT_ERR_CORRUPT (malformed XML or
 * cascade), FT_ERR_UNSUPPORTED; ft_last_error() gives a one-line explanation.
 * *out is owned by the caller. */
FT_API FT_NODISCARD ft_status ft_detector_load(const char *path, ft_detector **out);
FT_API FT_NODISCARD ft_status ft_detector_load_mem(const char *xml, size_t len,
                                                   ft_detector **out);
FT_API void ft_detector_destroy(ft_detector *d);   /* NULL is a no-op */

/* Paths of the default face and eye cascades (static strings). */
FT_API const char *ft_detector_default_path(void);
FT_API const char *ft_detector_default_eye_path(void);

/* Replace the eye cascade used by opts.find_eyes and ft_detect_eyes
 * (ft_detector_load's detector loads FT_DETECT_DEFAULT_EYE_CASCADE, when
 * present, on first use; ft_detector_load_mem's has none). Call it before
 * d is used to search for eyes, and so before it is shared between
 * threads (see "Threads" above); it may be called several times until
 * then. Errors as ft_detector_load, and FT_ERR_INVALID_ARG for NULL
 * arguments or once a detection has searched for eyes with d (the eye
 * cascade in use is kept; ft_last_error() says so). */
FT_API FT_NODISCARD ft_status ft_detector_load_eyes(ft_detector *d, const char *path);

/* Size of the face cascade's detection window (0 x 0 for NULL). */
FT_API void ft_detector_window(const ft_detector *d, int *w, int *h);

/* Detect faces in img (1, 3 = RGB or 4 = RGBA channels; alpha ignored).
 * opts may be NULL (defaults). *faces (free with ft_faces_free) holds *n
 * faces, largest first; *n may be 0 (then *faces is NULL). An image smaller
 * than the detection window gives 0 faces, not an error. Errors:
 * FT_ERR_INVALID_ARG (NULL pointers, bad image, options out of range),
 * FT_ERR_NOMEM, FT_ERR_TOO_LARGE. */
FT_API FT_NODISCARD ft_status ft_detect(const ft_detector *d, const ft_image *img,
                                 const ft_detect_opts *opts, ft_face **faces,
                                 int *n);
FT_API void ft_faces_free(ft_face *faces);

/* The eye search of opts.find_eyes on one face: the detector's eye cascade
 * in the upper band of face->box (an upright box: face->angle 0) on the
 * image equalised as ft_detect's upright pass, each half of the box on its
 * own. Sets face->has_eyes and face->eye where both eyes are found (what
 * ft_detect with find_eyes gives that box); else has_eyes 0, also for a
 * turned box or a detector without an eye cascade (ft_detector_load_mem's).
 * For a caller holding a box without eyes (ft_shape_fit_face). Errors:
 * FT_ERR_INVALID_ARG (NULL pointers, bad image, a box not finite or under
 * 1 pixel), FT_ERR_NOMEM, FT_ERR_TOO_LARGE. */
FT_API FT_NODISCARD ft_status ft_detect_eyes(const ft_detector *d, const ft_image *img,
                                             ft_face *face);

#ifdef __cplusplus
}
#endif
#endif
