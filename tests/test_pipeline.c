/* The pipeline API (facetoon/pipeline.h): create from the sample (detect +
 * fit), from given landmarks, face indices, the photo style's exactness,
 * the set_* calls, a cancelled run, ft_image_resize, error details. */
#include <pthread.h>

#include "ft_test.h"
#include "ft_test_face.h"

#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

static ft_image *g_sample; /* RGB sample, NULL when absent */

static int load_sample(void **state)
{
    ft_image *im = NULL;
    (void)state;
    if (access(ASTRONAUT, R_OK) == 0 && ft_image_load(ASTRONAUT, NULL, &im) == FT_OK &&
        ft_image_convert(im, 3, &g_sample) != FT_OK)
        g_sample = NULL;
    ft_image_destroy(im);
    return 0;
}

static int free_sample(void **state)
{
    (void)state;
    ft_image_destroy(g_sample);
    return 0;
}

#define NEED_SAMPLE()                                                         \
    do {                                                                      \
        if (!g_sample) {                                                      \
            printf("SKIP: %s is absent (run scripts/setup.sh)\n", ASTRONAUT); \
            skip();                                                           \
        }                                                                     \
    } while (0)

/* A textured 240 x 200 RGB photo and a synthetic face on it. */
static ft_image *fixture(ft_landmarks *lm)
{
    ft_test_face_params fp;
    ft_image *im = ft_test_gradient(240, 200, 3, 7);
    assert_non_null(im);
    ft_test_face_default(&fp, 120.0f, 95.0f, 120.0f);
    ft_test_face(&fp, lm);
    return im;
}

static int same_pixels(const ft_image *a, const ft_image *b)
{
    int y;
    if (a->width != b->width || a->height != b->height || a->channels != b->channels)
        return 0;
    for (y = 0; y < a->height; y++)
        if (memcmp(ft_image_px(a, 0, y), ft_image_px(b, 0, y),
                   (size_t)a->width * (size_t)a->channels) != 0)
            return 0;
    return 1;
}

static void happy(ft_rig_params *p)
{
    ft_expr_mix m;
    ft_expr_mix_zero(&m);
    m.w[FT_EXPR_HAPPINESS] = 1.0f;
    ft_expr_to_params(&m, p);
    ft_rig_params_apply_controls(p, 0.4f, 0.2f, 0.5f);
}

/* create on the sample: the landmarks and box are those of detect + fit. */
static void test_create_detects(void **state)
{
    ft_shape_model *m = NULL;
    ft_detector *d = NULL;
    ft_detect_opts dop;
    ft_fit_opts fo;
    ft_face *faces = NULL;
    ft_landmarks want, got;
    ft_rect box;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    int nf = 0, i;
    (void)state;
    NEED_SAMPLE();
    assert_int_equal(ft_shape_model_load(NULL, &m), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    ft_detect_opts_init(&dop);
    dop.find_eyes = 1;
    assert_int_equal(ft_detect(d, g_sample, &dop, &faces, &nf), FT_OK);
    assert_true(nf >= 1);
    ft_fit_opts_init(&fo);
    fo.box_kind = FT_BOX_DETECTOR;
    assert_int_equal(ft_shape_fit(m, g_sample, &faces[0].box,
                                  faces[0].has_eyes ? faces[0].eye : NULL, &fo, &want),
                     FT_OK);

    ft_pipeline_opts_init(&po);
    po.style = "photo";
    assert_int_equal(ft_pipeline_create(g_sample, &po, &pl), FT_OK);
    assert_int_equal(ft_pipeline_width(pl), g_sample->width);
    assert_int_equal(ft_pipeline_height(pl), g_sample->height);
    ft_pipeline_landmarks(pl, &got);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        assert_true(got.pt[i].x == want.pt[i].x);
        assert_true(got.pt[i].y == want.pt[i].y);
    }
    ft_pipeline_box(pl, &box);
    assert_true(box.x == faces[0].box.x && box.y == faces[0].box.y &&
                box.w == faces[0].box.w && box.h == faces[0].box.h);
    assert_true(same_pixels(ft_pipeline_image(pl), g_sample));
    ft_pipeline_destroy(pl);

    /* the same with the model and detector given (shared, only read) */
    po.model = m;
    po.detector = d;
    assert_int_equal(ft_pipeline_create(g_sample, &po, &pl), FT_OK);
    ft_pipeline_landmarks(pl, &got);
    assert_memory_equal(&got, &want, sizeof got);
    ft_pipeline_destroy(pl);

    ft_faces_free(faces);
    ft_detector_destroy(d);
    ft_shape_model_destroy(m);
}

/* face_index picks the smaller of two faces; past the last: FT_ERR_NO_FACE. */
static void test_face_index(void **state)
{
    ft_image *two = NULL;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_rect box;
    (void)state;
    NEED_SAMPLE();
    assert_int_equal(ft_test_two_faces(g_sample, &two), FT_OK);
    ft_pipeline_opts_init(&po);
    po.style = "photo";
    po.face_index = 1;
    assert_int_equal(ft_pipeline_create(two, &po, &pl), FT_OK);
    ft_pipeline_box(pl, &box);
    assert_true(fabsf(box.x + 0.5f * box.w - 735.0f) < 40.0f);
    assert_true(fabsf(box.y + 0.5f * box.h - 284.0f) < 40.0f);
    ft_pipeline_destroy(pl);

    po.face_index = 2;
    pl = (ft_pipeline *)&po; /* must be reset to NULL */
    assert_int_equal(ft_pipeline_create(two, &po, &pl), FT_ERR_NO_FACE);
    assert_null(pl);
    assert_string_equal(ft_last_error(), "only 2 faces found");
    ft_image_destroy(two);

    po.face_index = 0;
    two = ft_test_gradient(160, 120, 3, 40); /* nothing face-like */
    assert_int_equal(ft_pipeline_create(two, &po, &pl), FT_ERR_NO_FACE);
    assert_string_equal(ft_last_error(), "no face found");
    ft_image_destroy(two);
}

/* Given landmarks: kept as they are, box = their bounding box; with a
 * working size both follow p' = (p + 0.5) s - 0.5. */
static void test_given_landmarks(void **state)
{
    ft_landmarks lm, got;
    ft_image *im = fixture(&lm);
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_rect box, bb = ft_landmarks_bbox(&lm);
    int i;
    (void)state;
    ft_pipeline_opts_init(&po);
    po.landmarks = &lm;
    po.model_path = "/nonexistent/model.ftsm"; /* never needed */
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    ft_pipeline_landmarks(pl, &got);
    assert_memory_equal(&got, &lm, sizeof lm);
    ft_pipeline_box(pl, &box);
    assert_memory_equal(&box, &bb, sizeof box);
    ft_pipeline_destroy(pl);

    po.size = 120; /* half */
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    assert_int_equal(ft_pipeline_width(pl), 120);
    assert_int_equal(ft_pipeline_height(pl), 100);
    ft_pipeline_landmarks(pl, &got);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        assert_true(fabsf(got.pt[i].x - ((lm.pt[i].x + 0.5f) * 0.5f - 0.5f)) < 1e-4f);
        assert_true(fabsf(got.pt[i].y - ((lm.pt[i].y + 0.5f) * 0.5f - 0.5f)) < 1e-4f);
    }
    ft_pipeline_box(pl, &box);
    assert_true(fabsf(box.w - 0.5f * bb.w) < 1e-3f);
    ft_pipeline_destroy(pl);

    /* outside the image: FT_ERR_RANGE with a detail */
    for (i = 0; i < FT_NLANDMARKS; i++)
        lm.pt[i].x += 1000.0f;
    po.size = 0;
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_ERR_RANGE);
    assert_null(pl);
    assert_non_null(strstr(ft_last_error(), "outside the 240x200 image"));
    ft_image_destroy(im);
}

/* Style "photo", no caricature, neutral parameters: the input exactly; and
 * the moved landmarks are the photo's. */
static void test_photo_neutral_exact(void **state)
{
    ft_landmarks lm, moved;
    ft_image *im = fixture(&lm), *grey = NULL, *out = NULL, *rgb = NULL;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_rig_params p;
    int i;
    (void)state;
    ft_pipeline_opts_init(&po);
    po.landmarks = &lm;
    po.style = "photo";
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    assert_int_equal(ft_pipeline_render(pl, NULL, &out, &moved), FT_OK);
    assert_true(same_pixels(out, im));
    for (i = 0; i < FT_NLANDMARKS; i++)
        assert_true(fabsf(moved.pt[i].x - lm.pt[i].x) < 1e-3f &&
                    fabsf(moved.pt[i].y - lm.pt[i].y) < 1e-3f);
    ft_image_destroy(out);
    ft_rig_params_neutral(&p);
    assert_int_equal(ft_pipeline_render(pl, &p, &out, NULL), FT_OK);
    assert_true(same_pixels(out, im));
    ft_image_destroy(out);
    /* an expression moves pixels and landmarks */
    happy(&p);
    assert_int_equal(ft_pipeline_render(pl, &p, &out, &moved), FT_OK);
    assert_false(same_pixels(out, im));
    assert_true(fabsf(moved.pt[37].y - lm.pt[37].y) > 0.5f); /* upper lid */
    ft_image_destroy(out);
    ft_pipeline_destroy(pl);

    /* a grey photo comes out as RGB, the grey values in every channel */
    assert_int_equal(ft_image_convert(im, 1, &grey), FT_OK);
    assert_int_equal(ft_pipeline_create(grey, &po, &pl), FT_OK);
    assert_int_equal(ft_pipeline_render(pl, NULL, &out, NULL), FT_OK);
    assert_int_equal(out->channels, 3);
    assert_int_equal(ft_image_convert(grey, 3, &rgb), FT_OK);
    assert_true(same_pixels(out, rgb));
    ft_image_destroy(out);
    ft_image_destroy(rgb);
    ft_image_destroy(grey);
    ft_pipeline_destroy(pl);
    ft_image_destroy(im);
}

static ft_image *render(ft_pipeline *pl, const ft_rig_params *p)
{
    ft_image *out = NULL;
    assert_int_equal(ft_pipeline_render(pl, p, &out, NULL), FT_OK);
    return out;
}

/* ft_pipeline_render_into, into one image kept over frames, gives what
 * ft_pipeline_render gives (toon style, through the frame cache, with
 * frames in between); a wrong output image is refused with a detail. */
static void test_render_into(void **state)
{
    ft_landmarks lm, m1, m2;
    ft_image *im = fixture(&lm), *dst = NULL, *small = NULL, *grey = NULL, *out;
    ft_pipeline *a = NULL, *b = NULL;
    ft_pipeline_opts po;
    ft_rig_params p;
    int k;
    (void)state;
    ft_pipeline_opts_init(&po);
    po.landmarks = &lm;
    assert_int_equal(ft_pipeline_create(im, &po, &a), FT_OK);
    assert_int_equal(ft_pipeline_create(im, &po, &b), FT_OK);
    assert_int_equal(ft_image_create(ft_pipeline_width(a), ft_pipeline_height(a), 3, &dst),
                     FT_OK);
    for (k = 0; k < 4; k++) {
        ft_rig_params_neutral(&p);
        if (k & 1)
            happy(&p);
        p.eye_open[0] = p.eye_open[1] = k == 2 ? 0.2f : 1.0f;
        memset(dst->data, 0xA5, (size_t)dst->height * dst->stride);
        assert_int_equal(ft_pipeline_render_into(a, &p, dst, &m1), FT_OK);
        out = NULL;
        assert_int_equal(ft_pipeline_render(b, &p, &out, &m2), FT_OK);
        assert_true(same_pixels(out, dst));
        assert_memory_equal(&m1, &m2, sizeof m1);
        ft_image_destroy(out);
    }
    assert_int_equal(ft_image_create(ft_pipeline_width(a) - 1, ft_pipeline_height(a), 3,
                                     &small), FT_OK);
    assert_int_equal(ft_image_create(ft_pipeline_width(a), ft_pipeline_height(a), 1, &grey),
                     FT_OK);
    assert_int_equal(ft_pipeline_render_into(a, &p, small, NULL), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "RGB image"));
    assert_int_equal(ft_pipeline_render_into(a, &p, grey, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_pipeline_render_into(a, &p, NULL, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_pipeline_render_into(NULL, &p, dst, NULL), FT_ERR_INVALID_ARG);
    ft_image_destroy(small);
    ft_image_destroy(grey);
    ft_image_destroy(dst);
    ft_pipeline_destroy(a);
    ft_pipeline_destroy(b);
    ft_image_destroy(im);
}

/* set_landmarks / set_style / set_caricature change the output; a failed
 * one keeps the previous state. */
static void test_setters(void **state)
{
    ft_landmarks lm, lm2, got;
    ft_image *im = fixture(&lm), *a, *b, *c;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_caricature_opts co;
    ft_rig_params p;
    int i;
    (void)state;
    happy(&p);
    ft_pipeline_opts_init(&po);
    po.landmarks = &lm;
    po.style = "photo";
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    a = render(pl, &p);

    /* style */
    assert_int_equal(ft_pipeline_set_style(pl, "comic"), FT_OK);
    b = render(pl, &p);
    assert_false(same_pixels(a, b));
    assert_int_equal(ft_pipeline_set_style(pl, "no-such-style"), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "no-such-style"));
    assert_int_equal(ft_pipeline_set_style(pl, NULL), FT_OK); /* keep */
    c = render(pl, &p);
    assert_true(same_pixels(b, c)); /* still comic */
    ft_image_destroy(b);
    ft_image_destroy(c);
    assert_int_equal(ft_pipeline_set_style(pl, "photo"), FT_OK);
    c = render(pl, &p);
    assert_true(same_pixels(a, c));
    ft_image_destroy(c);

    /* caricature (a trapezoid needs no model) */
    ft_caricature_opts_init(&co);
    co.trapezoid = FT_TRAPEZOID_INVERTED;
    co.trapezoid_amount = 0.3f;
    assert_int_equal(ft_pipeline_set_caricature(pl, &co), FT_OK);
    b = render(pl, &p);
    assert_false(same_pixels(a, b));
    co.falloff = 50.0f; /* out of range: refused, previous caricature kept */
    assert_int_equal(ft_pipeline_set_caricature(pl, &co), FT_ERR_RANGE);
    assert_non_null(strstr(ft_last_error(), "caricature"));
    c = render(pl, &p);
    assert_true(same_pixels(b, c));
    ft_image_destroy(b);
    ft_image_destroy(c);
    ft_caricature_opts_init(&co);
    assert_int_equal(ft_pipeline_set_caricature(pl, &co), FT_OK);
    c = render(pl, &p);
    assert_true(same_pixels(a, c));
    ft_image_destroy(c);

    /* landmarks: the face 12 px to the right */
    lm2 = lm;
    for (i = 0; i < FT_NLANDMARKS; i++)
        lm2.pt[i].x += 12.0f;
    assert_int_equal(ft_pipeline_set_landmarks(pl, &lm2), FT_OK);
    ft_pipeline_landmarks(pl, &got);
    assert_memory_equal(&got, &lm2, sizeof got);
    b = render(pl, &p);
    assert_false(same_pixels(a, b));
    ft_image_destroy(b);
    for (i = 0; i < FT_NLANDMARKS; i++)
        lm2.pt[i].y = 5000.0f;
    assert_int_equal(ft_pipeline_set_landmarks(pl, &lm2), FT_ERR_RANGE);
    assert_non_null(strstr(ft_last_error(), "outside"));
    ft_pipeline_landmarks(pl, &got);
    assert_true(got.pt[0].x == lm.pt[0].x + 12.0f);
    assert_int_equal(ft_pipeline_set_landmarks(pl, &lm), FT_OK);
    b = render(pl, &p);
    assert_true(same_pixels(a, b));
    ft_image_destroy(b);

    ft_image_destroy(a);
    ft_pipeline_destroy(pl);
    ft_image_destroy(im);
}

typedef struct {
    int calls, cancel_at, last_total;
} progress_log;

static int on_progress(void *user, int done, int total)
{
    progress_log *l = user;
    l->calls++;
    assert_int_equal(done, l->calls);
    l->last_total = total;
    return l->cancel_at > 0 && done >= l->cancel_at;
}

/* run: every frame reported; cancelling returns FT_ERR_CANCELLED and leaves
 * nothing at the path. */
static void test_run_progress_cancel(void **state)
{
    ft_landmarks lm;
    ft_image *im = fixture(&lm);
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_timeline *tl = NULL;
    ft_anim_opts ao;
    ft_expr_mix mix;
    progress_log log = {0, 0, 0};
    char path[512];
    uint8_t *buf = NULL;
    size_t len = 0;
    struct stat sb;
    (void)state;
    snprintf(path, sizeof path, "%s/run.gif", ft_test_tmpdir());
    unlink(path);
    ft_pipeline_opts_init(&po);
    po.landmarks = &lm;
    po.size = 120;
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    ft_expr_mix_zero(&mix);
    mix.w[FT_EXPR_SURPRISE] = 1.0f;
    assert_int_equal(ft_timeline_create_default(&mix, 0.8f, 10, 1, 1, &tl), FT_OK);
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_GIF;

    log.cancel_at = 3;
    assert_int_equal(ft_pipeline_run(pl, tl, &ao, path, on_progress, &log),
                     FT_ERR_CANCELLED);
    assert_int_equal(log.calls, 3);
    assert_int_equal(log.last_total, 8);
    assert_non_null(strstr(ft_last_error(), "cancelled"));
    assert_int_not_equal(stat(path, &sb), 0);

    log.calls = 0;
    log.cancel_at = 0;
    assert_int_equal(ft_pipeline_run(pl, tl, &ao, path, on_progress, &log), FT_OK);
    assert_int_equal(log.calls, 8);
    assert_int_equal(ft_read_file(path, (size_t)1 << 24, &buf, &len), FT_OK);
    assert_true(len > 6 && memcmp(buf, "GIF89a", 6) == 0);
    ft_free(buf);
    unlink(path);

    /* NULL progress; a bad path fails with the writer's detail, no file */
    assert_int_equal(ft_pipeline_run(pl, tl, &ao, path, NULL, NULL), FT_OK);
    unlink(path);
    assert_int_not_equal(ft_pipeline_run(pl, tl, &ao, "/nonexistent/dir/x.gif", NULL, NULL),
                         FT_OK);
    assert_true(ft_last_error()[0] != '\0');
    assert_int_equal(ft_pipeline_run(pl, NULL, &ao, path, NULL, NULL), FT_ERR_INVALID_ARG);

    ft_timeline_destroy(tl);
    ft_pipeline_destroy(pl);
    ft_image_destroy(im);
}

/* ft_image_resize: sizes, pixel values, landmark mapping, errors. */
static void test_resize(void **state)
{
    ft_image *im = ft_test_gradient(100, 50, 3, 5), *out = NULL, *flat = NULL;
    ft_landmarks lm;
    int i;
    (void)state;
    memset(&lm, 0, sizeof lm);
    lm.pt[0].x = 9.5f;
    lm.pt[0].y = 19.5f;
    /* shrink by 2.5: area average */
    assert_int_equal(ft_image_resize(im, 40, &out, &lm), FT_OK);
    assert_int_equal(out->width, 40);
    assert_int_equal(out->height, 20);
    assert_int_equal(out->channels, 3);
    assert_true(fabsf(lm.pt[0].x - 3.5f) < 1e-5f); /* (9.5 + 0.5) * 0.4 - 0.5 */
    assert_true(fabsf(lm.pt[0].y - 7.5f) < 1e-5f);
    ft_image_destroy(out);
    /* grow by 3: bilinear, 300 x 150; a flat image stays flat */
    assert_int_equal(ft_image_create(100, 50, 4, &flat), FT_OK);
    memset(flat->data, 77, (size_t)flat->stride * 50);
    assert_int_equal(ft_image_resize(flat, 300, &out, NULL), FT_OK);
    assert_int_equal(out->width, 300);
    assert_int_equal(out->height, 150);
    assert_int_equal(out->channels, 4);
    for (i = 0; i < 300 * 150 * 4; i++)
        if (out->data[i] != 77)
            fail_msg("byte %d is %d", i, out->data[i]);
    ft_image_destroy(out);
    /* shrinking a flat image too */
    assert_int_equal(ft_image_resize(flat, 33, &out, NULL), FT_OK);
    assert_int_equal(out->width, 33);
    assert_int_equal(out->height, 17); /* lround(50 * 0.33) */
    for (i = 0; i < 33 * 17 * 4; i++)
        assert_int_equal(out->data[i], 77);
    ft_image_destroy(out);
    /* the same size: a copy, landmarks untouched */
    lm.pt[0].x = 9.25f;
    assert_int_equal(ft_image_resize(im, 100, &out, &lm), FT_OK);
    assert_true(same_pixels(out, im));
    assert_true(out->data != im->data);
    assert_true(lm.pt[0].x == 9.25f);
    ft_image_destroy(out);
    /* a tall image: the longer side is the height */
    ft_image_destroy(flat);
    flat = ft_test_gradient(20, 80, 1, 4);
    assert_int_equal(ft_image_resize(flat, 40, &out, NULL), FT_OK);
    assert_int_equal(out->width, 10);
    assert_int_equal(out->height, 40);
    ft_image_destroy(out);
    /* errors */
    out = (ft_image *)im;
    assert_int_equal(ft_image_resize(im, 0, &out, NULL), FT_ERR_INVALID_ARG);
    assert_null(out);
    assert_int_equal(ft_image_resize(im, -5, &out, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_image_resize(im, FT_MAX_DIM + 1, &out, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_image_resize(NULL, 10, &out, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_image_resize(im, 10, NULL, NULL), FT_ERR_INVALID_ARG);
    ft_image_destroy(flat);
    ft_image_destroy(im);
}

/* Error details of create, per thread. */
static void test_last_error(void **state)
{
    ft_landmarks lm;
    ft_image *im = fixture(&lm);
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    (void)state;
    ft_pipeline_opts_init(&po);
    assert_string_equal(po.style, "toon");
    assert_true(po.eyes == 1.0f && po.mouth == 0.0f && po.brows == 0.0f);
    assert_int_equal(ft_pipeline_create(NULL, &po, &pl), FT_ERR_INVALID_ARG);
    assert_true(ft_last_error()[0] != '\0');
    po.landmarks = &lm;
    po.style = "watercolour";
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_ERR_INVALID_ARG);
    assert_string_equal(ft_last_error(), "unknown style 'watercolour'");
    po.style = "sketch";
    po.face_index = -1;
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "negative"));
    po.face_index = 0;
    {   /* an ft_image filled in by hand: its rows checked */
        ft_image bad = *im;
        bad.stride = bad.width;   /* an RGB row needs 3 x width */
        assert_int_equal(ft_pipeline_create(&bad, &po, &pl), FT_ERR_INVALID_ARG);
        assert_non_null(strstr(ft_last_error(), "not a valid image"));
        assert_null(pl);
    }
    /* exaggeration needs the model: a missing one is named */
    po.caricature.exaggerate = 1.8f;
    po.model_path = "/nonexistent/model.ftsm";
    assert_int_not_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    assert_non_null(strstr(ft_last_error(), "/nonexistent/model.ftsm: "));
    po.caricature.exaggerate = 1.0f;
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    /* a success leaves the last failure's detail */
    assert_non_null(strstr(ft_last_error(), "/nonexistent/model.ftsm: "));
    assert_int_equal(ft_pipeline_render(pl, NULL, NULL, NULL), FT_ERR_INVALID_ARG);
    assert_true(ft_last_error()[0] != '\0');
    ft_pipeline_destroy(pl);
    ft_pipeline_destroy(NULL);
    assert_int_equal(ft_pipeline_width(NULL), 0);
    ft_image_destroy(im);
}

static void *fail_in_thread(void *arg)
{
    ft_pipeline_opts po;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts_init(&po);
    po.style = "no-style-here";
    if (ft_pipeline_create((const ft_image *)arg, &po, &pl) != FT_ERR_INVALID_ARG)
        return NULL;
    {
        static char copy[256];
        snprintf(copy, sizeof copy, "%s", ft_last_error());
        return copy;
    }
}

/* A failed create's detail belongs to its thread. */
static void test_last_error_per_thread(void **state)
{
    ft_image *im = ft_test_gradient(32, 32, 3, 4);
    ft_pipeline_opts po;
    ft_pipeline *pl = NULL;
    pthread_t th;
    void *res = NULL;
    (void)state;
    ft_pipeline_opts_init(&po);
    po.face_index = -3;
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_ERR_INVALID_ARG);
    assert_int_equal(pthread_create(&th, NULL, fail_in_thread, im), 0);
    assert_int_equal(pthread_join(th, &res), 0);
    assert_non_null(res);
    assert_non_null(strstr(res, "no-style-here"));
    assert_non_null(strstr(ft_last_error(), "-3"));
    ft_image_destroy(im);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_create_detects),
        cmocka_unit_test(test_face_index),
        cmocka_unit_test(test_given_landmarks),
        cmocka_unit_test(test_photo_neutral_exact),
        cmocka_unit_test(test_render_into),
        cmocka_unit_test(test_setters),
        cmocka_unit_test(test_run_progress_cancel),
        cmocka_unit_test(test_resize),
        cmocka_unit_test(test_last_error),
        cmocka_unit_test(test_last_error_per_thread),
    };
    return cmocka_run_group_tests(tests, load_sample, free_sample);
}
