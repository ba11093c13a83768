/* Shape module: landmark scheme tables, similarity fitting, the model file
 * (round trip, corrupt / truncated / other-version files), the mean-shape
 * services and the fit's argument checks, determinism and thread safety.
 * Uses only the model committed in models/ (no ../shared data). */
#include <pthread.h>

#include "ft_test.h"
#include "shape/shape_internal.h"

#define MODEL FT_SOURCE_DIR "/models/shape68.ftsm"

static uint8_t *g_buf;
static size_t g_len;
static ft_shape_model *g_m;

static int setup(void **state)
{
    (void)state;
    if (ft_read_file(MODEL, (size_t)64 << 20, &g_buf, &g_len) != FT_OK)
        return -1;
    if (ft_shape_model_load_mem(g_buf, g_len, &g_m) != FT_OK)
        return -1;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    free(g_buf);
    ft_shape_model_destroy(g_m);
    return 0;
}

static void test_scheme_tables(void **state)
{
    int count[5] = {0, 0, 0, 0, 0}, i;
    (void)state;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        int j = ft_shape_mirror_index(i);
        assert_in_range(j, 0, FT_NLANDMARKS - 1);
        assert_int_equal(ft_shape_mirror_index(j), i);       /* involution */
        assert_int_equal(ft_shape_component(j), ft_shape_component(i));
        count[ft_shape_component(i)]++;
    }
    assert_int_equal(count[FT_COMP_EYES], 12);
    assert_int_equal(count[FT_COMP_BROWS], 10);
    assert_int_equal(count[FT_COMP_CONTOUR], 17);
    assert_int_equal(count[FT_COMP_MOUTH], 20);
    assert_int_equal(count[FT_COMP_NOSE], 9);
    assert_int_equal(ft_shape_mirror_index(36), 45);
    assert_int_equal(ft_shape_mirror_index(48), 54);
    assert_int_equal(ft_shape_mirror_index(-1), -1);
    assert_int_equal(ft_shape_component(68), -1);
}

static void test_sim_fit_exact(void **state)
{
    double src[2 * 10], dst[2 * 10], w[10];
    ft__sim t = {0.8 * cos(0.3), 0.8 * sin(0.3), 12.5, -4}, f, inv, id;
    int i;
    (void)state;
    for (i = 0; i < 10; i++) {
        src[2 * i] = cos(i * 1.3) * (i + 1);
        src[2 * i + 1] = sin(i * 0.7) * 3 - i;
        ft__sim_apply(&t, src[2 * i], src[2 * i + 1], &dst[2 * i], &dst[2 * i + 1]);
        w[i] = 0.1 + i;
    }
    f = ft__sim_fit(src, dst, w, 10);
    assert_true(fabs(f.a - t.a) < 1e-9 && fabs(f.b - t.b) < 1e-9);
    assert_true(fabs(f.tx - t.tx) < 1e-9 && fabs(f.ty - t.ty) < 1e-9);
    inv = ft__sim_inverse(&t);
    id = ft__sim_compose(&inv, &t);
    assert_true(fabs(id.a - 1) < 1e-12 && fabs(id.b) < 1e-12);
    assert_true(fabs(id.tx) < 1e-12 && fabs(id.ty) < 1e-12);
}

static void test_mean_normalised(void **state)
{
    ft_landmarks mean;
    double cx = 0, cy = 0, r = 0;
    int i;
    (void)state;
    ft_shape_model_mean(g_m, &mean);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        cx += mean.pt[i].x;
        cy += mean.pt[i].y;
        r += mean.pt[i].x * mean.pt[i].x + mean.pt[i].y * mean.pt[i].y;
    }
    assert_true(fabs(cx / 68) < 1e-4 && fabs(cy / 68) < 1e-4);
    assert_true(fabs(sqrt(r / 68) - 1) < 1e-4);
    /* upright: eyes above the mouth, image-left eye left of the right one */
    assert_true(mean.pt[36].x < mean.pt[45].x);
    assert_true(mean.pt[36].y < mean.pt[57].y && mean.pt[27].y < mean.pt[33].y);
    /* mirror symmetric within a small tolerance */
    for (i = 0; i < FT_NLANDMARKS; i++) {
        int j = ft_shape_mirror_index(i);
        assert_true(fabsf(mean.pt[i].x + mean.pt[j].x) < 1e-3f);
        assert_true(fabsf(mean.pt[i].y - mean.pt[j].y) < 1e-3f);
    }
}

static void test_align_mean(void **state)
{
    ft_landmarks mean, face, out;
    double a = 90 * cos(-0.2), b = 90 * sin(-0.2);
    int i;
    (void)state;
    ft_shape_model_mean(g_m, &mean);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        face.pt[i].x = (float)(a * mean.pt[i].x - b * mean.pt[i].y + 200);
        face.pt[i].y = (float)(b * mean.pt[i].x + a * mean.pt[i].y + 150);
    }
    ft_shape_align_mean(g_m, &face, &out);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        assert_true(fabsf(out.pt[i].x - face.pt[i].x) < 1e-2f);
        assert_true(fabsf(out.pt[i].y - face.pt[i].y) < 1e-2f);
    }
    /* a distorted face: the aligned mean keeps the face's place and size */
    face.pt[8].y += 40;
    ft_shape_align_mean(g_m, &face, &out);
    {
        ft_rect fb = ft_landmarks_bbox(&face), ob = ft_landmarks_bbox(&out);
        assert_true(fabsf(fb.x + fb.w / 2 - (ob.x + ob.w / 2)) < 10);
        assert_true(ob.w > 0.8f * fb.w && ob.w < 1.2f * fb.w);
    }
}

static void test_round_trip(void **state)
{
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_shape_model_info info;
    (void)state;
    assert_int_equal(ft_shape_model_encode(g_m, &buf, &len), FT_OK);
    assert_int_equal(len, g_len);
    assert_memory_equal(buf, g_buf, len);
    ft_free(buf);
    ft_shape_model_get_info(g_m, &info);
    assert_int_equal(info.version, 9); /* int8 leaves, component cascades, the
                                          mouth's and jaw's chroma points, the
                                          second runs */
    assert_int_equal(info.n_points, 68);
    assert_true(info.n_levels >= 3);
    assert_true(info.n_modes >= 5 && info.n_modes <= 136);
    assert_true(info.variance_kept >= 0.97f && info.variance_kept <= 1.0f);
    assert_true(g_len <= (size_t)10000000); /* issue 18: shipped model <= 10 MB */
}

static void test_bad_files(void **state)
{
    ft_shape_model *m = NULL;
    uint8_t *copy = malloc(g_len);
    size_t cut;
    (void)state;
    assert_non_null(copy);
    /* empty, wrong magic */
    assert_int_equal(ft_shape_model_load_mem(g_buf, 0, &m),
                     FT_ERR_EMPTY);
    memcpy(copy, g_buf, g_len);
    copy[0] = 'X';
    assert_int_equal(ft_shape_model_load_mem(copy, g_len, &m),
                     FT_ERR_FORMAT);
    assert_null(m);
    /* another version: the previous one */
    memcpy(copy, g_buf, g_len);
    copy[4] = 1;
    assert_int_equal(ft_shape_model_load_mem(copy, g_len, &m),
                     FT_ERR_VERSION);
    assert_non_null(strstr(ft_last_error(), "version 1"));
    /* one flipped bit in the data: checksum */
    memcpy(copy, g_buf, g_len);
    copy[g_len / 2] ^= 0x10;
    assert_int_equal(ft_shape_model_load_mem(copy, g_len, &m),
                     FT_ERR_CORRUPT);
    /* an absurd count in the header */
    memcpy(copy, g_buf, g_len);
    copy[16] = 0xff;
    copy[17] = 0xff;
    assert_int_equal(ft_shape_model_load_mem(copy, g_len, &m),
                     FT_ERR_CORRUPT);
    /* every truncation fails cleanly */
    for (cut = 1; cut < g_len; cut += (cut < 200 ? 1 : 4099)) {
        ft_status st = ft_shape_model_load_mem(g_buf, cut, &m);
        assert_true(st == FT_ERR_TRUNCATED || st == FT_ERR_FORMAT);
        assert_null(m);
    }
    assert_int_equal(ft_shape_model_load_mem(g_buf, g_len - 1, &m),
                     FT_ERR_TRUNCATED);
    /* trailing garbage */
    {
        uint8_t *big = malloc(g_len + 8);
        assert_non_null(big);
        memcpy(big, g_buf, g_len);
        memset(big + g_len, 0, 8);
        assert_int_equal(ft_shape_model_load_mem(big, g_len + 8, &m),
                         FT_ERR_CORRUPT);
        free(big);
    }
    assert_int_equal(ft_shape_model_load(FT_SOURCE_DIR "/no/such.ftsm", &m), FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "no/such.ftsm"));
    free(copy);
}

static void test_default_model(void **state)
{
    ft_shape_model *m = NULL;
    (void)state;
    assert_non_null(ft_shape_default_model_path());
    assert_int_equal(ft_shape_model_load(NULL, &m), FT_OK);
    assert_non_null(m);
    ft_shape_model_destroy(m);
    ft_shape_model_destroy(NULL);
}

/* A synthetic face: bright ellipse, dark eyes, brows and mouth. */
static ft_image *synthetic_face(void)
{
    ft_image *im = NULL;
    int x, y;
    if (ft_image_create(160, 180, 3, &im) != FT_OK)
        return NULL;
    for (y = 0; y < 180; y++)
        for (x = 0; x < 160; x++) {
            double fx = (x - 80) / 55.0, fy = (y - 95) / 72.0;
            int v = fx * fx + fy * fy < 1 ? 190 : 60;
            double ex1 = (x - 58) / 9.0, ex2 = (x - 102) / 9.0, ey = (y - 80) / 4.5;
            double mx = (x - 80) / 20.0, my = (y - 135) / 5.0;
            if (ex1 * ex1 + ey * ey < 1 || ex2 * ex2 + ey * ey < 1)
                v = 30;
            if ((abs(x - 58) < 12 || abs(x - 102) < 12) && abs(y - 66) < 2)
                v = 50;
            if (mx * mx + my * my < 1)
                v = 90;
            uint8_t *p = ft_image_px(im, x, y);
            p[0] = (uint8_t)v;
            p[1] = (uint8_t)(v * 0.8);
            p[2] = (uint8_t)(v * 0.7);
        }
    return im;
}

static void test_fit_args(void **state)
{
    ft_image *im = synthetic_face();
    ft_landmarks lm, lm2;
    ft_rect box = {30, 30, 100, 110}, far = {500, 500, 80, 80}, edge = {120, 10, 100, 100};
    ft_rect tiny = {10, 10, 1, 1};
    ft_fit_opts o;
    (void)state;
    assert_non_null(im);
    ft_fit_opts_init(&o);
    assert_int_equal(o.use_weights, 1);
    assert_true(o.weights[FT_COMP_EYES] > o.weights[FT_COMP_BROWS]);
    assert_true(o.weights[FT_COMP_BROWS] > o.weights[FT_COMP_CONTOUR]);
    assert_true(o.weights[FT_COMP_CONTOUR] > o.weights[FT_COMP_MOUTH]);
    assert_true(o.weights[FT_COMP_MOUTH] >= o.weights[FT_COMP_NOSE]);
    assert_int_equal(ft_shape_fit(g_m, im, &far, NULL, &o, &lm), FT_ERR_RANGE);
    assert_int_equal(ft_shape_fit(g_m, im, &edge, NULL, &o, &lm), FT_ERR_RANGE);
    assert_int_equal(ft_shape_fit(g_m, im, &tiny, NULL, &o, &lm), FT_ERR_RANGE);
    assert_int_equal(ft_shape_fit(NULL, im, &box, NULL, &o, &lm), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_shape_fit(g_m, im, NULL, NULL, &o, &lm), FT_ERR_INVALID_ARG);
    o.max_iters = 0;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &lm), FT_ERR_INVALID_ARG);
    ft_fit_opts_init(&o);
    o.weights[2] = -1;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &lm), FT_ERR_INVALID_ARG);
    o.use_weights = 0; /* weights ignored */
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &lm), FT_OK);
    /* deterministic, finite, near the box; opts NULL = defaults */
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, NULL, &lm), FT_OK);
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, NULL, &lm2), FT_OK);
    assert_memory_equal(&lm, &lm2, sizeof lm);
    assert_int_equal(ft_landmarks_check(&lm, im->width, im->height, 40), FT_OK);
    /* a plausible face: eyes above nose tip above mouth, left eye left */
    assert_true(lm.pt[36].x < lm.pt[45].x);
    assert_true(lm.pt[37].y < lm.pt[33].y && lm.pt[33].y < lm.pt[57].y);
    /* refine (the ASM) from the ASM's result: stays close */
    ft_fit_opts_init(&o);
    o.method = FT_FIT_ASM;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &lm), FT_OK);
    assert_int_equal(ft_shape_fit_from(g_m, im, &lm, NULL, &lm2), FT_OK);
    {
        double d = 0;
        int i;
        for (i = 0; i < 68; i++)
            d += hypot(lm.pt[i].x - lm2.pt[i].x, lm.pt[i].y - lm2.pt[i].y) / 68;
        assert_true(d < 6);
    }
    lm2.pt[3].x = NAN;
    assert_int_equal(ft_shape_fit_from(g_m, im, &lm2, NULL, &lm), FT_ERR_RANGE);
    ft_image_destroy(im);
}

/* No face at all (a flat and a noisy photo), and boxes of 4-6 px: the
 * match stays poor, so the fit re-runs from its other starts; the call
 * still returns the best of them, finite and near the box. */
static void test_fit_poor_match(void **state)
{
    static const ft_rect boxes[] = {{40, 40, 80, 80}, {10, 10, 4, 4}, {150, 150, 6, 5}};
    ft_image *im = NULL;
    int kind;
    size_t b;
    (void)state;
    for (kind = 0; kind < 2; kind++) {
        uint32_t seed = 99;
        size_t i, n;
        assert_int_equal(ft_image_create(160, 160, 3, &im), FT_OK);
        n = (size_t)im->stride * (size_t)im->height;
        for (i = 0; i < n; i++) {
            seed = seed * 1664525u + 1013904223u;
            im->data[i] = (uint8_t)(kind ? seed >> 24 : 128);
        }
        for (b = 0; b < 2 * sizeof boxes / sizeof boxes[0]; b++) {
            ft_landmarks lm;
            ft_rect r;
            ft_fit_opts fo;
            /* the ASM (its retries), then the default (the cascade when
             * the model has one) */
            ft_fit_opts_init(&fo);
            fo.method = b % 2 ? FT_FIT_AUTO : FT_FIT_ASM;
            assert_int_equal(ft_shape_fit(g_m, im, &boxes[b / 2], NULL, &fo, &lm), FT_OK);
            assert_int_equal(ft_landmarks_check(&lm, im->width, im->height,
                                                4 * boxes[b / 2].w + 20), FT_OK);
            r = ft_landmarks_bbox(&lm);
            assert_true(fabsf(r.x + r.w / 2 - (boxes[b / 2].x + boxes[b / 2].w / 2)) <
                        2 * boxes[b / 2].w + 10);
        }
        ft_image_destroy(im);
        im = NULL;
    }
}

typedef struct {
    const ft_image *im;
    ft_rect box;
    ft_landmarks out;
    ft_status st;
} job_t;

static void *worker(void *arg)
{
    job_t *j = arg;
    int k;
    for (k = 0; k < 5; k++)
        j->st = ft_shape_fit(g_m, j->im, &j->box, NULL, NULL, &j->out);
    return NULL;
}

static void test_threads(void **state)
{
    ft_image *im = synthetic_face();
    job_t jobs[3];
    pthread_t th[3];
    ft_landmarks ref[3];
    int i;
    (void)state;
    assert_non_null(im);
    for (i = 0; i < 3; i++) {
        jobs[i].im = im;
        jobs[i].box.x = 28.0f + 3 * i;
        jobs[i].box.y = 32;
        jobs[i].box.w = 100;
        jobs[i].box.h = 105;
        assert_int_equal(ft_shape_fit(g_m, im, &jobs[i].box, NULL, NULL, &ref[i]), FT_OK);
    }
    for (i = 0; i < 3; i++)
        assert_int_equal(pthread_create(&th[i], NULL, worker, &jobs[i]), 0);
    for (i = 0; i < 3; i++) {
        pthread_join(th[i], NULL);
        assert_int_equal(jobs[i].st, FT_OK);
        assert_memory_equal(&jobs[i].out, &ref[i], sizeof ref[i]);
    }
    ft_image_destroy(im);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_scheme_tables),
        cmocka_unit_test(test_sim_fit_exact),
        cmocka_unit_test(test_mean_normalised),
        cmocka_unit_test(test_align_mean),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_bad_files),
        cmocka_unit_test(test_default_model),
        cmocka_unit_test(test_fit_args),
        cmocka_unit_test(test_fit_poor_match),
        cmocka_unit_test(test_threads),
    };
    FT_TEST_REQUIRE_PATH(MODEL);
    return cmocka_run_group_tests(tests, setup, teardown);
}
