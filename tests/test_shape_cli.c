/* `facetoon landmarks` end to end on data/astronaut.png (skipped when the
 * photo or the built tool is absent): .pts on stdout, JSON file, --box,
 * --from, --draw, and the errors for a box outside the image, for a
 * corrupt or truncated model and for a training folder without usable faces. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "ft_test.h"

#define PHOTO FT_DATA_DIR "/astronaut.png"

static char g_out[1 << 16];

/* Run a shell command, capture stdout+stderr into g_out; exit status. */
static int run(const char *fmt, ...)
{
    char cmd[4096];
    va_list ap;
    FILE *p;
    size_t n;
    int st;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    strncat(cmd, " 2>&1", sizeof cmd - strlen(cmd) - 1);
    p = popen(cmd, "r");
    assert_non_null(p);
    n = fread(g_out, 1, sizeof g_out - 1, p);
    g_out[n] = '\0';
    st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void test_stdout_pts(void **state)
{
    ft_landmarks lm;
    (void)state;
    assert_int_equal(run("'%s' landmarks '%s'", FT_CLI, PHOTO), 0);
    assert_int_equal(ft_landmarks_parse(g_out, strlen(g_out), 0, &lm, NULL), FT_OK);
    /* the astronaut's face: inside x 170..280, y 80..190 */
    assert_int_equal(ft_landmarks_check(&lm, 512, 512, 0), FT_OK);
    assert_true(lm.pt[30].x > 200 && lm.pt[30].x < 250);
    assert_true(lm.pt[8].y > 160 && lm.pt[8].y < 200);
    /* the default from the detector is the regression cascade (no re-fit
     * on this face), its eyes, mouth, brows, nose and jaw halves refined
     * by the component cascades: every part moves a little; the ASM finds
     * the same face, other points */
    {
        ft_landmarks le, la;
        double d = 0, dc = 0, da = 0;
        int i;
        assert_int_equal(run("'%s' landmarks '%s' --method ert", FT_CLI, PHOTO), 0);
        assert_int_equal(ft_landmarks_parse(g_out, strlen(g_out), 0, &le, NULL), FT_OK);
        assert_true(le.pt[30].x > 200 && le.pt[30].x < 250);
        assert_true(le.pt[8].y > 160 && le.pt[8].y < 200);
        assert_int_equal(run("'%s' landmarks '%s' --method asm", FT_CLI, PHOTO), 0);
        assert_int_equal(ft_landmarks_parse(g_out, strlen(g_out), 0, &la, NULL), FT_OK);
        assert_true(la.pt[30].x > 200 && la.pt[30].x < 250);
        for (i = 0; i < FT_NLANDMARKS; i++) {
            double di = hypot(le.pt[i].x - lm.pt[i].x, le.pt[i].y - lm.pt[i].y);
            if (i <= 16)
                d += di / 17;
            else
                dc += di / (FT_NLANDMARKS - 17);
            da += hypot(la.pt[i].x - lm.pt[i].x, la.pt[i].y - lm.pt[i].y);
        }
        assert_true(d > 0 && d < 3); /* px, on a face 100 px wide */
        assert_true(dc > 0 && dc < 3);
        assert_true(da > 0);
        assert_int_equal(run("'%s' landmarks '%s' --method dlib", FT_CLI, PHOTO), 2);
        assert_non_null(strstr(g_out, "--method must be ert or asm"));
    }
    /* points that cannot be written say why (it was only "cannot write
     * the output") */
    assert_int_equal(run("{ '%s' landmarks '%s' >/dev/full; }", FT_CLI, PHOTO), 1);
    assert_string_equal(g_out, "facetoon: landmarks: cannot write to stdout: "
                               "No space left on device\n");
}

static void test_json_box_from_draw(void **state)
{
    char json[512], pts[512], png[512];
    ft_landmarks lm, lm2;
    ft_rect box;
    ft_image *im = NULL;
    (void)state;
    snprintf(json, sizeof json, "%s/a.json", ft_test_tmpdir());
    snprintf(pts, sizeof pts, "%s/a.pts", ft_test_tmpdir());
    snprintf(png, sizeof png, "%s/a.png", ft_test_tmpdir());
    assert_int_equal(run("'%s' landmarks '%s' -o '%s' --draw '%s'", FT_CLI, PHOTO,
                         json, png), 0);
    assert_int_equal(ft_landmarks_load(json, 0, &lm, &box), FT_OK);
    assert_true(box.w > 40 && box.w < 140);
    assert_int_equal(ft_image_load(png, NULL, &im), FT_OK);
    assert_int_equal(im->width, 512);
    ft_image_destroy(im);
    /* from an explicit 300-W style box around the same face */
    assert_int_equal(run("'%s' landmarks '%s' --box 180,80,90,95 -o '%s'", FT_CLI,
                         PHOTO, pts), 0);
    assert_int_equal(ft_landmarks_load(pts, 0, &lm2, NULL), FT_OK);
    assert_true(fabsf(lm2.pt[30].x - lm.pt[30].x) < 10);
    /* refining the result again changes little */
    assert_int_equal(run("'%s' landmarks '%s' --from '%s'", FT_CLI, PHOTO, pts), 0);
    assert_int_equal(ft_landmarks_parse(g_out, strlen(g_out), 0, &lm, NULL), FT_OK);
    assert_true(fabsf(lm2.pt[36].x - lm.pt[36].x) < 6);
    {   /* --from a JSON of two faces: --face N starts from the N-th (the
         * second is the first moved 150 px right, off the face), a third is not there */
        char two[512];
        FILE *f;
        int k, i;
        snprintf(two, sizeof two, "%s/two.json", ft_test_tmpdir());
        f = fopen(two, "w");
        assert_non_null(f);
        fprintf(f, "{\"faces\": [");
        for (k = 0; k < 2; k++) {
            fprintf(f, "%s{\"points\": [", k ? ", " : "");
            for (i = 0; i < FT_NLANDMARKS; i++)
                fprintf(f, "%s[%.2f, %.2f]", i ? ", " : "", lm2.pt[i].x + 150.0 * k,
                        lm2.pt[i].y);
            fprintf(f, "]}");
        }
        fprintf(f, "]}\n");
        fclose(f);
        assert_int_equal(run("'%s' landmarks '%s' --from '%s' --face 1", FT_CLI, PHOTO, two), 0);
        assert_int_equal(ft_landmarks_parse(g_out, strlen(g_out), 0, &lm, NULL), FT_OK);
        printf("# --face 1 from the moved start: point 0 at x %.1f (the first face's %.1f)\n",
               lm.pt[0].x, lm2.pt[0].x);
        assert_true(lm.pt[0].x > lm2.pt[0].x + 100.0f);
        assert_int_equal(run("'%s' landmarks '%s' --from '%s' --face 2", FT_CLI, PHOTO, two), 1);
        assert_non_null(strstr(g_out, "no face 2"));
    }
}

/* The small face next to a large one (ft_test_two_faces): --face 1 fits
 * it, and the JSON of all faces has both. */
static void test_second_face(void **state)
{
    char path[512], json[512];
    ft_image *img = NULL, *two = NULL;
    ft_landmarks lm;
    ft_rect box;
    (void)state;
    assert_int_equal(ft_image_load(PHOTO, NULL, &img), FT_OK);
    assert_int_equal(ft_test_two_faces(img, &two), FT_OK);
    snprintf(path, sizeof path, "%s/two_faces.png", ft_test_tmpdir());
    snprintf(json, sizeof json, "%s/two_faces.json", ft_test_tmpdir());
    assert_int_equal(ft_image_save_png(two, path), FT_OK);
    ft_image_destroy(two);
    ft_image_destroy(img);
    assert_int_equal(run("'%s' landmarks '%s' --face 1", FT_CLI, path), 0);
    assert_int_equal(ft_landmarks_parse(g_out, strlen(g_out), 0, &lm, NULL), FT_OK);
    /* the small head: nose tip near (735, 279), outer eye corners 25+ px apart */
    assert_true(fabsf(lm.pt[30].x - 735) < 12 && fabsf(lm.pt[30].y - 279) < 12);
    assert_true(hypotf(lm.pt[45].x - lm.pt[36].x, lm.pt[45].y - lm.pt[36].y) > 25);
    assert_int_equal(run("'%s' landmarks '%s' -o '%s'", FT_CLI, path, json), 0);
    assert_int_equal(ft_landmarks_load(json, 1, &lm, &box), FT_OK);
    assert_true(box.x > 600);
    assert_int_equal(run("'%s' landmarks '%s' --face 2", FT_CLI, path), 1);
    assert_non_null(strstr(g_out, "only 2 faces found"));
}

/* train-shape names each file it goes without, the others train: an
 * unreadable .pts, a .pts without its image, an image that does not load
 * (the ASM alone on two copies of the sample: a fraction of a second) */
static void test_train_skips(void **state)
{
    char dir[600], path[700];
    const char *names[] = {"a", "b"};
    int i;
    (void)state;
    snprintf(dir, sizeof dir, "%s/trainskips", ft_test_tmpdir());
    mkdir(dir, 0755);
    for (i = 0; i < 2; i++) {
        assert_int_equal(run("cp '%s' '%s/%s.png' && '%s' landmarks '%s' -o '%s/%s.pts'",
                             PHOTO, dir, names[i], FT_CLI, PHOTO, dir, names[i]), 0);
    }
    assert_int_equal(run("cd '%s' && cp a.pts lone.pts && cp a.pts d.pts && echo junk > d.jpg",
                         dir), 0);
    snprintf(path, sizeof path, "%s/c.pts", dir);
    ft_test_write_text(path, "x");
    assert_int_equal(run("'%s' train-shape --data '%s' -o '%s/m.ftsm' --no-ert --no-detector -q",
                         FT_CLI, dir, dir), 0);
    printf("# %s", g_out);
    assert_non_null(strstr(g_out, "facetoon: train-shape: skipped "));
    assert_non_null(strstr(g_out, "/c.pts: not a .pts file"));
    assert_non_null(strstr(g_out, "/lone.pts: no lone.jpg, .png or .jpeg beside it\n"));
    assert_non_null(strstr(g_out, "/d.jpg: "));
    {   /* three lines, in name order, and the model written */
        const char *c = strstr(g_out, "/c.pts"), *l = strstr(g_out, "/lone.pts");
        int lines = 0;
        for (i = 0; g_out[i]; i++)
            lines += g_out[i] == '\n';
        assert_int_equal(lines, 3);
        assert_true(c < l);
    }
    snprintf(path, sizeof path, "%s/m.ftsm", dir);
    assert_int_equal(access(path, F_OK), 0);
}

static void test_errors(void **state)
{
    char bad[512];
    uint8_t *m = NULL;
    size_t len = 0;
    FILE *f;
    (void)state;
    assert_int_equal(run("'%s' landmarks --help", FT_CLI), 0);
    assert_non_null(strstr(g_out, "Usage: facetoon landmarks"));
    assert_int_equal(run("'%s' landmarks '%s' --box 600,600,50,50", FT_CLI, PHOTO), 1);
    assert_non_null(strstr(g_out, "outside"));
    assert_int_equal(run("'%s' landmarks '%s' --box 1,2", FT_CLI, PHOTO), 2);
    /* train-shape's --pts-origin: 0 or 1 (checked before any face is read) */
    assert_int_equal(run("'%s' train-shape --data /nonexistent -o x.ftsm --pts-origin 2",
                         FT_CLI), 2);
    assert_non_null(strstr(g_out, "--pts-origin must be 0 or 1"));
    assert_int_equal(run("'%s' train-shape --data /nonexistent -o x.ftsm --cascade-chroma 1025",
                         FT_CLI), 2);
    assert_non_null(strstr(g_out, "--cascade-chroma must be 0..1024"));
    /* a training folder without usable faces: the reason, one line */
    assert_int_equal(run("'%s' train-shape --data /nonexistent -o x.ftsm", FT_CLI), 1);
    assert_non_null(strstr(g_out, "cannot open training folder /nonexistent: No such file"));
    {
        char dir[600], path[700];
        snprintf(dir, sizeof dir, "%s/trainbad", ft_test_tmpdir());
        mkdir(dir, 0755);
        snprintf(path, sizeof path, "%s/a.pts", dir);
        ft_test_write_text(path, "version: 1\nn_points: 68\n{\n1 2\n}\n");
        snprintf(path, sizeof path, "%s/a.png", dir);
        ft_test_write_text(path, NULL);
        assert_int_equal(run("'%s' train-shape --data '%s' -o '%s/x.ftsm'", FT_CLI, dir,
                             dir), 1);
        printf("# %s", g_out);
        assert_non_null(strstr(g_out, "1 .pts unreadable, first a.pts: point 2 of 68"));
        assert_null(strchr(strchr(g_out, '\n') + 1, '\n'));
        /* both kinds counted: lone.pts has no photo */
        assert_int_equal(run("cd '%s' && '%s' landmarks '%s' -o lone.pts", dir, FT_CLI, PHOTO), 0);
        assert_int_equal(run("'%s' train-shape --data '%s' -o '%s/x.ftsm'", FT_CLI, dir,
                             dir), 1);
        assert_non_null(strstr(g_out, "(1 .pts unreadable, first a.pts: point 2 of 68: not "
                                      "two numbers; 1 .pts without an image)\n"));
        assert_null(strchr(strchr(g_out, '\n') + 1, '\n'));
        snprintf(path, sizeof path, "%s/lone.pts", dir);
        assert_int_equal(unlink(path), 0);
        snprintf(path, sizeof path, "%s/x.ftsm", dir);
        assert_int_equal(access(path, F_OK), -1);
        /* the model's file, checked before any training: not a training
         * file, not an input, not a folder, in a folder that exists */
        assert_int_equal(run("'%s' train-shape --data '%s' -o '%s/a.pts'", FT_CLI, dir, dir), 2);
        assert_non_null(strstr(g_out, "is a training file of"));
        assert_int_equal(run("'%s' train-shape --data '%s' -o '%s/a.PNG'", FT_CLI, dir, dir), 2);
        assert_int_equal(run("'%s' train-shape --data '%s' --components-from '%s/a.png' -o "
                             "'%s/a.png'", FT_CLI, dir, dir, dir), 2);
        assert_non_null(strstr(g_out, "is the input"));
        assert_int_equal(run("'%s' train-shape --data '%s' -o '%s/'", FT_CLI, dir, dir), 2);
        assert_non_null(strstr(g_out, "not a folder"));
        assert_int_equal(run("'%s' train-shape --data '%s' -o /nonexistent/m.ftsm", FT_CLI,
                             dir), 2);
        assert_non_null(strstr(g_out, "no folder /nonexistent/"));
        assert_int_equal(run("'%s' train-shape --data '%s' -o '%s/m.ftsm' --cascade '%s'",
                             FT_CLI, dir, dir, dir), 1);
        assert_non_null(strstr(g_out, "not a cascade file"));
        assert_int_equal(run("'%s' train-shape --bogus", FT_CLI), 2);
        assert_non_null(strstr(g_out, "'--bogus'"));
        {   /* the .pts is as it was written */
            struct stat sb;
            snprintf(path, sizeof path, "%s/a.pts", dir);
            assert_int_equal(stat(path, &sb), 0);
            assert_int_equal(sb.st_size, (off_t)strlen("version: 1\nn_points: 68\n{\n1 2\n}\n"));
        }
    }
    assert_int_equal(run("'%s' train-shape --help", FT_CLI), 0);
    assert_non_null(strstr(g_out, "--pts-origin N"));
    assert_non_null(strstr(g_out, "--no-chroma"));
    assert_int_equal(run("'%s' landmarks '%s' -o x.txt", FT_CLI, PHOTO), 2);
    /* truncated model */
    assert_int_equal(ft_read_file(FT_SOURCE_DIR "/models/shape68.ftsm", 64 << 20, &m, &len),
                     FT_OK);
    snprintf(bad, sizeof bad, "%s/trunc.ftsm", ft_test_tmpdir());
    f = fopen(bad, "wb");
    assert_non_null(f);
    fwrite(m, 1, len / 3, f);
    fclose(f);
    assert_int_equal(run("'%s' landmarks '%s' -m '%s'", FT_CLI, PHOTO, bad), 1);
    assert_non_null(strstr(g_out, "truncated"));
    /* another version */
    m[4] = 10;
    f = fopen(bad, "wb");
    assert_non_null(f);
    fwrite(m, 1, len, f);
    fclose(f);
    assert_int_equal(run("'%s' landmarks '%s' -m '%s'", FT_CLI, PHOTO, bad), 1);
    assert_non_null(strstr(g_out, "version 10"));
    ft_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stdout_pts),
        cmocka_unit_test(test_json_box_from_draw),
        cmocka_unit_test(test_second_face),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_train_skips),
    };
    FT_TEST_REQUIRE_PATH(PHOTO);
    FT_TEST_REQUIRE_PATH(FT_CLI);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
