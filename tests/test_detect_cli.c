#define _POSIX_C_SOURCE 200809L
/* `facetoon detect` end to end: output format, exit codes, messages.
 * Skips when the built tool, the default cascade or the sample is absent. */
#include "ft_test_cli.h"

#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

/* Run `FT_CLI detect <args>`; stdout and stderr into the buffers. */
static int run(const char *args, char *out, size_t outcap, char *err,
               size_t errcap)
{
    char a[3072];
    snprintf(a, sizeof a, "detect %s", args);
    return ft_test_run_cli(a, out, outcap, err, errcap);
}

static void test_text_and_json(void **state)
{
    char out[4096], err[4096], args[1024];
    double x, y, w, h, sc;
    (void)state;
    snprintf(args, sizeof args, "'%s'", ASTRONAUT);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 0);
    assert_int_equal(ft_test_count_lines(out), 1);
    assert_int_equal(sscanf(out, "%lf %lf %lf %lf %lf", &x, &y, &w, &h, &sc), 5);
    assert_true(x >= 150 && x + w <= 330 && y >= 60 && y + h <= 250);
    assert_true(sc >= 1);
    assert_string_equal(err, "");

    snprintf(args, sizeof args, "--json '%s'", ASTRONAUT);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 0);
    assert_int_equal(strncmp(out, "{\"faces\":[{\"box\":[", 18), 0);
    assert_non_null(strstr(out, "\"score\":"));
    assert_non_null(strstr(out, "]}\n"));

    /* options after the image, explicit cascade and min size */
    snprintf(args, sizeof args, "'%s' --min-size 40 --cascade '%s'", ASTRONAUT,
             FT_DETECT_DEFAULT_CASCADE);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 0);
    assert_true(ft_test_count_lines(out) >= 1);
}

/* A large and a small face: detect lists both, largest first (the
 * library's automatic search alone would leave the small one out). */
static void test_every_face(void **state)
{
    char out[4096], err[4096], args[1024], path[512];
    ft_image *img = NULL, *two = NULL;
    double x, y, w, h, sc;
    (void)state;
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &img), FT_OK);
    assert_int_equal(ft_test_two_faces(img, &two), FT_OK);
    snprintf(path, sizeof path, "%s/two_faces.png", ft_test_tmpdir());
    assert_int_equal(ft_image_save_png(two, path), FT_OK);
    ft_image_destroy(two);
    ft_image_destroy(img);
    snprintf(args, sizeof args, "'%s'", path);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 0);
    assert_int_equal(ft_test_count_lines(out), 2);
    assert_int_equal(sscanf(out, "%lf %lf %lf %lf %lf", &x, &y, &w, &h, &sc), 5);
    assert_true(x + w / 2 < 450 && w > 120);
    assert_int_equal(sscanf(strchr(out, '\n') + 1, "%lf %lf %lf %lf %lf", &x, &y, &w, &h, &sc),
                     5);
    assert_true(fabs(x + w / 2 - 735) < 20 && fabs(y + h / 2 - 284) < 25);
}

static void test_failures(void **state)
{
    char out[4096], err[4096], args[1024], path[512];
    FILE *f;
    ft_image *flat = NULL;
    (void)state;
    /* malformed cascade: one line, exit 1 */
    snprintf(path, sizeof path, "%s/bad.xml", ft_test_tmpdir());
    f = fopen(path, "w");
    assert_non_null(f);
    fputs("<opencv_storage><cascade><stageType>BOOST", f);
    fclose(f);
    snprintf(args, sizeof args, "'%s' --cascade '%s'", ASTRONAUT, path);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_int_equal(strncmp(err, "facetoon: detect: ", 18), 0);
    /* a cascade that is not there, or a folder: the file and the reason */
    snprintf(args, sizeof args, "'%s' --cascade '%s/none.xml'", ASTRONAUT, ft_test_tmpdir());
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_non_null(strstr(err, "cannot open "));
    assert_non_null(strstr(err, "none.xml: No such file or directory"));
    snprintf(args, sizeof args, "'%s' --cascade '%s'", ASTRONAUT, ft_test_tmpdir());
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_non_null(strstr(err, "Is a directory"));

    /* no face: exit 1, "IMAGE: no face found" */
    assert_int_equal(ft_image_create(120, 90, 3, &flat), FT_OK);
    memset(flat->data, 128, (size_t)flat->stride * 90);
    snprintf(path, sizeof path, "%s/flat.png", ft_test_tmpdir());
    assert_int_equal(ft_image_save_png(flat, path), FT_OK);
    ft_image_destroy(flat);
    snprintf(args, sizeof args, "'%s'", path);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_string_equal(out, "");
    assert_non_null(strstr(err, "flat.png: no face found"));
    /* boxes that cannot be written: one line that says why (it was
     * "cannot write the output", and with no face a second line) */
    snprintf(args, sizeof args, "--json '%s' >/dev/full", path);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_string_equal(err, "facetoon: detect: cannot write to stdout: "
                             "No space left on device\n");
    snprintf(args, sizeof args, "'%s' >/dev/full", ASTRONAUT);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_string_equal(err, "facetoon: detect: cannot write to stdout: "
                             "No space left on device\n");

    /* usage errors: exit 2 */
    snprintf(args, sizeof args, "--min-size abc '%s'", ASTRONAUT);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 2);
    assert_int_equal(run("", out, sizeof out, err, sizeof err), 2);
    snprintf(args, sizeof args, "--bogus '%s'", ASTRONAUT);
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 2);
    assert_int_equal(run("--help", out, sizeof out, err, sizeof err), 0);
    assert_non_null(strstr(out, "Usage: facetoon detect"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_text_and_json),
        cmocka_unit_test(test_every_face),
        cmocka_unit_test(test_failures),
    };
    FT_TEST_REQUIRE_PATH(FT_CLI);
    FT_TEST_REQUIRE_PATH(FT_DETECT_DEFAULT_CASCADE);
    FT_TEST_REQUIRE_PATH(ASTRONAUT);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
