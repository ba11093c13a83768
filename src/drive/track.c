/* Face tracking over video frames: detect, then start each fit from a box
 * derived from the previous frame's shape; a detection every few frames
 * (and any implausible fit) checks that the face is still there. */
#include <math.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "facetoon/driver.h"
#include "facetoon/landmarks.h"

#define FT__VERIFY_EVERY 5   /* frames between confirming detections */
/* Consecutive confirming detections that find no face near a confident
 * track before it is dropped; after a miss they run on every frame. The
 * detector misses a face now and then (the animated driver of held-out
 * lfpw_trainset_image_0140, its head turned 13 degrees: 4 frames of 200),
 * and dropping the track there restarted it from the largest detection
 * left, a 50 px false face below the chin: a wrong pose in the output. */
#define FT__VERIFY_MISSES 3
/* A track dropped that way (its fit still confident) is replaced only by a
 * face where it was or by one of about its size (box width within this
 * factor either way): the animated driver of lfpw_trainset_image_0140 made
 * with the sixth session's landmark model has 3 missed confirmations in a
 * row on frames 172-174, and the only detection left is a false face of
 * half the size below the chin. */
#define FT__KEEP_SIZE 0.67f

struct ft_tracker {
    const ft_shape_model *model;
    const ft_detector *det;
    int have;                 /* a track is running */
    int had;                  /* prev holds the last tracked face */
    ft_landmarks prev;
    /* The detector's box in the eye frame of the shape fitted in it
     * (centre offset and size in inter-ocular distances), learned on each
     * detection so derived boxes follow the detector's convention. */
    float kx, ky, kw, kh;
    int since_detect;
    int misses;               /* consecutive confirming detections that missed */
    float contrast;           /* the face's luminance contrast when detected */
    ft_fit_method method;     /* the cascade when the model has one, else the ASM */
};

/* Luminance spread (standard deviation) over a 12 x 12 grid of the
 * landmarks' bounding box: a track that slid off the face onto a flat or
 * very different region changes it by large factors. */
static float ft__face_contrast(const ft_image *img, const ft_landmarks *lm)
{
    ft_rect b = ft_landmarks_bbox(lm);
    double s = 0.0, s2 = 0.0;
    int i, j;
    for (j = 0; j < 12; j++)
        for (i = 0; i < 12; i++) {
            int x = (int)(b.x + (i + 0.5f) * b.w / 12.0f), y = (int)(b.y + (j + 0.5f) * b.h / 12.0f);
            const uint8_t *p;
            double v;
            x = x < 0 ? 0 : (x >= img->width ? img->width - 1 : x);
            y = y < 0 ? 0 : (y >= img->height ? img->height - 1 : y);
            p = ft_image_px(img, x, y);
            v = img->channels < 3 ? p[0] : 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
            s += v;
            s2 += v * v;
        }
    s /= 144.0;
    s2 = s2 / 144.0 - s * s;
    return (float)sqrt(s2 > 0.0 ? s2 : 0.0);
}

static ft_status ft__tracker_create_impl(const ft_shape_model *model,
                            const ft_detector *detector, ft_tracker **out)
{
    ft_tracker *t;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!model || !detector)
        return FT_ERR_INVALID_ARG;
    t = ft__calloc(1, sizeof *t);
    if (!t)
        return FT_ERR_NOMEM;
    t->model = model;
    t->det = detector;
    t->kx = 0.0f;
    t->ky = 0.45f;
    t->kw = t->kh = 2.2f;
    {
        /* The regression cascade follows lids and lips from frame to frame
         * where the ASM barely moves (doc/bench-drive.md); detections are
         * fitted with the same method so every frame's points share one
         * convention (the rest calibration mixes them). The component
         * cascades (FT_FIT_AUTO) follow a closing eye further (bench_lids),
         * but the eye gains of driver.c are calibrated on this reading: with
         * them a performer's eyes fluttering between 0.7 and 1 closed the
         * portrait's 0.46-0.52 on average, 2.7 times as far
         * (test_driver_eye_flutter; doc/bench-drive.md, twelfth session). */
        ft_shape_model_info info;
        ft_shape_model_get_info(model, &info);
        t->method = info.ert_stages > 0 ? FT_FIT_ERT : FT_FIT_ASM;
    }
    *out = t;
    return FT_OK;
}

ft_status ft_tracker_create(const ft_shape_model *model,
                            const ft_detector *detector, ft_tracker **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__tracker_create_impl(model, detector, out), seq);
}

void ft_tracker_destroy(ft_tracker *t)
{
    ft__free(t);
}

void ft_tracker_reset(ft_tracker *t)
{
    if (t)
        t->have = 0;
}

static float ft__iod(const ft_point eye[2])
{
    return hypotf(eye[1].x - eye[0].x, eye[1].y - eye[0].y);
}

static void ft__learn_box(ft_tracker *t, const ft_rect *box, const ft_landmarks *lm)
{
    ft_point e[2];
    float d, cx, cy;
    ft_landmarks_eye_centres(lm, e);
    d = ft__iod(e);
    if (!(d > 2.0f))
        return;
    cx = 0.5f * (e[0].x + e[1].x);
    cy = 0.5f * (e[0].y + e[1].y);
    t->kx = (box->x + 0.5f * box->w - cx) / d;
    t->ky = (box->y + 0.5f * box->h - cy) / d;
    t->kw = box->w / d;
    t->kh = box->h / d;
}

static ft_rect ft__derive_box(const ft_tracker *t, const ft_landmarks *lm)
{
    ft_point e[2];
    ft_rect r;
    float d, cx, cy;
    ft_landmarks_eye_centres(lm, e);
    d = ft__iod(e);
    cx = 0.5f * (e[0].x + e[1].x) + t->kx * d;
    cy = 0.5f * (e[0].y + e[1].y) + t->ky * d;
    r.w = t->kw * d;
    r.h = t->kh * d;
    r.x = cx - 0.5f * r.w;
    r.y = cy - 0.5f * r.h;
    return r;
}

static float ft__iou(const ft_rect *a, const ft_rect *b)
{
    float x0 = fmaxf(a->x, b->x), y0 = fmaxf(a->y, b->y);
    float x1 = fminf(a->x + a->w, b->x + b->w), y1 = fminf(a->y + a->h, b->y + b->h);
    float in = (x1 > x0 && y1 > y0) ? (x1 - x0) * (y1 - y0) : 0.0f;
    float un = a->w * a->h + b->w * b->h - in;
    return un > 0.0f ? in / un : 0.0f;
}

/* A frame's faces (ft_detect without eyes), detected at most once per
 * frame: the check of a track and a new track's start share them. */
typedef struct ft__frame_faces {
    ft_face *faces;
    int nf, done;
} ft__frame_faces;

/* Of the frame's faces (detected now if not yet), the one overlapping
 * `near` best (IoU above 0.2), else, when `largest` is set, the largest
 * (also when near is NULL): *n = 1 and *face; *n = 0 when none qualifies. */
static ft_status ft__detect(ft_tracker *t, const ft_image *frame, ft__frame_faces *ff,
                            const ft_rect *near, int largest, ft_face *face, int *n)
{
    int i, best = -1;
    float bi = 0.2f;
    if (!ff->done) {
        ft_detect_opts o;
        ft_status st;
        ft_detect_opts_init(&o);
        o.find_eyes = 0;
        st = ft_detect(t->det, frame, &o, &ff->faces, &ff->nf);
        if (st != FT_OK)
            return st;
        ff->done = 1;
    }
    *n = 0;
    if (ff->nf > 0) {
        for (i = 0; near && i < ff->nf; i++) {
            float v = ft__iou(&ff->faces[i].box, near);
            if (v > bi) {
                bi = v;
                best = i;
            }
        }
        if (best < 0 && largest)
            best = 0;
    }
    if (best >= 0) {
        *face = ff->faces[best];
        *n = 1;
    }
    return FT_OK;
}

/* The one place the fit is started from the previous shape: ft_shape_track
 * (the cascade from prev's pose), its confidence combined with the track's
 * plausibility. */
static ft_status ft__track_fit(ft_tracker *t, const ft_image *frame,
                               const ft_landmarks *prev, ft_landmarks *out,
                               float *confidence)
{
    ft_point e[2];
    ft_fit_opts fo;
    ft_status st;
    ft_point ne[2];
    float d0, d1, moved, conf = 0.0f;
    ft_landmarks_eye_centres(prev, e);
    ft_fit_opts_init(&fo);
    fo.method = t->method;
    st = ft_shape_track(t->model, frame, prev, &fo, out, &conf);
    if (st != FT_OK)
        return st;
    /* Plausibility of the track: the face keeps its size and does not jump
     * by more than an eye distance between frames. */
    ft_landmarks_eye_centres(out, ne);
    d0 = ft__iod(e);
    d1 = ft__iod(ne);
    moved = hypotf(ne[0].x + ne[1].x - e[0].x - e[1].x,
                   ne[0].y + ne[1].y - e[0].y - e[1].y) * 0.5f;
    *confidence = (conf >= FT_TRACK_REDETECT && d1 > 0.7f * d0 && d1 < 1.4f * d0 && moved < d0)
                      ? 1.0f
                      : 0.0f;
    if (t->contrast > 0.0f) {
        float c = ft__face_contrast(frame, out) / t->contrast;
        if (c < 0.4f || c > 2.5f)
            *confidence = 0.0f;
    }
    return FT_OK;
}

static ft_status ft__tracker_step(ft_tracker *t, const ft_image *frame, ft__frame_faces *ff,
                                  ft_landmarks *out, int *found)
{
    ft_status st;
    ft_face f;
    ft_rect last = {0.0f, 0.0f, 0.0f, 0.0f};
    int n = 0, keep = 0;
    if (t->have) {
        float conf = 0.0f;
        st = ft__track_fit(t, frame, &t->prev, out, &conf);
        if (st == FT_ERR_RANGE)
            conf = 0.0f;
        else if (st != FT_OK)
            return st;
        if (conf > 0.5f && (t->misses > 0 || ++t->since_detect >= FT__VERIFY_EVERY)) {
            ft_rect near = ft__derive_box(t, out);
            st = ft__detect(t, frame, ff, &near, 0, &f, &n);
            if (st != FT_OK)
                return st;
            t->since_detect = 0;
            if (n > 0) {
                t->misses = 0;
                ft__learn_box(t, &f.box, out);
            } else if (++t->misses >= FT__VERIFY_MISSES) {
                conf = 0.0f;
                keep = 1;
            }
        }
        if (conf > 0.5f) {
            t->prev = *out;
            *found = 1;
            return FT_OK;
        }
        t->have = 0;
    }
    /* a new track: after a lost one, the face where it was, else the
     * largest */
    if (t->had)
        last = ft__derive_box(t, &t->prev);
    st = ft__detect(t, frame, ff, t->had ? &last : NULL, 1, &f, &n);
    if (st != FT_OK)
        return st;
    if (keep && (n == 0 || f.box.w < FT__KEEP_SIZE * last.w || f.box.w > last.w / FT__KEEP_SIZE)) {
        /* a confident track that the detector keeps missing goes on where
         * no face of its size is found elsewhere */
        t->prev = *out;
        t->have = 1;
        t->misses = 0;
        t->since_detect = 0;
        *found = 1;
        return FT_OK;
    }
    if (n == 0)
        return FT_OK;
    {
        ft_fit_opts fo;
        ft_fit_opts_init(&fo);
        fo.method = t->method;
        st = ft_shape_fit(t->model, frame, &f.box, f.has_eyes ? f.eye : NULL, &fo, out);
        if (st == FT_ERR_RANGE)
            return FT_OK;
        if (st != FT_OK)
            return st;
    }
    ft__learn_box(t, &f.box, out);
    t->contrast = ft__face_contrast(frame, out);
    t->prev = *out;
    t->have = 1;
    t->had = 1;
    t->since_detect = 0;
    t->misses = 0;
    *found = 1;
    return FT_OK;
}

static ft_status ft__tracker_next_impl(ft_tracker *t, const ft_image *frame,
                          ft_landmarks *out, int *found)
{
    ft__frame_faces ff = {NULL, 0, 0};
    ft_status st;
    if (!t || !frame || !out || !found)
        return FT_ERR_INVALID_ARG;
    *found = 0;
    st = ft__tracker_step(t, frame, &ff, out, found);
    ft_faces_free(ff.faces);
    return st;
}

ft_status ft_tracker_next(ft_tracker *t, const ft_image *frame,
                          ft_landmarks *out, int *found)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__tracker_next_impl(t, frame, out, found), seq);
}
