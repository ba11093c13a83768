/* warp: identity, fast remap against the float reference, threads, ROI,
 * composition (also of a formula with a map), reset, extend rules, errors. */
#include <math.h>
#include "ft_test.h"
#include "warp/compose.h"

static ft_map *random_map(int w, int h, unsigned seed, float amp)
{
    ft_map *m = NULL;
    int x, y;
    if (ft_map_create(w, h, &m) != FT_OK)
        return NULL;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            float *p = m->xy + ((size_t)y * w + x) * 2;
            seed = seed * 1664525u + 1013904223u;
            p[0] = (float)x + amp * ((float)((seed >> 8) & 0xFFFF) / 65535.0f - 0.5f);
            seed = seed * 1664525u + 1013904223u;
            p[1] = (float)y + amp * ((float)((seed >> 8) & 0xFFFF) / 65535.0f - 0.5f);
        }
    ft_map_roi_add(m, 0, 0, w, h);
    return m;
}

static int max_abs_diff(const ft_image *a, const ft_image *b)
{
    int x, y, c, worst = 0;
    for (y = 0; y < a->height; y++)
        for (x = 0; x < a->width; x++)
            for (c = 0; c < a->channels; c++) {
                int d = abs((int)ft_image_px(a, x, y)[c] - (int)ft_image_px(b, x, y)[c]);
                if (d > worst)
                    worst = d;
            }
    return worst;
}

static void test_identity(void **state)
{
    static const int chans[3] = {1, 3, 4};
    int k;
    (void)state;
    for (k = 0; k < 3; k++) {
        ft_image *src = ft_test_gradient(37, 29, chans[k], 3), *dst = NULL;
        ft_map *m = NULL;
        ft_remap_opts o;
        assert_int_equal(ft_map_create(37, 29, &m), FT_OK);
        assert_int_equal(ft_image_create(37, 29, chans[k], &dst), FT_OK);
        ft_remap_opts_init(&o);
        /* identity with an empty ROI and with a full ROI */
        memset(dst->data, 0xCD, (size_t)dst->stride * dst->height);
        assert_int_equal(ft_remap(src, m, &o, dst), FT_OK);
        assert_int_equal(ft_test_diff_pixels(src, dst), 0);
        ft_map_roi_add(m, 0, 0, 37, 29);
        memset(dst->data, 0xCD, (size_t)dst->stride * dst->height);
        assert_int_equal(ft_remap(src, m, &o, dst), FT_OK);
        assert_int_equal(ft_test_diff_pixels(src, dst), 0);
        o.threads = 3;
        memset(dst->data, 0xCD, (size_t)dst->stride * dst->height);
        assert_int_equal(ft_remap(src, m, &o, dst), FT_OK);
        assert_int_equal(ft_test_diff_pixels(src, dst), 0);
        ft_map_destroy(m);
        ft_image_destroy(src);
        ft_image_destroy(dst);
    }
}

/* The fixed-point path agrees with the float reference within 1 level. */
static void test_fast_matches_reference(void **state)
{
    static const int chans[3] = {1, 3, 4};
    int k, e;
    (void)state;
    for (k = 0; k < 3; k++)
        for (e = 0; e < 2; e++) {
            ft_image *src = ft_test_gradient(64, 48, chans[k], 5), *a = NULL, *b = NULL;
            ft_map *m = random_map(64, 48, 7u + (unsigned)k, 9.0f);
            ft_remap_opts o;
            assert_non_null(m);
            assert_int_equal(ft_image_create(64, 48, chans[k], &a), FT_OK);
            assert_int_equal(ft_image_create(64, 48, chans[k], &b), FT_OK);
            ft_remap_opts_init(&o);
            o.extend = e ? FT_EXTEND_BACKGROUND : FT_EXTEND_CLAMP;
            o.background[0] = 10;
            o.background[1] = 200;
            o.background[2] = 30;
            assert_int_equal(ft_remap(src, m, &o, a), FT_OK);
            assert_int_equal(ft_remap_reference(src, m, &o, b), FT_OK);
            assert_true(max_abs_diff(a, b) <= 1);
            ft_map_destroy(m);
            ft_image_destroy(src);
            ft_image_destroy(a);
            ft_image_destroy(b);
        }
}

static void test_threads_identical(void **state)
{
    ft_image *src = ft_test_gradient(80, 200, 3, 4), *a = NULL, *b = NULL;
    ft_map *m = random_map(80, 200, 3u, 6.0f);
    ft_remap_opts o;
    int t;
    (void)state;
    assert_int_equal(ft_image_create(80, 200, 3, &a), FT_OK);
    assert_int_equal(ft_image_create(80, 200, 3, &b), FT_OK);
    ft_remap_opts_init(&o);
    assert_int_equal(ft_remap(src, m, &o, a), FT_OK);
    for (t = 2; t <= 8; t += 3) {
        o.threads = t;
        memset(b->data, 0, (size_t)b->stride * b->height);
        assert_int_equal(ft_remap(src, m, &o, b), FT_OK);
        assert_int_equal(ft_test_diff_pixels(a, b), 0);
    }
    ft_map_destroy(m);
    ft_image_destroy(src);
    ft_image_destroy(a);
    ft_image_destroy(b);
}

/* Outside the ROI pixels are copied; inside they follow the map. */
static void test_roi(void **state)
{
    ft_image *src = ft_test_gradient(50, 40, 3, 3), *dst = NULL;
    ft_map *m = NULL;
    int x, y;
    (void)state;
    assert_int_equal(ft_map_create(50, 40, &m), FT_OK);
    assert_int_equal(ft_image_create(50, 40, 3, &dst), FT_OK);
    for (y = 10; y < 20; y++)
        for (x = 5; x < 25; x++)
            m->xy[((size_t)y * 50 + x) * 2] = (float)(x + 2);
    ft_map_roi_add(m, 5, 10, 25, 20);
    assert_int_equal(m->roi_x0, 5);
    assert_int_equal(m->roi_y1, 20);
    assert_int_equal(ft_remap(src, m, NULL, dst), FT_OK);
    for (y = 0; y < 40; y++)
        for (x = 0; x < 50; x++) {
            int in = x >= 5 && x < 25 && y >= 10 && y < 20;
            assert_memory_equal(ft_image_px(dst, x, y), ft_image_px(src, in ? x + 2 : x, y), 3);
        }
    /* reset: identity again, empty ROI */
    ft_map_reset_roi(m);
    assert_int_equal(m->roi_x1 - m->roi_x0, 0);
    assert_true(m->xy[((size_t)15 * 50 + 10) * 2] == 10.0f);
    assert_int_equal(ft_remap(src, m, NULL, dst), FT_OK);
    assert_int_equal(ft_test_diff_pixels(src, dst), 0);
    ft_map_destroy(m);
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

static void test_compose(void **state)
{
    ft_map *a = NULL, *b = NULL, *out = NULL, *id = NULL;
    int x, y;
    (void)state;
    assert_int_equal(ft_map_create(30, 20, &a), FT_OK);
    assert_int_equal(ft_map_create(30, 20, &b), FT_OK);
    assert_int_equal(ft_map_create(30, 20, &out), FT_OK);
    assert_int_equal(ft_map_create(30, 20, &id), FT_OK);
    for (y = 0; y < 20; y++)
        for (x = 0; x < 30; x++) {
            a->xy[((size_t)y * 30 + x) * 2] = (float)x + 1.5f;       /* shift right 1.5 */
            b->xy[((size_t)y * 30 + x) * 2 + 1] = (float)y - 0.75f;  /* shift up 0.75 */
        }
    ft_map_roi_add(a, 0, 0, 30, 20);
    ft_map_roi_add(b, 0, 0, 30, 20);
    assert_int_equal(ft_map_compose(a, b, out), FT_OK);
    /* out(y) = b(a(y)): both shifts, inside where a(y) stays in the map */
    for (y = 0; y < 20; y++)
        for (x = 0; x < 27; x++) {
            const float *p = out->xy + ((size_t)y * 30 + x) * 2;
            assert_true(fabsf(p[0] - ((float)x + 1.5f)) < 1e-4f);
            assert_true(fabsf(p[1] - ((float)y - 0.75f)) < 1e-4f);
        }
    /* identity on either side */
    assert_int_equal(ft_map_compose(id, b, out), FT_OK);
    assert_memory_equal(out->xy, b->xy, sizeof(float) * 2 * 30 * 20);
    assert_int_equal(ft_map_compose(a, id, out), FT_OK);
    for (y = 0; y < 20; y++)
        for (x = 0; x < 30; x++) {
            const float *p = out->xy + ((size_t)y * 30 + x) * 2;
            assert_true(fabsf(p[0] - ((float)x + 1.5f)) < 1e-4f);
            assert_true(fabsf(p[1] - (float)y) < 1e-4f);
        }
    assert_int_equal(ft_map_compose(a, b, a), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_map_compose(NULL, b, out), FT_ERR_INVALID_ARG);
    ft_map_destroy(a);
    ft_map_destroy(b);
    ft_map_destroy(out);
    ft_map_destroy(id);
}

/* warp/compose.h: a formula's backward mapping composed with a map agrees
 * with ft_map_compose of the formula's stored map, keeps the map outside
 * the box, and is the formula itself without a map. */
static void shift_back(const void *ctx, double x, double y, double *sx, double *sy)
{
    const double *d = ctx;
    *sx = x + d[0];
    *sy = y + d[1];
}

static void test_compose_back(void **state)
{
    const double shift[2] = {1.25, -0.5};
    ft_map *a = NULL, *b = random_map(40, 30, 7u, 1.6f), *out = NULL, *ref = NULL;
    int x, y;
    (void)state;
    assert_non_null(b);
    assert_int_equal(ft_map_create(40, 30, &a), FT_OK);
    assert_int_equal(ft_map_create(40, 30, &out), FT_OK);
    assert_int_equal(ft_map_create(40, 30, &ref), FT_OK);
    b->roi_x0 = 0; b->roi_y0 = 0; b->roi_x1 = 40; b->roi_y1 = 30;
    for (y = 5; y < 25; y++)
        for (x = 4; x < 30; x++) {
            a->xy[((size_t)y * 40 + x) * 2] = (float)(x + shift[0]);
            a->xy[((size_t)y * 40 + x) * 2 + 1] = (float)(y + shift[1]);
        }
    ft_map_roi_add(a, 4, 5, 30, 25);
    assert_int_equal(ft__map_compose_back(shift_back, shift, b, 4, 5, 30, 25, out), FT_OK);
    assert_int_equal(ft_map_compose(a, b, ref), FT_OK);
    assert_int_equal(out->roi_x0, 0);
    assert_int_equal(out->roi_x1, 40);
    for (y = 0; y < 30; y++)
        for (x = 0; x < 40; x++) {
            size_t i = ((size_t)y * 40 + x) * 2;
            int in = x >= 4 && x < 30 && y >= 5 && y < 25;
            if (!in) {
                /* outside the box: the map's own values */
                assert_true(out->xy[i] == b->xy[i] && out->xy[i + 1] == b->xy[i + 1]);
                continue;
            }
            if (!(fabsf(out->xy[i] - ref->xy[i]) < 1e-3f &&
                  fabsf(out->xy[i + 1] - ref->xy[i + 1]) < 1e-3f))
                fail_msg("(%d, %d): %g %g vs ft_map_compose %g %g", x, y, out->xy[i],
                         out->xy[i + 1], ref->xy[i], ref->xy[i + 1]);
        }
    /* no map: the formula, rounded once; the ROI is the box */
    ft_map_set_identity(out);
    assert_int_equal(ft__map_compose_back(shift_back, shift, NULL, 4, 5, 30, 25, out), FT_OK);
    assert_memory_equal(out->xy, a->xy, sizeof(float) * 2 * 40 * 30);
    assert_int_equal(out->roi_x0, 4);
    assert_int_equal(out->roi_y1, 25);
    assert_int_equal(ft__map_compose_back(shift_back, shift, b, 0, 0, 40, 30, b),
                     FT_ERR_INVALID_ARG);
    assert_int_equal(ft__map_compose_back(NULL, shift, b, 0, 0, 40, 30, out),
                     FT_ERR_INVALID_ARG);
    ft_map_destroy(a);
    ft_map_destroy(b);
    ft_map_destroy(out);
    ft_map_destroy(ref);
}

static void test_extend_and_nonfinite(void **state)
{
    ft_image *src = ft_test_gradient(16, 16, 3, 2), *dst = NULL;
    ft_map *m = NULL;
    ft_remap_opts o;
    const uint8_t *p;
    (void)state;
    assert_int_equal(ft_map_create(16, 16, &m), FT_OK);
    assert_int_equal(ft_image_create(16, 16, 3, &dst), FT_OK);
    m->xy[0] = NAN;
    m->xy[1] = 3.0f;
    m->xy[2] = -50.0f;
    m->xy[3] = 0.0f;
    m->xy[4] = 15.0f;        /* the last column: exact, no read past the edge */
    m->xy[5] = 15.0f;
    ft_map_roi_add(m, 0, 0, 3, 1);
    ft_remap_opts_init(&o);
    o.extend = FT_EXTEND_BACKGROUND;
    o.background[0] = 1;
    o.background[1] = 2;
    o.background[2] = 3;
    assert_int_equal(ft_remap(src, m, &o, dst), FT_OK);
    p = ft_image_px(dst, 0, 0);
    assert_true(p[0] == 1 && p[1] == 2 && p[2] == 3);
    p = ft_image_px(dst, 1, 0);
    assert_true(p[0] == 1 && p[1] == 2 && p[2] == 3);
    assert_memory_equal(ft_image_px(dst, 2, 0), ft_image_px(src, 15, 15), 3);
    o.extend = FT_EXTEND_CLAMP;
    assert_int_equal(ft_remap(src, m, &o, dst), FT_OK);
    assert_memory_equal(ft_image_px(dst, 1, 0), ft_image_px(src, 0, 0), 3);
    ft_map_destroy(m);
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

/* Forward fields inverted by fixed-point iteration. */
static void test_invert_forward(void **state)
{
    const int w = 40, h = 30;
    float *f = calloc((size_t)w * h * 2, sizeof *f);
    ft_map *m = NULL;
    long bad = -1;
    int x, y;
    (void)state;
    assert_non_null(f);
    assert_int_equal(ft_map_create(w, h, &m), FT_OK);
    /* a uniform translation: the exact inverse */
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            f[((size_t)y * w + x) * 2] = 1.25f;
            f[((size_t)y * w + x) * 2 + 1] = -0.5f;
        }
    assert_int_equal(ft_map_invert_forward(f, w, h, 5, 5, 35, 25, 20, m, &bad), FT_OK);
    assert_int_equal(bad, 0);
    assert_true(fabsf(m->xy[((size_t)10 * w + 10) * 2] - 8.75f) < 1e-4f);
    assert_true(fabsf(m->xy[((size_t)10 * w + 10) * 2 + 1] - 10.5f) < 1e-4f);
    assert_true(m->xy[0] == 0.0f && m->roi_x0 == 5 && m->roi_y1 == 25);
    /* a smooth bump (max slope 0.5): y = X + f(X) holds at every pixel */
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            float dx = (float)x - 20.0f, dy = (float)y - 15.0f;
            float g = 3.0f * expf(-(dx * dx + dy * dy) / 50.0f);
            f[((size_t)y * w + x) * 2] = g;
            f[((size_t)y * w + x) * 2 + 1] = 0.5f * g;
        }
    assert_int_equal(ft_map_invert_forward(f, w, h, 0, 0, w, h, 50, m, &bad), FT_OK);
    assert_int_equal(bad, 0);
    assert_int_equal(ft_map_invert_forward(NULL, w, h, 0, 0, w, h, 5, m, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_map_invert_forward(f, w + 1, h, 0, 0, w, h, 5, m, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_map_invert_forward(f, w, h, 0, 0, w, h, 0, m, NULL), FT_ERR_INVALID_ARG);
    ft_map_destroy(m);
    free(f);
}

static void test_errors(void **state)
{
    ft_image *src = ft_test_gradient(8, 8, 3, 2), *dst = NULL, *g = NULL;
    ft_map *m = NULL;
    (void)state;
    assert_int_equal(ft_map_create(0, 8, &m), FT_ERR_INVALID_ARG);
    assert_null(m);
    assert_int_equal(ft_map_create(8, 8, &m), FT_OK);
    assert_int_equal(ft_image_create(9, 8, 3, &dst), FT_OK);
    assert_int_equal(ft_image_create(8, 8, 1, &g), FT_OK);
    assert_int_equal(ft_remap(src, m, NULL, dst), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_remap(src, m, NULL, g), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_remap(src, m, NULL, src), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_remap(NULL, m, NULL, g), FT_ERR_INVALID_ARG);
    ft_map_destroy(NULL);
    ft_map_reset_roi(NULL);
    {   /* the ROI is a public field: one past the map is clipped, in the
         * remap and in the reset (both read and wrote outside the map) */
        ft_image *out = NULL;
        assert_int_equal(ft_image_create(8, 8, 3, &out), FT_OK);
        m->roi_x0 = -100;
        m->roi_x1 = 1000;
        m->roi_y0 = -5;
        m->roi_y1 = 99;
        assert_int_equal(ft_remap(src, m, NULL, out), FT_OK);
        assert_int_equal(ft_test_diff_pixels(src, out), 0);   /* the identity map */
        ft_map_reset_roi(m);
        {   /* opts' enums and an ft_image filled in by hand are checked, in
             * both remaps (an unknown interp was taken for bilinear, a short
             * stride written past its rows) */
            ft_remap_opts ro;
            ft_image short_rows = *out;
            int ref;
            for (ref = 0; ref < 2; ref++) {
                ft_status (*remap)(const ft_image *, const ft_map *, const ft_remap_opts *,
                                   ft_image *) = ref ? ft_remap_reference : ft_remap;
                ft_remap_opts_init(&ro);
                ro.interp = (ft_interp)7;
                assert_int_equal(remap(src, m, &ro, out), FT_ERR_INVALID_ARG);
                assert_non_null(strstr(ft_last_error(), "interp 7 is neither"));
                ft_remap_opts_init(&ro);
                ro.extend = (ft_extend)-1;
                assert_int_equal(remap(src, m, &ro, out), FT_ERR_INVALID_ARG);
                assert_non_null(strstr(ft_last_error(), "extend -1 is neither"));
                short_rows.stride = 8;    /* 8 x 3 channels need 24 */
                assert_int_equal(remap(src, m, NULL, &short_rows), FT_ERR_INVALID_ARG);
                assert_non_null(strstr(ft_last_error(), "not a valid image: 8 x 8, 3 channels, stride 8"));
                ft_remap_opts_init(&ro);
                ro.interp = FT_INTERP_NEAREST;
                ro.extend = FT_EXTEND_BACKGROUND;
                assert_int_equal(remap(src, m, &ro, out), FT_OK);
            }
        }
        ft_image_destroy(out);
    }
    {   /* a forward field of NaN: no pixel read outside the field */
        float fw[8] = {NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN};
        ft_map *m2 = NULL;
        long unconverged = 0;
        ft_status st;
        assert_int_equal(ft_map_create(2, 2, &m2), FT_OK);
        st = ft_map_invert_forward(fw, 2, 2, 0, 0, 2, 2, 5, m2, &unconverged);
        assert_true(st == FT_OK || st == FT_ERR_INVALID_ARG);
        ft_map_destroy(m2);
    }
    ft_map_destroy(m);
    ft_image_destroy(src);
    ft_image_destroy(dst);
    ft_image_destroy(g);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identity),
        cmocka_unit_test(test_fast_matches_reference),
        cmocka_unit_test(test_threads_identical),
        cmocka_unit_test(test_roi),
        cmocka_unit_test(test_compose),
        cmocka_unit_test(test_compose_back),
        cmocka_unit_test(test_extend_and_nonfinite),
        cmocka_unit_test(test_invert_forward),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
