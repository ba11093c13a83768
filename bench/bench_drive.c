#define _POSIX_C_SOURCE 200809L
/* Measures of `facetoon drive` and `animate --audio` (issue 16).
 *
 *   bench_drive corr REF DRIVEN [--method M] [--fit auto|ert] [--sheet OUT.png [--frames a,b,c,d,e]]
 *                    [--dump] [--truth TIMELINE.json] [--start PHOTO
 *                    [--track-from prev|start|pose]] [--patches PREFIX]
 *       Re-detects the landmarks (fit_frame: by default the product's fit,
 *       the cascade and its component cascades, tracked from the previous
 *       frame's shape; --fit ert the cascade alone) on two videos of the same face and
 *       prints the Pearson r of their eye opening, mouth opening and brow
 *       height at lags -3..3; --dump prints every frame's readings of both,
 *       --truth each clip's r against the timeline that animated it;
 *       --patches writes PREFIX_ref.png and PREFIX_driven.png, the pixel
 *       measures' patches of every frame (write_patch_sheet).
 *   bench_drive speed PHOTO DRIVER [--size N] [--style S]
 *       Per-frame thread CPU time of ft_driver_feed + ft_pipeline_render
 *       (the driver's frames decoded beforehand, their middle 4:3 scaled to
 *       320 x 240; no encoding), and of one
 *       plain shape fit per frame as the same run's reference.
 *   bench_drive frames CLIP SHEET.png [--min-face F] [INDEX...]
 *       Per frame the re-detected eye line's angle (head roll), eye and
 *       mouth openings; the frames INDEX... side by side with their
 *       landmarks in SHEET.png. --min-face: detections narrower than F of
 *       the frame's width are false ones (default 0.2, the pairs' portrait
 *       rule; 0 for a clip whose face is smaller, e.g. the sample's).
 *   bench_drive audio SPEECH.wav OUT.mp4|webm
 *       Pearson r of the output's re-detected mouth opening against the
 *       speech envelope (RMS per frame window), and the start / end of the
 *       output's audio and video streams.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <libavformat/avformat.h>

#include "bench_common.h"
#include "av/av_decode.h"
#include "drive/eye_lids.h"
#include "drive/glitch.h"
#include "facetoon/facetoon.h"

/* Per frame, from the re-detected landmarks: eye opening, mouth opening
 * (inner lips), brow height, head roll; and from the pixels around them
 * against the clip's own first frames: the eyes' openness
 * (ft_face_eye_openness), the mouth's opening (ft_face_mouth_opening) and
 * the brows' raise (ft_face_brow_raise). */
/* How fit_frame got the last frame's landmarks (corr --dump): 'T' tracked
 * with confidence, 'k' a low-confidence track kept, 'D' a fresh detection,
 * '-' no face. */
static char g_how = '-';

#define NCH 7
static const char *ch_name[NCH] = {"eyes (landmarks)", "mouth (landmarks)",
                                   "brows (landmarks)", "eyes (pixels)",
                                   "mouth (pixels)", "brows (pixels)",
                                   "roll (landmarks)"};
typedef struct {
    double *v[NCH];
    char *how;    /* per frame: how the re-detection got it (fit_frame's g_how) */
    int n, cap, missed;
} series;

static void push(series *s, const double *x)
{
    int k;
    if (s->n == s->cap) {
        s->cap = s->cap ? s->cap * 2 : 256;
        for (k = 0; k < NCH; k++)
            s->v[k] = realloc(s->v[k], (size_t)s->cap * sizeof(double));
        s->how = realloc(s->how, (size_t)s->cap);
    }
    for (k = 0; k < NCH; k++)
        s->v[k][s->n] = x[k];
    s->how[s->n] = g_how;
    s->n++;
}

static ft_detector *g_det;
static ft_shape_model *g_model;


/* The landmark method of the re-detection (corr, audio): "track" (default:
 * the regression cascade from the previous frame's shape, ft_shape_track,
 * re-detecting when its confidence drops), "ert" or "asm" (every frame
 * from a fresh detection). */
static const char *g_method = "track";
/* The fit those methods run (--fit): "auto" (default) the product's
 * FT_FIT_AUTO, the cascade then the component cascades, as `landmarks` and
 * the driver fit (twelfth session); "ert" the cascade alone (the judge of
 * the sessions before). */
static ft_fit_method g_fit = FT_FIT_AUTO;
static int g_have, g_first;   /* g_first: the clip's first frame is next */
static ft_landmarks g_prev;

/* The start of the track (--start PHOTO): the face found on the clip's
 * still photo (ft_detect + the cascade on the photo, as the pipeline finds
 * it), its landmarks scaled to the clip's frame (the pipeline resizes the
 * photo so its longer side is the clip's). Both clips of B begin at rest,
 * so both start from these points; the cascade then reads each frame. */
static ft_image *g_photo;
static ft_landmarks g_photo_lm;
/* When a track whose confidence fell is restarted from a detection
 * (--redetect): "low" (default) whenever the detector finds a face not under
 * half the track's size; "never": the track goes on from its own previous
 * shape, a detection only when there is no track. */
static int g_redetect_never;
/* detections narrower than this share of the frame's width are false ones
 * (fit_frame) */
static float g_min_face = 0.2f;
/* Where each frame's track starts (--track-from): "prev" (default) the
 * previous frame's shape; "start" the start shape (--start) on every frame
 * (the head does not move in these clips unless the timeline rolls it);
 * "pose" the start shape moved onto the previous frame's head pose (a
 * similarity of the eye corners and the nose), so no expression's drift of
 * the points is carried from frame to frame while the head is followed. */
static const char *g_track_from = "prev";

/* lm = the start shape mapped by the similarity that best takes its eye
 * corners and nose onto those of pose (the driver's, ft__drive_rigid_sim). */
static void start_at_pose(const ft_landmarks *start, const ft_landmarks *pose, ft_landmarks *lm)
{
    ft__rigid_sim s;
    int k;
    *lm = *start;
    if (!ft__drive_rigid_sim(start, pose, &s))
        return;
    for (k = 0; k < FT_NLANDMARKS; k++) {
        double u = start->pt[k].x - s.ax, v = start->pt[k].y - s.ay;
        lm->pt[k].x = (float)(s.bx + s.p * u - s.q * v);
        lm->pt[k].y = (float)(s.by + s.q * u + s.p * v);
    }
}
static ft_landmarks g_start_lm;   /* the clip's start shape, in its frame */
static int g_have_start;

static int load_start(const char *path)
{
    ft_face *faces = NULL;
    ft_fit_opts fo;
    int n = 0, ok;
    if (ft_image_load(path, NULL, &g_photo) != FT_OK ||
        ft_detect(g_det, g_photo, NULL, &faces, &n) != FT_OK || n == 0) {
        fprintf(stderr, "%s: no face\n", path);
        ft_faces_free(faces);
        return -1;
    }
    ft_fit_opts_init(&fo);
    fo.method = g_fit;
    ok = ft_shape_fit(g_model, g_photo, &faces[0].box, faces[0].has_eyes ? faces[0].eye : NULL,
                      &fo, &g_photo_lm) == FT_OK;
    ft_faces_free(faces);
    return ok ? 0 : -1;
}

/* g_photo_lm in frame f's coordinates: 0 when the frame is not the photo
 * at another size. */
static int start_shape(const ft_image *f, ft_landmarks *lm)
{
    ft_image *tmp = NULL;
    int side = f->width > f->height ? f->width : f->height;
    if (!g_photo)
        return 0;
    *lm = g_photo_lm;
    if (ft_image_resize(g_photo, side, &tmp, lm) != FT_OK)
        return 0;
    /* the encoder pads an odd side to an even one */
    if (((tmp->width + 1) & ~1) != ((f->width + 1) & ~1) ||
        ((tmp->height + 1) & ~1) != ((f->height + 1) & ~1)) {
        ft_image_destroy(tmp);
        return 0;
    }
    ft_image_destroy(tmp);
    return 1;
}

/* Landmarks of one frame. */
static int fit_frame(const ft_image *f, ft_landmarks *lm)
{
    ft_face *faces = NULL;
    ft_landmarks tr;
    int n = 0, tracked = 0;
    ft_fit_opts fo;
    ft_fit_opts_init(&fo);
    if (strcmp(g_method, "asm") != 0)
        fo.method = g_fit;
    if (!strcmp(g_method, "track") && !g_have && g_first && start_shape(f, &g_prev)) {
        g_have = 1;
        g_start_lm = g_prev;
        g_have_start = 1;
    }
    g_first = 0;
    if (!strcmp(g_method, "track") && g_have) {
        float conf = 0;
        ft_landmarks from = g_prev;
        if (g_have_start && !strcmp(g_track_from, "start"))
            from = g_start_lm;
        else if (g_have_start && !strcmp(g_track_from, "pose"))
            start_at_pose(&g_start_lm, &g_prev, &from);
        if (ft_shape_track(g_model, f, &from, &fo, &tr, &conf) == FT_OK) {
            if (conf >= FT_TRACK_REDETECT || g_redetect_never) {
                g_prev = *lm = tr;
                g_how = 'T';
                return 1;
            }
            tracked = 1;
        }
    }
    if (ft_detect(g_det, f, NULL, &faces, &n) != FT_OK)
        n = 0;
    /* The clips are portraits (the face spans a third of the frame or
     * more): a detection under a fifth of the frame's width is a false one
     * in the background (seen on val 0050's toon); frames --min-face. */
    if (n > 0 && faces[0].box.w < g_min_face * (float)f->width)
        n = 0;
    if (tracked) {
        /* The track's confidence fell: a detection restarts it unless
         * there is none or it is under half the face's size (a toon's eye
         * or a beard read as a small face); then the track goes on from
         * the previous shape. Both clips of a pair are read by this rule. */
        ft_rect pb = ft_landmarks_bbox(&g_prev);
        if (n == 0 || faces[0].box.w < 0.5f * pb.w) {
            ft_faces_free(faces);
            g_prev = *lm = tr;
            g_how = 'k';
            return 1;
        }
    }
    g_have = 0;
    g_how = '-';
    if (n == 0) {
        ft_faces_free(faces);
        return 0;
    }
    if (ft_shape_fit(g_model, f, &faces[0].box, faces[0].has_eyes ? faces[0].eye : NULL,
                     &fo, lm) != FT_OK) {
        ft_faces_free(faces);
        return 0;
    }
    ft_faces_free(faces);
    g_prev = *lm;
    g_have = 1;
    g_how = 'D';
    return 1;
}

/* The eyes' openness, the mouth's opening and the brows' raise from the
 * pixels, as the driver reads them: the clip's own rest (the field-wise median of its
 * first EYE_CAL frames with a face, the driver's calibration rule; nothing
 * of the timeline or of the other clip) and ft_face_eye_openness (both
 * eyes averaged) / ft_face_mouth_opening / ft_face_brow_raise (both brows
 * averaged) against it. ms[i] / found[i] per frame; out[i], mouth[i],
 * brows[i] (the last two may be NULL) left alone where found[i] is 0. */
#define EYE_CAL 10
static int cmp_f(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

static void eyes_open(const ft_face_measure *ms, const int *found, int n, double *out,
                      double *mouth, double *brows, ft_face_measure *rest_out)
{
    ft_face_measure rest;
    float col[EYE_CAL], *r = (float *)&rest;
    int idx[EYE_CAL], nc = 0, i, k, nf = (int)(sizeof rest / sizeof(float));
    for (i = 0; i < n && nc < EYE_CAL; i++)
        if (found[i])
            idx[nc++] = i;
    if (nc == 0)
        return;
    for (k = 0; k < nf; k++) {
        for (i = 0; i < nc; i++)
            col[i] = ((const float *)&ms[idx[i]])[k];
        qsort(col, (size_t)nc, sizeof *col, cmp_f);
        r[k] = nc & 1 ? col[nc / 2] : 0.5f * (col[nc / 2 - 1] + col[nc / 2]);
    }
    if (rest_out)
        *rest_out = rest;
    for (i = 0; out && i < n; i++)
        if (found[i]) {
            float a = ft_face_eye_openness(&ms[i], &rest, 0);
            float b = ft_face_eye_openness(&ms[i], &rest, 1);
            out[i] = isfinite(a) && isfinite(b) ? 0.5 * (a + b) : (isfinite(a) ? a : b);
            if (mouth)
                mouth[i] = ft_face_mouth_opening(&ms[i], &rest);
            if (brows) {
                float c = ft_face_brow_raise(&ms[i], &rest, 0);
                float d = ft_face_brow_raise(&ms[i], &rest, 1);
                brows[i] = isfinite(c) && isfinite(d) ? 0.5 * (c + d) : (isfinite(c) ? c : d);
            }
        }
}

/* Per-frame measures kept for eyes_open. */
typedef struct {
    ft_face_measure *m;
    int *found;
    int n, cap;
} measures;

static void keep_measure(measures *k, const ft_face_measure *m, int found)
{
    if (k->n == k->cap) {
        k->cap = k->cap ? 2 * k->cap : 256;
        k->m = realloc(k->m, (size_t)k->cap * sizeof *k->m);
        k->found = realloc(k->found, (size_t)k->cap * sizeof *k->found);
        if (!k->m || !k->found) {
            fprintf(stderr, "out of memory\n");
            exit(1);
        }
    }
    if (found)
        k->m[k->n] = *m;
    k->found[k->n++] = found;
}

/* The pixel eye and mouth channels v, mv (one per frame) from the kept
 * measures: frames without a face repeat the previous value. */
static const char *g_patch_sheet;   /* corr --patches: the sheet being written */
static void write_patch_sheet(const measures *k, const char *path);
static void fill_eyes(measures *k, double *v, double *mv, double *bv)
{
    int i;
    if (g_patch_sheet)
        write_patch_sheet(k, g_patch_sheet);
    eyes_open(k->m, k->found, k->n, v, mv, bv, NULL);
    for (i = 0; i < k->n; i++) {
        if (!k->found[i] || !isfinite(v[i]))
            v[i] = i ? v[i - 1] : NAN;
        if (!k->found[i] || !isfinite(mv[i]))
            mv[i] = i ? mv[i - 1] : NAN;
        if (!k->found[i] || !isfinite(bv[i]))
            bv[i] = i ? bv[i - 1] : NAN;
    }
    free(k->m);
    free(k->found);
    memset(k, 0, sizeof *k);
}

/* corr --patches PREFIX: per clip a PNG of the pixel measures' patches,
 * one column block per frame (the clip's rest first, as eyes_open makes
 * it, then frames 0, 1, ...), 3 x 3 pixels per sample: the mouth patch on
 * top, then the image-left eye's (mean added back at 128) and its brow's. */
static void write_patch_sheet(const measures *k, const char *path)
{
    ft_face_measure rest;
    ft_image *s = NULL;
    const int Z = 3, cw = FT_EYE_PATCH_W + 1;
    const int h = FT_MOUTH_PATCH_H + 1 + FT_EYE_PATCH_H + 1 + FT_BROW_PATCH_H;
    int n = k->n + 1, c, x, y;
    memset(&rest, 0, sizeof rest);
    eyes_open(k->m, k->found, k->n, NULL, NULL, NULL, &rest);
    if (ft_image_create(cw * n * Z, h * Z, 1, &s) != FT_OK)
        return;
    memset(s->data, 0, (size_t)s->stride * s->height);
    for (c = 0; c < n; c++) {
        const ft_face_measure *m = c == 0 ? &rest : (k->found[c - 1] ? &k->m[c - 1] : NULL);
        if (!m)
            continue;
        for (y = 0; y < h; y++)
            for (x = 0; x < FT_MOUTH_PATCH_W; x++) {
                float v = -1.0f;
                int y2 = y - FT_MOUTH_PATCH_H - 1, y3 = y2 - FT_EYE_PATCH_H - 1, a, b;
                if (y < FT_MOUTH_PATCH_H)
                    v = m->mouth_patch[y * FT_MOUTH_PATCH_W + x];
                else if (y2 >= 0 && y2 < FT_EYE_PATCH_H && x < FT_EYE_PATCH_W)
                    v = 128.0f + m->eye_patch[0][y2 * FT_EYE_PATCH_W + x];
                else if (y3 >= 0 && x < FT_BROW_PATCH_W)
                    v = m->brow_patch[0][y3 * FT_BROW_PATCH_W + x];
                if (v < 0.0f)
                    continue;
                for (b = 0; b < Z; b++)
                    for (a = 0; a < Z; a++)
                        *ft_image_px(s, (c * cw + x) * Z + a, y * Z + b) =
                            (uint8_t)(v > 255.0f ? 255.0f : v);
            }
    }
    if (ft_image_save_png(s, path) != FT_OK)
        fprintf(stderr, "cannot write %s\n", path);
    ft_image_destroy(s);
}

/* The 68 landmarks as green 3 x 3 dots. */
static void draw_landmarks(ft_image *im, const ft_landmarks *lm)
{
    int j, x, y;
    for (j = 0; j < FT_NLANDMARKS; j++)
        for (y = (int)lrintf(lm->pt[j].y) - 1; y <= (int)lrintf(lm->pt[j].y) + 1; y++)
            for (x = (int)lrintf(lm->pt[j].x) - 1; x <= (int)lrintf(lm->pt[j].x) + 1; x++)
                if (x >= 0 && y >= 0 && x < im->width && y < im->height) {
                    uint8_t *q = ft_image_px(im, x, y);
                    q[0] = 0;
                    q[1] = 255;
                    q[2] = 0;
                }
}

static int measure_video(const char *path, series *s, ft_image **keep, int nkeep,
                         const int *which)
{
    measures ms = {0};
    ft_video_reader *r;
    const ft_image *f;
    double t;
    int i = 0, k;
    if (ft_video_open(path, FT_VIDEO_FILE, 25.0, &r) != FT_OK) {
        fprintf(stderr, "%s: %s\n", path, ft_last_error());
        return -1;
    }
    g_have = 0;
    g_first = 1;
    g_have_start = 0;
    while (ft_video_read(r, &f, &t) == FT_OK && f) {
        ft_landmarks lm;
        ft_face_measure m;
        double x[NCH];
        if (fit_frame(f, &lm) && ft_face_measure_landmarks(&lm, &m) == FT_OK &&
            ft_face_measure_eyes(f, &lm, &m) == FT_OK) {
            /* lid to lid over the eye's width, both eyes */
            x[0] = 0.5 * ((m.eye_upper[0] + m.eye_lower[0]) / m.eye_width[0] +
                          (m.eye_upper[1] + m.eye_lower[1]) / m.eye_width[1]);
            x[1] = m.mouth_open;
            x[2] = 0.5 * (m.brow[0] + m.brow[1]);
            x[3] = NAN;   /* eyes_open, below */
            x[4] = NAN;   /* eyes_open, below */
            x[5] = NAN;   /* eyes_open, below */
            x[6] = m.roll;
            push(s, x);
            keep_measure(&ms, &m, 1);
        } else {
            /* keep the frame count: repeat the previous value */
            int c;
            g_how = '-';
            s->missed++;
            for (c = 0; c < NCH; c++)
                x[c] = s->n ? s->v[c][s->n - 1] : NAN;
            push(s, x);
            keep_measure(&ms, NULL, 0);
        }
        for (k = 0; k < nkeep; k++)
            if (which[k] == i && !keep[k]) {
                if (ft_image_convert(f, 3, &keep[k]) != FT_OK)
                    keep[k] = NULL;
                else if (g_how != '-')
                    draw_landmarks(keep[k], &lm);
            }
        i++;
    }
    ft_video_close(r);
    fill_eyes(&ms, s->v[3], s->v[4], s->v[5]);
    return i;
}

static double pearson(const double *a, const double *b, int n)
{
    double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;
    int i, m = 0;
    for (i = 0; i < n; i++)
        if (isfinite(a[i]) && isfinite(b[i])) {
            ma += a[i];
            mb += b[i];
            m++;
        }
    if (m < 3)
        return NAN;
    ma /= m;
    mb /= m;
    for (i = 0; i < n; i++)
        if (isfinite(a[i]) && isfinite(b[i])) {
            sab += (a[i] - ma) * (b[i] - mb);
            saa += (a[i] - ma) * (a[i] - ma);
            sbb += (b[i] - mb) * (b[i] - mb);
        }
    return sab / sqrt(saa * sbb + 1e-30);
}

/* Least-squares slope of b on a. */
static double slope(const double *a, const double *b, int n)
{
    double ma = 0, mb = 0, sab = 0, saa = 0;
    int i;
    for (i = 0; i < n; i++) {
        ma += a[i];
        mb += b[i];
    }
    ma /= n;
    mb /= n;
    for (i = 0; i < n; i++) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
    }
    return saa > 0 ? sab / saa : 0;
}

/* r of a[i] against b[i + lag]. */
static double pearson_lag(const double *a, const double *b, int n, int lag)
{
    if (lag >= 0)
        return pearson(a, b + lag, n - lag);
    return pearson(a - lag, b, n + lag);
}

/* Prints r at lag 0 and the best lag in -3..3; returns 1 when the issue's
 * goal holds: the best lag within +-1 and its r >= 0.85. */
static int report(const char *name, const double *a, const double *b, int n)
{
    int lag, best = 0;
    double rb = -2;
    printf("  %-18s r(lag 0) = %.3f", name, pearson(a, b, n));
    for (lag = -3; lag <= 3; lag++) {
        double r = pearson_lag(a, b, n, lag);
        if (r > rb) {
            rb = r;
            best = lag;
        }
    }
    printf("   best lag %+d (r %.3f)\n", best, rb);
    return best >= -1 && best <= 1 && rb >= 0.85;
}

static int load_models(void)
{
    if (ft_detector_load(NULL, &g_det) != FT_OK ||
        ft_shape_model_load(NULL, &g_model) != FT_OK) {
        fprintf(stderr, "cannot load the detector or the model\n");
        return -1;
    }
    return 0;
}

static int cmd_corr(int argc, char **argv)
{
    series a = {0}, b = {0};
    const char *sheet = NULL;
    int which[5], nkeep = 0, na, nb, i, dump = 0;
    const char *start = NULL, *patches = NULL;
    ft_image *ka[5] = {0}, *kb[5] = {0};
    ft_timeline *tl = NULL;
    if (argc < 4)
        return 2;
    for (i = 0; i < 5; i++)
        which[i] = 10 + i * 27;
    for (i = 4; i < argc; i++) {
        if (!strcmp(argv[i], "--sheet") && i + 1 < argc) {
            sheet = argv[++i];
            nkeep = 5;
        } else if (!strcmp(argv[i], "--method") && i + 1 < argc) {
            g_method = argv[++i];
        } else if (!strcmp(argv[i], "--fit") && i + 1 < argc) {
            i++;
            if (strcmp(argv[i], "auto") && strcmp(argv[i], "ert"))
                return 2;
            g_fit = !strcmp(argv[i], "ert") ? FT_FIT_ERT : FT_FIT_AUTO;
        } else if (!strcmp(argv[i], "--frames") && i + 1 < argc) {
            /* the sheet's five frames, "a,b,c,d,e" */
            if (sscanf(argv[++i], "%d,%d,%d,%d,%d", &which[0], &which[1], &which[2], &which[3],
                       &which[4]) != 5)
                return 2;
        } else if (!strcmp(argv[i], "--dump")) {
            dump = 1;
        } else if (!strcmp(argv[i], "--patches") && i + 1 < argc) {
            patches = argv[++i];
        } else if (!strcmp(argv[i], "--start") && i + 1 < argc) {
            start = argv[++i];
        } else if (!strcmp(argv[i], "--track-from") && i + 1 < argc) {
            g_track_from = argv[++i];
        } else if (!strcmp(argv[i], "--redetect") && i + 1 < argc) {
            g_redetect_never = !strcmp(argv[++i], "never");
        } else if (!strcmp(argv[i], "--truth") && i + 1 < argc) {
            uint8_t *buf = NULL;
            size_t len = 0;
            if (ft_read_file(argv[++i], 1 << 20, &buf, &len) != FT_OK ||
                ft_timeline_parse_json((const char *)buf, len, &tl) != FT_OK) {
                fprintf(stderr, "%s: cannot read the timeline\n", argv[i]);
                return 1;
            }
            free(buf);
        }
    }
    if (load_models() || (start && load_start(start)))
        return 1;
    {
        char pa[4096], pb[4096];
        snprintf(pa, sizeof pa, "%s_ref.png", patches ? patches : "");
        snprintf(pb, sizeof pb, "%s_driven.png", patches ? patches : "");
        g_patch_sheet = patches ? pa : NULL;
        na = measure_video(argv[2], &a, ka, nkeep, which);
        g_patch_sheet = patches ? pb : NULL;
        nb = measure_video(argv[3], &b, kb, nkeep, which);
        g_patch_sheet = NULL;
    }
    if (na < 0 || nb < 0)
        return 1;
    if (dump) {
        /* per frame: how each clip's landmarks were got (T tracked, k a
         * low-confidence track kept, D detected, - none) and its six
         * channels; with --truth, the timeline's eyes, mouth, brows first */
        printf("frame%s | REF how eyes_lm mouth_lm brows_lm eyes_px mouth_px brows_px | DRIVEN "
               "how ...\n",
               tl ? " true_eyes true_mouth true_brows" : "");
        for (i = 0; i < na && i < nb; i++) {
            int c;
            printf("%3d", i);
            if (tl) {
                ft_rig_params p;
                ft_timeline_eval(tl, (float)(i / 25.0), &p);
                printf(" %.3f %.3f %+.3f", 0.5 * (p.eye_open[0] + p.eye_open[1]), p.mouth_open,
                       0.5 * (p.brow_raise[0] + p.brow_raise[1]));
            }
            printf(" | %c", a.how[i]);
            for (c = 0; c < NCH - 1; c++)
                printf(" %+.3f", a.v[c][i]);
            printf(" | %c", b.how[i]);
            for (c = 0; c < NCH - 1; c++)
                printf(" %+.3f", b.v[c][i]);
            printf("\n");
        }
    }
    printf("%s: %d frames (%d without a face)\n%s: %d frames (%d without a face)\n", argv[2],
           na, a.missed, argv[3], nb, b.missed);
    if (tl) {
        /* each clip against the timeline's truth (25 fps), the judge's own
         * accuracy on it */
        int n = na > nb ? na : nb, c;
        double *tv[3];
        for (c = 0; c < 3; c++)
            tv[c] = malloc((size_t)n * sizeof(double));
        for (i = 0; i < n; i++) {
            ft_rig_params p;
            ft_timeline_eval(tl, (float)(i / 25.0), &p);
            tv[0][i] = 0.5 * (p.eye_open[0] + p.eye_open[1]);
            tv[1][i] = p.mouth_open;
            tv[2][i] = 0.5 * (p.brow_raise[0] + p.brow_raise[1]);
        }
        printf(" against the timeline (lm / px, lag 0): REF eyes %.3f / %.3f mouth %.3f / %.3f "
               "brows %.3f / %.3f; DRIVEN eyes %.3f / %.3f mouth %.3f / %.3f brows %.3f / %.3f\n",
               pearson(tv[0], a.v[0], na), pearson(tv[0], a.v[3], na), pearson(tv[1], a.v[1], na),
               pearson(tv[1], a.v[4], na), pearson(tv[2], a.v[2], na), pearson(tv[2], a.v[5], na),
               pearson(tv[0], b.v[0], nb), pearson(tv[0], b.v[3], nb), pearson(tv[1], b.v[1], nb),
               pearson(tv[1], b.v[4], nb), pearson(tv[2], b.v[2], nb), pearson(tv[2], b.v[5], nb));
        for (c = 0; c < 3; c++)
            free(tv[c]);
        ft_timeline_destroy(tl);
    }
    {
        int pass[NCH] = {0};
        for (i = 0; i < NCH; i++) {
            /* the roll only when the reference's head turns (else it is the
             * fits' wander alone) */
            int j;
            double lo = 1e30, hi = -1e30;
            for (j = 0; i == NCH - 1 && j < na; j++)
                if (isfinite(a.v[i][j])) {
                    lo = fmin(lo, a.v[i][j]);
                    hi = fmax(hi, a.v[i][j]);
                }
            if (i < NCH - 1 || hi - lo > 4.0)
                pass[i] = report(ch_name[i], a.v[i], b.v[i], na < nb ? na : nb);
        }
        /* a signal meets the goal when either reading does (landmarks or
         * pixels); the frame counts must be equal */
        printf("goal (r >= 0.85, best lag within +-1): eyes %s mouth %s brows %s frames %s -> %s\n",
               pass[0] || pass[3] ? "yes" : "no", pass[1] || pass[4] ? "yes" : "no",
               pass[2] || pass[5] ? "yes" : "no", na == nb ? "equal" : "DIFFER",
               (pass[0] || pass[3]) && (pass[1] || pass[4]) && (pass[2] || pass[5]) && na == nb
                   ? "PASS"
                   : "fail");
    }
    if (sheet && ka[0] && kb[0]) {
        int w = ka[0]->width, h = ka[0]->height, x, y, k;
        ft_image *s = NULL;
        if (ft_image_create(w * 5, h * 2, 3, &s) == FT_OK) {
            for (k = 0; k < 5; k++)
                for (y = 0; y < h; y++)
                    for (x = 0; x < w; x++) {
                        if (ka[k] && ka[k]->width == w && ka[k]->height == h)
                            memcpy(ft_image_px(s, k * w + x, y), ft_image_px(ka[k], x, y), 3);
                        if (kb[k] && kb[k]->width == w && kb[k]->height == h)
                            memcpy(ft_image_px(s, k * w + x, y + h), ft_image_px(kb[k], x, y), 3);
                    }
            if (ft_image_save_png(s, sheet) != FT_OK)
                fprintf(stderr, "cannot write %s\n", sheet);
            ft_image_destroy(s);
        }
    }
    return 0;
}

static int cmd_speed(int argc, char **argv)
{
    const char *photo, *driver, *style = "toon";
    int size = 512, i, n = 0, cap = 0, reps = 1;
    ft_image **frames = NULL, *img = NULL;
    double *ts = NULL;
    ft_video_reader *r;
    const ft_image *f;
    double t;
    ft_pipeline *pl;
    ft_pipeline_opts po;
    ft_driver *d;
    ft_driver_opts dopt;
    double feed = 0, render = 0, fit = 0, dec0, dec = 0;
    if (argc < 4)
        return 2;
    photo = argv[2];
    driver = argv[3];
    for (i = 4; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--size"))
            size = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--style"))
            style = argv[i + 1];
        else if (!strcmp(argv[i], "--reps"))
            reps = atoi(argv[i + 1]);
    }
    if (load_models())
        return 1;
    if (ft_video_open(driver, FT_VIDEO_FILE, 25.0, &r) != FT_OK) {
        fprintf(stderr, "%s: %s\n", driver, ft_last_error());
        return 1;
    }
    dec0 = ft_bench_cpu_ms();
    while (ft_video_read(r, &f, &t) == FT_OK && f) {
        if (n == cap) {
            cap = cap ? cap * 2 : 256;
            frames = realloc(frames, (size_t)cap * sizeof *frames);
            ts = realloc(ts, (size_t)cap * sizeof *ts);
        }
        {
            /* the middle 4:3 of the frame at 320 x 240 (the driver) */
            int cw = f->width, ch = f->width * 3 / 4;
            ft_image v;
            if (ch > f->height) {
                ch = f->height;
                cw = f->height * 4 / 3;
            }
            v = ft_image_view(f, (f->width - cw) / 2, (f->height - ch) / 2, cw, ch);
            if (ft_image_resize(&v, 320, &frames[n], NULL) != FT_OK)
                return 1;
        }
        ts[n++] = t;
    }
    dec = ft_bench_cpu_ms() - dec0;
    ft_video_close(r);
    if (n == 0 || ft_image_load(photo, NULL, &img) != FT_OK)
        return 1;
    ft_pipeline_opts_init(&po);
    po.size = size;
    po.style = style;
    po.model = g_model;
    po.detector = g_det;
    if (ft_pipeline_create(img, &po, &pl) != FT_OK) {
        fprintf(stderr, "%s: %s\n", photo, ft_last_error());
        return 1;
    }
    for (int rep = 0; rep < reps; rep++) {
        double fe = 0, re = 0, fi = 0;
        ft_driver_opts_init(&dopt);
        dopt.model = g_model;
        dopt.detector = g_det;
        if (ft_driver_create(&dopt, &d) != FT_OK)
            return 1;
        for (i = 0; i < n; i++) {
            ft_drive_result res;
            ft_image *out = NULL;
            double c0 = ft_bench_cpu_ms(), c1, c2;
            if (ft_driver_feed(d, frames[i], ts[i], &res) != FT_OK)
                return 1;
            c1 = ft_bench_cpu_ms();
            if (ft_pipeline_render(pl, &res.params, &out, NULL) != FT_OK)
                return 1;
            c2 = ft_bench_cpu_ms();
            ft_image_destroy(out);
            fe += c1 - c0;
            re += c2 - c1;
            /* reference: one shape fit from the tracked shape's box */
            if (res.found) {
                ft_landmarks lm;
                ft_rect box = ft_landmarks_bbox(&res.lm);
                ft_fit_opts fo;
                ft_fit_opts_init(&fo);
                c0 = ft_bench_cpu_ms();
                if (ft_shape_fit(g_model, frames[i], &box, NULL, &fo, &lm) != FT_OK)
                    fi += 0.0;
                fi += ft_bench_cpu_ms() - c0;
            }
        }
        if (rep == 0 || fe + re < feed + render) {
            feed = fe;
            render = re;
            fit = fi;
        }
        if (rep == reps - 1)
            printf("lost frames: %d of %d\n", ft_driver_lost_frames(d), n);
        ft_driver_destroy(d);
    }
    printf("driver %s: %d frames %dx%d; output %dx%d style %s (thread CPU, best of %d)\n",
           driver, n, frames[0]->width, frames[0]->height, ft_pipeline_width(pl),
           ft_pipeline_height(pl), style, reps);
    printf("  decode        %.2f ms/frame\n", dec / n);
    printf("  track+measure %.2f ms/frame\n", feed / n);
    printf("  render        %.2f ms/frame\n", render / n);
    printf("  total         %.2f ms/frame = %.1f frames/s (decode excluded; %.1f with it)\n",
           (feed + render) / n, 1000.0 * n / (feed + render), 1000.0 * n / (feed + render + dec));
    printf("  reference: one ASM fit per frame %.2f ms (same run)\n", fit / n);
    ft_pipeline_destroy(pl);
    for (i = 0; i < n; i++)
        ft_image_destroy(frames[i]);
    free(frames);
    free(ts);
    ft_image_destroy(img);
    return 0;
}

static void stream_times(const char *path)
{
    AVFormatContext *fc = NULL;
    unsigned i;
    if (avformat_open_input(&fc, path, NULL, NULL) < 0 || avformat_find_stream_info(fc, NULL) < 0)
        return;
    for (i = 0; i < fc->nb_streams; i++) {
        AVStream *s = fc->streams[i];
        AVPacket *p = av_packet_alloc();
        double first = 1e30, end = -1e30;
        av_seek_frame(fc, -1, 0, AVSEEK_FLAG_BACKWARD);
        while (av_read_frame(fc, p) >= 0) {
            if ((unsigned)p->stream_index == i && p->pts != AV_NOPTS_VALUE) {
                double a = p->pts * av_q2d(s->time_base);
                double b = (p->pts + p->duration) * av_q2d(s->time_base);
                first = fmin(first, a);
                end = fmax(end, b);
            }
            av_packet_unref(p);
        }
        av_packet_free(&p);
        printf("  stream %u (%s): starts %.3f s, ends %.3f s\n", i,
               av_get_media_type_string(s->codecpar->codec_type), first, end);
    }
    avformat_close_input(&fc);
}

static int cmd_audio(int argc, char **argv)
{
    ft_audio a;
    float *mono = NULL;
    series s = {0};
    double *env;
    int nf, i;
    double fps = 25.0;
    ft_video_reader *r;
    if (argc < 4)
        return 2;
    if (load_models())
        return 1;
    if (ft_audio_load(argv[2], &a) != FT_OK ||
        ft_audio_mono(&a, &mono) != FT_OK) {
        fprintf(stderr, "%s: %s\n", argv[2], ft_last_error());
        return 1;
    }
    if (ft_video_open(argv[3], FT_VIDEO_FILE, 25.0, &r) == FT_OK) {
        fps = ft_video_fps(r);
        ft_video_close(r);
    }
    nf = measure_video(argv[3], &s, NULL, 0, NULL);
    if (nf <= 0)
        return 1;
    env = calloc((size_t)nf, sizeof *env);
    for (i = 0; i < nf; i++) {
        size_t j0 = (size_t)(i * a.sample_rate / fps), j1 = (size_t)((i + 1) * a.sample_rate / fps), j;
        double e = 0;
        if (j1 > a.frames)
            j1 = a.frames;
        for (j = j0; j < j1; j++)
            e += (double)mono[j] * mono[j];
        env[i] = j1 > j0 ? sqrt(e / (double)(j1 - j0)) : 0.0;
    }
    printf("%s: %.3f s of audio at %d Hz; %s: %d frames at %.2f fps (%d without a face)\n",
           argv[2], (double)a.frames / a.sample_rate, a.sample_rate, argv[3], nf, fps, s.missed);
    report(ch_name[1], env, s.v[1], nf);
    report(ch_name[4], env, s.v[4], nf);
    stream_times(argv[3]);
    free(env);
    free(mono);
    ft_audio_free(&a);
    return 0;
}

/* Per frame: the driver's tracked measurements and its parameters; with a
 * timeline (the one that animated the driver), only the Pearson r of the
 * driver's parameters against the timeline's. */
static int cmd_trace(int argc, char **argv)
{
    ft_video_reader *r;
    ft_driver *d;
    ft_driver_opts o;
    ft_timeline *tl = NULL;
    const ft_image *f;
    double t, *v[8];
    int i = 0, k, cap = 4096, nrest = 0, rfound[EYE_CAL];
    ft_face_measure restm[EYE_CAL], rest;
    if (argc < 3 || load_models())
        return 2;
    if (argc >= 4) {
        uint8_t *buf = NULL;
        size_t len = 0;
        if (ft_read_file(argv[3], 1 << 20, &buf, &len) != FT_OK ||
            ft_timeline_parse_json((const char *)buf, len, &tl) != FT_OK) {
            fprintf(stderr, "%s: cannot read the timeline\n", argv[3]);
            return 1;
        }
        free(buf);
    }
    for (k = 0; k < 8; k++)
        v[k] = calloc((size_t)cap, sizeof(double));
    for (k = 0; k < EYE_CAL; k++)
        rfound[k] = 1;
    ft_driver_opts_init(&o);
    o.model = g_model;
    o.detector = g_det;
    if (ft_driver_create(&o, &d) != FT_OK ||
        ft_video_open(argv[2], FT_VIDEO_FILE, 25.0, &r) != FT_OK)
        return 1;
    while (ft_video_read(r, &f, &t) == FT_OK && f && i < cap) {
        ft_drive_result res;
        if (ft_driver_feed(d, f, t, &res) != FT_OK)
            return 1;
        if (tl) {
            ft_rig_params p;
            ft_timeline_eval(tl, (float)t, &p);
            v[0][i] = 0.5 * (res.params.eye_open[0] + res.params.eye_open[1]);
            v[1][i] = res.params.mouth_open;
            v[2][i] = 0.5 * (res.params.brow_raise[0] + res.params.brow_raise[1]);
            v[3][i] = 0.5 * (p.eye_open[0] + p.eye_open[1]);
            v[4][i] = p.mouth_open;
            v[5][i] = 0.5 * (p.brow_raise[0] + p.brow_raise[1]);
            v[6][i] = res.params.roll;
            v[7][i] = p.roll;
            if (argc >= 5 && !strcmp(argv[4], "--dump")) {
                /* the driver's inputs: its landmark readings and the pixel
                 * measures against a rest made by the driver's rule (the
                 * field-wise median of the first 10 frames with a face) */
                float mo = NAN, eo = NAN, bo = NAN;
                if (res.found) {
                    if (nrest < EYE_CAL)
                        restm[nrest++] = res.m;
                    eyes_open(restm, rfound, nrest, NULL, NULL, NULL, &rest);
                    eo = 0.5f * (ft_face_eye_openness(&res.m, &rest, 0) +
                                 ft_face_eye_openness(&res.m, &rest, 1));
                    mo = ft_face_mouth_opening(&res.m, &rest);
                    bo = 0.5f * (ft_face_brow_raise(&res.m, &rest, 0) +
                                 ft_face_brow_raise(&res.m, &rest, 1));
                }
                /* the mouth corners' midpoint below the eyes' centre, iod */
                ft_point ec[2];
                double mid;
                ft_landmarks_eye_centres(&res.lm, ec);
                mid = (0.5 * (res.lm.pt[48].y + res.lm.pt[54].y) - 0.5 * (ec[0].y + ec[1].y)) /
                      hypot(ec[1].x - ec[0].x, (double)ec[1].y - ec[0].y);
                float lid[2] = {NAN, NAN}, pe[2] = {NAN, NAN}, pb[2] = {NAN, NAN};
                if (res.found)
                    for (k = 0; k < 2; k++) {
                        lid[k] = ft__eye_lids_open(&res.m, &rest, k);
                        pe[k] = ft_face_eye_openness(&res.m, &rest, k);
                        pb[k] = ft_face_brow_raise(&res.m, &rest, k);
                    }
                printf("%3d %d true %.3f %.3f %+.3f  rig %.3f %.3f %+.3f  lm eye %.3f %.3f "
                       "mouth %.3f brow %.3f corners %.3f  px eye %.3f mouth %.3f brow %.3f"
                       "  per eye px %.3f %.3f lids %.3f %.3f brow %.3f %.3f rig %.3f %.3f\n",
                       i, res.found, v[3][i], v[4][i], v[5][i], v[0][i], v[1][i], v[2][i],
                       res.m.eye_upper[0] + res.m.eye_lower[0],
                       res.m.eye_upper[1] + res.m.eye_lower[1], res.m.mouth_open,
                       0.5 * (res.m.brow[0] + res.m.brow[1]), mid, eo, mo, bo, pe[0], pe[1],
                       lid[0], lid[1], pb[0], pb[1], res.params.eye_open[0],
                       res.params.eye_open[1]);
            }
        } else {
            printf("%3d %d tex %.3f %.3f eye %.3f %.3f mouth %.3f dark %.3f brow %.3f | eye_open "
                   "%.2f lid %.2f mouth %.3f mw %.3f brow %.2f roll %.1f\n",
                   i, res.found, res.m.eye_texture[0], res.m.eye_texture[1],
                   res.m.eye_upper[0] + res.m.eye_lower[0], res.m.eye_upper[1] + res.m.eye_lower[1],
                   res.m.mouth_open, res.m.mouth_dark, res.m.brow_dark[0], res.params.eye_open[0],
                   res.params.lower_lid[0], res.params.mouth_open, res.params.mouth_width,
                   res.params.brow_raise[0], res.roll);
        }
        i++;
    }
    if (tl) {
        printf("%s against %s, %d frames, %d lost:\n", argv[2], argv[3], i,
               ft_driver_lost_frames(d));
        report("eyes", v[3], v[0], i);
        report("mouth", v[4], v[1], i);
        report("brows", v[5], v[2], i);
        {
            double sr = 0;
            for (k = 0; k < i; k++)
                sr += fabs(v[7][k]);
            if (sr > 0)
                report("roll", v[7], v[6], i);
        }
        printf("  slope driver/timeline: eyes %.2f mouth %.2f brows %.2f roll %.2f\n",
               slope(v[3], v[0], i), slope(v[4], v[1], i), slope(v[5], v[2], i),
               slope(v[7], v[6], i));
    }
    for (k = 0; k < 8; k++)
        free(v[k]);
    ft_timeline_destroy(tl);
    ft_video_close(r);
    ft_driver_destroy(d);
    return 0;
}

/* follow --patches FILE: per frame, float32: the timeline's eyes, mouth,
 * brows; the 68 landmarks (x, y); each eye's RGB on a 21 x 25 grid of
 * its corner frame (1.4 x the corner distance along, 1.2 x across,
 * centred between the corners; row-major, across outer); NaN without a
 * face. For offline study of eye-openness measures. */
#define PW 21
#define PH 25
static void write_patches(FILE *fp, const ft_image *f, const ft_landmarks *lm, double e,
                          double m, double b)
{
    float rec[3 + 2 * FT_NLANDMARKS + 2 * PW * PH * 3];
    int k, i, j, c, n = 0;
    rec[n++] = (float)e;
    rec[n++] = (float)m;
    rec[n++] = (float)b;
    for (k = 0; k < FT_NLANDMARKS; k++) {
        rec[n++] = lm ? lm->pt[k].x : NAN;
        rec[n++] = lm ? lm->pt[k].y : NAN;
    }
    for (k = 0; k < 2; k++) {
        ft_point a = lm ? lm->pt[36 + 6 * k] : (ft_point){0, 0};
        ft_point q = lm ? lm->pt[39 + 6 * k] : (ft_point){0, 0};
        float ux = q.x - a.x, uy = q.y - a.y, len = hypotf(ux, uy);
        float cx = 0.5f * (a.x + q.x), cy = 0.5f * (a.y + q.y);
        if (len > 0) {
            ux /= len;
            uy /= len;
        }
        for (j = 0; j < PH; j++)
            for (i = 0; i < PW; i++) {
                float sa = ((float)i / (PW - 1) - 0.5f) * 1.4f * len;
                float sd = ((float)j / (PH - 1) - 0.5f) * 1.2f * len;
                int x = (int)lrintf(cx + sa * ux - sd * uy), y = (int)lrintf(cy + sa * uy + sd * ux);
                const uint8_t *p;
                x = x < 0 ? 0 : (x >= f->width ? f->width - 1 : x);
                y = y < 0 ? 0 : (y >= f->height ? f->height - 1 : y);
                p = ft_image_px(f, x, y);
                for (c = 0; c < 3; c++)
                    rec[n++] = lm && len > 0 ? (float)p[f->channels >= 3 ? c : 0] : NAN;
            }
    }
    fwrite(rec, sizeof(float), (size_t)n, fp);
}

/* How well one landmark method follows a clip animated by a known timeline:
 * per frame, the landmarks (asm / ert from a fresh detection, or track:
 * ft_shape_track from the previous frame's shape, re-detecting below
 * FT_TRACK_REDETECT), their eye opening over the eye's width, inner-lip gap
 * and brow height (inter-ocular units), and the Pearson r of each against
 * the timeline's eyes / mouth / brows. --dump prints every frame (the landmark
 * readings, then the pixel readings). */
static int cmd_follow(int argc, char **argv)
{
    ft_video_reader *r;
    ft_timeline *tl = NULL;
    const ft_image *f;
    const char *method = "asm", *sheet = NULL;
    FILE *patches = NULL;
    static const int pick[5] = {0, 20, 42, 60, 85};
    ft_image *keep[5] = {0};
    measures ms = {0};
    double t, *v[9];
    int i = 0, k, cap = 4096, dump = 0, have = 0, missed = 0;
    ft_landmarks prev;
    uint8_t *buf = NULL;
    size_t len = 0;
    if (argc < 4 || load_models())
        return 2;
    for (k = 4; k < argc; k++) {
        if (!strcmp(argv[k], "--method") && k + 1 < argc)
            method = argv[++k];
        else if (!strcmp(argv[k], "--dump"))
            dump = 1;
        else if (!strcmp(argv[k], "--sheet") && k + 1 < argc)
            sheet = argv[++k];
        else if (!strcmp(argv[k], "--patches") && k + 1 < argc)
            patches = fopen(argv[++k], "wb");
    }
    if (ft_read_file(argv[3], 1 << 20, &buf, &len) != FT_OK ||
        ft_timeline_parse_json((const char *)buf, len, &tl) != FT_OK) {
        fprintf(stderr, "%s: cannot read the timeline\n", argv[3]);
        return 1;
    }
    free(buf);
    for (k = 0; k < 9; k++)
        v[k] = calloc((size_t)cap, sizeof(double));
    if (ft_video_open(argv[2], FT_VIDEO_FILE, 25.0, &r) != FT_OK)
        return 1;
    while (ft_video_read(r, &f, &t) == FT_OK && f && i < cap) {
        ft_landmarks lm;
        ft_face_measure m;
        ft_rig_params p;
        ft_fit_opts fo;
        int ok = 0;
        ft_fit_opts_init(&fo);
        if (!strcmp(method, "ert") || !strcmp(method, "track"))
            fo.method = g_fit;
        if (!strcmp(method, "track") && have) {
            float conf = 0;
            ok = ft_shape_track(g_model, f, &prev, &fo, &lm, &conf) == FT_OK &&
                 conf >= FT_TRACK_REDETECT;
        }
        if (!ok) {
            ft_face *faces = NULL;
            int n = 0;
            if (ft_detect(g_det, f, NULL, &faces, &n) == FT_OK && n > 0)
                ok = ft_shape_fit(g_model, f, &faces[0].box,
                                  faces[0].has_eyes ? faces[0].eye : NULL, &fo, &lm) == FT_OK;
            ft_faces_free(faces);
        }
        have = ok;
        if (ok)
            prev = lm;
        ft_timeline_eval(tl, (float)t, &p);
        v[3][i] = 0.5 * (p.eye_open[0] + p.eye_open[1]);
        v[4][i] = p.mouth_open;
        v[5][i] = 0.5 * (p.brow_raise[0] + p.brow_raise[1]);
        if (ok && ft_face_measure_landmarks(&lm, &m) == FT_OK &&
            ft_face_measure_eyes(f, &lm, &m) == FT_OK) {
            keep_measure(&ms, &m, 1);
            v[6][i] = NAN;   /* fill_eyes, below */
            v[7][i] = NAN;   /* fill_eyes, below */
            v[8][i] = NAN;   /* fill_eyes, below */
            v[0][i] = 0.5 * ((m.eye_upper[0] + m.eye_lower[0]) / m.eye_width[0] +
                             (m.eye_upper[1] + m.eye_lower[1]) / m.eye_width[1]);
            v[1][i] = m.mouth_open;
            v[2][i] = 0.5 * (m.brow[0] + m.brow[1]);
        } else {
            missed++;
            keep_measure(&ms, NULL, 0);
            for (k = 0; k < 9; k = k == 2 ? 6 : k + 1)
                v[k][i] = i ? v[k][i - 1] : NAN;
        }
        for (k = 0; sheet && k < 5; k++)
            if (pick[k] == i && ft_image_convert(f, 3, &keep[k]) == FT_OK && ok) {
                int j;
                for (j = 0; j < FT_NLANDMARKS; j++) {
                    int x0 = (int)lrintf(lm.pt[j].x), y0 = (int)lrintf(lm.pt[j].y), x, y;
                    for (y = y0 - 1; y <= y0 + 1; y++)
                        for (x = x0 - 1; x <= x0 + 1; x++)
                            if (x >= 0 && y >= 0 && x < keep[k]->width && y < keep[k]->height) {
                                uint8_t *q = ft_image_px(keep[k], x, y);
                                q[0] = 0;
                                q[1] = 255;
                                q[2] = 0;
                            }
                }
            }
        if (patches)
            write_patches(patches, f, ok ? &lm : NULL, v[3][i], v[4][i], v[5][i]);
        if (dump)
            printf("%3d true %.3f %.3f %+.3f  lm %.3f %.3f %.3f\n", i, v[3][i], v[4][i], v[5][i],
                   v[0][i], v[1][i], v[2][i]);
        i++;
    }
    fill_eyes(&ms, v[6], v[7], v[8]);
    for (k = 0; dump && k < i; k++)
        printf("%3d true %.3f %.3f %+.3f  px %.3f %.3f %.3f\n", k, v[3][k], v[4][k], v[5][k],
               v[6][k], v[7][k], v[8][k]);
    printf("%s (%s) against %s, %d frames, %d without a face:\n", argv[2], method, argv[3], i,
           missed);
    report("eyes", v[3], v[0], i);
    report("mouth", v[4], v[1], i);
    report("brows", v[5], v[2], i);
    report("eyes (pixels)", v[3], v[6], i);
    report("mouth (pixels)", v[4], v[7], i);
    report("brows (pixels)", v[5], v[8], i);
    if (sheet && keep[0]) {
        int w = keep[0]->width, h = keep[0]->height, x, y;
        ft_image *s = NULL;
        if (ft_image_create(w * 5, h, 3, &s) == FT_OK) {
            for (k = 0; k < 5; k++)
                for (y = 0; y < h && keep[k]; y++)
                    for (x = 0; x < w; x++)
                        memcpy(ft_image_px(s, k * w + x, y), ft_image_px(keep[k], x, y), 3);
            if (ft_image_save_png(s, sheet) != FT_OK)
                fprintf(stderr, "cannot write %s\n", sheet);
            ft_image_destroy(s);
        }
    }
    for (k = 0; k < 5; k++)
        ft_image_destroy(keep[k]);
    if (patches)
        fclose(patches);
    for (k = 0; k < 9; k++)
        free(v[k]);
    ft_timeline_destroy(tl);
    ft_video_close(r);
    return 0;
}

/* Frames of a clip side by side with their re-detected landmarks drawn
 * (green), and per frame the re-detected eye line's angle (the head roll of
 * ft_face_measure_landmarks, degrees, + clockwise): the check of a rolled
 * render. Frames: the indices given, or every one (no sheet then). */
static int cmd_frames(int argc, char **argv)
{
    ft_video_reader *r;
    const ft_image *f;
    double t;
    int want[16], nw = 0, i = 0, k;
    ft_image *keep[16] = {0};
    if (argc < 4 || load_models())
        return 2;
    for (k = 4; k < argc && nw < 16; k++) {
        if (!strcmp(argv[k], "--min-face") && k + 1 < argc) {
            g_min_face = strtof(argv[++k], NULL);
            continue;
        }
        want[nw++] = atoi(argv[k]);
    }
    if (ft_video_open(argv[2], FT_VIDEO_FILE, 25.0, &r) != FT_OK) {
        fprintf(stderr, "%s: %s\n", argv[2], ft_last_error());
        return 1;
    }
    g_have = 0;
    while (ft_video_read(r, &f, &t) == FT_OK && f) {
        ft_landmarks lm;
        ft_face_measure m;
        int ok = fit_frame(f, &lm) && ft_face_measure_landmarks(&lm, &m) == FT_OK;
        if (ok)
            printf("%3d roll %+.2f eyes %.3f %.3f mouth %.3f\n", i, m.roll,
                   (m.eye_upper[0] + m.eye_lower[0]) / m.eye_width[0],
                   (m.eye_upper[1] + m.eye_lower[1]) / m.eye_width[1], m.mouth_open);
        else
            printf("%3d no face\n", i);
        for (k = 0; k < nw; k++)
            if (want[k] == i && !keep[k] && ft_image_convert(f, 3, &keep[k]) == FT_OK && ok) {
                int j, x, y;
                for (j = 0; j < FT_NLANDMARKS; j++)
                    for (y = (int)lrintf(lm.pt[j].y) - 1; y <= (int)lrintf(lm.pt[j].y) + 1; y++)
                        for (x = (int)lrintf(lm.pt[j].x) - 1; x <= (int)lrintf(lm.pt[j].x) + 1;
                             x++)
                            if (x >= 0 && y >= 0 && x < keep[k]->width && y < keep[k]->height) {
                                uint8_t *q = ft_image_px(keep[k], x, y);
                                q[0] = 0;
                                q[1] = 255;
                                q[2] = 0;
                            }
            }
        i++;
    }
    ft_video_close(r);
    for (k = 0; k < nw && !keep[k]; k++)
        ;
    if (nw && k < nw) {
        int w = keep[k]->width, h = keep[k]->height, x, y;
        ft_image *s = NULL;
        if (ft_image_create(w * nw, h, 3, &s) == FT_OK) {
            memset(s->data, 0, (size_t)s->stride * s->height);
            for (k = 0; k < nw; k++)
                for (y = 0; y < h && keep[k]; y++)
                    for (x = 0; x < w; x++)
                        memcpy(ft_image_px(s, k * w + x, y), ft_image_px(keep[k], x, y), 3);
            if (ft_image_save_png(s, argv[3]) != FT_OK)
                fprintf(stderr, "cannot write %s\n", argv[3]);
            ft_image_destroy(s);
        }
    }
    for (k = 0; k < nw; k++)
        ft_image_destroy(keep[k]);
    return 0;
}

int main(int argc, char **argv)
{
    int rc = 2;
    if (argc >= 2 && !strcmp(argv[1], "corr"))
        rc = cmd_corr(argc, argv);
    else if (argc >= 2 && !strcmp(argv[1], "speed"))
        rc = cmd_speed(argc, argv);
    else if (argc >= 2 && !strcmp(argv[1], "follow"))
        rc = cmd_follow(argc, argv);
    else if (argc >= 2 && !strcmp(argv[1], "trace"))
        rc = cmd_trace(argc, argv);
    else if (argc >= 2 && !strcmp(argv[1], "audio"))
        rc = cmd_audio(argc, argv);
    else if (argc >= 2 && !strcmp(argv[1], "frames"))
        rc = cmd_frames(argc, argv);
    if (rc == 2)
        fprintf(stderr, "usage: bench_drive corr REF DRIVEN [--sheet OUT.png] | speed PHOTO "
                        "DRIVER [--size N] [--style S] [--reps N] | audio SPEECH.wav OUT | trace "
                        "DRIVER [TIMELINE.json] | follow CLIP TIMELINE.json [--method M] | frames CLIP "
                        "SHEET.png [--min-face F] [INDEX...]\n");
    ft_detector_destroy(g_det);
    ft_shape_model_destroy(g_model);
    return rc;
}
