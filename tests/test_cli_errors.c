/* Errors that name their cause, one line, exit code as before (issue 17):
 * missing / folder inputs, the model path said once, timeline size, order,
 * duplicates and trailing text, landmarks out of the image or degenerate,
 * a too-small --box, the batch summary of an "a/" input, a full disk
 * under a still (its reason, the path once); and the capped
 * working size (a 2560 px photo works at 2048 unless --full-size). */
#define _GNU_SOURCE
#include "ft_test_cli.h"

#include <errno.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>

#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

static char out[65536], err[8192];

static int cli(const char *fmt, ...)
{
    char args[3000];
    va_list ap;
    int rc;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    rc = ft_test_run_cli(args, out, sizeof out, err, sizeof err);
    printf("# facetoon %s -> %d: %s", args, rc, err);
    return rc;
}

static void test_inputs(void **state)
{
    char gif[600];
    (void)state;
    ft_test_tmp_path(gif, sizeof gif, "x.gif");
    assert_int_equal(cli("animate /nonexistent/photo.png -o '%s'", gif), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_non_null(strstr(err, "No such file or directory"));
    assert_int_equal(cli("animate '%s' -o '%s'", ft_test_tmpdir(), gif), 1);
    assert_non_null(strstr(err, "Is a directory"));
    assert_int_equal(cli("animate %s --model /nonexistent.ftsm -o '%s'", ASTRONAUT, gif), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    /* the path once */
    assert_non_null(strstr(err, "/nonexistent.ftsm"));
    assert_null(strstr(strstr(err, "/nonexistent.ftsm") + 1, "/nonexistent.ftsm"));
    assert_non_null(strstr(err, "No such file"));
}

static void test_timelines(void **state)
{
    char tl[600], gif[600];
    FILE *f;
    int i;
    (void)state;
    ft_test_tmp_path(tl, sizeof tl, "t.json");
    ft_test_tmp_path(gif, sizeof gif, "t.gif");
    ft_test_write_text(tl, "{\"duration\": 2, \"keyframes\": [{\"t\": 1}, {\"t\": 0.5}]}");
    assert_int_equal(cli("animate %s --timeline '%s' -o '%s' -q", ASTRONAUT, tl, gif), 1);
    assert_non_null(strstr(err, "keyframe 1"));
    assert_non_null(strstr(err, "time order"));
    ft_test_write_text(tl, "{\"duration\": 2, \"keyframes\": [{\"t\": 0}, {\"t\": 1}, {\"t\": 1}]}");
    assert_int_equal(cli("animate %s --timeline '%s' -o '%s' -q", ASTRONAUT, tl, gif), 1);
    assert_non_null(strstr(err, "keyframe 2"));
    assert_non_null(strstr(err, "repeats"));
    ft_test_write_text(tl, "{\"duration\": 2, \"keyframes\": [{\"t\": 0}]} trailing");
    assert_int_equal(cli("animate %s --timeline '%s' -o '%s' -q", ASTRONAUT, tl, gif), 1);
    assert_non_null(strstr(err, "after the timeline"));
    f = fopen(tl, "w");
    fputs("{\"duration\": 2, \"keyframes\": [{\"t\": 0}]}", f);
    for (i = 0; i < (1 << 20) / 64 + 1; i++)
        fputs("                                                               \n", f);
    fclose(f);
    assert_int_equal(cli("animate %s --timeline '%s' -o '%s' -q", ASTRONAUT, tl, gif), 1);
    assert_non_null(strstr(err, "1 MB limit"));
    assert_null(strstr(err, "pixel"));
    assert_int_equal(access(gif, F_OK), -1);
}

static void write_pts(const char *path, double x0, double y0, double step,
                      int bad_index, double bx, double by)
{
    FILE *f = fopen(path, "w");
    int i;
    fprintf(f, "version: 1\nn_points: 68\n{\n");
    for (i = 0; i < 68; i++) {
        if (i == bad_index)
            fprintf(f, "%g %g\n", bx, by);
        else
            fprintf(f, "%g %g\n", x0 + (i % 17) * step, y0 + (i / 17) * step);
    }
    fprintf(f, "}\n");
    fclose(f);
}

static void test_points(void **state)
{
    char pts[600], gif[600];
    (void)state;
    ft_test_tmp_path(pts, sizeof pts, "p.pts");
    ft_test_tmp_path(gif, sizeof gif, "p.gif");
    write_pts(pts, 100, 100, 0, -1, 0, 0); /* all at one spot */
    assert_int_equal(cli("animate %s --points '%s' -o '%s' -q", ASTRONAUT, pts, gif), 1);
    assert_non_null(strstr(err, "degenerate"));
    {
        ft_landmarks lm, moved;
        char *text = NULL;
        assert_int_equal(cli("landmarks %s -o '%s'", ASTRONAUT, pts), 0);
        assert_int_equal(ft_landmarks_load(pts, 0, &lm, NULL), FT_OK);
        moved = lm;
        moved.pt[40].y = 700; /* point 41 far below the 512 x 512 photo */
        assert_int_equal(ft_landmarks_format_pts(&moved, &text), FT_OK);
        ft_test_write_text(pts, text);
        free(text);
        assert_int_equal(cli("animate %s --points '%s' -o '%s' -q", ASTRONAUT, pts, gif), 1);
        assert_non_null(strstr(err, "point 41"));
        assert_non_null(strstr(err, "outside"));
        /* a 0.25 (w + h) margin accepted y = 700 before; 10% + 2 px is
         * accepted now: a chin just over the border */
        moved = lm;
        moved.pt[8].y = 530;
        assert_int_equal(ft_landmarks_format_pts(&moved, &text), FT_OK);
        ft_test_write_text(pts, text);
        free(text);
        assert_int_equal(cli("render %s --points '%s' -o '%s/p.png' --size 64", ASTRONAUT,
                             pts, ft_test_tmpdir()), 0);
    }
    assert_int_equal(cli("landmarks %s --box 0,0,1,1", ASTRONAUT), 1);
    assert_non_null(strstr(err, "too small"));
}

static void test_batch_summary(void **state)
{
    char dir[600], od[600];
    (void)state;
    ft_test_tmp_path(dir, sizeof dir, "adir");
    mkdir(dir, 0755);
    ft_test_tmp_path(od, sizeof od, "batch/");
    assert_int_equal(cli("animate '%s/' %s -o '%s' --duration 0.2 --size 64", dir,
                         ASTRONAUT, od), 1);
    assert_null(strstr(err, "(first: )"));
    assert_non_null(strstr(err, "adir"));
}

/* A still that cannot be written (a full disk: the full device under a
 * .png / .pts name) names the disk's reason, not "No such file". */
static void test_full_disk(void **state)
{
    char png[600], pts[600];
    int made;
    (void)state;
    ft_test_tmp_path(png, sizeof png, "full.png");
    ft_test_tmp_path(pts, sizeof pts, "full.pts");
    unlink(png);
    unlink(pts);
    made = mknod(png, S_IFCHR | 0666, makedev(1, 7)) == 0 &&
           mknod(pts, S_IFCHR | 0666, makedev(1, 7)) == 0;
    if (!made) {
        printf("# no mknod (%s): skipped\n", strerror(errno));
        unlink(png);
        skip();
    }
    assert_int_equal(cli("render %s -o '%s' --style photo --size 64", ASTRONAUT, png), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_non_null(strstr(err, strerror(ENOSPC)));
    /* the path once */
    assert_non_null(strstr(err, png));
    assert_null(strstr(strstr(err, png) + 1, png));
    assert_int_equal(cli("caricature %s -o '%s'", ASTRONAUT, png), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_non_null(strstr(err, strerror(ENOSPC)));
    assert_int_equal(cli("landmarks %s -o '%s'", ASTRONAUT, pts), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_non_null(strstr(err, strerror(ENOSPC)));
    unlink(png);
    unlink(pts);
}

/* A 2560 px photo: worked at 2048 by default, at 2560 with --full-size. */
static void test_working_size_cap(void **state)
{
    char big[600], pts[600], png[600];
    ft_image *a = NULL, *b = NULL, *o = NULL;
    ft_landmarks lm;
    char *text = NULL;
    int i;
    (void)state;
    ft_test_tmp_path(big, sizeof big, "big.png");
    ft_test_tmp_path(pts, sizeof pts, "big.pts");
    ft_test_tmp_path(png, sizeof png, "big-out.png");
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &a), FT_OK);
    assert_int_equal(ft_image_resize(a, 2560, &b, NULL), FT_OK);
    assert_int_equal(ft_image_save_png(b, big), FT_OK);
    /* the sample's landmarks (shape model), scaled 5x */
    assert_int_equal(cli("landmarks %s -o '%s'", ASTRONAUT, pts), 0);
    assert_int_equal(ft_landmarks_load(pts, 0, &lm, NULL), FT_OK);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        lm.pt[i].x = (float)((lm.pt[i].x + 0.5) * 5 - 0.5);
        lm.pt[i].y = (float)((lm.pt[i].y + 0.5) * 5 - 0.5);
    }
    assert_int_equal(ft_landmarks_format_pts(&lm, &text), FT_OK);
    ft_test_write_text(pts, text);
    free(text);
    assert_int_equal(cli("render '%s' --points '%s' -o '%s' --style photo", big, pts, png), 0);
    assert_int_equal(ft_image_load(png, NULL, &o), FT_OK);
    assert_int_equal(o->width, 2048);
    assert_int_equal(o->height, 2048);
    /* the same face as the resized photo: the capped decode averages areas */
    {
        ft_image *ref = NULL;
        assert_int_equal(ft_image_resize(b, 2048, &ref, NULL), FT_OK);
        printf("# capped render vs resized photo: %.1f dB\n", ft_test_psnr(ref, o));
        assert_true(ft_test_psnr(ref, o) > 30.0);
        ft_image_destroy(ref);
    }
    ft_image_destroy(o);
    assert_int_equal(cli("render '%s' --points '%s' -o '%s' --style photo --full-size", big,
                         pts, png), 0);
    assert_int_equal(ft_image_load(png, NULL, &o), FT_OK);
    assert_int_equal(o->width, 2560);
    ft_image_destroy(o);
    assert_int_equal(cli("animate --help"), 0);
    assert_non_null(strstr(out, "--full-size"));
    ft_image_destroy(a);
    ft_image_destroy(b);
    unlink(big);
    unlink(png);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_inputs),
        cmocka_unit_test(test_timelines),
        cmocka_unit_test(test_points),
        cmocka_unit_test(test_batch_summary),
        cmocka_unit_test(test_full_disk),
        cmocka_unit_test(test_working_size_cap),
    };
    FT_TEST_REQUIRE_PATH(ASTRONAUT);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
