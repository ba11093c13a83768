/* `facetoon caricature` end to end on a synthetic photo with synthetic
 * landmarks (made here): identity, caricature + style, usage errors.
 * Skips when the facetoon binary has not been built. */
#include <sys/wait.h>

#include "ft_test.h"
#include "ft_test_face.h"

static char g_img[512], g_pts[512], g_far[512];

static int run(const char *args)
{
    char cmd[8192];
    int st;
    snprintf(cmd, sizeof cmd, "'%s' caricature %s >/dev/null 2>&1", FT_CLI, args);
    st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int setup(void **state)
{
    ft_image *im = NULL;
    ft_test_face_params p;
    ft_landmarks lm;
    char *text = NULL;
    int x, y;
    (void)state;
    snprintf(g_img, sizeof g_img, "%s/face.png", ft_test_tmpdir());
    snprintf(g_pts, sizeof g_pts, "%s/face.pts", ft_test_tmpdir());
    snprintf(g_far, sizeof g_far, "%s/far.pts", ft_test_tmpdir());
    if (ft_image_create(160, 180, 3, &im) != FT_OK)
        return -1;
    ft_test_face_default(&p, 80.0f, 90.0f, 80.0f);
    ft_test_face(&p, &lm);
    for (y = 0; y < 180; y++)
        for (x = 0; x < 160; x++) {
            uint8_t *q = ft_image_px(im, x, y);
            double fx = (x - 80.0) / 42.0, fy = (y - 92.0) / 55.0;
            int in = fx * fx + fy * fy < 1.0;
            q[0] = (uint8_t)(in ? 220 : 40 + x / 2);
            q[1] = (uint8_t)(in ? 170 : 60 + ((x / 8 + y / 8) & 1) * 90);
            q[2] = (uint8_t)(in ? 140 : 200 - y / 2);
        }
    for (x = 36; x < 48; x++) /* dark eyes and mouth under the landmarks */
        ft_image_px(im, (int)lm.pt[x].x, (int)lm.pt[x].y)[0] = 20;
    if (ft_image_save_png(im, g_img) != FT_OK)
        return -1;
    if (ft_landmarks_format_pts(&lm, &text) != FT_OK ||
        ft_write_file_atomic(g_pts, text, strlen(text)) != FT_OK)
        return -1;
    ft_free(text);
    for (x = 0; x < FT_NLANDMARKS; x++)
        lm.pt[x].x += 5000.0f;
    if (ft_landmarks_format_pts(&lm, &text) != FT_OK ||
        ft_write_file_atomic(g_far, text, strlen(text)) != FT_OK)
        return -1;
    ft_free(text);
    ft_image_destroy(im);
    return 0;
}

static void test_help(void **state)
{
    (void)state;
    assert_int_equal(run("--help"), 0);
    assert_int_equal(run("-h"), 0);
}

static void test_identity(void **state)
{
    char args[4096], out[512];
    ft_image *a = NULL, *b = NULL;
    (void)state;
    snprintf(out, sizeof out, "%s/id.png", ft_test_tmpdir());
    snprintf(args, sizeof args, "'%s' -o '%s' --points '%s' --exaggerate 1 --style photo",
             g_img, out, g_pts);
    assert_int_equal(run(args), 0);
    assert_int_equal(ft_image_load(g_img, NULL, &a), FT_OK);
    assert_int_equal(ft_image_load(out, NULL, &b), FT_OK);
    assert_int_equal(a->width, b->width);
    assert_int_equal(a->height, b->height);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    ft_image_destroy(a);
    ft_image_destroy(b);
}

static void test_caricature_and_style(void **state)
{
    char args[4096], out[512], pout[512];
    ft_image *a = NULL, *b = NULL;
    ft_landmarks lm, moved;
    (void)state;
    snprintf(out, sizeof out, "%s/car.png", ft_test_tmpdir());
    snprintf(pout, sizeof pout, "%s/car.pts", ft_test_tmpdir());
    /* trapezoid alone needs no model */
    snprintf(args, sizeof args,
             "'%s' -o '%s' --points '%s' --trapezoid upright-shrink:0.5 --style toon "
             "--points-out '%s'", g_img, out, g_pts, pout);
    assert_int_equal(run(args), 0);
    assert_int_equal(ft_image_load(g_img, NULL, &a), FT_OK);
    assert_int_equal(ft_image_load(out, NULL, &b), FT_OK);
    assert_int_equal(a->width, b->width);
    assert_true(ft_test_diff_pixels(a, b) > 1000);
    assert_int_equal(ft_landmarks_load(g_pts, 0, &lm, NULL), FT_OK);
    assert_int_equal(ft_landmarks_load(pout, 0, &moved, NULL), FT_OK);
    /* upright shrink: the brows (top) come closer together */
    assert_true(moved.pt[26].x - moved.pt[17].x < lm.pt[26].x - lm.pt[17].x - 2.0f);
    ft_image_destroy(b);
    b = NULL;
    /* exaggeration needs the shipped shape model's mean */
    if (ft_shape_default_model_path()) {
        snprintf(args, sizeof args,
                 "'%s' -o '%s' --points '%s' --exaggerate 2.2 --style comic", g_img,
                 out, g_pts);
        assert_int_equal(run(args), 0);
        assert_int_equal(ft_image_load(out, NULL, &b), FT_OK);
        assert_true(ft_test_diff_pixels(a, b) > 1000);
    } else {
        printf("note: no shape model, --exaggerate not run\n");
    }
    ft_image_destroy(a);
    ft_image_destroy(b);
}

static void test_errors(void **state)
{
    char args[4096], out[512];
    (void)state;
    snprintf(out, sizeof out, "%s/err.png", ft_test_tmpdir());
    assert_int_equal(run(""), 2);
    snprintf(args, sizeof args, "'%s'", g_img);
    assert_int_equal(run(args), 2); /* no -o */
    snprintf(args, sizeof args, "'%s' -o '%s' --exaggerate 5", g_img, out);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "'%s' -o '%s' --exaggerate 1.5x", g_img, out);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "'%s' -o '%s' --trapezoid sideways", g_img, out);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "'%s' -o '%s' --style oil", g_img, out);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "'%s' -o '%s.gif'", g_img, out);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "'%s' -o '%s' --bogus", g_img, out);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "'%s' '%s' -o '%s'", g_img, g_img, out);
    assert_int_equal(run(args), 2);
    snprintf(args, sizeof args, "'%s/missing.png' -o '%s' --points '%s'", ft_test_tmpdir(),
             out, g_pts);
    assert_int_equal(run(args), 1);
    snprintf(args, sizeof args, "'%s' -o '%s' --points '%s/missing.pts' --trapezoid upright",
             g_img, out, ft_test_tmpdir());
    assert_int_equal(run(args), 1);
    snprintf(args, sizeof args, "'%s' -o '%s' --points '%s' --trapezoid upright", g_img,
             out, g_far);
    assert_int_equal(run(args), 1);
    assert_int_equal(access(out, F_OK), -1); /* nothing written on failure */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help),
        cmocka_unit_test(test_identity),
        cmocka_unit_test(test_caricature_and_style),
        cmocka_unit_test(test_errors),
    };
    FT_TEST_REQUIRE_PATH(FT_CLI);
    return cmocka_run_group_tests(tests, setup, NULL);
}
