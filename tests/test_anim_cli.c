/* facetoon render / animate through the built binary: options, exit codes,
 * outputs. Skips when the binary is absent. */
#include <sys/wait.h>

#include "test_anim_fixture.h"

static char img_path[512], pts_path[512];

static int run(const char *fmt, ...)
{
    char cmd[2048];
    va_list ap;
    int rc;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

static int setup(void **state)
{
    ft_image *im = fx_image(128, 3);
    ft_landmarks lm;
    char *text = NULL;
    (void)state;
    snprintf(img_path, sizeof img_path, "%s/face.png", ft_test_tmpdir());
    snprintf(pts_path, sizeof pts_path, "%s/face.pts", ft_test_tmpdir());
    fx_points(128, &lm);
    if (!im || ft_image_save_png(im, img_path) != FT_OK ||
        ft_landmarks_format_pts(&lm, &text) != FT_OK ||
        ft_write_file_atomic(pts_path, text, strlen(text)) != FT_OK)
        return -1;
    ft_free(text);
    ft_image_destroy(im);
    return 0;
}

static void test_help(void **state)
{
    (void)state;
    assert_int_equal(run("%s render --help > /dev/null", FT_CLI), 0);
    assert_int_equal(run("%s animate --help > /dev/null", FT_CLI), 0);
}

static void test_render(void **state)
{
    char out[600];
    ft_image *im = NULL, *src = NULL;
    (void)state;
    snprintf(out, sizeof out, "%s/r.png", ft_test_tmpdir());
    remove(out);
    assert_int_equal(run("%s render %s -o %s --points %s --expr happy=0.8,surprise=0.2 "
                         "--eyes 0.5 --mouth 0.1 --brows 0.3 --style photo",
                         FT_CLI, img_path, out, pts_path), 0);
    assert_int_equal(ft_image_load(out, NULL, &im), FT_OK);
    assert_int_equal(ft_image_load(img_path, NULL, &src), FT_OK);
    assert_int_equal(im->width, 128);
    assert_true(ft_test_diff_pixels(im, src) > 50);
    ft_image_destroy(im);
    /* neutral, photo style: the input pixel for pixel */
    assert_int_equal(run("%s render %s -o %s --points %s --style photo", FT_CLI, img_path,
                         out, pts_path), 0);
    assert_int_equal(ft_image_load(out, NULL, &im), FT_OK);
    assert_int_equal(ft_test_diff_pixels(im, src), 0);
    ft_image_destroy(im);
    /* --size and the toon style */
    assert_int_equal(run("%s render %s -o %s --points %s --expr sad --size 64", FT_CLI,
                         img_path, out, pts_path), 0);
    assert_int_equal(ft_image_load(out, NULL, &im), FT_OK);
    assert_int_equal(im->width, 64);
    ft_image_destroy(im);
    ft_image_destroy(src);
}

static void test_usage_errors(void **state)
{
    (void)state;
#define Q " --points %s > /dev/null 2>&1"
    assert_int_equal(run("%s render %s" Q, FT_CLI, img_path, pts_path), 2);            /* no -o */
    assert_int_equal(run("%s render %s -o x.gif" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s render %s -o x.png --expr bored" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s render %s -o x.png --expr happy=3" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s render %s -o x.png --eyes 3" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s render %s -o x.png --eyes -1" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s render %s -o x.png --brows 2" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s render %s -o x.png --mouth abc" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s render %s -o x.png --frobnicate" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s animate %s -o x.gif --fps 0" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s animate %s -o x.gif --fps -5" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s animate %s -o x.gif --duration 0" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s animate %s -o x.gif --duration -2" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s animate %s -o x.gif --size 3" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s animate %s -o x.txt" Q, FT_CLI, img_path, pts_path), 2);
    assert_int_equal(run("%s animate -o x.gif" Q, FT_CLI, pts_path), 2);
#undef Q
    /* runtime failures: 1 */
    assert_int_equal(run("%s render /nonexistent.png -o x.png --points %s > /dev/null 2>&1",
                         FT_CLI, pts_path), 1);
    assert_int_equal(run("%s render %s -o x.png --points /nonexistent.pts > /dev/null 2>&1",
                         FT_CLI, img_path), 1);
}

static void test_animate_frames(void **state)
{
    char dir[600], path[700], tl[600];
    FILE *f;
    int i;
    (void)state;
    snprintf(dir, sizeof dir, "%s/frames/", ft_test_tmpdir());
    assert_int_equal(run("rm -rf %s", dir), 0);
    assert_int_equal(run("%s animate %s -o %s --points %s --expr surprise --duration 0.6 "
                         "--fps 10 --loop -q --style photo",
                         FT_CLI, img_path, dir, pts_path), 0);
    for (i = 0; i < 6; i++) {
        snprintf(path, sizeof path, "%sframe_%05d.png", dir, i);
        assert_int_equal(access(path, R_OK), 0);
    }
    snprintf(path, sizeof path, "%sframe_%05d.png", dir, 6);
    assert_int_not_equal(access(path, R_OK), 0);
    /* a timeline file */
    snprintf(tl, sizeof tl, "%s/tl.json", ft_test_tmpdir());
    f = fopen(tl, "w");
    assert_non_null(f);
    fputs("{\"duration\": 0.5, \"fps\": 8, \"keyframes\": [{\"t\": 0},"
          " {\"t\": 0.25, \"expr\": {\"anger\": 1}}]}", f);
    fclose(f);
    assert_int_equal(run("rm -rf %s", dir), 0);
    assert_int_equal(run("%s animate %s -o %s --points %s --timeline %s -q --no-blink",
                         FT_CLI, img_path, dir, pts_path, tl), 0);
    snprintf(path, sizeof path, "%sframe_%05d.png", dir, 3);
    assert_int_equal(access(path, R_OK), 0);
    {   /* what the file sets is not also given (it was silently dropped):
         * a usage error naming the option, nothing written */
        static const char *const sets[] = {"--expr sad", "--eyes 0.5", "--mouth 0.2",
                                           "--brows 0.3", "--duration 2", "--fps 10",
                                           "--loop", "--seed 9"};
        char gif[600];
        size_t k;
        snprintf(gif, sizeof gif, "%s/tl_both.gif", ft_test_tmpdir());
        for (k = 0; k < sizeof sets / sizeof sets[0]; k++) {
            char opt[32], *sp;
            assert_int_equal(run("%s animate %s -o %s --points %s --timeline %s -q %s 2> %s.err",
                                 FT_CLI, img_path, gif, pts_path, tl, sets[k], gif), 2);
            assert_int_not_equal(access(gif, F_OK), 0);
            snprintf(opt, sizeof opt, "%s", sets[k]);
            if ((sp = strchr(opt, ' ')) != NULL)
                *sp = '\0';
            assert_int_equal(run("grep -q -- '%s is set by the --timeline file' %s.err", opt, gif), 0);
        }
    }
    f = fopen(tl, "w");
    assert_non_null(f);
    fputs("{\"keyframes\": [{\"t\": 0, \"ease\": \"wobbly\"}]}", f);
    fclose(f);
    assert_int_equal(run("%s animate %s -o %s --points %s --timeline %s -q > /dev/null 2>&1",
                         FT_CLI, img_path, dir, pts_path, tl), 1);
}

/* --seed takes the blink schedule's whole range, 0..4294967295, as the
 * timeline file's "seed" and the studio's seed do (doc/api.md) */
static void test_seed_range(void **state)
{
    char gif[600];
    (void)state;
    snprintf(gif, sizeof gif, "%s/seed.gif", ft_test_tmpdir());
#define Q " -q --duration 0.2 --fps 5 --style photo > /dev/null 2>&1"
    assert_int_equal(run("%s animate %s -o %s --points %s --seed 4294967295" Q, FT_CLI,
                         img_path, gif, pts_path), 0);
    assert_int_equal(run("%s animate %s -o %s --points %s --seed 2147483648" Q, FT_CLI,
                         img_path, gif, pts_path), 0);
    assert_int_equal(run("%s animate %s -o %s --points %s --seed 0" Q, FT_CLI,
                         img_path, gif, pts_path), 0);
    assert_int_equal(run("%s animate %s -o %s --points %s --seed 4294967296" Q, FT_CLI,
                         img_path, gif, pts_path), 2);
    assert_int_equal(run("%s animate %s -o %s --points %s --seed -1" Q, FT_CLI,
                         img_path, gif, pts_path), 2);
#undef Q
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help),
        cmocka_unit_test(test_render),
        cmocka_unit_test(test_usage_errors),
        cmocka_unit_test(test_animate_frames),
        cmocka_unit_test(test_seed_range),
    };
    FT_TEST_REQUIRE_PATH(FT_CLI);
    return cmocka_run_group_tests(tests, setup, NULL);
}
