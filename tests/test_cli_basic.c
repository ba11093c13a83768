/* The facetoon tool: --help, --version, exit codes, one-line errors. */
#define _POSIX_C_SOURCE 200809L
#include "ft_test_cli.h"

static void test_version_help(void **state)
{
    char out[8192], err[4096];
    (void)state;
    assert_int_equal(ft_test_run_cli("--version", out, sizeof out, err, sizeof err), 0);
    assert_non_null(strstr(out, FT_VERSION_STRING));
    assert_int_equal(ft_test_run_cli("--help", out, sizeof out, err, sizeof err), 0);
    assert_non_null(strstr(out, "Usage: facetoon"));
    assert_non_null(strstr(out, "animate"));
    assert_int_equal(ft_test_run_cli("", out, sizeof out, err, sizeof err), 2);
    /* what goes to stdout must get there: a full or closed stdout fails */
    assert_int_equal(ft_test_run_cli("--version >/dev/full", out, sizeof out, err, sizeof err),
                     1);
    assert_non_null(strstr(err, "cannot write to stdout: No space left on device"));
    assert_int_equal(ft_test_run_cli("animate --help >&-", out, sizeof out, err, sizeof err),
                     1);
    assert_int_equal(ft_test_count_lines(err), 1);
}

static void test_usage_errors(void **state)
{
    char out[8192], err[4096];
    (void)state;
    assert_int_equal(ft_test_run_cli("frobnicate", out, sizeof out, err, sizeof err), 2);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_non_null(strstr(err, "facetoon: "));
    assert_int_equal(ft_test_run_cli("--bogus", out, sizeof out, err, sizeof err), 2);
    assert_int_equal(ft_test_count_lines(err), 1);
}

static void test_bad_image_one_line(void **state)
{
    char out[8192], err[4096], path[600], args[800];
    FILE *f;
    (void)state;
    snprintf(path, sizeof path, "%s/not_an_image.png", ft_test_tmpdir());
    f = fopen(path, "w");
    fputs("definitely not a picture", f);
    fclose(f);
    snprintf(args, sizeof args, "detect %s", path);
    assert_int_equal(ft_test_run_cli(args, out, sizeof out, err, sizeof err), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_non_null(strstr(err, "facetoon: "));
    assert_non_null(strstr(err, path));
    snprintf(args, sizeof args, "detect %s/does_not_exist.jpg", ft_test_tmpdir());
    assert_int_equal(ft_test_run_cli(args, out, sizeof out, err, sizeof err), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_version_help),
        cmocka_unit_test(test_usage_errors),
        cmocka_unit_test(test_bad_image_one_line),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
