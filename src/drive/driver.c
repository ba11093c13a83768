/* The driver: per frame track, measure, calibrate, map, filter; lost faces
 * hold and ease back to neutral. */
#include <math.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "drive/eye_lids.h"
#include "drive/glitch.h"
#include "drive/mix.h"
#include "facetoon/driver.h"
#include "facetoon/expr.h"

/* Filtered channels. */
enum { FT__C_EYE0, FT__C_EYE1, FT__C_LID0, FT__C_LID1, FT__C_BROW0, FT__C_BROW1,
       FT__C_MOPEN, FT__C_MWIDTH, FT__C_ROLL, FT__NCH };

/* The landmark fits and the pixel measures read a rendered motion at a
 * scale of their own (a shape fit pulls towards its mean shape; a brow's
 * darkness centroid moves with only part of the strip; the eye's template
 * model reads the rig's closing at about half): driving with the measured
 * changes as they are moved the portrait by another amount than the
 * performer. These gains are the inverses of the median slopes of the
 * driver's parameters on the timeline that animated the driver (`bench_drive
 * trace A.mp4 tl.json`), re-measured 2026-12-24 with the shipped cascade on
 * drivers made from six held-out TRAINING faces (doc/bench-drive.md): eyes
 * 0.45-0.65 (median 0.51; with the openness's fitted lid level of the
 * same day 0.79-1.40 at gain 2, median 1.15, hence 1.75), mouth opening 0.40-0.89 (median 0.65), inner
 * lips 1.60-1.96 at the former gain 3 (median 1.76), brow points
 * 0.88-1.33 at gain 2 (median 1.24), brow texture 0.46-0.86 (median 0.65).
 * The brows are the mean of the points' and the texture's readings, the
 * points weighed by their agreement with the texture (ft__brow_weight).
 * The mouth is the cascade's inner lips alone: the dark-cavity reading it
 * was once maxed with inflated it on beards and shadows. */
#define FT__EYE_GAIN 1.75f
#define FT__MOUTH_GAIN 1.7f
#define FT__MOUTH_PX_GAIN 1.5f
#define FT__BROW_GAIN 1.6f
#define FT__BROW_PX_GAIN 1.5f

/* a tracked frame whose eye corners and nose change shape by more than this
 * (RMS, x the inter-ocular distance, after a similarity alignment) from the
 * frame before it, when that one was taken, is a fit that jumped: its pose
 * is held for that frame (ft__drive_rigid_change). Animated drivers of the
 * bench sets: at most 0.016 between frames; a jumped fit 0.073. */
#define FT__GLITCH 0.04f

/* the head roll's dead zone, degrees (ft__ch_to_params) */
#define FT__ROLL_DEAD 0.5f

/* frames of an eye reading's noise estimate (ft__eye_noise) */
#define FT__EYE_NW 25
/* frames of an eye reading's medians kept for a closure's duration
 * (ft__eye_halfwidth): 2.5 s at 25 fps, 0.53 s at 120 */
#define FT__EYE_NM 64

#define FT__NFIELDS ((int)(sizeof(ft_face_measure) / sizeof(float)))

struct ft_driver {
    ft_driver_opts o;
    ft_shape_model *own_model;
    ft_detector *own_det;
    ft_tracker *trk;
    ft_one_euro f[FT__NCH];
    ft_face_measure rest;
    float *calib;              /* calib_frames x FT__NFIELDS */
    int ncalib;
    int calibrated;            /* rest final */
    int have_rest;
    int frames, lost;
    double t_prev;
    int started;
    float last[FT__NCH];       /* last output channels */
    double lost_since;         /* time the face was lost, < 0: not lost */
    float lost_from[FT__NCH];  /* the pose held when it was lost */
    ft_landmarks good;         /* the last frame's landmarks, when taken */
    int have_good;             /* the last frame was found and taken */
    int held;                  /* the last frame was held (a jumped fit) */
    /* the performer's eye (ft__eye_calib): per eye the last three
     * openness readings and the lowest of the current closure (their
     * median; INFINITY: none under way) */
    float eye_hist[2][3];
    int eye_nh[2];
    float eye_run_low[2];
    /* per eye the last FT__EYE_NM medians and their times, a ring from
     * eye_nm's count (ft__eye_halfwidth) */
    float eye_med[2][FT__EYE_NM];
    double eye_med_t[2][FT__EYE_NM];
    int eye_nm[2];
    float eye_blink[2];        /* the deepest blink's reading (NAN: none yet) */
    float eye_closed[2];       /* the deepest completed closure's (NAN: none) */
    int eye_ncl[2];            /* completed closures per eye */
    /* per eye the last FT__EYE_NW |second differences| of the reading
     * (ft__eye_noise), a ring from eye_nw's count */
    float eye_d2[2][FT__EYE_NW];
    int eye_nw[2];
    /* per eye, over the calibrated frames where it closes: sums of the
     * appearance's closing x = 1 - openness times the lids' closing y
     * (ft__eye_lids_open), and of x squared (ft__eye_gain) */
    double eye_sxy[2], eye_sxx[2];
    /* per brow, over the calibrated frames: the points' raise against the
     * texture's (ft__brow_weight) */
    ft__agree brow_agree[2];
    /* per eye, over the calibrated frames: the appearance's closing, the
     * lids' and the instrument (ft__eye_mix) */
    ft__mix eye_mix[2];
    /* over the calibrated frames where both eyes close: the second
     * moments of the two eyes' mapped closings (x the image-left eye's, y
     * the other's; ft__eye_couple) */
    ft__agree eye_pair;
};

void ft_driver_opts_init(ft_driver_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->gain = 1.0f;
    o->smooth = 1.0f;
    o->blink = 1;
    o->calib_frames = 10;
    o->hold_s = 0.2f;
    o->ease_s = 0.5f;
}

static void ft__neutral_ch(float *c)
{
    int i;
    for (i = 0; i < FT__NCH; i++)
        c[i] = 0.0f;
    c[FT__C_EYE0] = c[FT__C_EYE1] = c[FT__C_LID0] = c[FT__C_LID1] = 1.0f;
}

static void ft__init_filters(ft_driver *d)
{
    /* Speed terms by the channels' ranges (eyes 0..1, brows +-0.5 a,
     * mouth 0..0.3, roll degrees): a blink or a jaw drop passes within a
     * frame at 25 fps while the rest cutoff (1.5 Hz at smooth 1) removes
     * the fit's jitter. With half these terms a slow motion (an eye
     * closing over half a second) came out a frame late: the driver's
     * eyes and mouth lagged the timeline by +1 frame on 19 and 20 of the
     * 24 held-out TRAINING drivers, their raw readings by 0 (bench_drive
     * trace), and a judge's reading error of one frame more made a pair's
     * best lag 2 (doc/bench-drive.md, drive8). Now 13 and 18 of them lag
     * by 0; the frame-to-frame roughness of the eyes rose by a quarter and
     * the sd at rest (still clips of ten held-out faces) from 0.010 to
     * 0.011. The brows, which lagged on 4 of them, keep their term: twice
     * it only made them rougher (by a quarter). */
    static const float beta[FT__NCH] = {4.0f, 4.0f, 4.0f, 4.0f, 3.0f, 3.0f, 16.0f, 10.0f, 0.1f};
    int i;
    float s = d->o.smooth;
    for (i = 0; i < FT__NCH; i++)
        ft_one_euro_init(&d->f[i], s > 0.0f ? 1.5f / s : 0.0f, s > 0.0f ? beta[i] / s : 0.0f,
                         4.0f);
}

static ft_status ft__driver_create_impl(const ft_driver_opts *opts, ft_driver **out)
{
    ft_driver_opts def;
    ft_driver *d;
    ft_status st;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!opts) {
        ft_driver_opts_init(&def);
        opts = &def;
    }
    if (!(opts->gain >= 0.0f && opts->gain <= 4.0f) ||
        !(opts->smooth >= 0.0f && opts->smooth <= 10.0f) ||
        opts->calib_frames < 1 || opts->calib_frames > 1000 ||
        !(opts->hold_s >= 0.0f && opts->hold_s <= 60.0f) ||
        !(opts->ease_s >= 0.0f && opts->ease_s <= 60.0f))
        return FT_ERR_INVALID_ARG;
    d = ft__calloc(1, sizeof *d);
    if (!d)
        return FT_ERR_NOMEM;
    d->o = *opts;
    d->calib = ft__alloc_array((size_t)opts->calib_frames * FT__NFIELDS, sizeof(float));
    if (!d->calib) {
        ft__free(d);
        return FT_ERR_NOMEM;
    }
    if (!opts->model) {
        st = ft_shape_model_load(NULL, &d->own_model);
        if (st != FT_OK)
            goto fail;
        d->o.model = d->own_model;
    }
    if (!opts->detector) {
        st = ft_detector_load(NULL, &d->own_det);
        if (st != FT_OK)
            goto fail;
        d->o.detector = d->own_det;
    }
    st = ft_tracker_create(d->o.model, d->o.detector, &d->trk);
    if (st != FT_OK)
        goto fail;
    ft__init_filters(d);
    ft__neutral_ch(d->last);
    d->lost_since = -1.0;
    d->eye_run_low[0] = d->eye_run_low[1] = INFINITY;
    d->eye_blink[0] = d->eye_blink[1] = NAN;
    d->eye_closed[0] = d->eye_closed[1] = NAN;
    *out = d;
    return FT_OK;
fail:
    ft_driver_destroy(d);
    return st;
}

ft_status ft_driver_create(const ft_driver_opts *opts, ft_driver **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__driver_create_impl(opts, out), seq);
}

void ft_driver_destroy(ft_driver *d)
{
    if (!d)
        return;
    ft_tracker_destroy(d->trk);
    ft_detector_destroy(d->own_det);
    ft_shape_model_destroy(d->own_model);
    ft__free(d->calib);
    ft__free(d);
}

int ft_driver_frames(const ft_driver *d)
{
    return d ? d->frames : 0;
}

int ft_driver_lost_frames(const ft_driver *d)
{
    return d ? d->lost : 0;
}

void ft_driver_set_rest_measure(ft_driver *d, const ft_face_measure *m)
{
    if (!d || !m)
        return;
    d->rest = *m;
    d->have_rest = 1;
    d->calibrated = 1;
}

static ft_status ft__driver_set_rest_impl(ft_driver *d, const ft_image *frame)
{
    ft_tracker *t = NULL;
    ft_landmarks lm;
    ft_face_measure m;
    ft_status st;
    int found = 0;
    if (!d || !frame)
        return FT_ERR_INVALID_ARG;
    st = ft_tracker_create(d->o.model, d->o.detector, &t);
    if (st != FT_OK)
        return st;
    st = ft_tracker_next(t, frame, &lm, &found);
    ft_tracker_destroy(t);
    if (st != FT_OK)
        return st;
    if (!found)
        return FT_ERR_NO_FACE;
    st = ft_face_measure_landmarks(&lm, &m);
    if (st == FT_OK)
        st = ft_face_measure_eyes(frame, &lm, &m);
    if (st != FT_OK)
        return st;
    ft_driver_set_rest_measure(d, &m);
    return FT_OK;
}

ft_status ft_driver_set_rest(ft_driver *d, const ft_image *frame)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__driver_set_rest_impl(d, frame), seq);
}

static int ft__cmpf(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

/* rest = field-wise median of the calibration frames so far. */
static void ft__calib_add(ft_driver *d, const ft_face_measure *m)
{
    float col[1000], *r = (float *)&d->rest;
    const float *v = (const float *)m;
    int i, k;
    if (d->ncalib < d->o.calib_frames) {
        memcpy(d->calib + (size_t)d->ncalib * FT__NFIELDS, v, sizeof *m);
        d->ncalib++;
    }
    for (k = 0; k < FT__NFIELDS; k++) {
        for (i = 0; i < d->ncalib; i++)
            col[i] = d->calib[(size_t)i * FT__NFIELDS + k];
        qsort(col, (size_t)d->ncalib, sizeof(float), ft__cmpf);
        r[k] = (d->ncalib & 1) ? col[d->ncalib / 2]
                               : 0.5f * (col[d->ncalib / 2 - 1] + col[d->ncalib / 2]);
    }
    d->have_rest = 1;
    if (d->ncalib >= d->o.calib_frames)
        d->calibrated = 1;
}

/* The eyes' side of the mapping, per eye (ft__map_ch): in, the closing
 * gain of the reading (ft__eye_gain), whether the eye takes the other eye's
 * opening (ft__eye_follow), the opening read by ft__eye_mix (the mix, or
 * the appearance's alone; used where finite instead of the appearance's)
 * and the coupling factor (ft__eye_couple); out, the reading used (NAN
 * where none) and the eye's own mapped closing, before the coupling and the
 * following. */
typedef struct ft__eye_map {
    float gain[2];
    int follow[2];
    float mix[2];
    float couple[2];
    float a[2];
    float closing[2];
} ft__eye_map;

/* eyes closing by less than this are not coupled; nor does a frame teach
 * the coupling unless both close by more (ft__eye_couple) */
#define FT__COUPLE_MIN 0.1f

static float ft__smoothstep(float x)
{
    x = ft__clampf(x, 0.0f, 1.0f);
    return x * x * (3.0f - 2.0f * x);
}

/* The eyes of a face close together: where both eyes close, an eye whose
 * mapped closing c is the shallower is taken to min(c_o, f' c), c_o the
 * other eye's, f its coupling factor (ft__eye_couple, at least 1) and f'
 * that factor from c = 2 FT__COUPLE_MIN on, easing to 1 at FT__COUPLE_MIN
 * and below (the other eye of a wink moves a little with it: 0.05-0.09 of
 * a closing on the sample portrait, test_driver_eye_follow). A
 * closure held shut before any blink (bench/drive/held_closure.sh) shut
 * one of the portrait's eyes and left the other at 0.2-0.7 on 9 of 20
 * held-out training drivers: that eye's reading (appearance and lids) sees
 * the closing compressed, and without a blink nothing sets its gain to a
 * shut eye (doc/bench-drive.md, twenty-third session). A wink keeps the
 * other eye's own closing (its own c is about 0: f c stays small). */
static void ft__eye_couple_apply(const float *couple, float *rr)
{
    float c[2] = {1.0f - rr[0], 1.0f - rr[1]};
    int k;
    for (k = 0; k < 2; k++) {
        float co = c[1 - k], f;
        if (!(c[k] > FT__COUPLE_MIN && co > c[k]))
            continue;
        f = 1.0f + (couple[k] - 1.0f) * ft__smoothstep((c[k] - FT__COUPLE_MIN) / FT__COUPLE_MIN);
        rr[k] = 1.0f - fminf(co, f * c[k]);
    }
}

/* e (may be NULL: the appearance's reading with FT__EYE_GAIN, no
 * following, no coupling): the eyes (ft__eye_map); brow_w (may be NULL: 1):
 * per brow the weight of the brow points' reading against the texture's
 * (ft__brow_weight); brow_rd (may be NULL): per brow the points' and then
 * the texture's raise as mapped (NAN where the texture has none). */
static void ft__map_ch(const ft_face_measure *m, const ft_face_measure *rest,
                       float gain, int blink, ft__eye_map *e, const float *brow_w,
                       float *brow_rd, float *c)
{
    float rr[2];
    int k;
    ft__neutral_ch(c);
    for (k = 0; k < 2; k++) {
        float tot = m->eye_upper[k] + m->eye_lower[k];
        float tot0 = rest->eye_upper[k] + rest->eye_lower[k];
        float r = tot0 > 1e-4f ? tot / tot0 : 1.0f;
        /* The pixels when both frames have them: the eye's appearance
         * between the performer's open eye and its lid-covered template
         * (ft_face_eye_openness). It follows the lids where the shape's
         * lid points barely move. */
        float a = e && isfinite(e->mix[k]) ? e->mix[k] : ft_face_eye_openness(m, rest, k);
        if (e)
            e->a[k] = a;
        if (isfinite(a))
            r = 1.0f + (a < 1.0f && e ? e->gain[k] : FT__EYE_GAIN) * (a - 1.0f);
        rr[k] = 1.0f + gain * (r - 1.0f);
        if (e)
            e->closing[k] = 1.0f - rr[k];
    }
    if (e)
        ft__eye_couple_apply(e->couple, rr);
    if (e && (e->follow[0] || e->follow[1])) {
        float o0 = rr[0], o1 = rr[1];
        if (e->follow[0])
            rr[0] = o1;
        if (e->follow[1])
            rr[1] = o0;
    }
    for (k = 0; k < 2; k++) {
        float tot0 = rest->eye_upper[k] + rest->eye_lower[k];
        float u0 = fmaxf(rest->eye_upper[k], 1e-3f), a0 = 0.5f * rest->eye_width[k];
        float r = rr[k];
        if (!blink && r < 1.0f)
            r = 1.0f;
        if (r < 1.0f) {
            /* closing: both lids go to the corner line (as the rig does) */
            c[FT__C_EYE0 + k] = fmaxf(r, 0.0f);
            c[FT__C_LID0 + k] = fmaxf(r, 0.0f);
        } else {
            /* widening: the upper lid rises by the extra opening */
            c[FT__C_EYE0 + k] = 1.0f + (r - 1.0f) * tot0 / u0;
            c[FT__C_LID0 + k] = 1.0f;
        }
        {
            /* the mean of the cascade's brow points and the brow's
             * texture matched against rest (ft_face_brow_raise); the pixel
             * strip's darkness centroid, used before, inverts where a
             * deep-set eye's shadow lies in the strip (doc/bench-drive.md) */
            float db = m->brow[k] - rest->brow[k], bp = ft_face_brow_raise(m, rest, k);
            float w = brow_w ? brow_w[k] : 1.0f, pts, px;
            pts = a0 > 1e-3f ? FT__BROW_GAIN * gain * db / a0 : 0.0f;
            px = isfinite(bp) ? FT__BROW_PX_GAIN * gain * 2.0f * bp : NAN;
            c[FT__C_BROW0 + k] = isfinite(px) ? (w * pts + px) / (1.0f + w) : pts;
            if (brow_rd) {
                brow_rd[k] = pts;
                brow_rd[2 + k] = px;
            }
        }
    }
    if (rest->mouth_width > 1e-3f) {
        /* the lips' and chin's texture matched against rest's
         * (ft_face_mouth_opening) when both frames have it, else the
         * cascade's inner lips */
        float dm = ft_face_mouth_opening(m, rest);
        if (isfinite(dm))
            c[FT__C_MOPEN] = FT__MOUTH_PX_GAIN * gain * dm;
        else
            c[FT__C_MOPEN] = FT__MOUTH_GAIN * gain * (m->mouth_open - rest->mouth_open) /
                             rest->mouth_width;
        c[FT__C_MWIDTH] = gain * 2.0f * (m->mouth_width / rest->mouth_width - 1.0f);
    }
    c[FT__C_ROLL] = gain * (m->roll - rest->roll);
}

static void ft__ch_to_params(const float *c, ft_rig_params *p, float *roll)
{
    int k;
    ft_rig_params_neutral(p);
    for (k = 0; k < 2; k++) {
        p->eye_open[k] = c[FT__C_EYE0 + k];
        p->lower_lid[k] = c[FT__C_LID0 + k];
        p->brow_raise[k] = c[FT__C_BROW0 + k];
        p->brow_head[k] = c[FT__C_BROW0 + k] / 6.0f;
    }
    p->mouth_open = c[FT__C_MOPEN];
    p->mouth_width = c[FT__C_MWIDTH];
    if (p->mouth_open > 0.03f)
        p->teeth = 0.6f;
    {
        /* A soft dead zone: the fit's roll wanders by up to 1 degree on a
         * still head (bench_drive trace on val drivers), which would turn
         * the portrait's head (and re-render it) on every frame; below
         * 0.5 degrees nothing, from 2 degrees on the roll as measured. */
        float a = fabsf(c[FT__C_ROLL]);
        p->roll = c[FT__C_ROLL] * ft__smoothstep((a - FT__ROLL_DEAD) / (3.0f * FT__ROLL_DEAD));
    }
    ft_rig_params_clamp(p);
    if (roll)
        *roll = c[FT__C_ROLL];
}

void ft_driver_map(const ft_face_measure *m, const ft_face_measure *rest,
                   float gain, int blink, ft_rig_params *out, float *roll)
{
    float c[FT__NCH];
    if (!m || !rest || !out)
        return;
    ft__map_ch(m, rest, gain, blink, NULL, NULL, NULL, c);
    ft__ch_to_params(c, out, roll);
}


/* The performer's eye: how far a closing of the appearance reading
 * (ft_face_eye_openness) goes. That reading's range differs by performer
 * and eye (per unit of true opening 0.07-0.99 on the held-out training
 * drivers), so one gain closed some portraits' eyes too far and others'
 * hardly at all. Two measures set the closing gain (ft__eye_gain):
 * - the lids' shifts (ft__eye_lids_open) read the same closings at
 *   0.46-0.98 on those drivers: over the frames where the eye closes, the
 *   least-squares slope of the lids' closing on the appearance's, over
 *   FT__EYE_S0 (chosen on the held-out pairs: the drivers' median eye
 *   slope on the timeline about 1; 0.74, the lids' median slope, left it
 *   at 0.83), with FT__EYE_GAIN as a prior of weight FT__EYE_T0 (squared
 *   closing); it holds from the first closing on and does not assume that
 *   any closure was a shut eye (the bench's drivers close to 0.2 of the
 *   timeline and never shut);
 * - a blink: a closure (the run of readings from the first median of three
 *   consecutive ones under 1 - FT__EYE_EXC until the reading is back over
 *   halfway to rest, its depth the lowest such median) that stays under
 *   halfway for at most FT__EYE_BLINK_S (ft__eye_halfwidth) and closes at least FT__EYE_BLINK_DEEP of the deepest
 *   closure seen (a brief shallow dip of the reading is no blink; a slow
 *   full closure a little deeper than the blinks keeps them). Its depth is
 *   a shut eye: the gain is at least 1 / (1 - depth). The lids' bands are
 *   lost where the lids meet (their shift reads 0.25-0.3 of a blink of
 *   helen_trainset_2165528796_1), so without this a blinking performer's
 *   portrait did not shut its eyes.
 * Within FT__EYE_GMIN..FT__EYE_GMAX. */
#define FT__EYE_EXC 0.1f
/* An eye whose reading has formed no closure while the other eye has
 * completed FT__EYE_FOLLOW of them takes that eye's opening (ft__map_ch):
 * its reading does not follow its lids (held-out driver
 * helen_trainset_2066420581_1's image-left eye, a low-contrast sepia photo:
 * its lowest reading 0.91 where the other eye's is 0.64, slope 0.07 on the
 * timeline against 0.40). A performer who blinks completes closures with
 * both eyes; one who winks one eye repeatedly but never blinks the other
 * gets the wink on both. */
#define FT__EYE_FOLLOW 1
#define FT__EYE_GMIN 1.0f
/* The limit was 4; with the eye read as the mix of its appearance and
 * its lids (ft__eye_mix, drive8) in the appearance's units, an appearance
 * that sees the closing compressed needs more: held-out driver
 * helen_trainset_1124465440_1, whose appearance moves 0.09-0.12 per unit
 * of closing while its lids read 0.76-0.91, stopped at 4 (its eyes'
 * slope on the timeline 0.54; with 8, 0.77, r 0.855 -> 0.891), and a blink
 * read 0.25 deep (a rig's blink of the sample portrait to 0.7) closed the
 * portrait's eyes to 0.48 instead of shutting them. At 8 it held the
 * bench's under-closing drivers lfpw_trainset_image_0404 and 0762 only
 * once their slow closures no longer counted as blinks
 * (ft__eye_halfwidth; doc/bench-drive.md, drive9). */
#define FT__EYE_GMAX 8.0f

#define FT__EYE_S0 0.62
#define FT__EYE_T0 0.2
#define FT__EYE_BLINK_S 0.5
#define FT__EYE_BLINK_DEEP 0.8f
static float ft__eye_gain(const ft_driver *d, int k)
{
    double g = (d->eye_sxy[k] / FT__EYE_S0 + FT__EYE_GAIN * FT__EYE_T0) /
               (d->eye_sxx[k] + FT__EYE_T0);
    if (1.0f - d->eye_blink[k] >= FT__EYE_BLINK_DEEP * (1.0f - d->eye_closed[k]))
        g = fmax(g, 1.0 / fmax(1.0 - d->eye_blink[k], 1e-3));
    return ft__clampf((float)g, FT__EYE_GMIN, FT__EYE_GMAX);
}

/* A blink is deeper than the reading's own noise: at least
 * FT__EYE_BLINK_SNR times its sd at rest, estimated as the median of the
 * last FT__EYE_NW absolute second differences of three readings all
 * within FT__EYE_EXC of rest, over 1.65 (white noise of sd s: a second
 * difference of sd 2.45 s, median absolute 1.65 s; a smooth motion adds
 * little to it; 0, any closure, before there is one). On a still
 * held-out face whose reading jitters by sd 0.06
 * (helen_trainset_2257804450_1, a clip with a neutral timeline), dips of
 * 0.15-0.18 counted as blinks, set the closing gain to its limit and
 * shut the portrait's eyes by a third at rest (the eyes' sd 0.12;
 * doc/bench-drive.md, drive8); a real blink reads 10-60 times the noise. */
#define FT__EYE_BLINK_SNR 5.0f
static float ft__eye_noise(const ft_driver *d, int k)
{
    float v[FT__EYE_NW];
    int n = d->eye_nw[k] < FT__EYE_NW ? d->eye_nw[k] : FT__EYE_NW;
    if (n == 0)
        return 0.0f;
    memcpy(v, d->eye_d2[k], sizeof(float) * (size_t)n);
    qsort(v, (size_t)n, sizeof(float), ft__cmpf);
    return v[n / 2] / 1.65f;
}

/* How long a completed closure of eye k stayed under `half` (halfway
 * between rest and its lowest median): t, the time of the median back over
 * it, less the time of the earliest median of the run under it just
 * before; INFINITY where that run is longer than the kept medians. A
 * closure's duration is read at half its own depth, as the width of a
 * peak at half its height, so that it does not depend on the reading's
 * scale: measured from the first median under 1 - FT__EYE_EXC, as before,
 * a slow closure that a compressed reading sees only 0.1-0.14 deep
 * (held-out drivers lfpw_trainset_image_0762, helen_trainset_1124465440_1:
 * the bench's 1.6 s closures to 0.2) lay under that level for its lowest
 * 0.3 s alone, and counted as a blink (doc/bench-drive.md, drive9). */
static double ft__eye_halfwidth(const ft_driver *d, int k, float half, double t)
{
    int n = d->eye_nm[k] < FT__EYE_NM ? d->eye_nm[k] : FT__EYE_NM, i;
    double t0 = t;
    /* the newest median is the one back over half */
    for (i = 1; i < n; i++) {
        int j = (d->eye_nm[k] - 1 - i) % FT__EYE_NM;
        if (!(d->eye_med[k][j] <= half))
            return t - t0;
        t0 = d->eye_med_t[k][j];
    }
    return INFINITY;
}

/* eye_a: per eye the reading used (ft__map_ch); lids: the lids' opening
 * (ft__eye_lids_open, NAN where none) */
static void ft__eye_calib(ft_driver *d, const float *eye_a, const float *lids, double t)
{
    int k;
    for (k = 0; k < 2; k++) {
        float a = eye_a[k], *h = d->eye_hist[k], med, lo;
        if (!isfinite(a))
            continue;
        h[0] = h[1];
        h[1] = h[2];
        h[2] = a;
        if (d->eye_nh[k] < 3)
            d->eye_nh[k]++;
        if (d->eye_nh[k] < 3)
            continue;
        med = fmaxf(fminf(h[0], h[1]), fminf(fmaxf(h[0], h[1]), h[2]));
        if (fminf(fminf(h[0], h[1]), h[2]) >= 1.0f - FT__EYE_EXC)   /* about rest */
            d->eye_d2[k][d->eye_nw[k]++ % FT__EYE_NW] = fabsf(h[2] - 2.0f * h[1] + h[0]);
        if (a < 1.0f) {
            /* a closing eye: the lids' shifts against the appearance's
             * closing (ft__eye_gain) */
            float g = lids[k];
            if (isfinite(g)) {
                double x = 1.0 - a, y = 1.0 - g;
                d->eye_sxy[k] += x * y;
                d->eye_sxx[k] += x * x;
            }
        }
        d->eye_med[k][d->eye_nm[k] % FT__EYE_NM] = med;
        d->eye_med_t[k][d->eye_nm[k] % FT__EYE_NM] = t;
        d->eye_nm[k]++;
        if (med < 1.0f - FT__EYE_EXC && med < d->eye_run_low[k])
            d->eye_run_low[k] = med;
        lo = d->eye_run_low[k];
        if (isfinite(lo) && med > 1.0f - 0.5f * (1.0f - lo)) {
            /* back over halfway: the closure is complete; a brief one is a
             * blink, whose depth is the performer's shut eye */
            d->eye_ncl[k]++;
            if (!(d->eye_closed[k] <= lo))
                d->eye_closed[k] = lo;
            if (ft__eye_halfwidth(d, k, 1.0f - 0.5f * (1.0f - lo), t) <= FT__EYE_BLINK_S &&
                !(d->eye_blink[k] <= lo) &&
                1.0f - lo >= FT__EYE_BLINK_SNR * ft__eye_noise(d, k))
                d->eye_blink[k] = lo;
            d->eye_run_low[k] = INFINITY;
        }
    }
}

/* The brows: the brow points' raise and the brow texture's
 * (ft_face_brow_raise) are averaged where they agree. The points follow a
 * brow only as far as the shape fit sees it: on a fair brow under a fringe
 * (held-out driver afw_237815567_3, a blond child) the points stood still
 * or rose while the brows were lowered (r -0.33 against the timeline; the
 * texture 0.91-0.96), and their mean halved the brows' motion and added
 * that error (the driver's brows r 0.74, slope 0.41; doc/bench-drive.md,
 * drive8). The points' weight against the texture's 1 is their
 * correlation with it about rest over the calibrated frames (clamped to
 * 0..1), reached once the texture has moved by FT__BROW_MOVE (sum of
 * squared raises: about 25 frames of a 0.2 raise); before that 1 (the
 * plain mean). The texture reads the brow's own pixels, so it is the one
 * kept where they disagree. */
#define FT__BROW_MOVE 1.0
static float ft__brow_weight(const ft_driver *d, int k)
{
    return ft__agree_weight(&d->brow_agree[k], FT__BROW_MOVE);
}

static void ft__brow_calib(ft_driver *d, const float *br)
{
    int k;
    for (k = 0; k < 2; k++)
        ft__agree_add(&d->brow_agree[k], br[k], br[2 + k]);
}

/* The coupling factor of eye k (ft__eye_couple_apply): the least-squares
 * slope of the other eye's mapped closing on this eye's, over the
 * calibrated frames where both close by at least FT__COUPLE_MIN, with 1 as
 * a prior of weight FT__COUPLE_T (squared closing: the slope is about the
 * data's after a few frames of a closure), within 1..FT__COUPLE_MAX. Learned
 * from the closings the two eyes make together, so a performer whose eyes
 * read alike keeps 1 (an eye closed further than the other on purpose
 * stays so), and a wink, which the other eye does not share, teaches
 * nothing. On the held-out drivers whose held closure shut one eye only,
 * the other eye's closing was 0.3-0.8 of it (slopes 1.3-3.1). */
#define FT__COUPLE_T 0.1
#define FT__COUPLE_MAX 4.0f
static float ft__eye_couple(const ft_driver *d, int k)
{
    const ft__agree *a = &d->eye_pair;
    double f = (a->xy + FT__COUPLE_T) / ((k == 0 ? a->xx : a->yy) + FT__COUPLE_T);
    return ft__clampf((float)f, 1.0f, FT__COUPLE_MAX);
}

/* closing: per eye its own mapped closing (ft__eye_map) */
static void ft__couple_calib(ft_driver *d, const float *closing)
{
    if (closing[0] >= FT__COUPLE_MIN && closing[1] >= FT__COUPLE_MIN)
        ft__agree_add(&d->eye_pair, closing[0], closing[1]);
}

/* The eye's two closing readings, mixed by their noise. The appearance's
 * closing p = 1 - ft_face_eye_openness and the lids' l = 1 -
 * ft__eye_lids_open read the same closing at scales and with noise of
 * their own, and each fails on some performers where the other does not
 * (held-out TRAINING drivers, r against the timeline: the appearance
 * 0.62-0.72 on the small eyes of helen_trainset_1124465440_1, whose lids
 * read 0.99-1.00; the lids 0.30 and -0.15 on an eye each of
 * lfpw_trainset_image_0039 and afw_9545523490_2, whose appearance reads
 * 0.93-0.94; doc/bench-drive.md, drive8). As one factor seen by several
 * readings (p = f + e_p, l = s f + e_l, and the instrument z: the other
 * eye's p + l and this eye's lid landmarks' closing 1 - (upper + lower) /
 * rest's, whose errors are their own), the second moments about rest over
 * the calibrated frames give the lids' scale s = E[l z] / E[p z], the
 * factor's power E[p l] E[p z] / E[l z] and so each reading's noise; the
 * mix is the noise-weighted mean of p and l / s (in the appearance's
 * units, so the closing gain of ft__eye_gain applies to it as before), each
 * noise at least FT__MIX_FLOOR of its reading's power. It applies once the
 * appearance has closed by FT__MIX_MOVE (mix.h), fully from twice that, and
 * only while p, l and z all covary positively (else the appearance alone,
 * as before). */
#define FT__MIX_FLOOR 0.05
/* out: per eye the opening read (the appearance's where there is no mix);
 * lids: the lids' opening */
static void ft__eye_mix(ft_driver *d, const ft_face_measure *m, float *out, float *lids)
{
    float p[2], l[2], z[2];
    int k;
    for (k = 0; k < 2; k++) {
        float tot0 = d->rest.eye_upper[k] + d->rest.eye_lower[k];
        p[k] = 1.0f - ft_face_eye_openness(m, &d->rest, k);
        lids[k] = ft__eye_lids_open(m, &d->rest, k);
        l[k] = 1.0f - lids[k];
        z[k] = tot0 > 1e-4f ? 1.0f - (m->eye_upper[k] + m->eye_lower[k]) / tot0 : NAN;
    }
    for (k = 0; k < 2; k++) {
        float x;
        if (d->calibrated)
            ft__mix_add(&d->eye_mix[k], p[k], l[k], p[1 - k] + l[1 - k] + z[k]);
        x = ft__mix_read(&d->eye_mix[k], p[k], l[k], FT__MIX_MOVE, FT__MIX_FLOOR);
        out[k] = 1.0f - (isfinite(x) ? x : p[k]);
    }
}

static ft_status ft__driver_feed_impl(ft_driver *d, const ft_image *frame, double t,
                         ft_drive_result *out)
{
    ft_landmarks lm;
    ft_status st;
    float c[FT__NCH], dt, bw[2], br[4], el[2];
    ft__eye_map e;
    int found = 0, i;
    if (!d || !frame || !out || !isfinite(t))
        return FT_ERR_INVALID_ARG;
    if (d->started && !(t > d->t_prev))
        return FT_ERR_INVALID_ARG;
    dt = d->started ? (float)(t - d->t_prev) : 0.0f;
    memset(out, 0, sizeof *out);
    st = ft_tracker_next(d->trk, frame, &lm, &found);
    if (st != FT_OK)
        return st;
    if (found && (ft_face_measure_landmarks(&lm, &out->m) != FT_OK ||
                  ft_face_measure_eyes(frame, &lm, &out->m) != FT_OK))
        found = 0;
    d->started = 1;
    d->t_prev = t;
    d->frames++;
    if (found && d->have_good && !d->held &&
        ft__drive_rigid_change(&lm, &d->good) > FT__GLITCH) {
        /* a one-frame jump of the fit: hold the last pose for this frame
         * (the next frame is taken whatever it reads: a real jump costs one
         * frame) */
        d->held = 1;
        out->lm = d->good;
        ft__ch_to_params(d->last, &out->params, &out->roll);
        out->found = 1;
        out->calibrated = d->calibrated;
        return FT_OK;
    }
    d->held = 0;
    if (found) {
        if (!d->calibrated)
            ft__calib_add(d, &out->m);
        for (i = 0; i < 2; i++) {
            e.gain[i] = ft__eye_gain(d, i);
            e.follow[i] = d->eye_ncl[i] == 0 && d->eye_ncl[1 - i] >= FT__EYE_FOLLOW;
            e.couple[i] = ft__eye_couple(d, i);
        }
        for (i = 0; i < 2; i++)
            bw[i] = ft__brow_weight(d, i);
        ft__eye_mix(d, &out->m, e.mix, el);
        ft__map_ch(&out->m, &d->rest, d->o.gain, d->o.blink, &e, bw, br, c);
        if (d->calibrated) {
            ft__eye_calib(d, e.a, el, t);
            ft__couple_calib(d, e.closing);
            ft__brow_calib(d, br);
        }
        if (d->lost_since >= 0.0) {
            /* back from a loss: continue from the eased pose */
            for (i = 0; i < FT__NCH; i++) {
                d->f[i].x = d->last[i];
                d->f[i].dx = 0.0f;
            }
            d->lost_since = -1.0;
        }
        for (i = 0; i < FT__NCH; i++)
            d->last[i] = ft_one_euro_filter(&d->f[i], c[i], dt);
        out->lm = lm;
        d->good = lm;
        d->have_good = 1;
    } else {
        float w, n[FT__NCH];
        d->have_good = 0;
        d->lost++;
        if (d->lost_since < 0.0) {
            d->lost_since = t;
            memcpy(d->lost_from, d->last, sizeof d->last);
        }
        w = d->o.ease_s > 0.0f
                ? ft__smoothstep(((float)(t - d->lost_since) - d->o.hold_s) / d->o.ease_s)
                : ((float)(t - d->lost_since) >= d->o.hold_s ? 1.0f : 0.0f);
        ft__neutral_ch(n);
        for (i = 0; i < FT__NCH; i++)
            d->last[i] = d->lost_from[i] + w * (n[i] - d->lost_from[i]);
        memcpy(c, d->last, sizeof c);
    }
    ft__ch_to_params(d->last, &out->params, &out->roll);
    out->found = found;
    out->calibrated = d->calibrated;
    return FT_OK;
}

ft_status ft_driver_feed(ft_driver *d, const ft_image *frame, double t,
                         ft_drive_result *out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__driver_feed_impl(d, frame, t, out), seq);
}
