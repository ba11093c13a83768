/* Caricature maps on synthetic faces: identity, injectivity, Brennan point
 * motion, identity far from the face, option parsing, errors. */
#include <unistd.h>
#include "ft_test.h"
#include "ft_test_face.h"

#include "facetoon/caricature.h"

#define W 200
#define H 220

static void make_face(ft_landmarks *face, ft_landmarks *mean)
{
    ft_test_face_params p;
    ft_test_face_default(&p, 100.0f, 105.0f, 90.0f);
    ft_test_face(&p, mean);
    /* this face: wider jaw, eyes closer together, bigger mouth */
    p.jaw_w *= 1.08f;
    p.eye_dx *= 0.92f;
    p.mouth_w *= 1.12f;
    p.nose_len *= 1.1f;
    ft_test_face(&p, face);
}

static const float *at(const ft_map *m, int x, int y)
{
    return m->xy + ((size_t)y * m->width + x) * 2;
}

/* Jacobian determinant of the map by forward differences, minimum over all
 * pixels; also checks every value is finite. */
static double min_jacobian(const ft_map *m)
{
    double mn = 1e30;
    int x, y;
    for (y = 0; y + 1 < m->height; y++)
        for (x = 0; x + 1 < m->width; x++) {
            const float *p = at(m, x, y), *px = at(m, x + 1, y), *py = at(m, x, y + 1);
            double a = px[0] - p[0], b = py[0] - p[0];
            double c = px[1] - p[1], d = py[1] - p[1], j = a * d - b * c;
            assert_true(isfinite(p[0]) && isfinite(p[1]));
            if (j < mn)
                mn = j;
        }
    return mn;
}

static void test_identity(void **state)
{
    ft_landmarks face, mean, out;
    ft_caricature_opts o;
    ft_map *m;
    ft_image *src = ft_test_gradient(W, H, 3, 7), *dst = NULL;
    int i;
    (void)state;
    make_face(&face, &mean);
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    assert_int_equal(ft_image_create(W, H, 3, &dst), FT_OK);
    ft_caricature_opts_init(&o);
    /* k = 1, amount 0 with a mode, and NONE with an amount: all identity */
    o.trapezoid = FT_TRAPEZOID_UPRIGHT;
    o.trapezoid_amount = 0.0f;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, &out), FT_OK);
    assert_true(m->roi_x1 <= m->roi_x0 || m->roi_y1 <= m->roi_y0);
    assert_int_equal(ft_remap(src, m, NULL, dst), FT_OK);
    assert_int_equal(ft_test_diff_pixels(src, dst), 0);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        assert_true(out.pt[i].x == face.pt[i].x);
        assert_true(out.pt[i].y == face.pt[i].y);
    }
    o.trapezoid = FT_TRAPEZOID_NONE;
    o.trapezoid_amount = 0.7f;
    /* the mean is not needed when k = 1 */
    assert_int_equal(ft_caricature_build(&face, NULL, &o, m, &out), FT_OK);
    assert_int_equal(ft_remap(src, m, NULL, dst), FT_OK);
    assert_int_equal(ft_test_diff_pixels(src, dst), 0);
    ft_map_destroy(m);
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

static void check_trapezoid(ft_trapezoid_mode mode, int shrink, float amount)
{
    ft_landmarks face, mean, out;
    ft_caricature_opts o;
    ft_map *m;
    int x, y, moved = 0;
    make_face(&face, &mean);
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    ft_caricature_opts_init(&o);
    o.trapezoid = mode;
    o.trapezoid_shrink = shrink;
    o.trapezoid_amount = amount;
    assert_int_equal(ft_caricature_build(&face, NULL, &o, m, &out), FT_OK);
    for (y = 0; y < H; y++) {
        /* rows keep their height and are strictly increasing in x */
        for (x = 0; x < W; x++) {
            assert_float_equal(at(m, x, y)[1], (float)y, 1e-4);
            if (x > 0)
                assert_true(at(m, x, y)[0] > at(m, x - 1, y)[0] + 0.05f);
            if (fabsf(at(m, x, y)[0] - (float)x) > 0.5f)
                moved++;
        }
        /* the frame edges stay put: no tearing */
        assert_float_equal(at(m, 0, y)[0], 0.0f, 1e-3);
        assert_float_equal(at(m, W - 1, y)[0], (float)(W - 1), 1e-3);
    }
    assert_true(moved > 1000);
    assert_true(min_jacobian(m) > 0.0);
    /* upright stretch: the chin row widens (its source is narrower), the
     * top of the head row does not */
    {
        int yb = (int)face.pt[8].y - 2, yt = (int)(face.pt[19].y - 20);
        float wb = at(m, 150, yb)[0] - at(m, 50, yb)[0];
        float wt = at(m, 150, yt)[0] - at(m, 50, yt)[0];
        if (mode == FT_TRAPEZOID_UPRIGHT)
            assert_true(wb < wt); /* bottom samples a narrower source: wider */
        else
            assert_true(wb > wt);
    }
    /* points follow: the landmark's output position maps back onto it */
    for (x = 0; x < FT_NLANDMARKS; x++) {
        int px = (int)floorf(out.pt[x].x + 0.5f), py = (int)floorf(out.pt[x].y + 0.5f);
        assert_float_equal(out.pt[x].y, face.pt[x].y, 1e-4);
        assert_float_equal(at(m, px, py)[0], face.pt[x].x, 1.5);
    }
    ft_map_destroy(m);
}

static void test_trapezoid_injective(void **state)
{
    (void)state;
    check_trapezoid(FT_TRAPEZOID_UPRIGHT, 0, 0.5f);
    check_trapezoid(FT_TRAPEZOID_UPRIGHT, 1, 1.0f);
    check_trapezoid(FT_TRAPEZOID_INVERTED, 0, 1.0f);
    check_trapezoid(FT_TRAPEZOID_INVERTED, 1, 0.6f);
}

static void test_trapezoid_near_edge(void **state)
{
    /* a face touching the frame: the amount is limited, the map stays
     * injective */
    ft_test_face_params p;
    ft_landmarks face;
    ft_caricature_opts o;
    ft_map *m;
    int x, y;
    (void)state;
    ft_test_face_default(&p, 52.0f, 120.0f, 95.0f);
    ft_test_face(&p, &face);
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    ft_caricature_opts_init(&o);
    o.trapezoid = FT_TRAPEZOID_INVERTED;
    o.trapezoid_shrink = 1;
    o.trapezoid_amount = 1.0f;
    assert_int_equal(ft_caricature_build(&face, NULL, &o, m, NULL), FT_OK);
    for (y = 0; y < H; y++)
        for (x = 1; x < W; x++)
            assert_true(at(m, x, y)[0] > at(m, x - 1, y)[0]);
    assert_true(min_jacobian(m) > 0.0);
    ft_map_destroy(m);
}

static void test_rotated_face(void **state)
{
    /* a face rolled by 20 degrees: the trapezoid follows the face's axis,
     * stays injective and leaves the frame edges alone */
    ft_landmarks face, mean, rf, rm, out;
    ft_caricature_opts o;
    ft_map *m;
    const double a = 20.0 * 3.14159265358979 / 180.0;
    double ang0, ang1, w0, w1;
    int i, y;
    (void)state;
    make_face(&face, &mean);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double dx = face.pt[i].x - 100.0, dy = face.pt[i].y - 105.0;
        double mx = mean.pt[i].x - 100.0, my = mean.pt[i].y - 105.0;
        rf.pt[i].x = (float)(100.0 + dx * cos(a) - dy * sin(a));
        rf.pt[i].y = (float)(105.0 + dx * sin(a) + dy * cos(a));
        rm.pt[i].x = (float)(100.0 + mx * cos(a) - my * sin(a));
        rm.pt[i].y = (float)(105.0 + mx * sin(a) + my * cos(a));
    }
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    ft_caricature_opts_init(&o);
    o.trapezoid = FT_TRAPEZOID_INVERTED;
    o.trapezoid_amount = 0.8f;
    o.exaggerate = 1.8f;
    assert_int_equal(ft_caricature_build(&rf, &rm, &o, m, &out), FT_OK);
    assert_true(min_jacobian(m) > 0.0);
    for (y = 0; y < H; y++) {
        assert_float_equal(at(m, 0, y)[0], 0.0f, 1e-3);
        assert_float_equal(at(m, W - 1, y)[0], (float)(W - 1), 1e-3);
    }
    for (i = 0; i < FT_NLANDMARKS; i++) {
        int px = (int)floorf(out.pt[i].x + 0.5f), py = (int)floorf(out.pt[i].y + 0.5f);
        assert_float_equal(at(m, px, py)[0], rf.pt[i].x, 3.0);
        assert_float_equal(at(m, px, py)[1], rf.pt[i].y, 3.0);
    }
    /* wide top: the brows spread along the (rotated) eye line */
    o.exaggerate = 1.0f;
    assert_int_equal(ft_caricature_build(&rf, NULL, &o, m, &out), FT_OK);
    w0 = hypot(rf.pt[26].x - rf.pt[17].x, rf.pt[26].y - rf.pt[17].y);
    w1 = hypot(out.pt[26].x - out.pt[17].x, out.pt[26].y - out.pt[17].y);
    ang0 = atan2(rf.pt[26].y - rf.pt[17].y, rf.pt[26].x - rf.pt[17].x);
    ang1 = atan2(out.pt[26].y - out.pt[17].y, out.pt[26].x - out.pt[17].x);
    assert_true(w1 > w0 + 5.0);
    assert_float_equal(ang1, ang0, 0.02);
    assert_true(min_jacobian(m) > 0.0);
    ft_map_destroy(m);
}

static void test_brennan_points(void **state)
{
    ft_landmarks face, mean, out, pk;
    ft_caricature_opts o;
    ft_map *m;
    int i;
    float ks[] = {0.5f, 1.5f, 2.0f, 2.5f};
    size_t j;
    (void)state;
    make_face(&face, &mean);
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    for (j = 0; j < sizeof ks / sizeof *ks; j++) {
        ft_caricature_opts_init(&o);
        o.exaggerate = ks[j];
        assert_int_equal(ft_caricature_build(&face, &mean, &o, m, &out), FT_OK);
        ft_caricature_points(&face, &mean, ks[j], &pk);
        /* mesh vertices (0-59) land at mean + k (p - mean) */
        for (i = 0; i < 60; i++) {
            assert_float_equal(out.pt[i].x, pk.pt[i].x, 1e-3);
            assert_float_equal(out.pt[i].y, pk.pt[i].y, 1e-3);
        }
        /* inner lip follows the mesh: near its exaggerated place */
        for (i = 60; i < 68; i++) {
            assert_float_equal(out.pt[i].x, pk.pt[i].x, 3.0);
            assert_float_equal(out.pt[i].y, pk.pt[i].y, 3.0);
        }
        /* the backward map sends each output landmark back to the photo's */
        for (i = 0; i < FT_NLANDMARKS; i++) {
            int px = (int)floorf(out.pt[i].x + 0.5f), py = (int)floorf(out.pt[i].y + 0.5f);
            assert_float_equal(at(m, px, py)[0], face.pt[i].x, 1.0 + ks[j]);
            assert_float_equal(at(m, px, py)[1], face.pt[i].y, 1.0 + ks[j]);
        }
        assert_true(min_jacobian(m) > 0.0);
        /* identity far from the face */
        assert_float_equal(at(m, 0, 0)[0], 0.0f, 1e-6);
        assert_float_equal(at(m, W - 1, H - 1)[1], (float)(H - 1), 1e-6);
        assert_true(m->roi_x0 > 0 || m->roi_y0 > 0 || m->roi_x1 < W || m->roi_y1 < H);
    }
    ft_map_destroy(m);
}

/* Distance of the output landmarks from the mean grows linearly in k. */
static void test_brennan_linear(void **state)
{
    ft_landmarks face, mean, out;
    ft_caricature_opts o;
    ft_map *m;
    double sk = 0, sd = 0, skk = 0, skd = 0, sdd = 0, r2, n = 0;
    int s, i;
    (void)state;
    make_face(&face, &mean);
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    for (s = 0; s <= 10; s++) {
        double k = 1.0 + s * 0.1, d = 0;
        ft_caricature_opts_init(&o);
        o.exaggerate = (float)k;
        assert_int_equal(ft_caricature_build(&face, &mean, &o, m, &out), FT_OK);
        for (i = 0; i < FT_NLANDMARKS; i++)
            d += hypot(out.pt[i].x - mean.pt[i].x, out.pt[i].y - mean.pt[i].y);
        d /= FT_NLANDMARKS;
        sk += k;
        sd += d;
        skk += k * k;
        skd += k * d;
        sdd += d * d;
        n++;
    }
    r2 = (n * skd - sk * sd) * (n * skd - sk * sd) /
         ((n * skk - sk * sk) * (n * sdd - sd * sd));
    assert_true(r2 >= 0.98);
    ft_map_destroy(m);
}

static void test_pixels_follow(void **state)
{
    /* a dot painted at a landmark appears at its caricatured position */
    ft_landmarks face, mean, out;
    ft_caricature_opts o;
    ft_map *m;
    ft_image *src, *dst;
    int x, y, lm = 8, bx = 0, by = 0, best = 1 << 30;
    (void)state;
    make_face(&face, &mean);
    assert_int_equal(ft_image_create(W, H, 1, &src), FT_OK);
    assert_int_equal(ft_image_create(W, H, 1, &dst), FT_OK);
    memset(src->data, 200, (size_t)W * H);
    for (y = -1; y <= 1; y++)
        for (x = -1; x <= 1; x++)
            *ft_image_px(src, (int)face.pt[lm].x + x, (int)face.pt[lm].y + y) = 0;
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    ft_caricature_opts_init(&o);
    o.exaggerate = 2.5f;
    o.trapezoid = FT_TRAPEZOID_INVERTED;
    o.trapezoid_amount = 0.4f;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, &out), FT_OK);
    assert_int_equal(ft_remap(src, m, NULL, dst), FT_OK);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++)
            if (*ft_image_px(dst, x, y) < best) {
                best = *ft_image_px(dst, x, y);
                bx = x;
                by = y;
            }
    assert_true(best < 100);
    assert_float_equal((float)bx, out.pt[lm].x, 2.5);
    assert_float_equal((float)by, out.pt[lm].y, 2.5);
    ft_map_destroy(m);
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

static void test_errors(void **state)
{
    ft_landmarks face, mean;
    ft_caricature_opts o;
    ft_map *m;
    (void)state;
    make_face(&face, &mean);
    assert_int_equal(ft_map_create(W, H, &m), FT_OK);
    ft_caricature_opts_init(&o);
    assert_int_equal(ft_caricature_build(NULL, &mean, &o, m, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_caricature_build(&face, &mean, &o, NULL, NULL), FT_ERR_INVALID_ARG);
    o.exaggerate = 3.5f;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, NULL), FT_ERR_RANGE);
    o.exaggerate = NAN;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, NULL), FT_ERR_RANGE);
    o.exaggerate = 2.0f;
    assert_int_equal(ft_caricature_build(&face, NULL, &o, m, NULL), FT_ERR_INVALID_ARG);
    o.exaggerate = 1.0f;
    o.trapezoid_amount = 1.5f;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, NULL), FT_ERR_RANGE);
    o.trapezoid_amount = 0.5f;
    o.trapezoid = (ft_trapezoid_mode)7;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, NULL), FT_ERR_RANGE);
    ft_caricature_opts_init(&o);
    o.exaggerate = 2.0f;
    face.pt[3].x = NAN;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, NULL), FT_ERR_INVALID_ARG);
    make_face(&face, &mean);
    mean.pt[5].y = INFINITY;
    assert_int_equal(ft_caricature_build(&face, &mean, &o, m, NULL), FT_ERR_INVALID_ARG);
    /* all points in one spot: degenerate */
    memset(&face, 0, sizeof face);
    assert_int_equal(ft_caricature_build(&face, &face, &o, m, NULL), FT_ERR_INVALID_ARG);
    /* a point far outside (finite): its triangles are clipped in double
     * (the int conversion overflowed and the fill ran for minutes) */
    make_face(&face, &mean);
    face.pt[30].x = 1e30f;
    alarm(60);
    {
        ft_status st = ft_caricature_build(&face, &mean, &o, m, NULL);
        assert_true(st == FT_OK || st == FT_ERR_INVALID_ARG || st == FT_ERR_RANGE);
    }
    alarm(0);
    ft_map_destroy(m);
}

static void test_parse(void **state)
{
    ft_caricature_opts o;
    (void)state;
    ft_caricature_opts_init(&o);
    assert_int_equal(ft_trapezoid_parse("upright", &o), FT_OK);
    assert_int_equal(o.trapezoid, FT_TRAPEZOID_UPRIGHT);
    assert_int_equal(o.trapezoid_shrink, 0);
    assert_float_equal(o.trapezoid_amount, 0.3f, 1e-6);
    assert_int_equal(ft_trapezoid_parse("inverted-shrink:0.45", &o), FT_OK);
    assert_int_equal(o.trapezoid, FT_TRAPEZOID_INVERTED);
    assert_int_equal(o.trapezoid_shrink, 1);
    assert_float_equal(o.trapezoid_amount, 0.45f, 1e-6);
    assert_int_equal(ft_trapezoid_parse("upright-stretch:1", &o), FT_OK);
    assert_int_equal(o.trapezoid_shrink, 0);
    assert_int_equal(ft_trapezoid_parse("none", &o), FT_OK);
    assert_int_equal(o.trapezoid, FT_TRAPEZOID_NONE);
    assert_int_equal(ft_trapezoid_parse("upright:1.5", &o), FT_ERR_RANGE);
    assert_int_equal(ft_trapezoid_parse("upright:-0.1", &o), FT_ERR_RANGE);
    assert_int_equal(ft_trapezoid_parse("upright:", &o), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_trapezoid_parse("upright:0.2x", &o), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_trapezoid_parse("sideways", &o), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_trapezoid_parse("upright-squash", &o), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_trapezoid_parse("", &o), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_trapezoid_parse(NULL, &o), FT_ERR_INVALID_ARG);
    assert_int_equal(o.trapezoid, FT_TRAPEZOID_NONE); /* failures change nothing */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identity),
        cmocka_unit_test(test_trapezoid_injective),
        cmocka_unit_test(test_trapezoid_near_edge),
        cmocka_unit_test(test_rotated_face),
        cmocka_unit_test(test_brennan_points),
        cmocka_unit_test(test_brennan_linear),
        cmocka_unit_test(test_pixels_follow),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
