/*
 * facetoon/driver.h - drive the portrait's rig from a performer (frames of
 * a video or a webcam) or from a voice (audio samples).
 *
 * Usage (video; render each result with ft_pipeline_render):
 *     ft_driver_opts o;  ft_driver_opts_init(&o);
 *     ft_driver *d;
 *     if (ft_driver_create(&o, &d) != FT_OK) ...
 *     for (each frame, at t seconds) {
 *         ft_drive_result r;
 *         if (ft_driver_feed(d, frame, t, &r) != FT_OK) ...   // r.params: the rig's pose
 *         if (ft_pipeline_render(pl, &r.params, &out, NULL) != FT_OK) ...
 *         ...; ft_image_destroy(out);
 *     }
 *     ft_driver_destroy(d);
 *
 * Usage (voice):
 *     ft_lipsync *ls;
 *     if (ft_lipsync_create(16000, 25.0f, NULL, &ls) != FT_OK) ...
 *     if (ft_lipsync_feed(ls, samples, n) != FT_OK) ...  // mono float, any block size
 *     ft_rig_params mouth;
 *     while (ft_lipsync_next(ls, &mouth, NULL) == 1) ...  // one result per frame
 *     ft_lipsync_destroy(ls);
 *
 * What the driver does per frame: it finds the face (ft_detect on the first
 * frame and whenever the track is lost; otherwise the shape fit starts from
 * a box derived from the previous frame's shape, and a detection every few
 * frames confirms the track), measures the face (ft_face_measure), compares
 * it with the performer's rest values (the median of the first
 * calib_frames frames with a face, or one frame given by
 * ft_driver_set_rest) and, for the eyes, scales each eye's closing by how
 * far its lids have moved in the frames so far and by the performer's
 * deepest blink (a blink then shuts the portrait's eyes however little the
 * performer's eyes read, and a squint that never shuts stays a squint);
 * where both eyes close, the one read as closing less follows the other by
 * a factor learned from the closings they make together (eyes held shut
 * before any blink shut both; a wink stays a wink), filters every channel
 * in time with a One-Euro filter
 * (Casiez, Roussel & Vogel, CHI 2012: a low-pass whose cutoff rises with the
 * speed of the signal, so a face at rest does not jitter and a blink does
 * not lag) and maps the result to rig parameters (units of rig.h, relative
 * to the performer's own face, so they fit any portrait). A frame where the
 * face is lost holds the last good pose, which then eases back to neutral.
 * A frame whose fit jumps (its eye corners and nose change shape against
 * the frame before, which no head motion or expression does) holds the last
 * pose for that frame alone, and the frame after it is taken whatever it
 * reads; the held frame is found, not lost.
 *
 * The lip-sync: the jaw opening follows the loudness envelope of the speech
 * band (300-3400 Hz, band-pass biquads; the RMS of each frame's samples) as
 * an amplitude relative to a slowly decaying peak; the mouth shape follows the
 * spectral balance: energy of the first-formant band of open vowels
 * (500-1200 Hz) widens and opens, energy concentrated low (rounded vowels:
 * low F1 and F2) narrows, a high second-formant band (1500-3000 Hz, spread
 * vowels) widens; silence and plosive closures shut the mouth.
 *
 * Threading: a driver or a lip-sync object is used by one thread at a time.
 * The model and detector given in the options are only read.
 */
#ifndef FACETOON_DRIVER_H
#define FACETOON_DRIVER_H

#include "facetoon/image.h"
#include "facetoon/detect.h"
#include "facetoon/shape.h"
#include "facetoon/rig.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------ */
/* Measurements of one face (68 landmarks)                              */
/* ------------------------------------------------------------------ */

/* The eye patch's grid (ft_face_measure.eye_patch). */
#define FT_EYE_PATCH_W 23
#define FT_EYE_PATCH_H 27
/* The mouth patch's grid (ft_face_measure.mouth_patch). */
#define FT_MOUTH_PATCH_W 17
#define FT_MOUTH_PATCH_H 69
/* The brow patch's grid (ft_face_measure.brow_patch). */
#define FT_BROW_PATCH_W 15
#define FT_BROW_PATCH_H 61

/* Lengths are in units of the inter-ocular distance (between the eye
 * centres), so they do not change with the face's size in the frame. */
typedef struct ft_face_measure {
    float eye_upper[2];   /* upper-lid opening above the corner line [0]
                             image-left eye (36-41), [1] (42-47) */
    float eye_lower[2];   /* lower-lid opening below it */
    float eye_width[2];   /* corner to corner */
    float brow[2];        /* brow height: mean of the brow points' height
                             above the eye's corner line */
    float mouth_open;     /* inner-lip gap (61-67, 62-66, 63-65) */
    float mouth_width;    /* outer corners 48-54 */
    float roll;           /* head roll, degrees; + = the head's top leans to
                             the image's right (clockwise on screen) */
    float iod;            /* inter-ocular distance in pixels */
    /* From the pixels (ft_face_measure_eyes; 0 when not measured): the
     * luminance contrast (standard deviation / the cheek's median) of a box
     * on the eye (centred between the corners, 0.6 x the corner distance
     * wide, 0.4 x high): iris and sclera against the lids, which go
     * uniform as they close. The 68-point shape follows lids poorly; the
     * pixels do not. */
    float eye_texture[2];
    /* Also from the pixels: the mean height (inter-ocular units) of the
     * mouth box's columns darker than 0.45 x the cheek - the open mouth's
     * cavity, which the shape's inner lips follow poorly. */
    float mouth_dark;
    /* And the brows' height from the pixels: the darkness-weighted mean
     * height (inter-ocular units, above the eye's corner line) of a strip
     * 0.3..1.3 x the eye's width above it (the ASM drags its brow points
     * along with the lids; the driver reads the cascade's points). */
    float brow_dark[2];
    /* Each eye's appearance for its openness (ft_face_eye_openness): the
     * luminance on a grid of FT_EYE_PATCH_W x FT_EYE_PATCH_H points of the
     * eye's corner frame: the window of 21 x 25 points spans 1.4 x the
     * corner distance along the corner line and 1.2 x across it, centred
     * between the corners, and the grid has one more point on every side
     * (rows from the brow side down, row-major); bilinear, minus the
     * patch's mean (a global exposure change cancels). All zero when not
     * measured. The field-wise median of rest frames (the driver's
     * calibration) is the performer's open-eye template. */
    float eye_patch[2][FT_EYE_PATCH_H * FT_EYE_PATCH_W];
    /* The mouth's appearance for its opening (ft_face_mouth_opening): the
     * luminance on FT_MOUTH_PATCH_W x FT_MOUTH_PATCH_H points of a frame
     * centred on the mouth corners' midpoint (48, 54), turned with the eye
     * line and scaled by the inter-ocular distance (unit U = 0.85 iod, a
     * typical corner distance): U / 2 across, from 0.6 U above the centre
     * to 1.5 U below it (rows from the nose down); bilinear. All zero when not
     * measured; the calibration's median is the rest template. */
    float mouth_patch[FT_MOUTH_PATCH_H * FT_MOUTH_PATCH_W];
    /* Each brow's appearance for its height (ft_face_brow_raise): the
     * luminance on FT_BROW_PATCH_W x FT_BROW_PATCH_H points of a frame
     * centred on the eye's corners' midpoint, turned with the eye line and
     * scaled by the inter-ocular distance (unit B = 0.4 iod, a typical
     * corner distance; the corners of a closing eye draw together): B
     * across, from 1.8 B above the centre down to it (rows from the top
     * down); bilinear. All zero when not measured. */
    float brow_patch[2][FT_BROW_PATCH_H * FT_BROW_PATCH_W];
} ft_face_measure;

/* Measure lm. Errors: FT_ERR_INVALID_ARG (NULL, non-finite points),
 * FT_ERR_RANGE (the eyes closer than 2 px). */
FT_API FT_NODISCARD ft_status ft_face_measure_landmarks(const ft_landmarks *lm,
                                                 ft_face_measure *out);

/* Fill m's pixel measures (eye_texture, mouth_dark, brow_dark, eye_patch,
 * mouth_patch, brow_patch)
 * from img (grey, RGB or RGBA) around lm's eyes, mouth and brows; m's
 * landmark measures must be filled first (ft_face_measure_landmarks).
 * Errors: FT_ERR_INVALID_ARG. */
FT_API FT_NODISCARD ft_status ft_face_measure_eyes(const ft_image *img,
                                            const ft_landmarks *lm,
                                            ft_face_measure *m);

/* Openness of eye `eye` (0 image-left, 1) in m against the performer's
 * rest (open-eye) measurements: the least-squares coefficient a of
 * m's patch in the model  patch = closed + a (rest - closed), where rest is
 * rest->eye_patch and closed is the same template with the lid aperture
 * (the rows between rest's lid landmarks, one more on each side) filled
 * with the lid skin just above it (per column, the median of the three
 * rows 2..4 above the upper lid) plus one level fitted with a (the
 * closed lid's brightness relative to that sample: on a deep-set eye the
 * sample lies in the crease's shadow and the closed lid is brighter):
 * 1 = as open as at rest, 0 = the lid covers the aperture, > 1 wider;
 * the sum runs over the aperture's
 * rows and the middle columns between the corners. Follows closing on
 * faces whose lid landmarks barely move, and does not invert with skin
 * tone (it is relative to the performer's own open and lid-covered
 * appearance). m's patch is read at the shift of up to one grid point
 * either way whose model fits it best (over the aperture and below it):
 * the landmarks' corners jitter and drift with the brows by about a point.
 * NAN when rest has no patch or a flat one. */
FT_API float ft_face_eye_openness(const ft_face_measure *m, const ft_face_measure *rest,
                                  int eye);

/* Mouth opening in m against the performer's rest (closed-mouth)
 * measurements, in units of rest's corner distance (48-54): how far the
 * lower lip and chin moved down minus how far the upper lip moved up,
 * each found by matching m's mouth patch to rest's (mean-removed sum of
 * squared differences over the lower lip's band, 0.08..0.5 U below the
 * corners' midpoint, moved 0.12 U up to 0.74 U down; the upper lip's band,
 * 0.08..0.45 U above it, moved up to 0.25 U up or down, U = 0.85 iod (the
 * patch's unit, ft_face_measure.mouth_patch); a parabola
 * through the best shift's neighbours refines it). The texture of the lips, beard and chin
 * moves with the jaw where the shape's inner-lip points may not: 0 at
 * rest, positive open, negative pressed. Where the lower band matches
 * poorly (its best shift's mean squared residual over half the band's
 * variance at rest: a mouth opened as a painted cavity under a beard, or
 * a track that jumped), the reading is bounded by the cavity's height
 * (the median over the patch's central columns of the rows between the
 * lips that differ from rest by over 20 grey levels against each of
 * rest's rows within 2, after the patch's mean change is removed), or is
 * that height where the shift is NAN. NAN when rest has no patch or a
 * flat one, or when a band's best shift is at an end of its range (no
 * located match) and the lower band matches well. */
FT_API float ft_face_mouth_opening(const ft_face_measure *m, const ft_face_measure *rest);

/* Raise of brow `eye` (0 image-left, 1) in m against the performer's rest,
 * in units of rest's eye corner distance, + up: the vertical shift that
 * best matches m's brow patch to rest's over a band of +-0.27 B (the
 * patch's unit, 0.4 iod) about rest's brow height (the brow points' mean
 * height), moved up to 0.42 B either way (mean-removed sum of squared
 * differences, refined by a parabola). The brow's texture moves with it
 * where the shape's brow points are dragged by the lids; the patch is not
 * framed by the eye's own corner distance, which shrinks as the eye closes.
 * NAN when rest has no patch or a flat one, or when the best shift is at
 * an end of the range. */
FT_API float ft_face_brow_raise(const ft_face_measure *m, const ft_face_measure *rest, int eye);

/* ------------------------------------------------------------------ */
/* One-Euro filter                                                      */
/* ------------------------------------------------------------------ */

typedef struct ft_one_euro {
    float min_cutoff;     /* Hz at rest (lower = smoother) */
    float beta;           /* cutoff increase per unit/s of speed */
    float d_cutoff;       /* Hz of the speed estimate's low-pass */
    float x, dx;          /* state */
    int started;
} ft_one_euro;

FT_API void ft_one_euro_init(ft_one_euro *f, float min_cutoff, float beta,
                      float d_cutoff);
/* Filter x observed dt seconds after the previous value (dt <= 0: the
 * previous dt is not known; the value passes unchanged). */
FT_API float ft_one_euro_filter(ft_one_euro *f, float x, float dt);
FT_API void ft_one_euro_reset(ft_one_euro *f);

/* ------------------------------------------------------------------ */
/* Face tracker                                                         */
/* ------------------------------------------------------------------ */

typedef struct ft_tracker ft_tracker;

/* model and detector are borrowed (must outlive the tracker).
 * Errors: FT_ERR_INVALID_ARG, FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_tracker_create(const ft_shape_model *model,
                                         const ft_detector *detector,
                                         ft_tracker **out);
FT_API void ft_tracker_destroy(ft_tracker *t);   /* NULL is a no-op */
/* Track the face in one frame: *found = 1 and out set, or *found = 0 (no
 * face; the track is dropped and the next frame detects again).
 * Errors: those of ft_detect / ft_shape_fit other than a missing face. */
FT_API FT_NODISCARD ft_status ft_tracker_next(ft_tracker *t, const ft_image *frame,
                                       ft_landmarks *out, int *found);
/* Forget the track (the next frame detects). */
FT_API void ft_tracker_reset(ft_tracker *t);

/* ------------------------------------------------------------------ */
/* Driver: frames -> rig parameters                                     */
/* ------------------------------------------------------------------ */

typedef struct ft_driver_opts {
    const ft_shape_model *model;   /* NULL: the shipped model is loaded */
    const ft_detector *detector;   /* NULL: the default cascades */
    float gain;           /* motion scale (default 1; 0..4) */
    float smooth;         /* filter strength (default 1; 0 = no filter, 0..10) */
    int blink;            /* 1 (default): eye closing is followed; 0: the
                             eyes keep their rest opening */
    int calib_frames;     /* rest = median of the first N frames with a face
                             (default 10; 1..1000) */
    float hold_s;         /* a lost face holds the last pose for this long
                             (default 0.2 s) ... */
    float ease_s;         /* ... then eases back to neutral over this long
                             (default 0.5 s) */
    int reserved[8];
} ft_driver_opts;

FT_API void ft_driver_opts_init(ft_driver_opts *o);

typedef struct ft_drive_result {
    ft_rig_params params; /* the pose for the portrait */
    float roll;           /* head roll relative to rest, degrees (filtered,
                             x gain); params.roll is the same through a soft
                             dead zone (0 below 0.5 degrees, as measured
                             from 2 degrees on: a still head's fit wanders
                             by about 1), clamped to +-FT_ROLL_MAX_DEG */
    int found;            /* 1: the face was found in this frame */
    int calibrated;       /* 1: the rest values are final */
    ft_landmarks lm;      /* the performer's landmarks (when found) */
    ft_face_measure m;    /* their measurements (when found) */
} ft_drive_result;

typedef struct ft_driver ft_driver;

/* Errors: FT_ERR_INVALID_ARG (options out of range), model or cascade
 * errors (FT_ERR_IO, FT_ERR_FORMAT, ...), FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_driver_create(const ft_driver_opts *opts,
                                        ft_driver **out);
FT_API void ft_driver_destroy(ft_driver *d);   /* NULL is a no-op */
/* One driver frame (grey, RGB or RGBA) at t seconds (increasing).
 * Errors: FT_ERR_INVALID_ARG (NULL, t not increasing), FT_ERR_NOMEM,
 * errors of the detector or fit. */
FT_API FT_NODISCARD ft_status ft_driver_feed(ft_driver *d, const ft_image *frame,
                                      double t, ft_drive_result *out);
/* Use this frame's face as the rest pose (the calibration is final).
 * Errors: FT_ERR_NO_FACE, those of ft_driver_feed. */
FT_API FT_NODISCARD ft_status ft_driver_set_rest(ft_driver *d, const ft_image *frame);
/* The same from measurements. */
FT_API void ft_driver_set_rest_measure(ft_driver *d, const ft_face_measure *m);
/* Frames fed so far, and those of them where the face was lost. */
FT_API int ft_driver_frames(const ft_driver *d);
FT_API int ft_driver_lost_frames(const ft_driver *d);
/* Pure mapping: measurements m against rest values, with gain; no
 * filtering (blink: follow the eye closing). The eyes' opening is
 * ft_face_eye_openness when rest has an eye patch, else the lid landmarks'
 * opening over rest's. The measured changes are scaled by fixed
 * calibration gains before `gain` (x1.75 the eye openness; x1.5 the mouth
 * opening of ft_face_mouth_opening, x1.7 the inner lips' when it is NAN;
 * the brows: the mean of the brow points' height change x1.6 and of
 * ft_face_brow_raise x1.5 when it is finite; brow_dark is not used: it
 * inverts where a deep-set eye's shadow lies in its strip): the measures
 * read a rendered motion at about those scales' inverses
 * (doc/bench-drive.md). The driver (ft_driver_feed) also calibrates each
 * eye's closing from the performer's own frames (its closing gain, 1..8,
 * from the lids' shifts against the eye's appearance where it closes, and
 * at least 1 / (1 - depth) of the deepest blink, a blink being a brief
 * closure deeper than five times the reading's noise at rest; an eye
 * whose reading forms no closure while the other's does follows the
 * other; where both close, the shallower is taken towards the other's
 * closing by the slope learned between them, 1..4), instead of the
 * fixed one, which this function keeps; and, once the performer has moved,
 * it reads each eye as the mix of its appearance and its lids' shifts
 * weighed by their noise (a one-factor model of the two and of the other
 * eye's and the lid landmarks' readings), and weighs the brow points
 * against the brow texture by their agreement (0..1 against 1), where
 * this function takes the appearance alone and the plain mean. */
FT_API void ft_driver_map(const ft_face_measure *m, const ft_face_measure *rest,
                   float gain, int blink, ft_rig_params *out, float *roll);

/* ------------------------------------------------------------------ */
/* Lip-sync: audio samples -> mouth parameters                          */
/* ------------------------------------------------------------------ */

typedef struct ft_lipsync_opts {
    float gain;           /* opening scale (default 1; 0..4) */
    float max_open;       /* mouth_open at full loudness (default 0.22) */
    float floor_db;       /* silence below peak - floor_db (default 32) */
    int reserved[6];
} ft_lipsync_opts;

FT_API void ft_lipsync_opts_init(ft_lipsync_opts *o);

typedef struct ft_lipsync ft_lipsync;

/* sample_rate 4000..192000; fps 1..120; opts may be NULL.
 * Errors: FT_ERR_INVALID_ARG, FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_lipsync_create(int sample_rate, float fps,
                                         const ft_lipsync_opts *opts,
                                         ft_lipsync **out);
FT_API void ft_lipsync_destroy(ft_lipsync *ls);   /* NULL is a no-op */
/* Mono samples in [-1, 1] (any count). Errors: FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_lipsync_feed(ft_lipsync *ls, const float *samples,
                                       size_t n);
/* The end of the audio: the last partial frame becomes available. */
FT_API void ft_lipsync_flush(ft_lipsync *ls);
/* Next frame's mouth: 1 and *out (neutral + mouth_open, mouth_width,
 * upper_lip, teeth), or 0 when not enough audio has been fed yet. Frame i
 * covers [i / fps, (i + 1) / fps). envelope (may be NULL) receives the
 * frame's speech-band level in 0..1. */
FT_API int ft_lipsync_next(ft_lipsync *ls, ft_rig_params *out, float *envelope);

/* ------------------------------------------------------------------ */
/* Audio files                                                          */
/* ------------------------------------------------------------------ */

typedef struct ft_audio {
    float *samples;       /* interleaved, channels per frame */
    size_t frames;        /* sample frames */
    int channels;
    int sample_rate;
} ft_audio;

/* Read a sound file with libsndfile (WAV, FLAC, Ogg, ...) into *out (free
 * with ft_audio_free), at the file's sample rate, which must be
 * 8000..192000 Hz (what both ft_lipsync_create and ft_anim_writer_set_audio
 * take; `facetoon animate --audio` reads other rates through FFmpeg, which
 * resamples them). Errors: FT_ERR_IO (cannot open), FT_ERR_FORMAT (not a
 * sound file), FT_ERR_EMPTY (no samples), FT_ERR_TOO_LARGE (over 600 s, or
 * over 16 channels: the message says which), FT_ERR_UNSUPPORTED (a sample
 * rate outside 8000..192000 Hz), FT_ERR_NOMEM; ft_last_error() says more. */
FT_API FT_NODISCARD ft_status ft_audio_load(const char *path, ft_audio *out);
FT_API void ft_audio_free(ft_audio *a);
/* Mix down to mono into a new buffer (*mono, malloc'ed: free()). */
FT_API FT_NODISCARD ft_status ft_audio_mono(const ft_audio *a, float **mono);

#ifdef __cplusplus
}
#endif
#endif
