/* The drive module: face measurements, the One-Euro filter, the mapping,
 * the driver on frames rendered from the sample portrait, the lip-sync and
 * sound files. */
#define _DEFAULT_SOURCE
#include <sndfile.h>

#include <sys/wait.h>

#include "ft_test.h"
#include "av/av_decode.h"
#include "drive/eye_lids.h"
#include "drive/glitch.h"
#include "drive/mix.h"
#include "facetoon/driver.h"

#define SAMPLE FT_DATA_DIR "/astronaut.png"

/* A face-like set of 68 points: the model's mean shape scaled to iod ~ 60 px
 * and centred at (cx, cy). */
static void mean_face(ft_landmarks *lm, float cx, float cy, float scale)
{
    ft_shape_model *m = NULL;
    int i;
    assert_int_equal(ft_shape_model_load(NULL, &m), FT_OK);
    ft_shape_model_mean(m, lm);
    ft_shape_model_destroy(m);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        lm->pt[i].x = cx + scale * lm->pt[i].x;
        lm->pt[i].y = cy + scale * lm->pt[i].y;
    }
}

static void test_measure(void **state)
{
    ft_landmarks lm, rot;
    ft_face_measure a, b, c;
    float ang = 10.0f * 3.14159265f / 180.0f;
    int i;
    (void)state;
    mean_face(&lm, 200, 200, 150);
    assert_int_equal(ft_face_measure_landmarks(&lm, &a), FT_OK);
    assert_true(a.iod > 20.0f);
    assert_true(fabsf(a.roll) < 2.0f);
    assert_true(a.eye_upper[0] > 0.0f && a.eye_lower[0] > 0.0f);
    assert_true(a.brow[0] > a.eye_upper[0]);
    assert_true(a.mouth_width > 0.5f && a.mouth_width < 1.5f);
    /* the same face turned by 10 degrees clockwise on screen, twice the size */
    for (i = 0; i < FT_NLANDMARKS; i++) {
        float x = lm.pt[i].x - 200, y = lm.pt[i].y - 200;
        rot.pt[i].x = 300 + 2.0f * (x * cosf(ang) - y * sinf(ang));
        rot.pt[i].y = 300 + 2.0f * (x * sinf(ang) + y * cosf(ang));
    }
    assert_int_equal(ft_face_measure_landmarks(&rot, &b), FT_OK);
    assert_float_equal(b.roll - a.roll, 10.0f, 0.2f);
    assert_float_equal(b.iod, 2.0f * a.iod, 0.01f * a.iod);
    assert_float_equal(b.eye_upper[0], a.eye_upper[0], 1e-3f);
    assert_float_equal(b.brow[1], a.brow[1], 1e-3f);
    assert_float_equal(b.mouth_open, a.mouth_open, 1e-3f);
    /* lids shut: upper lid points onto the corner line; mouth opened */
    c.iod = 0;
    rot = lm;
    rot.pt[37].y = rot.pt[41].y;
    rot.pt[38].y = rot.pt[40].y;
    for (i = 0; i < 3; i++)
        rot.pt[65 + i].y += 0.2f * a.iod;
    assert_int_equal(ft_face_measure_landmarks(&rot, &c), FT_OK);
    assert_true(c.eye_upper[0] + c.eye_lower[0] < 0.05f * (a.eye_upper[0] + a.eye_lower[0]) + 1e-3f);
    assert_float_equal(c.mouth_open - a.mouth_open, 0.2f, 0.01f);
    /* degenerate and bad input */
    for (i = 0; i < FT_NLANDMARKS; i++)
        rot.pt[i] = lm.pt[0];
    assert_int_equal(ft_face_measure_landmarks(&rot, &c), FT_ERR_RANGE);
    rot.pt[3].x = NAN;
    assert_int_equal(ft_face_measure_landmarks(&rot, &c), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_face_measure_landmarks(NULL, &c), FT_ERR_INVALID_ARG);
}

static void test_one_euro(void **state)
{
    ft_one_euro f;
    double in_var = 0, out_var = 0;
    float y = 0;
    int i, reach = -1;
    unsigned seed = 12345;
    (void)state;
    /* at rest: noise of +-0.02 is cut to a fraction */
    ft_one_euro_init(&f, 1.5f, 0.7f, 1.0f);
    for (i = 0; i < 500; i++) {
        float n;
        seed = seed * 1103515245u + 12345u;
        n = ((float)((seed >> 8) & 0xffff) / 65535.0f - 0.5f) * 0.04f;
        y = ft_one_euro_filter(&f, 1.0f + n, 0.04f);
        if (i >= 100) {
            in_var += (double)n * n;
            out_var += (double)(y - 1.0f) * (y - 1.0f);
        }
    }
    assert_true(out_var < 0.25 * in_var);
    /* a blink (1 -> 0 step) is followed within two frames at 25 fps */
    ft_one_euro_reset(&f);
    for (i = 0; i < 20; i++)
        y = ft_one_euro_filter(&f, 1.0f, 0.04f);
    for (i = 0; i < 10; i++) {
        y = ft_one_euro_filter(&f, 0.0f, 0.04f);
        if (reach < 0 && y < 0.5f)
            reach = i;
    }
    assert_true(reach >= 0 && reach <= 1);
    /* min_cutoff 0 = no filtering */
    ft_one_euro_init(&f, 0.0f, 0.0f, 1.0f);
    (void)ft_one_euro_filter(&f, 3.0f, 0.04f);
    assert_float_equal(ft_one_euro_filter(&f, 7.0f, 0.04f), 7.0f, 1e-6f);
}

static void test_map(void **state)
{
    ft_face_measure rest, m;
    ft_rig_params p;
    float roll;
    (void)state;
    memset(&rest, 0, sizeof rest);
    rest.eye_upper[0] = rest.eye_upper[1] = 0.1f;
    rest.eye_lower[0] = rest.eye_lower[1] = 0.05f;
    rest.eye_width[0] = rest.eye_width[1] = 0.6f;
    rest.brow[0] = rest.brow[1] = 0.35f;
    rest.mouth_open = 0.02f;
    rest.mouth_width = 0.8f;
    m = rest;
    ft_driver_map(&m, &rest, 1.0f, 1, &p, &roll);
    assert_float_equal(p.eye_open[0], 1.0f, 1e-5f);
    assert_float_equal(p.mouth_open, 0.0f, 1e-5f);
    assert_float_equal(p.brow_raise[1], 0.0f, 1e-5f);
    /* left eye half shut, brows up by 0.3 a, mouth open 0.1 x width, roll 5
     * (the brows and the mouth measured at the calibration's x1.6 and x1.7 under-read) */
    m.eye_upper[0] = 0.025f;
    m.eye_lower[0] = 0.05f;
    m.brow[0] = m.brow[1] = 0.35f + 0.3f * 0.3f / 1.6f;
    m.mouth_open = 0.02f + 0.08f / 1.7f;
    m.roll = 5.0f;
    ft_driver_map(&m, &rest, 1.0f, 1, &p, &roll);
    assert_float_equal(p.eye_open[0], 0.5f, 1e-3f);
    assert_float_equal(p.lower_lid[0], 0.5f, 1e-3f);
    assert_float_equal(p.eye_open[1], 1.0f, 1e-5f);
    assert_float_equal(p.brow_raise[0], 0.3f, 1e-3f);
    assert_float_equal(p.mouth_open, 0.1f, 1e-3f);
    assert_float_equal(roll, 5.0f, 1e-4f);
    assert_float_equal(p.roll, 5.0f, 1e-4f);   /* the rig renders it */
    m.roll = 0.4f;                             /* a still head's wander: none */
    ft_driver_map(&m, &rest, 1.0f, 1, &p, &roll);
    assert_float_equal(p.roll, 0.0f, 1e-6f);
    assert_float_equal(roll, 0.4f, 1e-4f);
    m.roll = 5.0f;
    /* gain 2 doubles the motion; no blink keeps the eyes open */
    ft_driver_map(&m, &rest, 2.0f, 0, &p, &roll);
    assert_float_equal(p.mouth_open, 0.2f, 1e-3f);
    assert_float_equal(p.eye_open[0], 1.0f, 1e-5f);
    assert_float_equal(roll, 10.0f, 1e-4f);
}

/* The sample portrait (RGB), its fit, rig and animator, a frame to render
 * into, and the detector and model that found it: what a driver test
 * renders and feeds. */
typedef struct portrait {
    ft_image *img, *small, *frame;
    ft_detector *det;
    ft_shape_model *model;
    ft_animator *an;
} portrait;

static void portrait_open(portrait *q)
{
    ft_face *faces = NULL;
    ft_landmarks lm;
    ft_rig rig;
    int nf = 0;
    memset(q, 0, sizeof *q);
    assert_int_equal(ft_image_load(SAMPLE, NULL, &q->img), FT_OK);
    assert_int_equal(ft_image_convert(q->img, 3, &q->small), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &q->det), FT_OK);
    assert_int_equal(ft_shape_model_load(NULL, &q->model), FT_OK);
    assert_int_equal(ft_detect(q->det, q->small, NULL, &faces, &nf), FT_OK);
    assert_true(nf >= 1);
    assert_int_equal(ft_shape_fit(q->model, q->small, &faces[0].box, NULL, NULL, &lm), FT_OK);
    ft_faces_free(faces);
    assert_int_equal(ft_rig_from_landmarks(&lm, q->small->width, q->small->height, &rig), FT_OK);
    assert_int_equal(ft_animator_create(&rig, q->small->width, q->small->height, &q->an), FT_OK);
    assert_int_equal(ft_image_create(q->small->width, q->small->height, 3, &q->frame), FT_OK);
}

static void portrait_close(portrait *q)
{
    ft_animator_destroy(q->an);
    ft_image_destroy(q->frame);
    ft_image_destroy(q->small);
    ft_image_destroy(q->img);
    ft_detector_destroy(q->det);
    ft_shape_model_destroy(q->model);
}

/* A driver of the portrait's detector and model, calibrated on its first
 * 5 frames, its filter set to `smooth` (0: the mapped values as they
 * are). */
static ft_driver *portrait_driver(const portrait *q, float smooth)
{
    ft_driver_opts o;
    ft_driver *d = NULL;
    ft_driver_opts_init(&o);
    o.model = q->model;
    o.detector = q->det;
    o.calib_frames = 5;
    o.smooth = smooth;
    assert_int_equal(ft_driver_create(&o, &d), FT_OK);
    return d;
}

/* Frames of the sample portrait rendered with the rig: the driver must
 * read back the eye closing and the mouth opening they show. */
static void test_driver_frames(void **state)
{
    portrait q;
    ft_image *small, *frame;
    ft_animator *an;
    ft_driver *d = NULL;
    ft_driver_opts o;
    ft_drive_result r;
    int i;
    float eye_min = 9, mouth_max = -9, eye_rest = 0, mouth_rest = 1;
    (void)state;
    portrait_open(&q);
    small = q.small;
    frame = q.frame;
    an = q.an;
    ft_driver_opts_init(&o);
    o.model = q.model;
    o.detector = q.det;
    o.calib_frames = 5;
    assert_int_equal(ft_driver_create(&o, &d), FT_OK);
    /* 5 rest frames, then the eyes close and the mouth opens, then rest */
    for (i = 0; i < 16; i++) {
        ft_rig_params p;
        ft_rig_params_neutral(&p);
        if (i >= 7 && i < 11) {
            p.eye_open[0] = p.eye_open[1] = 0.05f;
            p.lower_lid[0] = p.lower_lid[1] = 0.05f;
            p.mouth_open = 0.25f;
            p.teeth = 0.6f;
        }
        assert_int_equal(ft_animator_render(an, small, &p, NULL, frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, frame, i * 0.04, &r), FT_OK);
        assert_true(r.found);
        if (i == 4) {
            assert_true(r.calibrated);
            eye_rest = r.params.eye_open[0];
            mouth_rest = r.params.mouth_open;
        }
        if (i >= 8 && i < 11) {
            eye_min = fminf(eye_min, 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]));
            mouth_max = fmaxf(mouth_max, r.params.mouth_open);
        }
    }
    assert_float_equal(eye_rest, 1.0f, 0.1f);
    assert_true(fabsf(mouth_rest) < 0.03f);
    assert_true(eye_min < 0.6f);
    assert_true(mouth_max > 0.08f);
    /* back at rest at the end */
    assert_true(r.params.eye_open[0] > 0.8f);
    assert_true(r.params.mouth_open < 0.05f);
    assert_int_equal(ft_driver_frames(d), 16);
    assert_int_equal(ft_driver_lost_frames(d), 0);
    /* time must increase */
    assert_int_equal(ft_driver_feed(d, frame, 0.1, &r), FT_ERR_INVALID_ARG);
    /* a frame without a face: lost, the pose is held then eases back */
    {
        ft_image *flat = NULL;
        ft_rig_params p;
        ft_driver_destroy(d);
        assert_int_equal(ft_driver_create(&o, &d), FT_OK);
        ft_rig_params_neutral(&p);
        p.mouth_open = 0.25f;
        for (i = 0; i < 5; i++) {
            assert_int_equal(ft_animator_render(an, small, i < 3 ? NULL : &p, NULL, frame),
                             FT_OK);
            assert_int_equal(ft_driver_feed(d, frame, i * 0.04, &r), FT_OK);
        }
        mouth_max = r.params.mouth_open;
        assert_true(mouth_max > 0.05f);
        assert_int_equal(ft_image_create(small->width, small->height, 3, &flat), FT_OK);
        memset(flat->data, 128, (size_t)flat->stride * flat->height);
        assert_int_equal(ft_driver_feed(d, flat, 0.24, &r), FT_OK);
        assert_false(r.found);
        assert_float_equal(r.params.mouth_open, mouth_max, 1e-4f);  /* held */
        assert_int_equal(ft_driver_feed(d, flat, 2.0, &r), FT_OK);
        assert_float_equal(r.params.mouth_open, 0.0f, 1e-4f);       /* eased back */
        assert_int_equal(ft_driver_lost_frames(d), 2);
        ft_image_destroy(flat);
    }
    ft_driver_destroy(d);
    portrait_close(&q);
}

/* The performer's closed eye (driver.c, ft__eye_calib): frames of the
 * sample portrait whose eyes close to 0.3 twice (as a performer whose
 * blink reads that little), at rest between. The first closure reads with
 * the default gain (0.47 here); once it is complete its depth is the
 * performer's closed eye, and the second, equal closure shuts the
 * portrait's eyes (0.01). A single frame with the eyes shut is no
 * closure: a closure after only that reads as a first one. */
static float drive_closures(ft_driver *d, ft_animator *an, const ft_image *small, ft_image *frame,
                            const int *seq, int n, float *first)
{
    ft_drive_result r;
    float lo = 9.0f;
    int i;
    *first = 9.0f;
    for (i = 0; i < n; i++) {
        ft_rig_params p;
        ft_rig_params_neutral(&p);
        if (seq[i] == 1) {
            p.eye_open[0] = p.eye_open[1] = 0.3f;
            p.lower_lid[0] = p.lower_lid[1] = 0.3f;
        } else if (seq[i] == 2) {
            p.eye_open[0] = p.eye_open[1] = 0.0f;
            p.lower_lid[0] = p.lower_lid[1] = 0.0f;
        }
        assert_int_equal(ft_animator_render(an, small, &p, NULL, frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, frame, i * 0.04, &r), FT_OK);
        assert_true(r.found);
        /* the lowest filtered eye of the first and of the last closure */
        if (seq[i] == 1 && i < n / 2)
            *first = fminf(*first, 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]));
        if (seq[i] == 1 && i >= n / 2)
            lo = fminf(lo, 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]));
    }
    return lo;
}

static void test_driver_eye_calib(void **state)
{
    /* 0 rest, 1 half-way, 2 shut */
    static const int twice[] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0,
                                0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0};
    static const int flick[] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 2, 0,
                                0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0};
    const int n = (int)(sizeof twice / sizeof twice[0]);
    portrait q;
    ft_image *small, *frame;
    ft_animator *an;
    ft_driver *d = NULL;
    float first, second;
    (void)state;
    portrait_open(&q);
    small = q.small;
    frame = q.frame;
    an = q.an;
    d = portrait_driver(&q, 0.0f);   /* the mapped values as they are */
    second = drive_closures(d, an, small, frame, twice, n, &first);
    /* the first closure only part-way (the default gain), the second shut */
    assert_true(first > 0.2f);
    assert_true(first < 0.9f);
    assert_true(second < 0.1f);
    ft_driver_destroy(d);
    /* a one-frame shut eye calibrates nothing */
    d = portrait_driver(&q, 0.0f);
    second = drive_closures(d, an, small, frame, flick, n, &first);
    ft_driver_destroy(d);
    assert_true(second < 0.1f);   /* the first closure is still complete */
    {
        static const int late[] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0,
                                   0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 0, 0};
        float f2, s2;
        d = portrait_driver(&q, 0.0f);
        s2 = drive_closures(d, an, small, frame, late, n, &f2);
        ft_driver_destroy(d);
        /* only the flick before it: the closure reads as a first one */
        assert_float_equal(s2, first, 0.05f);
    }
    portrait_close(&q);
}

/* An eye whose reading forms no closure while the other eye completes one
 * (driver.c, FT__EYE_FOLLOW: held-out helen_trainset_2066420581_1's
 * image-left eye barely reads its lids) takes the other eye's opening:
 * frames of the sample portrait where only the image-right eye closes to
 * 0.3. During that eye's first closure the other stays open; from its
 * second on, both close. Once the image-left eye has completed a closure
 * of its own (both eyes closing), a closing of the other eye alone stays a
 * wink. */
static void test_driver_eye_follow(void **state)
{
    /* per segment of 6 frames: 0 rest, 1 image-right eye at 0.3, 2 both */
    static const int seg[] = {0, 1, 0, 1, 0, 2, 0, 1, 0};
    const int nseg = (int)(sizeof seg / sizeof seg[0]);
    float lo0[9], lo1[9];
    portrait q;
    ft_driver *d = NULL;
    ft_drive_result r;
    int i, k, n = 0;
    (void)state;
    portrait_open(&q);
    d = portrait_driver(&q, 0.0f);
    for (k = 0; k < nseg; k++) {
        lo0[k] = lo1[k] = 9.0f;
        for (i = 0; i < 6; i++, n++) {
            ft_rig_params p;
            ft_rig_params_neutral(&p);
            if (seg[k] >= 1)
                p.eye_open[1] = p.lower_lid[1] = 0.3f;
            if (seg[k] == 2)
                p.eye_open[0] = p.lower_lid[0] = 0.3f;
            assert_int_equal(ft_animator_render(q.an, q.small, &p, NULL, q.frame), FT_OK);
            assert_int_equal(ft_driver_feed(d, q.frame, n * 0.04, &r), FT_OK);
            assert_true(r.found);
            lo0[k] = fminf(lo0[k], r.params.eye_open[0]);
            lo1[k] = fminf(lo1[k], r.params.eye_open[1]);
        }
    }
    ft_driver_destroy(d);
    portrait_close(&q);
    for (k = 0; k < nseg; k++)
        printf("segment %d (%d): eyes %.2f %.2f\n", k, seg[k], lo0[k], lo1[k]);
    assert_true(lo1[1] < 0.9f);    /* the first wink closes that eye ... */
    assert_true(lo0[1] > 0.85f);   /* ... and not the other */
    assert_true(lo1[3] < 0.3f);    /* the second: calibrated, */
    assert_true(lo0[3] < 0.5f);    /* and the other eye follows */
    assert_true(lo0[5] < 0.5f && lo1[5] < 0.5f);
    assert_true(lo1[7] < 0.3f);    /* after the left eye's own closure */
    assert_true(lo0[7] > 0.85f);   /* a wink stays a wink */
}

/* A blink is deeper than the reading's noise (driver.c, ft__eye_noise): a
 * performer whose eyes flutter at rest (the sample portrait rendered with
 * its eyes' opening drawn at random in 0.7..1 every frame, as a face whose
 * reading jitters) is not taken for a blinker: the flutter's dips, brief
 * and shallow, no longer set the closing gain to a shut eye, so the
 * portrait's eyes flutter less than the performer's (they closed 1.7 times
 * as far), and real blinks (shut for three frames) still shut the
 * portrait's eyes from the second on. */
static float noise(unsigned *st);
static void test_driver_eye_flutter(void **state)
{
    portrait q;
    ft_driver *d;
    ft_drive_result r;
    unsigned st = 11;
    double sum_in = 0.0, sum_out = 0.0;
    float blink = 9.0f;
    int i;
    (void)state;
    portrait_open(&q);
    d = portrait_driver(&q, 0.0f);
    for (i = 0; i < 120; i++) {
        ft_rig_params p;
        float e = i < 5 ? 1.0f : 0.85f + 0.15f * noise(&st);
        if (i >= 100)   /* two blinks: the first sets the gain, the second shuts */
            e = (i >= 100 && i < 103) || (i >= 110 && i < 113) ? 0.0f : 1.0f;
        ft_rig_params_neutral(&p);
        p.eye_open[0] = p.eye_open[1] = p.lower_lid[0] = p.lower_lid[1] = e;
        assert_int_equal(ft_animator_render(q.an, q.small, &p, NULL, q.frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, q.frame, i * 0.04, &r), FT_OK);
        assert_true(r.found);
        if (i >= 60 && i < 100) {
            sum_in += 1.0f - e;
            sum_out += 1.0f - 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]);
        }
        if (i >= 110)
            blink = fminf(blink, 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]));
    }
    ft_driver_destroy(d);
    portrait_close(&q);
    printf("flutter: performer closing %.3f, portrait %.3f; blink %.2f\n", sum_in / 40,
           sum_out / 40, blink);
    assert_true(sum_out < sum_in);   /* 0.08 against 0.17; 0.29 with any dip a blink */
    assert_true(blink < 0.1f);
}

/* Two slow closings of both eyes fed to d from frame *n on: each 1 ->
 * 1 - depth -> 1 over 30 frames (1.2 s at 25 fps), then 6 at rest; lo[c]:
 * the lowest mean driven eye opening of closing c. */
static void slow_closures(portrait *q, ft_driver *d, float depth, int *n, float lo[2])
{
    ft_drive_result r;
    int c, i;
    for (c = 0; c < 2; c++) {
        lo[c] = 9.0f;
        for (i = 0; i < 36; i++, (*n)++) {
            ft_rig_params p;
            float e = i < 30 ? 1.0f - depth * sinf(3.14159265f * (float)i / 30.0f) : 1.0f;
            ft_rig_params_neutral(&p);
            p.eye_open[0] = p.eye_open[1] = p.lower_lid[0] = p.lower_lid[1] = e;
            assert_int_equal(ft_animator_render(q->an, q->small, &p, NULL, q->frame), FT_OK);
            assert_int_equal(ft_driver_feed(d, q->frame, *n * 0.04, &r), FT_OK);
            assert_true(r.found);
            lo[c] = fminf(lo[c], 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]));
        }
    }
}

/* A slow closing is no blink (driver.c, ft__eye_gain): frames of the
 * sample portrait whose eyes close to 0.3 over 0.6 s and open again, twice
 * (as the bench's drivers, whose timeline never shuts the eyes). The
 * second closure reads about as deep as the rig's 0.3, scaled by the lids'
 * shifts, not shut (the deepest closure used to map to a shut eye); the
 * same closures done as blinks (0.24 s, test_driver_eye_calib) shut it. */
static void test_driver_eye_squint(void **state)
{
    portrait q;
    ft_driver *d = NULL;
    ft_drive_result r;
    float lo[2];
    int i, n = 0;
    (void)state;
    portrait_open(&q);
    d = portrait_driver(&q, 0.0f);
    for (i = 0; i < 6; i++, n++) {
        assert_int_equal(ft_animator_render(q.an, q.small, NULL, NULL, q.frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, q.frame, n * 0.04, &r), FT_OK);
    }
    slow_closures(&q, d, 0.7f, &n, lo);
    ft_driver_destroy(d);
    portrait_close(&q);
    printf("slow closures to 0.3: %.2f, %.2f\n", lo[0], lo[1]);
    assert_true(lo[1] > 0.1f);   /* not shut */
    assert_true(lo[1] < 0.6f);   /* but closed */
}

/* A slow closure that the eye's reading sees only shallowly is no blink
 * (driver.c, ft__eye_halfwidth): held-out drivers whose reading is
 * compressed (lfpw_trainset_image_0762: the bench's 1.6 s closures to 0.2
 * read 0.12-0.14 deep) lay under 1 - FT__EYE_EXC for the closures' lowest
 * 0.3 s alone, and that counted as a blink, whose depth set the closing
 * gain to a shut eye: the portrait's eyes would shut on a closure that
 * only narrows them. Frames of the sample portrait whose eyes close to
 * `depth` and open again over 40 frames (1.6 s: a linear fall and rise
 * with 0.24 s at the bottom, as the bench's timeline), three times; the
 * lowest mean driven eye of the last closure. */
static float shallow_closures(float depth)
{
    portrait q;
    ft_driver *d;
    ft_drive_result r;
    float lo = 9.0f;
    int i, n = 0;
    portrait_open(&q);
    d = portrait_driver(&q, 0.0f);
    for (i = 0; i < 10 + 3 * 40; i++, n++) {
        ft_rig_params p;
        int j = (i - 10) % 40;
        float e = 1.0f;
        if (i >= 10) {
            float x = j < 17 ? (float)j / 17.0f : (j < 23 ? 1.0f : (float)(40 - j) / 17.0f);
            e = 1.0f - (1.0f - depth) * x;
        }
        ft_rig_params_neutral(&p);
        p.eye_open[0] = p.eye_open[1] = p.lower_lid[0] = p.lower_lid[1] = e;
        assert_int_equal(ft_animator_render(q.an, q.small, &p, NULL, q.frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, q.frame, n * 0.04, &r), FT_OK);
        assert_true(r.found);
        if (i >= 10 + 2 * 40)
            lo = fminf(lo, 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]));
    }
    ft_driver_destroy(d);
    portrait_close(&q);
    return lo;
}

static void test_driver_eye_shallow(void **state)
{
    float lo75, lo70;
    (void)state;
    lo75 = shallow_closures(0.75f);
    lo70 = shallow_closures(0.7f);
    printf("slow closures to 0.75, 0.70: portrait %.3f, %.3f\n", lo75, lo70);
    /* narrowed, not shut: no further than the performer (0.88, 0.82;
     * with the closure's duration from its first median under 0.9, as
     * before, 0.56 and 0.69) */
    assert_true(lo75 > 0.75f && lo75 < 0.97f);
    assert_true(lo70 > 0.7f && lo70 < 0.97f);
}

/* A blink that the eye's reading sees shallowly still shuts the portrait's
 * eyes (driver.c, FT__EYE_GMAX): frames of the sample portrait whose eyes
 * blink to `depth` (3 frames) three times, 0.6 s apart; the lowest mean
 * driven eye of the last blink. */
static float shallow_blinks(float depth)
{
    portrait q;
    ft_driver *d;
    ft_drive_result r;
    float lo = 9.0f;
    int i;
    portrait_open(&q);
    d = portrait_driver(&q, 0.0f);
    for (i = 0; i < 10 + 3 * 15; i++) {
        ft_rig_params p;
        float e = i >= 10 && (i - 10) % 15 < 3 ? depth : 1.0f;
        ft_rig_params_neutral(&p);
        p.eye_open[0] = p.eye_open[1] = p.lower_lid[0] = p.lower_lid[1] = e;
        assert_int_equal(ft_animator_render(q.an, q.small, &p, NULL, q.frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, q.frame, i * 0.04, &r), FT_OK);
        assert_true(r.found);
        if (i >= 10 + 2 * 15)
            lo = fminf(lo, 0.5f * (r.params.eye_open[0] + r.params.eye_open[1]));
    }
    ft_driver_destroy(d);
    portrait_close(&q);
    return lo;
}

static void test_driver_eye_shallow_blink(void **state)
{
    float lo70, lo60;
    (void)state;
    lo70 = shallow_blinks(0.7f);
    lo60 = shallow_blinks(0.6f);
    printf("blinks to 0.70, 0.60: portrait %.3f, %.3f\n", lo70, lo60);
    /* shut (0.03, 0.00; with the gain's former limit 4, 0.48 and 0.28) */
    assert_true(lo70 < 0.2f);
    assert_true(lo60 < 0.1f);
}

/* A performer who has blinked and then shuts the eyes slowly (1 -> 0 -> 1
 * over 1.2 s), twice: both slow closures shut the portrait's eyes. (On the
 * sample the lids' gain alone does it; where the lids' reading is lost as
 * they meet, the blinks' depth does, also after a slow closure a little
 * deeper than them, FT__EYE_BLINK_DEEP: doc/bench-drive.md, drive7.) */
static void test_driver_eye_slow_shut(void **state)
{
    portrait q;
    ft_driver *d = NULL;
    ft_drive_result r;
    float lo[2];
    int i, n = 0;
    (void)state;
    portrait_open(&q);
    d = portrait_driver(&q, 0.0f);
    for (i = 0; i < 36; i++, n++) {
        /* rest, then two blinks (4 frames at 0.1, 0.16 s) */
        ft_rig_params p;
        ft_rig_params_neutral(&p);
        if ((i >= 8 && i < 12) || (i >= 22 && i < 26))
            p.eye_open[0] = p.eye_open[1] = p.lower_lid[0] = p.lower_lid[1] = 0.1f;
        assert_int_equal(ft_animator_render(q.an, q.small, &p, NULL, q.frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, q.frame, n * 0.04, &r), FT_OK);
    }
    slow_closures(&q, d, 1.0f, &n, lo);
    ft_driver_destroy(d);
    portrait_close(&q);
    printf("slow full closures after blinks: %.2f, %.2f\n", lo[0], lo[1]);
    assert_true(lo[0] < 0.1f);
    assert_true(lo[1] < 0.1f);
}

/* The eyes close together (driver.c, ft__eye_couple_apply): a performer
 * who has not blinked holds the eyes shut for 0.9 s, one eye's closing
 * read at half the other's (frames of the sample portrait with the
 * image-left eye shut and the other at 0.5, as a driver whose reading of
 * one eye is compressed: bench/drive/held_closure.sh). The portrait's
 * shallower eye follows the shut one (it stayed at the performer's half
 * before: 0.65, the shut eye 0.11). After it, a wink of the image-left eye
 * alone leaves the other open: the coupling is learned from the closings
 * both eyes make, and a wink's other eye does not close. */
static void test_driver_eye_held_couple(void **state)
{
    portrait q;
    ft_driver *d;
    ft_drive_result r;
    float held[2] = {0.0f, 0.0f}, wink[2] = {9.0f, 9.0f};
    int i, nh = 0;
    (void)state;
    portrait_open(&q);
    d = portrait_driver(&q, 0.0f);
    for (i = 0; i < 70; i++) {
        ft_rig_params p;
        int k;
        ft_rig_params_neutral(&p);
        if (i >= 8 && i < 31) {            /* held: 23 frames, 0.92 s */
            p.eye_open[0] = p.lower_lid[0] = 0.0f;
            p.eye_open[1] = p.lower_lid[1] = 0.5f;
        }
        if (i >= 50 && i < 54)             /* a wink of the image-left eye */
            p.eye_open[0] = p.lower_lid[0] = 0.0f;
        assert_int_equal(ft_animator_render(q.an, q.small, &p, NULL, q.frame), FT_OK);
        assert_int_equal(ft_driver_feed(d, q.frame, i * 0.04, &r), FT_OK);
        assert_true(r.found);
        if (i >= 16 && i < 31) {           /* the held closure's second half */
            for (k = 0; k < 2; k++)
                held[k] += r.params.eye_open[k];
            nh++;
        }
        if (i >= 50 && i < 56)
            for (k = 0; k < 2; k++)
                wink[k] = fminf(wink[k], r.params.eye_open[k]);
    }
    ft_driver_destroy(d);
    portrait_close(&q);
    printf("held shut / at 0.5: portrait %.3f %.3f; wink: %.3f %.3f\n", held[0] / nh,
           held[1] / nh, wink[0], wink[1]);
    assert_true(held[0] / nh < 0.2f);
    assert_true(held[1] / nh < 0.25f);   /* follows the shut eye (0.65 before) */
    assert_true(wink[0] < 0.3f);
    assert_true(wink[1] > 0.85f);        /* a wink stays a wink */
}

/* The lids' opening (eye_lids.c): in a patch with an upper lid band (a
 * dark lash line over lighter skin) and a lower one, the upper band moved
 * down by u rows and the lower up by l rows read 1 - (u + l) / (the lids'
 * distance in rows); rest reads 1; a flat rest NAN. */
static void test_eye_lids(void **state)
{
    ft_face_measure rest, m;
    const int W = FT_EYE_PATCH_W, H = FT_EYE_PATCH_H;
    int i, j;
    (void)state;
    memset(&rest, 0, sizeof rest);
    /* an eye 0.6 iod wide, lids 0.12 above and 0.06 below the corner line:
     * window rows 12 - 0.12 / 0.72 * 24 = 8 and 12 + 2 = 14 (patch rows
     * 9 and 15): 6 rows apart */
    rest.eye_width[0] = rest.eye_width[1] = 0.6f;
    rest.eye_upper[0] = rest.eye_upper[1] = 0.12f;
    rest.eye_lower[0] = rest.eye_lower[1] = 0.06f;
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++) {
            float v = 20.0f * sinf(0.9f * (float)j) + 3.0f * (float)(i % 3);   /* skin */
            if (j == 9)
                v = -80.0f;   /* the upper lash line */
            else if (j == 8)
                v = -30.0f;
            else if (j == 15)
                v = -50.0f;   /* the lower lid's */
            else if (j > 9 && j < 15)
                v = 60.0f;    /* the eye between */
            rest.eye_patch[0][j * W + i] = v;
        }
    assert_float_equal(ft__eye_lids_open(&rest, &rest, 0), 1.0f, 0.02f);
    /* the upper band 3 rows down, the lower 1 up (the aperture's rows
     * between them, the skin outside as it was) */
    m = rest;
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++) {
            float v;
            if (j >= 5 && j <= 13)
                v = rest.eye_patch[0][(j - 3) * W + i];   /* rows 2..10 moved down 3 */
            else if (j >= 14 && j <= 19)
                v = rest.eye_patch[0][(j + 1) * W + i];   /* rows 15..20 moved up 1 */
            else
                v = rest.eye_patch[0][j * W + i];
            m.eye_patch[0][j * W + i] = v;
        }
    assert_float_equal(ft__eye_lids_open(&m, &rest, 0), 1.0f - 4.0f / 6.0f, 0.05f);
    /* a flat rest says nothing */
    assert_true(isnan(ft__eye_lids_open(&m, &rest, 1)));
    assert_true(isnan(ft__eye_lids_open(&m, &rest, 2)));
}

/* A reproducible noise in -1..1 (a linear congruential generator). */
static float noise(unsigned *st)
{
    *st = *st * 1664525u + 1013904223u;
    return (float)(*st >> 8) / (float)(1u << 23) - 1.0f;
}

static double corr(const float *a, const float *b, int n)
{
    double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;
    int i;
    for (i = 0; i < n; i++) {
        ma += a[i] / n;
        mb += b[i] / n;
    }
    for (i = 0; i < n; i++) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return sab / sqrt(saa * sbb);
}

/* Two closing readings of one motion (mix.c): p = f + e_p, l = 2 f + e_l,
 * the instrument z = f + e_z. Where p is the noisy one (as an eye's
 * appearance on a small eye), the mix follows l / 2 and beats p; where l
 * is (as lids that are lost), it stays about as good as p; before the motion, or with
 * an instrument that moves against them, there is no mix (NAN). */
static void test_eye_mix(void **state)
{
    enum { N = 200 };
    float f[N], p[N], l[N], z[N], x[N];
    unsigned st = 7;
    int c, i;
    (void)state;
    for (c = 0; c < 2; c++) {
        ft__mix a;
        float np = c == 0 ? 0.45f : 0.02f, nl = c == 0 ? 0.04f : 0.9f;
        memset(&a, 0, sizeof a);
        for (i = 0; i < N; i++) {
            f[i] = 0.4f * (1.0f - cosf(0.15f * (float)i));   /* 0..0.8 */
            p[i] = f[i] + np * noise(&st);
            l[i] = 2.0f * f[i] + nl * noise(&st);
            z[i] = f[i] + 0.3f * noise(&st);
            if (i == 0) /* no motion yet */
                assert_true(isnan(ft__mix_read(&a, p[i], l[i], 0.5, 0.05)));
            ft__mix_add(&a, p[i], l[i], z[i]);
        }
        for (i = 0; i < N; i++)
            x[i] = ft__mix_read(&a, p[i], l[i], 0.5, 0.05);
        for (i = 0; i < N; i++)
            assert_false(isnan(x[i]));
        if (c == 0) {
            assert_true(corr(f, p, N) < 0.85);
            assert_true(corr(f, x, N) > 0.98);
        } else {
            assert_true(corr(f, p, N) > 0.99);
            assert_true(corr(f, l, N) < 0.85);
            /* 0.999 -> 0.991 here: each noise is at least 0.05 of its
             * reading's power, so a clean p is not trusted alone */
            assert_true(corr(f, x, N) > corr(f, p, N) - 0.01);
        }
    }
    {
        /* an instrument against them: no mix */
        ft__mix a;
        memset(&a, 0, sizeof a);
        for (i = 0; i < N; i++)
            ft__mix_add(&a, f[i], 2.0f * f[i], -f[i]);
        assert_true(isnan(ft__mix_read(&a, 0.5f, 1.0f, 0.5, 0.05)));
    }
}

/* An appearance that sees the closing compressed (p = 0.12 f, as held-out
 * helen_trainset_1124465440_1's eyes) beside lids that read it (l = 0.8 f)
 * is read as their mix from its first closure on (mix.h, FT__MIX_MOVE):
 * within the first closure (40 frames, f up to 0.8; the appearance alone
 * before the mix) the mix is there before the eye has reopened, and the
 * closure reads closer to f than by p alone. With the former move 0.5 the
 * appearance had not moved enough in the whole closure. */
static void test_eye_mix_first_closure(void **state)
{
    enum { N = 40 };
    float f[N], p[N], x[N];
    unsigned st = 5;
    ft__mix a;
    int i, first = -1;
    (void)state;
    memset(&a, 0, sizeof a);
    for (i = 0; i < N; i++) {
        float l, z;
        f[i] = 0.4f * (1.0f - cosf(6.2831853f * (float)i / (float)N));
        p[i] = 0.12f * f[i] + 0.04f * noise(&st);
        l = 0.8f * f[i] + 0.03f * noise(&st);
        z = f[i] + 0.1f * noise(&st);
        ft__mix_add(&a, p[i], l, z);
        x[i] = ft__mix_read(&a, p[i], l, FT__MIX_MOVE, 0.05);
        if (first < 0 && isfinite(x[i]))
            first = i;
        if (!isfinite(x[i]))
            x[i] = p[i];
    }
    printf("first closure: mixed from frame %d of %d; r %.3f, appearance %.3f\n", first, N,
           corr(f, x, N), corr(f, p, N));
    assert_true(first >= 0 && first < 3 * N / 4);
    assert_true(corr(f, x, N) > corr(f, p, N) + 0.02);
}

/* The brows' two readings (mix.c, ft__agree): points that follow the
 * texture weigh about as much as it; points that stand still or move
 * against it weigh nothing; before the texture has moved, 1 (the mean). */
static void test_brow_agree(void **state)
{
    ft__agree a, b, c;
    unsigned st = 3;
    int i;
    (void)state;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    memset(&c, 0, sizeof c);
    assert_float_equal(ft__agree_weight(&a, 1.0), 1.0f, 1e-6f);
    for (i = 0; i < 100; i++) {
        float y = 0.4f * sinf(0.2f * (float)i);
        ft__agree_add(&a, 0.8f * y + 0.02f * noise(&st), y);
        ft__agree_add(&b, -0.3f * y + 0.02f * noise(&st), y);
        ft__agree_add(&c, 0.02f * noise(&st), y);
        ft__agree_add(&c, NAN, y);   /* no reading: skipped */
        if (i == 1)   /* barely moved: still about the mean */
            assert_true(ft__agree_weight(&b, 1.0) > 0.9f);
    }
    assert_true(ft__agree_weight(&a, 1.0) > 0.95f);
    assert_float_equal(ft__agree_weight(&b, 1.0), 0.0f, 1e-6f);
    assert_true(ft__agree_weight(&c, 1.0) < 0.3f);
}

/* The driver's check of a fit that jumps (ft__drive_rigid_change, which
 * FT__GLITCH 0.04 in driver.c thresholds): the head moving in the image
 * plane (shift, turn, scale) and every expression (lids shut, mouth wide
 * open, brows up) read near 0; a fit whose nose slid off the eyes by 0.15 of
 * their distance, or whose eyes are squeezed together, reads above 0.04. */
static void test_driver_glitch(void **state)
{
    ft_landmarks a, b;
    float iod;
    int i;
    (void)state;
    mean_face(&a, 200, 180, 120.0f);
    iod = a.pt[45].x - a.pt[36].x;
    assert_true(iod > 20);
    assert_float_equal(ft__drive_rigid_change(&a, &a), 0.0f, 1e-6f);
    /* head motion: turned 25 degrees, 1.3x larger, moved */
    {
        const float c = cosf(0.436f), s = sinf(0.436f);
        for (i = 0; i < FT_NLANDMARKS; i++) {
            float x = a.pt[i].x - 200, y = a.pt[i].y - 180;
            b.pt[i].x = 1.3f * (c * x - s * y) + 260;
            b.pt[i].y = 1.3f * (s * x + c * y) + 150;
        }
        assert_true(ft__drive_rigid_change(&b, &a) < 0.001f);
        assert_true(ft__drive_rigid_change(&a, &b) < 0.001f);
    }
    /* expression: lids shut, mouth open by half the iod, brows raised */
    b = a;
    for (i = 37; i <= 47; i++)
        if (i != 39 && i != 42 && i != 45)
            b.pt[i].y = 0.5f * (a.pt[i < 42 ? 36 : 42].y + a.pt[i < 42 ? 39 : 45].y);
    for (i = 17; i <= 26; i++)
        b.pt[i].y -= 0.15f * iod;
    for (i = 5; i <= 11; i++)
        b.pt[i].y += 0.5f * iod;
    for (i = 55; i <= 59; i++)
        b.pt[i].y += 0.5f * iod;
    assert_true(ft__drive_rigid_change(&b, &a) < 0.001f);
    /* a jump: the nose slid sideways, or the eyes squeezed */
    b = a;
    for (i = 27; i <= 35; i++)
        b.pt[i].x += 0.15f * iod;
    assert_true(ft__drive_rigid_change(&b, &a) > 0.04f);
    b = a;
    for (i = 36; i <= 47; i++)
        b.pt[i].x = 200 + 0.6f * (a.pt[i].x - 200);
    assert_true(ft__drive_rigid_change(&b, &a) > 0.04f);
    /* degenerate */
    memset(&b, 0, sizeof b);
    assert_true(isinf(ft__drive_rigid_change(&a, &b)));
    assert_true(isinf(ft__drive_rigid_change(&b, &a)));
}

/* The eye's openness against a rest template: 1 for the rest patch, 0 for
 * its aperture covered by the lid skin above it (or by a lid of another
 * level than that skin), linear between, NAN for a flat rest. */
static void test_eye_openness(void **state)
{
    ft_face_measure rest, m;
    const int W = FT_EYE_PATCH_W, H = FT_EYE_PATCH_H;   /* the window from (1, 1) */
    int i, j, k;
    (void)state;
    memset(&rest, 0, sizeof rest);
    /* an eye 0.6 iod wide, lids 0.12 above and 0.06 below the corner line:
     * window rows 12 - 0.12 / 0.72 * 24 = 8 and 12 + 2 = 14, patch rows 9
     * and 15; the aperture's middle columns (window 5..15) dark */
    for (k = 0; k < 2; k++) {
        rest.eye_width[k] = 0.6f;
        rest.eye_upper[k] = 0.12f;
        rest.eye_lower[k] = 0.06f;
        for (j = 0; j < H; j++)
            for (i = 0; i < W; i++)
                rest.eye_patch[k][j * W + i] =
                    (j >= 9 && j <= 15) ? ((i - 11) * (i - 11) < 9 ? -60.0f : 40.0f) : 10.0f;
    }
    assert_float_equal(ft_face_eye_openness(&rest, &rest, 0), 1.0f, 1e-5f);
    m = rest;
    for (j = 8; j <= 16; j++)
        for (i = 0; i < W; i++)
            m.eye_patch[0][j * W + i] = 10.0f;   /* the lid skin over the aperture */
    assert_float_equal(ft_face_eye_openness(&m, &rest, 0), 0.0f, 1e-5f);
    assert_float_equal(ft_face_eye_openness(&m, &rest, 1), 1.0f, 1e-5f);
    /* a deep-set eye: the rows above the lid lie in the crease's shadow and
     * the closed lid is brighter than them (val 0133): still closed */
    for (j = 8; j <= 16; j++)
        for (i = 0; i < W; i++)
            m.eye_patch[0][j * W + i] = 35.0f;
    assert_float_equal(ft_face_eye_openness(&m, &rest, 0), 0.0f, 1e-5f);
    for (j = 8; j <= 16; j++)
        for (i = 0; i < W; i++)
            m.eye_patch[0][j * W + i] = 10.0f;
    for (j = 0; j < H * W; j++)
        m.eye_patch[0][j] = 0.5f * (m.eye_patch[0][j] + rest.eye_patch[0][j]);
    assert_float_equal(ft_face_eye_openness(&m, &rest, 0), 0.5f, 1e-5f);
    /* the frame's patch one point off (the corners jittered): found */
    m = rest;
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++)
            m.eye_patch[0][j * W + i] =
                rest.eye_patch[0][(j > 0 ? j - 1 : 0) * W + (i + 1 < W ? i + 1 : i)];
    assert_float_equal(ft_face_eye_openness(&m, &rest, 0), 1.0f, 1e-5f);
    /* a flat rest (not measured) says nothing */
    for (j = 0; j < H * W; j++)
        rest.eye_patch[1][j] = 0.0f;
    assert_true(isnan(ft_face_eye_openness(&m, &rest, 1)));
    assert_true(isnan(ft_face_eye_openness(&m, &rest, 2)));
}

/* The mouth's opening against a rest template: the lower face's texture
 * moved down by k rows and the upper lip's up by u rows read (k + u) rows
 * of 2.1 / (H - 1) corner distances; rest itself reads 0, and so does the
 * whole patch moved down; a flat rest NAN. */
static void test_mouth_opening(void **state)
{
    ft_face_measure rest, m;
    const int W = FT_MOUTH_PATCH_W, H = FT_MOUTH_PATCH_H;
    const float step = 2.1f / (float)(H - 1);
    int i, j;
    (void)state;
    memset(&rest, 0, sizeof rest);
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++)   /* a texture that no shift maps onto itself */
            rest.mouth_patch[j * W + i] = 100.0f + 40.0f * sinf(0.7f * (float)j + 0.3f * (float)i) +
                                          25.0f * cosf(0.23f * (float)(j * j) / 7.0f);
    /* the corner distance at rest = the patch's unit (0.85 iod): readings
     * in patch units (with 0, every reading is NAN, which
     * assert_float_equal does not catch) */
    rest.mouth_width = 0.85f;
    assert_false(isnan(ft_face_mouth_opening(&rest, &rest)));
    assert_float_equal(ft_face_mouth_opening(&rest, &rest), 0.0f, 1e-4f);
    /* rows below the lip line (row 0.6 / step = 19.4) moved down by 6 rows,
     * rows above it up by 2 */
    m = rest;
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++)
            m.mouth_patch[j * W + i] = rest.mouth_patch[(j >= 20 ? j - 6 : j + 2) * W + i];
    assert_false(isnan(ft_face_mouth_opening(&m, &rest)));
    assert_float_equal(ft_face_mouth_opening(&m, &rest), 8.0f * step, 0.5f * step);
    /* a closed mouth whose patch was read 6 rows too high (the cascade's
     * mouth points jumped up by 0.07 iod: val 0123's driver, brows
     * lowered): every row's texture lies 6 rows down, both bands alike,
     * and the opening is 0, not "no match" */
    m = rest;
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++)
            m.mouth_patch[j * W + i] = rest.mouth_patch[(j >= 6 ? j - 6 : 0) * W + i];
    assert_false(isnan(ft_face_mouth_opening(&m, &rest)));
    assert_float_equal(ft_face_mouth_opening(&m, &rest), 0.0f, 0.5f * step);
    memset(rest.mouth_patch, 0, sizeof rest.mouth_patch);
    assert_true(isnan(ft_face_mouth_opening(&m, &rest)));
}

/* rest := a mouth patch of lip texture (no two rows alike), corner
 * distance 0.85 */
static void mouth_rest_texture(ft_face_measure *rest)
{
    const int W = FT_MOUTH_PATCH_W, H = FT_MOUTH_PATCH_H;
    int i, j;
    memset(rest, 0, sizeof *rest);
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++)
            rest->mouth_patch[j * W + i] = 100.0f + 40.0f * sinf(0.7f * (float)j + 0.3f * (float)i) +
                                           25.0f * cosf(0.23f * (float)(j * j) / 7.0f);
    rest->mouth_width = 0.85f;
}

/* A mouth opened as a painted cavity (val 0050's bearded mouth: teeth and a
 * dark throat painted between the lips, nothing below moved): the lower
 * lip's band has no shift that matches, and the reading is the cavity's
 * height, 12 rows (in rest's corner distances), also in a brighter
 * frame. */
static void test_mouth_cavity(void **state)
{
    ft_face_measure rest, m;
    const int W = FT_MOUTH_PATCH_W, H = FT_MOUTH_PATCH_H;
    const float step = 2.1f / (float)(H - 1);
    float v;
    int i, j;
    (void)state;
    mouth_rest_texture(&rest);
    m = rest;
    /* rows 20..31 (0.02..0.36 corner distances below the corner line):
     * teeth (255) on 20..23, a dark throat (10) on 24..31 */
    for (j = 20; j < 32; j++)
        for (i = 0; i < W; i++)
            m.mouth_patch[j * W + i] = j < 24 ? 255.0f : 10.0f;
    v = ft_face_mouth_opening(&m, &rest);
    assert_false(isnan(v));
    assert_float_equal(v, 12.0f * step, 1.01f * step);
    /* half the corner distance at rest: twice the reading */
    rest.mouth_width = 0.425f;
    assert_float_equal(ft_face_mouth_opening(&m, &rest), 24.0f * step, 2.02f * step);
    rest.mouth_width = 0.85f;
    /* the same frame 30 grey levels brighter (light) reads the same: the
     * patch's mean change is removed */
    for (j = 0; j < H * W; j++)
        m.mouth_patch[j] += 30.0f;
    assert_float_equal(ft_face_mouth_opening(&m, &rest), 12.0f * step, 1.01f * step);
}

/* An open mouth drawn anew (a toon's: held-out lfpw_trainset_image_0318)
 * whose lower band's best match is poor and lies UP from rest, above the
 * upper band's: that is no located match, and the reading is the
 * cavity's (the rows that changed), not the shift's negative opening. */
static void test_mouth_false_low(void **state)
{
    ft_face_measure rest, m;
    const int W = FT_MOUTH_PATCH_W, H = FT_MOUTH_PATCH_H;
    const float step = 2.1f / (float)(H - 1);
    float v;
    int i, j;
    (void)state;
    mouth_rest_texture(&rest);
    m = rest;
    /* from row 20 (0.02 corner distances below the corner line) down:
     * rest's texture from 3 rows lower, with a new drawing over it (a
     * +-30 checker), so every shift of the lower band (rows 22..35)
     * matches poorly and the best lies 3 rows up */
    for (j = 20; j < H; j++)
        for (i = 0; i < W; i++)
            m.mouth_patch[j * W + i] = rest.mouth_patch[(j + 3 < H ? j + 3 : H - 1) * W + i] +
                                       ((i + j) % 2 ? 30.0f : -30.0f);
    v = ft_face_mouth_opening(&m, &rest);
    assert_false(isnan(v));
    assert_true(v >= 2.5f * step);
    assert_true(v <= 14.5f * step);
}

/* The brow's raise against a rest template: the patch's rows moved up by
 * k read k rows of 1.8 / (H - 1) corner distances; rest reads 0; a flat
 * rest NAN. */
static void test_brow_raise(void **state)
{
    ft_face_measure rest, m;
    const int W = FT_BROW_PATCH_W, H = FT_BROW_PATCH_H;
    const float step = 1.8f / (float)(H - 1);
    int i, j;
    (void)state;
    memset(&rest, 0, sizeof rest);
    /* corner distance 0.4 iod = the patch's unit (rows of 1.8 / (H - 1) of
     * it); brows 0.9 corner distances up: row 30 */
    rest.eye_width[0] = rest.eye_width[1] = 0.4f;
    rest.brow[0] = rest.brow[1] = 0.36f;
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++)
            rest.brow_patch[0][j * W + i] = 100.0f + 50.0f * sinf(0.5f * (float)j + 0.2f * (float)i) +
                                            30.0f * cosf(0.11f * (float)(j * j) / 5.0f);
    assert_float_equal(ft_face_brow_raise(&rest, &rest, 0), 0.0f, 0.02f * step);
    m = rest;
    for (j = 0; j < H; j++)
        for (i = 0; i < W; i++)   /* raised by 5 rows */
            m.brow_patch[0][j * W + i] = rest.brow_patch[0][(j + 5 < H ? j + 5 : H - 1) * W + i];
    assert_float_equal(ft_face_brow_raise(&m, &rest, 0), 5.0f * step, 0.3f * step);
    assert_true(isnan(ft_face_brow_raise(&m, &rest, 1)));   /* eye 1: no patch */
}

/* Distance from p to the segment a-b. */
static float seg_dist(float px, float py, ft_point a, ft_point b)
{
    float dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
    float t = l2 > 0.0f ? ((px - a.x) * dx + (py - a.y) * dy) / l2 : 0.0f;
    t = t < 0.0f ? 0.0f : (t > 1.0f ? 1.0f : t);
    return hypotf(px - a.x - t * dx, py - a.y - t * dy);
}

/* A face drawn from lm on grey skin: each brow (17-21, 22-26) a dark
 * stroke 0.07 iod thick raised by `raise` iod above its points; each eye
 * open (white between the lids 36-41 / 42-47, a dark iris, a dark lid
 * line) or, when `closed`, a dark line between its corners as lm had
 * them at rest (lm0). */
static void draw_face(ft_image *im, const ft_landmarks *lm0, float iod, float raise, int closed)
{
    int x, y, k, i;
    for (y = 0; y < im->height; y++)
        for (x = 0; x < im->width; x++) {
            float px = (float)x, py = (float)y, v = 170.0f;
            for (k = 0; k < 2; k++) {
                const ft_point *e = lm0->pt + 36 + 6 * k;
                float cx = 0.0f, cy = 0.0f, up = 0.0f, lo = 0.0f, t;
                for (i = 0; i < 4; i++) {   /* the brow stroke */
                    ft_point a = lm0->pt[17 + 5 * k + i], b = lm0->pt[18 + 5 * k + i];
                    a.y -= raise * iod;
                    b.y -= raise * iod;
                    if (seg_dist(px, py, a, b) < 0.035f * iod)
                        v = 50.0f;
                }
                for (i = 0; i < 6; i++) {
                    cx += e[i].x / 6.0f;
                    cy += e[i].y / 6.0f;
                }
                /* the lids as parabolas through the corners and the lid points */
                t = (px - e[0].x) / (e[3].x - e[0].x);
                if (t < 0.0f || t > 1.0f)
                    continue;
                up = 0.5f * (e[1].y + e[2].y) - e[0].y;
                lo = 0.5f * (e[4].y + e[5].y) - e[0].y;
                {
                    float base = e[0].y + t * (e[3].y - e[0].y), w = 4.0f * t * (1.0f - t);
                    float yu = base + up * w, yl = base + lo * w;
                    if (closed) {
                        if (fabsf(py - (base + 0.3f * lo * w)) < 0.02f * iod)
                            v = 40.0f;
                    } else if (fabsf(py - yu) < 0.02f * iod) {
                        v = 40.0f;
                    } else if (py > yu && py < yl) {
                        v = hypotf(px - cx, py - cy) < 0.09f * iod ? 45.0f : 235.0f;
                    }
                }
            }
            for (i = 0; i < im->channels; i++)
                ft_image_px(im, x, y)[i] = (uint8_t)v;
        }
}

/* The brows' raise does not move when the eyes close: a face drawn in code
 * whose eyes shut while its brows stay, with landmarks as the cascade
 * places them on a closed drawn eye (lids on the corner line and the
 * corners pulled 15 % together, as measured on toons: 10-20 %); the brow
 * patch framed by the corners read that as raised brows (0.1 corner
 * distances; doc/bench-drive.md, drive5). And brows raised by 0.08 iod read
 * 0.08 iod in rest's corner distances, with the eyes open or shut. */
static void test_brow_lids(void **state)
{
    ft_landmarks lm0, lm;
    ft_face_measure rest, m;
    ft_image *im;
    float iod, w;
    int k, i, c, closed;
    (void)state;
    mean_face(&lm0, 200, 260, 100);
    assert_int_equal(ft_face_measure_landmarks(&lm0, &rest), FT_OK);
    iod = rest.iod;
    assert_int_equal(ft_image_create(400, 400, 3, &im), FT_OK);
    draw_face(im, &lm0, iod, 0.0f, 0);
    assert_int_equal(ft_face_measure_eyes(im, &lm0, &rest), FT_OK);
    for (k = 0; k < 2; k++)
        assert_float_equal(ft_face_brow_raise(&rest, &rest, k), 0.0f, 1e-4f);
    for (c = 0; c < 4; c++) {
        float raise = c & 1 ? 0.08f : 0.0f;
        closed = c >> 1;
        lm = lm0;
        for (k = 0; k < 2 && closed; k++) {
            ft_point *e = lm.pt + 36 + 6 * k;
            ft_point mid = {0.5f * (e[0].x + e[3].x), 0.5f * (e[0].y + e[3].y)};
            e[0].x = mid.x + 0.85f * (e[0].x - mid.x);
            e[3].x = mid.x + 0.85f * (e[3].x - mid.x);
            for (i = 1; i < 6; i++) {
                float t = (e[i].x - lm0.pt[36 + 6 * k].x) / (lm0.pt[39 + 6 * k].x - lm0.pt[36 + 6 * k].x);
                e[i].x = e[0].x + t * (e[3].x - e[0].x);
                e[i].y = e[0].y + t * (e[3].y - e[0].y);
            }
        }
        for (i = 17; i < 27; i++)
            lm.pt[i].y -= raise * iod;
        draw_face(im, &lm0, iod, raise, closed);
        assert_int_equal(ft_face_measure_landmarks(&lm, &m), FT_OK);
        assert_int_equal(ft_face_measure_eyes(im, &lm, &m), FT_OK);
        for (k = 0; k < 2; k++) {
            float b = ft_face_brow_raise(&m, &rest, k);
            w = rest.eye_width[k];
            assert_false(isnan(b));
            assert_float_equal(b, raise / w, 0.025f);
        }
    }
    ft_image_destroy(im);
}

/* Angle of the eye line (eye centres, 36-41 to 42-47), degrees. */
static float eye_line_deg(const ft_landmarks *lm)
{
    ft_point e[2];
    ft_landmarks_eye_centres(lm, e);
    return atan2f(e[1].y - e[0].y, e[1].x - e[0].x) * (180.0f / (float)M_PI);
}

/* The head roll of the rig: a rolled render turns the re-detected eye line
 * by about the asked angle, the moved landmarks by it exactly (up to the
 * fade's bending), the frame's edges and far background do not move, and a
 * timeline carries "roll". */
static void test_roll(void **state)
{
    static const float ask[3] = {12.0f, -12.0f, 25.0f};
    ft_image *img = NULL, *small = NULL, *frame = NULL, *flat = NULL;
    ft_detector *det = NULL;
    ft_shape_model *model = NULL;
    ft_face *faces = NULL;
    ft_landmarks lm, mv, fit;
    ft_rig rig;
    ft_animator *an = NULL;
    ft_fit_opts fo;
    ft_timeline *tl = NULL;
    ft_rig_params p;
    float base_fit = 0.0f, base = 0.0f;
    int nf = 0, i, k, x;
    const char *json = "{\"duration\": 2, \"fps\": 25, \"blink\": false, \"keyframes\": "
                       "[{\"t\": 0, \"roll\": -10, \"ease\": \"linear\"}, {\"t\": 2, "
                       "\"roll\": 20}]}";
    const char *bad = "{\"keyframes\": [{\"t\": 0, \"roll\": 31}]}";
    (void)state;
    assert_int_equal(ft_image_load(SAMPLE, NULL, &img), FT_OK);
    assert_int_equal(ft_image_convert(img, 3, &small), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &det), FT_OK);
    assert_int_equal(ft_shape_model_load(NULL, &model), FT_OK);
    assert_int_equal(ft_detect(det, small, NULL, &faces, &nf), FT_OK);
    assert_true(nf >= 1);
    ft_fit_opts_init(&fo);
    fo.method = FT_FIT_ERT;
    assert_int_equal(ft_shape_fit(model, small, &faces[0].box, NULL, &fo, &lm), FT_OK);
    assert_int_equal(ft_rig_from_landmarks(&lm, small->width, small->height, &rig), FT_OK);
    assert_int_equal(ft_animator_create(&rig, small->width, small->height, &an), FT_OK);
    assert_int_equal(ft_image_create(small->width, small->height, 3, &frame), FT_OK);
    assert_int_equal(ft_image_create(small->width, small->height, 3, &flat), FT_OK);
    base = eye_line_deg(&lm);
    assert_int_equal(ft_shape_fit(model, small, &faces[0].box, NULL, &fo, &fit), FT_OK);
    base_fit = eye_line_deg(&fit);
    ft_rig_params_neutral(&p);
    assert_int_equal(ft_animator_render(an, small, &p, NULL, flat), FT_OK);
    for (k = 0; k < 3; k++) {
        ft_face *f2 = NULL;
        int n2 = 0;
        ft_rig_params_neutral(&p);
        p.roll = ask[k];
        p.mouth_open = 0.2f;   /* the cavity turns with the head */
        p.teeth = 0.6f;
        assert_int_equal(ft_animator_render(an, small, &p, NULL, frame), FT_OK);
        ft_animator_landmarks(an, &p, &mv);
        assert_float_equal(eye_line_deg(&mv) - base, ask[k], 0.5f);
        /* the chin (near the pivot) moves little, the brows much */
        assert_true(hypotf(mv.pt[8].x - lm.pt[8].x, mv.pt[8].y - lm.pt[8].y) <
                    hypotf(mv.pt[19].x - lm.pt[19].x, mv.pt[19].y - lm.pt[19].y));
        assert_int_equal(ft_detect(det, frame, NULL, &f2, &n2), FT_OK);
        assert_true(n2 >= 1);
        assert_int_equal(ft_shape_fit(model, frame, &f2[0].box, NULL, &fo, &fit), FT_OK);
        ft_faces_free(f2);
        assert_float_equal(eye_line_deg(&fit) - base_fit, ask[k], 0.2f * fabsf(ask[k]));
        /* the frame's edges stay put */
        for (x = 0; x < small->width; x++)
            for (i = 0; i < 3; i++) {
                assert_int_equal(ft_image_px(frame, x, 0)[i], ft_image_px(small, x, 0)[i]);
                assert_int_equal(ft_image_px(frame, x, small->height - 1)[i],
                                 ft_image_px(small, x, small->height - 1)[i]);
            }
        /* and so does the mouth cavity: dark pixels about the moved mouth centre */
        {
            float cx = 0.0f, cy = 0.0f;
            const uint8_t *q;
            for (i = 61; i < 68; i++) {
                cx += mv.pt[i].x / 7.0f;
                cy += mv.pt[i].y / 7.0f;
            }
            if (p.mouth_open > 0.0f) {
                q = ft_image_px(frame, (int)lrintf(cx), (int)lrintf(cy));
                assert_true(q[0] + q[1] + q[2] < 3 * 150);
            }
        }
    }
    /* the driver reads a performer's roll back and hands it to the rig:
     * 5 calibration frames upright, then the head turned by 10 degrees */
    {
        ft_driver *d = NULL;
        ft_driver_opts o;
        ft_drive_result res;
        ft_driver_opts_init(&o);
        o.model = model;
        o.detector = det;
        o.calib_frames = 5;
        o.smooth = 0.0f;
        assert_int_equal(ft_driver_create(&o, &d), FT_OK);
        for (i = 0; i < 9; i++) {
            ft_rig_params_neutral(&p);
            p.roll = i < 5 ? 0.0f : 10.0f;
            assert_int_equal(ft_animator_render(an, small, &p, NULL, frame), FT_OK);
            assert_int_equal(ft_driver_feed(d, frame, i * 0.04, &res), FT_OK);
            assert_true(res.found);
            if (i < 5)
                assert_float_equal(res.params.roll, 0.0f, 1e-6f);  /* the dead zone */
        }
        assert_float_equal(res.params.roll, 10.0f, 2.0f);
        ft_driver_destroy(d);
    }
    /* out of range clamps */
    ft_rig_params_neutral(&p);
    p.roll = 90.0f;
    ft_rig_params_clamp(&p);
    assert_float_equal(p.roll, FT_ROLL_MAX_DEG, 1e-6f);
    /* the timeline */
    assert_int_equal(ft_timeline_parse_json(json, strlen(json), &tl), FT_OK);
    ft_timeline_eval(tl, 0.0f, &p);
    assert_float_equal(p.roll, -10.0f, 1e-4f);
    ft_timeline_eval(tl, 1.0f, &p);
    assert_float_equal(p.roll, 5.0f, 1e-4f);
    ft_timeline_destroy(tl);
    tl = NULL;
    assert_int_equal(ft_timeline_parse_json(bad, strlen(bad), &tl), FT_ERR_RANGE);
    assert_null(tl);
    ft_faces_free(faces);
    ft_animator_destroy(an);
    ft_image_destroy(frame);
    ft_image_destroy(flat);
    ft_image_destroy(small);
    ft_image_destroy(img);
    ft_detector_destroy(det);
    ft_shape_model_destroy(model);
}

/* Voiced bursts (120 Hz pulse train through two formant-like resonances)
 * between silences. */
static float *make_speech(int rate, double secs, size_t *n)
{
    size_t i, len = (size_t)(rate * secs);
    float *s = calloc(len, sizeof *s);
    double ph = 0;
    for (i = 0; i < len; i++) {
        double t = (double)i / rate;
        int voiced = (t > 0.4 && t < 0.8) || (t > 1.2 && t < 1.5);
        ph += 120.0 / rate;
        if (voiced)
            s[i] = (float)(0.3 * sin(2 * M_PI * 700 * t) * (0.6 + 0.4 * sin(2 * M_PI * ph)) +
                           0.15 * sin(2 * M_PI * 1200 * t));
    }
    *n = len;
    return s;
}

static void test_lipsync(void **state)
{
    ft_lipsync *ls = NULL;
    ft_rig_params p;
    float env, *s;
    size_t n, k;
    int frames = 0, quiet_ok = 1;
    float voiced_min = 1, silent_max = 0;
    (void)state;
    s = make_speech(16000, 2.0, &n);
    assert_int_equal(ft_lipsync_create(16000, 25.0f, NULL, &ls), FT_OK);
    /* fed in odd-sized blocks */
    for (k = 0; k < n; k += 777)
        assert_int_equal(ft_lipsync_feed(ls, s + k, k + 777 < n ? 777 : n - k), FT_OK);
    ft_lipsync_flush(ls);
    while (ft_lipsync_next(ls, &p, &env) == 1) {
        double t = (frames + 0.5) / 25.0;
        if ((t > 0.5 && t < 0.75) || (t > 1.3 && t < 1.45))
            voiced_min = fminf(voiced_min, p.mouth_open);
        if (t < 0.35 || (t > 0.95 && t < 1.15) || t > 1.7) {
            silent_max = fmaxf(silent_max, p.mouth_open);
            quiet_ok &= env < 0.2f;
        }
        frames++;
    }
    assert_int_equal(frames, 50);
    assert_true(voiced_min > 0.08f);
    assert_true(silent_max < 0.02f);
    assert_true(quiet_ok);
    assert_int_equal(ft_lipsync_next(ls, &p, &env), 0);
    ft_lipsync_destroy(ls);
    assert_int_equal(ft_lipsync_create(100, 25.0f, NULL, &ls), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_lipsync_create(16000, 0.0f, NULL, &ls), FT_ERR_INVALID_ARG);
    free(s);
}

static void test_audio_file(void **state)
{
    char wav[600], bad[600], empty[600];
    SF_INFO info;
    SNDFILE *sf;
    ft_audio a;
    float *s, *mono = NULL;
    size_t n, i;
    FILE *f;
    (void)state;
    snprintf(wav, sizeof wav, "%s/speech.wav", ft_test_tmpdir());
    snprintf(bad, sizeof bad, "%s/bad.wav", ft_test_tmpdir());
    snprintf(empty, sizeof empty, "%s/empty.wav", ft_test_tmpdir());
    s = make_speech(22050, 1.0, &n);
    memset(&info, 0, sizeof info);
    info.samplerate = 22050;
    info.channels = 2;
    info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
    sf = sf_open(wav, SFM_WRITE, &info);
    assert_non_null(sf);
    {
        float *st = calloc(2 * n, sizeof *st);
        for (i = 0; i < n; i++)
            st[2 * i] = st[2 * i + 1] = s[i];
        assert_int_equal(sf_writef_float(sf, st, (sf_count_t)n), (sf_count_t)n);
        free(st);
    }
    sf_close(sf);
    assert_int_equal(ft_audio_load(wav, &a), FT_OK);
    assert_int_equal(a.channels, 2);
    assert_int_equal(a.sample_rate, 22050);
    assert_int_equal(a.frames, n);
    assert_int_equal(ft_audio_mono(&a, &mono), FT_OK);
    assert_float_equal(mono[(size_t)(0.6 * 22050)], s[(size_t)(0.6 * 22050)], 1e-3f);
    free(mono);
    ft_audio_free(&a);
    f = fopen(bad, "wb");
    fputs("this is not a sound file at all, just some text\n", f);
    fclose(f);
    f = fopen(empty, "wb");
    fclose(f);
    assert_int_equal(ft_audio_load(bad, &a), FT_ERR_FORMAT);
    assert_int_equal(ft_audio_load(empty, &a), FT_ERR_EMPTY);
    assert_int_equal(ft_audio_load("/nonexistent/x.wav", &a), FT_ERR_IO);
    free(s);
    /* the limits say which was hit: 601 s (at 4 kHz: 4.8 MB), 17 channels */
    {
        static const struct { int rate, channels; double secs; const char *says; } big[2] = {
            {4000, 1, 601.0, "601 s long: at most 600 s"},
            {8000, 17, 0.01, "17 channels: at most 16"},
        };
        int k;
        for (k = 0; k < 2; k++) {
            size_t frames = (size_t)(big[k].secs * big[k].rate);
            float *z = calloc(frames * (size_t)big[k].channels, sizeof *z);
            assert_non_null(z);
            memset(&info, 0, sizeof info);
            info.samplerate = big[k].rate;
            info.channels = big[k].channels;
            info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
            sf = sf_open(wav, SFM_WRITE, &info);
            assert_non_null(sf);
            assert_int_equal(sf_writef_float(sf, z, (sf_count_t)frames), (sf_count_t)frames);
            sf_close(sf);
            free(z);
            assert_int_equal(ft_audio_load(wav, &a), FT_ERR_TOO_LARGE);
            printf("%s\n", ft_last_error());
            assert_non_null(strstr(ft_last_error(), big[k].says));
            assert_null(a.samples);
        }
        remove(wav);
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The tracker on the bench's animated driver of held-out training face
 * lfpw_trainset_image_0140 (`facetoon animate ... --timeline
 * bench/drive/measure_timeline.json --no-blink --style photo --size 320`,
 * as bench/drive/pair.sh makes it): on 4 of its 200 H.264 frames the
 * detector that confirms the track every 5 frames finds no face (the head
 * is turned 13 degrees), and a track dropped there restarted from the
 * largest detection left, a 50 px false face below the chin (the eye
 * distance fell to 0.38 of the face's). A confident track now survives
 * FT__VERIFY_MISSES - 1 missed confirmations, and one dropped after
 * FT__VERIFY_MISSES (frames 172-174 of the clip made with the sixth
 * session's landmark model) is replaced only by a face where it was or of
 * its size: once the tracker holds the face, every frame keeps its size
 * (the median over the clip). With the fourteenth session's model the
 * clip's first 4 frames show the detector that false face alone (the real
 * one below its threshold in those H.264 frames), so the track starts
 * there and moves to the face on frame 4: at most 5 start-up frames are
 * allowed before it. Skipped without
 * ../shared/faces300w or the video module. */
static void test_tracker_missed_detection(void **state)
{
    const char *photo = FT_SHARED_DIR "/faces300w/train/lfpw_trainset_image_0140.jpg";
    char clip[1024], cmd[4096];
    ft_shape_model *model = NULL;
    ft_detector *det = NULL;
    ft_tracker *t = NULL;
    ft_video_reader *r = NULL;
    const ft_image *f;
    double ts, iods[256], sorted[256], med;
    int n = 0, rc, k, first;
    (void)state;
    if (access(photo, R_OK) != 0) {
        printf("SKIP (test_tracker_missed_detection): %s is absent\n", photo);
        skip();
    }
    snprintf(clip, sizeof clip, "%s/A0140.mp4", ft_test_tmpdir());
    snprintf(cmd, sizeof cmd,
             "%s animate %s --timeline %s/bench/drive/measure_timeline.json --no-blink "
             "--style photo --size 320 -o %s -q",
             FT_CLI, photo, FT_SOURCE_DIR, clip);
    rc = system(cmd);
    assert_true(WIFEXITED(rc) && WEXITSTATUS(rc) == 0);
    assert_int_equal(ft_shape_model_load(NULL, &model), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &det), FT_OK);
    assert_int_equal(ft_tracker_create(model, det, &t), FT_OK);
    assert_int_equal(ft_video_open(clip, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while (ft_video_read(r, &f, &ts) == FT_OK && f) {
        ft_landmarks lm;
        double ex = 0, ey = 0, fx = 0, fy = 0, iod;
        int found = 0;
        assert_int_equal(ft_tracker_next(t, f, &lm, &found), FT_OK);
        assert_true(found);
        for (k = 0; k < 6; k++) {
            ex += lm.pt[36 + k].x / 6.0;
            ey += lm.pt[36 + k].y / 6.0;
            fx += lm.pt[42 + k].x / 6.0;
            fy += lm.pt[42 + k].y / 6.0;
        }
        iod = hypot(fx - ex, fy - ey);
        assert_true(n < 256);
        iods[n] = sorted[n] = iod;
        n++;
    }
    assert_int_equal(n, 200);
    qsort(sorted, (size_t)n, sizeof sorted[0], cmp_double);
    med = sorted[n / 2];
    for (first = 0; first < n && !(iods[first] >= 0.8 * med && iods[first] <= 1.25 * med);
         first++)
        ;
    printf("eye distance: median %.1f, first frame of the face %d\n", med, first);
    assert_true(first <= 5);
    for (k = first; k < n; k++) {
        if (iods[k] < 0.8 * med || iods[k] > 1.25 * med)
            printf("frame %d: eye distance %.1f, the median %.1f\n", k, iods[k], med);
        assert_true(iods[k] >= 0.8 * med && iods[k] <= 1.25 * med);
    }
    ft_video_close(r);
    ft_tracker_destroy(t);
    ft_detector_destroy(det);
    ft_shape_model_destroy(model);
    remove(clip);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_measure),    cmocka_unit_test(test_one_euro),
        cmocka_unit_test(test_map),        cmocka_unit_test(test_driver_frames),
        cmocka_unit_test(test_driver_glitch),
        cmocka_unit_test(test_lipsync),    cmocka_unit_test(test_audio_file),
        cmocka_unit_test(test_roll),       cmocka_unit_test(test_eye_openness),
        cmocka_unit_test(test_mouth_opening), cmocka_unit_test(test_mouth_cavity),
        cmocka_unit_test(test_mouth_false_low), cmocka_unit_test(test_driver_eye_calib),
        cmocka_unit_test(test_brow_raise),
        cmocka_unit_test(test_brow_lids),
        cmocka_unit_test(test_tracker_missed_detection),
        cmocka_unit_test(test_driver_eye_follow),
        cmocka_unit_test(test_driver_eye_squint),
        cmocka_unit_test(test_driver_eye_slow_shut),
        cmocka_unit_test(test_driver_eye_held_couple),
        cmocka_unit_test(test_driver_eye_shallow),
        cmocka_unit_test(test_driver_eye_shallow_blink),
        cmocka_unit_test(test_eye_lids),
        cmocka_unit_test(test_eye_mix),
        cmocka_unit_test(test_eye_mix_first_closure),
        cmocka_unit_test(test_driver_eye_flutter),
        cmocka_unit_test(test_brow_agree),
    };
    FT_TEST_REQUIRE_PATH(SAMPLE);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
