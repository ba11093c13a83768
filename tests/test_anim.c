/* anim: rig, eyelid/mouth/brow fields, expression units, timeline, render.
 * Fixture: a synthetic face of ellipses with hand-made 68 points, made in
 * code at any scale. */
#include "ft_test.h"
#include "facetoon/rig.h"
#include "facetoon/expr.h"

#include "test_anim_fixture.h"

typedef struct fx {
    ft_image *img, *out;
    ft_landmarks lm;
    ft_rig rig;
    ft_animator *an;
} fx;

static void fx_make(fx *f, int size, int channels)
{
    memset(f, 0, sizeof *f);
    f->img = fx_image(size, channels);
    assert_non_null(f->img);
    assert_int_equal(ft_image_create(size, size, channels, &f->out), FT_OK);
    fx_points(size, &f->lm);
    assert_int_equal(ft_rig_from_landmarks(&f->lm, size, size, &f->rig), FT_OK);
    assert_int_equal(ft_animator_create(&f->rig, size, size, &f->an), FT_OK);
}

static void fx_free(fx *f)
{
    ft_animator_destroy(f->an);
    ft_image_destroy(f->img);
    ft_image_destroy(f->out);
}

static void fx_params(ft_expr e, float w, ft_rig_params *p)
{
    ft_expr_mix m;
    ft_expr_mix_zero(&m);
    m.w[e] = w;
    ft_expr_to_params(&m, p);
}

/* ------------------------------------------------------------------ */
/* Tests                                                               */
/* ------------------------------------------------------------------ */

static void test_rig_geometry(void **state)
{
    fx f;
    (void)state;
    fx_make(&f, 128, 3);
    /* a: half the corner distance (10), widened by 12 % for landmark slack */
    assert_true(fabsf(f.rig.eye[0].a - 11.2f) < 0.05f);
    /* c0, d0 measured on the lid points: 4.5 / (1 - (4/11.2)^2) */
    assert_true(fabsf(f.rig.eye[0].c0 - 4.5f / (1.0f - 0.1276f)) < 0.1f);
    assert_true(fabsf(f.rig.eye[1].d0 - 4.5f / (1.0f - 0.1276f)) < 0.1f);
    assert_true(f.rig.eye[0].b > 1.8f * f.rig.eye[0].c0 - 1e-3f);
    assert_true(fabsf(f.rig.scale - 40.0f) < 1e-3f);
    assert_true(fabsf(f.rig.up.y + 1.0f) < 1e-4f);
    assert_true(fabsf(f.rig.mouth.M - 20.0f) < 1e-3f);
    assert_true(fabsf(f.rig.mouth.n_up - 1.5f) < 1e-3f);
    /* brow p1 is the middle point, p2 the head (nose end) */
    assert_true(fabsf(f.rig.brow[0].p1.x - 45.0f) < 1e-3f);
    assert_true(fabsf(f.rig.brow[0].p2.x - 56.0f) < 1e-3f);
    assert_true(fabsf(f.rig.brow[1].p2.x - 72.0f) < 1e-3f);
    fx_free(&f);
}

static void test_rig_errors(void **state)
{
    ft_landmarks lm;
    ft_rig rig;
    (void)state;
    fx_points(128, &lm);
    assert_int_equal(ft_rig_from_landmarks(NULL, 128, 128, &rig), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_rig_from_landmarks(&lm, 0, 128, &rig), FT_ERR_INVALID_ARG);
    lm.pt[5].x = NAN;
    assert_int_equal(ft_rig_from_landmarks(&lm, 128, 128, &rig), FT_ERR_INVALID_ARG);
    fx_points(128, &lm);
    {
        int i;   /* everything collapsed onto one point */
        for (i = 0; i < FT_NLANDMARKS; i++)
            lm.pt[i] = lm.pt[0];
    }
    assert_int_equal(ft_rig_from_landmarks(&lm, 128, 128, &rig), FT_ERR_RANGE);
    assert_non_null(strstr(ft_last_error(), "too small: its eyes are 0.0 px apart"));
    fx_points(128, &lm);
    {
        int i;   /* upside down: the mouth above the eyes */
        for (i = 0; i < FT_NLANDMARKS; i++)
            lm.pt[i].y = 127.0f - lm.pt[i].y;
    }
    assert_int_equal(ft_rig_from_landmarks(&lm, 128, 128, &rig), FT_ERR_RANGE);
    assert_string_equal(ft_last_error(), "the mouth is not below the eyes");
}

static void test_neutral_identity(void **state)
{
    static const int chans[3] = {1, 3, 4};
    int k;
    (void)state;
    for (k = 0; k < 3; k++) {
        fx f;
        ft_rig_params p;
        ft_expr_mix m;
        fx_make(&f, 96, chans[k]);
        memset(f.out->data, 0xCD, (size_t)f.out->stride * f.out->height);
        assert_int_equal(ft_animator_render(f.an, f.img, NULL, NULL, f.out), FT_OK);
        assert_int_equal(ft_test_diff_pixels(f.img, f.out), 0);
        {   /* hand-filled images are checked: a short stride, no data */
            ft_image bad = *f.out;
            bad.stride = bad.width * bad.channels - 1;
            assert_int_equal(ft_animator_render(f.an, f.img, NULL, NULL, &bad),
                             FT_ERR_INVALID_ARG);
            assert_non_null(strstr(ft_last_error(), "not a valid image"));
            bad = *f.img;
            bad.data = NULL;
            assert_int_equal(ft_animator_render(f.an, &bad, NULL, NULL, f.out),
                             FT_ERR_INVALID_ARG);
        }
        ft_expr_mix_zero(&m);
        ft_expr_to_params(&m, &p);
        ft_rig_params_apply_controls(&p, 1.0f, 0.0f, 0.0f);
        memset(f.out->data, 0xCD, (size_t)f.out->stride * f.out->height);
        assert_int_equal(ft_animator_render(f.an, f.img, &p, NULL, f.out), FT_OK);
        assert_int_equal(ft_test_diff_pixels(f.img, f.out), 0);
        fx_free(&f);
    }
}

/* Changed pixels lie inside the map's ROI, which lies inside the face's
 * influence region (the landmark box grown by half the eye distance). */
static void test_locality(void **state)
{
    fx f;
    int e, x, y;
    ft_rect bb;
    (void)state;
    fx_make(&f, 128, 3);
    bb = ft_landmarks_bbox(&f.lm);
    for (e = 0; e < FT_EXPR_COUNT; e++) {
        ft_rig_params p;
        const ft_map *m;
        long changed = 0;
        fx_params((ft_expr)e, 1.0f, &p);
        assert_int_equal(ft_animator_render(f.an, f.img, &p, NULL, f.out), FT_OK);
        m = ft_animator_map(f.an);
        /* the jaw drop reaches below the chin: the box grows by a scale */
        assert_true(m->roi_x0 >= (int)(bb.x - f.rig.scale));
        assert_true(m->roi_x1 <= (int)(bb.x + bb.w + f.rig.scale) + 1);
        assert_true(m->roi_y0 >= (int)(bb.y - f.rig.scale));
        assert_true(m->roi_y1 <= (int)(bb.y + bb.h + f.rig.scale) + 1);
        for (y = 0; y < 128; y++)
            for (x = 0; x < 128; x++) {
                int in = x >= m->roi_x0 && x < m->roi_x1 && y >= m->roi_y0 && y < m->roi_y1;
                int diff = memcmp(ft_image_px(f.img, x, y), ft_image_px(f.out, x, y), 3) != 0;
                if (diff)
                    changed++;
                if (!in)
                    assert_false(diff);
            }
        assert_true(changed > 20);   /* every unit visibly moves something */
    }
    fx_free(&f);
}

/* Finite-difference Jacobian of the backward map: positive everywhere
 * except at the mouth cavity (synthesised) and where the lids occlude the
 * eyeball (a tear, monotone). */
static void check_jacobian(fx *f, const ft_rig_params *p, int tag)
{
    const ft_map *m;
    int x, y;
    assert_int_equal(ft_animator_build_map(f->an, p, NULL), FT_OK);
    m = ft_animator_map(f->an);
    for (y = m->roi_y0; y < m->roi_y1 - 1; y++)
        for (x = m->roi_x0; x < m->roi_x1 - 1; x++) {
            const float *a = m->xy + ((size_t)y * m->width + x) * 2;
            const float *b = a + 2, *c = a + (size_t)m->width * 2;
            float j00 = b[0] - a[0], j10 = b[1] - a[1], j01 = c[0] - a[0],
                  j11 = c[1] - a[1];
            float det = j00 * j11 - j01 * j10;
            /* The lid margins are occlusion seams (the lid slides over the
             * eyeball): a tear where the map jumps, not a fold. */
            if (fabsf(j10) + fabsf(j11) > 2.5f || fabsf(j00) + fabsf(j01) > 2.5f)
                continue;
            if (ft_animator_cavity(f->an, x, y) > 0.0f ||
                ft_animator_cavity(f->an, x + 1, y) > 0.0f ||
                ft_animator_cavity(f->an, x, y + 1) > 0.0f)
                continue;
            if (!(det > 0.0f))
                print_error("case %d: det %g at %d,%d\n", tag, (double)det, x, y);
            assert_true(det > 0.0f);
        }
}

static void test_jacobian_positive(void **state)
{
    fx f;
    int e;
    ft_rig_params p;
    (void)state;
    fx_make(&f, 128, 3);
    for (e = 0; e < FT_EXPR_COUNT; e++) {
        fx_params((ft_expr)e, 1.0f, &p);
        check_jacobian(&f, &p, e);
        fx_params((ft_expr)e, FT_EXPR_MAX_WEIGHT, &p);
        check_jacobian(&f, &p, 10 + e);
    }
    ft_rig_params_neutral(&p);
    ft_rig_params_apply_controls(&p, 0.0f, 0.6f, 1.0f);
    check_jacobian(&f, &p, 20);
    ft_rig_params_neutral(&p);
    ft_rig_params_apply_controls(&p, 2.0f, -0.5f, -1.0f);
    check_jacobian(&f, &p, 21);
    fx_free(&f);
}

/* The same parameters on a face twice as big move points twice as far. */
static void test_scales_with_face(void **state)
{
    fx a, b;
    static const float probe[][2] = {{45, 36}, {44, 48}, {84, 47}, {50, 88},
                                     {64, 100}, {78, 86}, {64, 110}, {30, 44}};
    int e, k;
    (void)state;
    fx_make(&a, 128, 3);
    fx_make(&b, 256, 3);
    for (e = 0; e < FT_EXPR_COUNT; e++) {
        ft_rig_params p;
        const ft_map *ma, *mb;
        fx_params((ft_expr)e, 1.0f, &p);
        assert_int_equal(ft_animator_build_map(a.an, &p, NULL), FT_OK);
        assert_int_equal(ft_animator_build_map(b.an, &p, NULL), FT_OK);
        ma = ft_animator_map(a.an);
        mb = ft_animator_map(b.an);
        for (k = 0; k < (int)(sizeof probe / sizeof probe[0]); k++) {
            int xa = (int)probe[k][0], ya = (int)probe[k][1];
            /* pixel centre (x, y) at scale 1 is (2x + 0.5, 2y + 0.5) at scale
             * 2: average the four pixels around it */
            const float *pa = ma->xy + ((size_t)ya * 128 + xa) * 2;
            float da[2] = {pa[0] - xa, pa[1] - ya}, db[2] = {0, 0};
            int dx, dy, c;
            for (dy = 0; dy < 2; dy++)
                for (dx = 0; dx < 2; dx++) {
                    int xb = 2 * xa + dx, yb = 2 * ya + dy;
                    const float *pb = mb->xy + ((size_t)yb * 256 + xb) * 2;
                    db[0] += 0.25f * (pb[0] - xb);
                    db[1] += 0.25f * (pb[1] - yb);
                }
            if (ft_animator_cavity(b.an, 2 * xa, 2 * ya) > 0.0f ||
                ft_animator_cavity(a.an, xa, ya) > 0.0f)
                continue;
            for (c = 0; c < 2; c++)
                if (!(fabsf(db[c] - 2.0f * da[c]) <= 0.6f + 0.08f * fabsf(2.0f * da[c]))) {
                    print_error("%s probe %d: %g vs 2 * %g\n", ft_expr_name((ft_expr)e),
                                k, (double)db[c], (double)da[c]);
                    fail();
                }
        }
    }
    fx_free(&a);
    fx_free(&b);
}

static float ear(const ft_landmarks *lm, int o)
{
    const ft_point *p = lm->pt + o;
    float v1 = hypotf(p[1].x - p[5].x, p[1].y - p[5].y);
    float v2 = hypotf(p[2].x - p[4].x, p[2].y - p[4].y);
    float h = hypotf(p[0].x - p[3].x, p[0].y - p[3].y);
    return (v1 + v2) / (2.0f * h);
}

static long dark_pixels(const ft_image *im, int x0, int y0, int x1, int y1)
{
    long n = 0;
    int x, y;
    for (y = y0; y < y1; y++)
        for (x = x0; x < x1; x++)
            if (ft_image_px(im, x, y)[0] < 80 && ft_image_px(im, x, y)[2] < 80)
                n++;
    return n;
}

static void test_eyes_close(void **state)
{
    fx f;
    ft_rig_params p;
    ft_landmarks moved;
    long before, after;
    (void)state;
    fx_make(&f, 128, 3);
    assert_true(ear(&f.lm, 36) > 0.4f);
    ft_rig_params_neutral(&p);
    ft_rig_params_apply_controls(&p, 0.0f, 0.0f, 0.0f);
    ft_animator_landmarks(f.an, &p, &moved);
    assert_true(ear(&moved, 36) <= 0.05f);
    assert_true(ear(&moved, 42) <= 0.05f);
    /* and in the pixels: the dark irises are covered by lid skin */
    before = dark_pixels(f.img, 34, 44, 56, 57) + dark_pixels(f.img, 74, 44, 96, 57);
    assert_int_equal(ft_animator_render(f.an, f.img, &p, NULL, f.out), FT_OK);
    after = dark_pixels(f.out, 34, 44, 56, 57) + dark_pixels(f.out, 74, 44, 96, 57);
    assert_true(before > 80);
    assert_true(after * 20 < before);
    /* a wink: only eye 0 */
    ft_rig_params_neutral(&p);
    p.eye_open[0] = 0.0f;
    p.lower_lid[0] = 0.0f;
    ft_animator_landmarks(f.an, &p, &moved);
    assert_true(ear(&moved, 36) <= 0.05f);
    assert_true(fabsf(ear(&moved, 42) - ear(&f.lm, 42)) < 1e-3f);
    fx_free(&f);
}

static void test_eyeball_bound(void **state)
{
    fx f;
    ft_rig_params p;
    float c1, d1, c2, d2;
    (void)state;
    fx_make(&f, 128, 3);
    ft_rig_params_neutral(&p);
    p.eye_open[0] = 2.0f;
    p.lower_lid[0] = 2.0f;
    ft_animator_eye_openings(f.an, &p, 0, &c1, &d1);
    p.eye_open[0] = 10.0f;   /* clamped by the rig, not by the caller */
    p.lower_lid[0] = 10.0f;
    ft_animator_eye_openings(f.an, &p, 0, &c2, &d2);
    assert_true(c2 == c1 && d2 == d1);
    assert_true(c1 + d1 <= 1.05f * f.rig.eye[0].a + 1e-3f);
    assert_true(c1 >= f.rig.eye[0].c0 && d1 >= f.rig.eye[0].d0);
    p.eye_open[0] = -3.0f;   /* never crossed */
    p.lower_lid[0] = -3.0f;
    ft_animator_eye_openings(f.an, &p, 0, &c1, &d1);
    assert_true(c1 == 0.0f && d1 == 0.0f);
    fx_free(&f);
}

/* The response grows with the weight: mean displacement over the ROI, and
 * the landmark each unit is about. */
static void test_monotonic(void **state)
{
    fx f;
    int e, k;
    (void)state;
    fx_make(&f, 128, 3);
    for (e = 0; e < FT_EXPR_COUNT; e++) {
        double prev = -1.0;
        float prev_key = -1e9f;
        for (k = 0; k <= 4; k++) {
            ft_rig_params p;
            ft_landmarks moved;
            const ft_map *m;
            double sum = 0.0;
            float key;
            int x, y;
            fx_params((ft_expr)e, 0.25f * (float)k, &p);
            assert_int_equal(ft_animator_build_map(f.an, &p, NULL), FT_OK);
            m = ft_animator_map(f.an);
            for (y = 0; y < 128; y++)
                for (x = 0; x < 128; x++) {
                    const float *q = m->xy + ((size_t)y * 128 + x) * 2;
                    sum += fabs(q[0] - x) + fabs(q[1] - y);
                }
            assert_true(sum >= prev - 1e-6);
            if (k > 0)
                assert_true(sum > prev);
            prev = sum;
            ft_animator_landmarks(f.an, &p, &moved);
            switch (e) {
            case FT_EXPR_HAPPINESS: key = f.lm.pt[48].y - moved.pt[48].y; break; /* corner up */
            case FT_EXPR_SADNESS: key = f.lm.pt[21].y - moved.pt[21].y; break;   /* brow head up */
            case FT_EXPR_FEAR: key = moved.pt[54].x - moved.pt[48].x; break;     /* lips stretched */
            case FT_EXPR_ANGER: key = moved.pt[19].y - f.lm.pt[19].y; break;     /* brow down */
            case FT_EXPR_DISGUST: key = f.lm.pt[51].y - moved.pt[51].y; break;   /* upper lip up */
            default: key = moved.pt[57].y - moved.pt[51].y; break;               /* mouth opens */
            }
            if (k > 0 && !(key > prev_key)) {
                print_error("%s w=%g: %g after %g\n", ft_expr_name((ft_expr)e),
                            0.25 * k, (double)key, (double)prev_key);
                fail();
            }
            prev_key = key;
        }
    }
    fx_free(&f);
}

static void test_mouth_cavity(void **state)
{
    fx f;
    ft_rig_params p;
    const uint8_t *c;
    (void)state;
    fx_make(&f, 128, 3);
    ft_rig_params_neutral(&p);
    ft_rig_params_apply_controls(&p, 1.0f, 0.4f, 0.0f);
    p.teeth = 0.0f;
    assert_int_equal(ft_animator_render(f.an, f.img, &p, NULL, f.out), FT_OK);
    /* the centre of the opened mouth is the synthesised dark interior */
    assert_true(ft_animator_cavity(f.an, 64, 91) > 0.99f);
    c = ft_image_px(f.out, 64, 91);
    assert_true(c[0] < 120 && c[1] < 40 && c[2] < 50);
    /* the chin moved down with the jaw */
    {
        ft_landmarks moved;
        ft_animator_landmarks(f.an, &p, &moved);
        assert_true(moved.pt[57].y > f.lm.pt[57].y + 5.0f);
        assert_true(moved.pt[8].y > f.lm.pt[8].y + 1.0f);
        assert_true(fabsf(moved.pt[51].y - f.lm.pt[51].y) < moved.pt[57].y - f.lm.pt[57].y);
    }
    /* with no_cavity the pixels are the warped photo */
    {
        ft_render_opts ro;
        ft_render_opts_init(&ro);
        ro.no_cavity = 1;
        assert_int_equal(ft_animator_render(f.an, f.img, &p, &ro, f.out), FT_OK);
    }
    fx_free(&f);
}

static void test_render_with_post(void **state)
{
    fx f;
    ft_map *post, *shift;
    ft_image *ref;
    ft_rig_params p;
    int x, y;
    (void)state;
    fx_make(&f, 96, 3);
    assert_int_equal(ft_map_create(96, 96, &post), FT_OK);
    /* an identity post map changes nothing */
    fx_params(FT_EXPR_SURPRISE, 1.0f, &p);
    assert_int_equal(ft_image_create(96, 96, 3, &ref), FT_OK);
    assert_int_equal(ft_animator_render(f.an, f.img, &p, NULL, ref), FT_OK);
    assert_int_equal(ft_animator_render_with(f.an, f.img, &p, post, NULL, f.out), FT_OK);
    assert_int_equal(ft_test_diff_pixels(ref, f.out), 0);
    /* a post map shifting by one pixel shifts the frame */
    assert_int_equal(ft_map_create(96, 96, &shift), FT_OK);
    for (y = 0; y < 96; y++)
        for (x = 0; x < 96; x++)
            shift->xy[((size_t)y * 96 + x) * 2] = (float)x + 1.0f;
    ft_map_roi_add(shift, 0, 0, 96, 96);
    ft_rig_params_neutral(&p);
    assert_int_equal(ft_animator_render_with(f.an, f.img, &p, shift, NULL, f.out), FT_OK);
    for (y = 0; y < 96; y++)
        for (x = 0; x < 95; x++)
            assert_memory_equal(ft_image_px(f.out, x, y), ft_image_px(f.img, x + 1, y), 3);
    assert_int_equal(ft_animator_render_with(f.an, f.img, &p, NULL, NULL, NULL),
                     FT_ERR_INVALID_ARG);
    ft_map_destroy(post);
    ft_map_destroy(shift);
    ft_image_destroy(ref);
    fx_free(&f);
}

static void test_expr_names_and_parse(void **state)
{
    ft_expr_mix m;
    (void)state;
    assert_string_equal(ft_expr_name(FT_EXPR_HAPPINESS), "happiness");
    assert_null(ft_expr_name(FT_EXPR_COUNT));
    assert_int_equal(ft_expr_from_name("happy"), FT_EXPR_HAPPINESS);
    assert_int_equal(ft_expr_from_name("SAD"), FT_EXPR_SADNESS);
    assert_int_equal(ft_expr_from_name("fear"), FT_EXPR_FEAR);
    assert_int_equal(ft_expr_from_name("anger"), FT_EXPR_ANGER);
    assert_int_equal(ft_expr_from_name("disgust"), FT_EXPR_DISGUST);
    assert_int_equal(ft_expr_from_name("surprise"), FT_EXPR_SURPRISE);
    assert_int_equal(ft_expr_from_name("bored"), -1);
    assert_int_equal(ft_expr_mix_parse("happiness=0.8,surprise=0.2", &m), FT_OK);
    assert_true(fabsf(m.w[FT_EXPR_HAPPINESS] - 0.8f) < 1e-6f);
    assert_true(fabsf(m.w[FT_EXPR_SURPRISE] - 0.2f) < 1e-6f);
    assert_true(m.w[FT_EXPR_FEAR] == 0.0f);
    assert_int_equal(ft_expr_mix_parse("sad", &m), FT_OK);
    assert_true(m.w[FT_EXPR_SADNESS] == 1.0f);
    assert_int_equal(ft_expr_mix_parse("happy=x", &m),
                     FT_ERR_INVALID_ARG);
    assert_int_equal(ft_expr_mix_parse("joyful=1", &m),
                     FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "joyful"));
    assert_int_equal(ft_expr_mix_parse("happy=-0.1", &m), FT_ERR_RANGE);
    assert_int_equal(ft_expr_mix_parse("happy=2.5", &m), FT_ERR_RANGE);
    assert_int_equal(ft_expr_mix_parse("happy=nan", &m), FT_ERR_RANGE);
    assert_int_equal(ft_expr_mix_parse(NULL, &m), FT_ERR_INVALID_ARG);
    /* One expression twice, by the same name or an alias, is refused (the
     * first weight would be dropped without a word). */
    assert_int_equal(ft_expr_mix_parse("happiness=0.5,fear,happiness=0.3", &m),
                     FT_ERR_INVALID_ARG);
    assert_string_equal(ft_last_error(), "happiness is given twice");
    assert_int_equal(ft_expr_mix_parse("sadness=1,Sad=0.2", &m), FT_ERR_INVALID_ARG);
    assert_string_equal(ft_last_error(), "'Sad' is sadness again");
    /* "" is the neutral mix; a string of separators only is refused */
    m.w[FT_EXPR_FEAR] = 0.5f;
    assert_int_equal(ft_expr_mix_parse("", &m), FT_OK);
    assert_true(m.w[FT_EXPR_FEAR] == 0.0f);
    assert_int_equal(ft_expr_mix_parse(",", &m), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "',' names no expression"));
    assert_int_equal(ft_expr_mix_parse(" , ", &m), FT_ERR_INVALID_ARG);
}

/* Mixes are weighted sums of the units' offsets; the result is clamped. */
static void test_expr_mix_sum(void **state)
{
    ft_expr_mix m;
    ft_rig_params a, b, ab, n;
    (void)state;
    ft_expr_mix_zero(&m);
    m.w[FT_EXPR_HAPPINESS] = 0.5f;
    ft_expr_to_params(&m, &a);
    ft_expr_mix_zero(&m);
    m.w[FT_EXPR_SURPRISE] = 0.5f;
    ft_expr_to_params(&m, &b);
    ft_expr_mix_zero(&m);
    m.w[FT_EXPR_HAPPINESS] = 0.5f;
    m.w[FT_EXPR_SURPRISE] = 0.5f;
    ft_expr_to_params(&m, &ab);
    ft_rig_params_neutral(&n);
    assert_true(fabsf((ab.corner_lift - n.corner_lift) -
                      ((a.corner_lift - n.corner_lift) + (b.corner_lift - n.corner_lift))) < 1e-5f);
    assert_true(fabsf((ab.brow_raise[0] - n.brow_raise[0]) -
                      ((a.brow_raise[0] - n.brow_raise[0]) + (b.brow_raise[0] - n.brow_raise[0]))) < 1e-5f);
    assert_true(fabsf((ab.eye_open[1] - n.eye_open[1]) -
                      ((a.eye_open[1] - n.eye_open[1]) + (b.eye_open[1] - n.eye_open[1]))) < 1e-5f);
    /* a huge weight clamps */
    ft_expr_mix_zero(&m);
    m.w[FT_EXPR_SURPRISE] = 1000.0f;
    ft_expr_to_params(&m, &a);
    assert_true(a.eye_open[0] <= 2.0f && a.mouth_open <= 0.8f && a.brow_raise[0] <= 1.0f);
}

static void test_timeline_basic(void **state)
{
    ft_timeline *tl = NULL;
    ft_expr_mix m;
    ft_rig_params p0, p1, pm;
    int i, n, blinked = 0;
    float minb = 1.0f;
    (void)state;
    ft_expr_mix_zero(&m);
    m.w[FT_EXPR_SURPRISE] = 1.0f;
    assert_int_equal(ft_timeline_create_default(&m, 3.0f, 25, 1, 1, &tl), FT_OK);
    n = ft_timeline_frames(tl);
    assert_int_equal(n, 75);
    assert_int_equal(ft_timeline_fps(tl), 25);
    /* looping: the end meets the start */
    ft_timeline_set_blink(tl, 0);
    ft_timeline_eval(tl, 0.0f, &p0);
    ft_timeline_eval(tl, 3.0f - 1e-4f, &p1);
    assert_true(fabsf(p0.mouth_open - p1.mouth_open) < 1e-2f);
    assert_true(fabsf(p0.brow_raise[0] - p1.brow_raise[0]) < 1e-2f);
    ft_timeline_eval(tl, 1.5f, &pm);
    assert_true(pm.mouth_open > 0.2f && pm.eye_open[0] > 1.2f);
    /* blinks */
    ft_timeline_set_blink(tl, 1);
    for (i = 0; i < n; i++) {
        float b = ft_timeline_blink(tl, ft_timeline_frame_time(tl, i));
        assert_true(b >= 0.0f && b <= 1.0f);
        if (b < minb)
            minb = b;
        if (b < 0.5f)
            blinked++;
    }
    assert_true(minb < 0.2f);
    assert_true(blinked >= 2 && blinked <= 12);   /* a blink, not a long closure */
    ft_timeline_destroy(tl);
    assert_int_equal(ft_timeline_create(0.0f, 25, 0, 0, &tl), FT_ERR_RANGE);
    assert_int_equal(ft_timeline_create(2.0f, 0, 0, 0, &tl), FT_ERR_RANGE);
    assert_int_equal(ft_timeline_create(2.0f, -5, 0, 0, &tl), FT_ERR_RANGE);
    assert_int_equal(ft_timeline_create(601.0f, 25, 0, 0, &tl), FT_ERR_RANGE);
}

static void test_timeline_json(void **state)
{
    static const char good[] =
        "{\"duration\": 2, \"fps\": 10, \"loop\": false, \"blink\": false,"
        " \"keyframes\": ["
        "  {\"t\": 0, \"expr\": {\"happy\": 0}, \"ease\": \"linear\"},"
        "  {\"t\": 1, \"expr\": {\"happiness\": 1}, \"eyes\": 0.5, \"mouth\": 0.2,"
        "   \"brows\": 0.5, \"ease\": \"hold\"},"
        "  {\"t\": 2, \"expr\": \"sad=1\"}]}";
    static const char *const bad[] = {
        "", "[]", "{\"keyframes\": []}", "{\"keyframes\": [{\"expr\": {}}]}",
        "{\"fps\": 0, \"keyframes\": [{\"t\": 0}]}",
        "{\"keyframes\": [{\"t\": 0, \"expr\": {\"bored\": 1}}]}",
        "{\"keyframes\": [{\"t\": 0, \"ease\": \"bouncy\"}]}",
        "{\"keyframes\": [{\"t\": 0, \"eyes\": 5}]}",
        "{\"duration\": 1, \"keyframes\": [{\"t\": 2}]}",
        "{\"keyframes\": [{\"t\": 0, \"expr\": {\"happy\": 3}}]}",
        "{\"loop\": 1, \"keyframes\": [{\"t\": 0}]}", "{\"keyframes\": [1]}",
        "{\"keyframes\": [{\"t\": 0, \"expr\": {\"happy\": 1, \"happiness\": 0.5}}]}",
        "{\"keyframes\": [{\"t\": 0, \"expr\": \"fear=1,fear=0\"}]}",
    };
    ft_timeline *tl = NULL;
    ft_rig_params p;
    size_t i;
    (void)state;
    assert_int_equal(ft_timeline_parse_json(good, strlen(good), &tl),
                     FT_OK);
    assert_int_equal(ft_timeline_frames(tl), 20);
    assert_int_equal(ft_timeline_loop(tl), 0);
    ft_timeline_eval(tl, 0.5f, &p);            /* linear half way to happiness */
    assert_true(p.corner_lift > 0.15f && p.corner_lift < 0.3f);
    ft_timeline_eval(tl, 1.5f, &p);            /* hold: still the key at t = 1 */
    assert_true(p.corner_lift > 0.3f);
    assert_true(fabsf(p.eye_open[0] - 0.5f * 0.85f) < 1e-3f);
    ft_timeline_eval(tl, 2.0f, &p);            /* the last key: sadness */
    assert_true(p.corner_lift < -0.2f);
    ft_timeline_destroy(tl);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        tl = NULL;
        assert_int_not_equal(ft_timeline_parse_json(bad[i], strlen(bad[i]), &tl), FT_OK);
        assert_null(tl);
        assert_true(ft_last_error()[0] != '\0');
    }
}

/* The threaded map build gives the same map as one thread. */
static void test_threads_same_map(void **state)
{
    fx f;
    ft_rig_params p;
    ft_render_opts ro;
    float *one;
    size_t n = (size_t)2 * 128 * 128;
    int t;
    (void)state;
    fx_make(&f, 128, 3);
    fx_params(FT_EXPR_SURPRISE, 1.0f, &p);
    ft_render_opts_init(&ro);
    assert_int_equal(ft_animator_build_map(f.an, &p, &ro), FT_OK);
    one = malloc(n * sizeof *one);
    assert_non_null(one);
    memcpy(one, ft_animator_map(f.an)->xy, n * sizeof *one);
    for (t = 2; t <= 5; t += 3) {
        ro.threads = t;
        assert_int_equal(ft_animator_build_map(f.an, &p, &ro), FT_OK);
        assert_memory_equal(one, ft_animator_map(f.an)->xy, n * sizeof *one);
    }
    free(one);
    fx_free(&f);
}

static void test_controls(void **state)
{
    fx f;
    ft_rig_params p;
    ft_landmarks moved;
    (void)state;
    fx_make(&f, 128, 3);
    ft_rig_params_neutral(&p);
    ft_rig_params_apply_controls(&p, 1.0f, 0.0f, 1.0f);
    ft_animator_landmarks(f.an, &p, &moved);
    assert_true(moved.pt[19].y < f.lm.pt[19].y - 2.0f);   /* raised */
    ft_rig_params_neutral(&p);
    ft_rig_params_apply_controls(&p, 1.0f, 0.0f, -1.0f);
    ft_animator_landmarks(f.an, &p, &moved);
    assert_true(moved.pt[19].y > f.lm.pt[19].y + 1.0f);   /* lowered */
    fx_free(&f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rig_geometry),
        cmocka_unit_test(test_rig_errors),
        cmocka_unit_test(test_neutral_identity),
        cmocka_unit_test(test_locality),
        cmocka_unit_test(test_jacobian_positive),
        cmocka_unit_test(test_scales_with_face),
        cmocka_unit_test(test_eyes_close),
        cmocka_unit_test(test_eyeball_bound),
        cmocka_unit_test(test_monotonic),
        cmocka_unit_test(test_mouth_cavity),
        cmocka_unit_test(test_render_with_post),
        cmocka_unit_test(test_expr_names_and_parse),
        cmocka_unit_test(test_expr_mix_sum),
        cmocka_unit_test(test_timeline_basic),
        cmocka_unit_test(test_timeline_json),
        cmocka_unit_test(test_threads_same_map),
        cmocka_unit_test(test_controls),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
