/* The facetoon tool: --help, --version, exit codes, one-line errors. */
#define _POSIX_C_SOURCE 200809L
#include <sys/wait.h>

#include "ft_test.h"

/* Run a shell command; capture stdout and stderr; return the exit code. */
static int run(const char *args, char *out, size_t outcap, char *err, size_t errcap)
{
    char cmd[2048], ef[600];
    FILE *p, *e;
    size_t n;
    int status;
    snprintf(ef, sizeof ef, "%s/stderr.txt", ft_test_tmpdir());
    snprintf(cmd, sizeof cmd, "%s %s 2>%s", FT_CLI, args, ef);
    p = popen(cmd, "r");
    assert_non_null(p);
    n = fread(out, 1, outcap - 1, p);
    out[n] = '\0';
    status = pclose(p);
    e = fopen(ef, "r");
    n = e ? fread(err, 1, errcap - 1, e) : 0;
    err[n] = '\0';
    if (e)
        fclose(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static void test_version_help(void **state)
{
    char out[8192], err[4096];
    (void)state;
    assert_int_equal(run("--version", out, sizeof out, err, sizeof err), 0);
    assert_non_null(strstr(out, FT_VERSION_STRING));
    assert_int_equal(run("--help", out, sizeof out, err, sizeof err), 0);
    assert_non_null(strstr(out, "Usage: facetoon"));
    assert_non_null(strstr(out, "animate"));
    assert_int_equal(run("", out, sizeof out, err, sizeof err), 2);
}

static void test_usage_errors(void **state)
{
    char out[8192], err[4096];
    (void)state;
    assert_int_equal(run("frobnicate", out, sizeof out, err, sizeof err), 2);
    assert_int_equal(count_lines(err), 1);
    assert_non_null(strstr(err, "facetoon: "));
    assert_int_equal(run("--bogus", out, sizeof out, err, sizeof err), 2);
    assert_int_equal(count_lines(err), 1);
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
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_int_equal(count_lines(err), 1);
    assert_non_null(strstr(err, "facetoon: "));
    assert_non_null(strstr(err, path));
    snprintf(args, sizeof args, "detect %s/does_not_exist.jpg", ft_test_tmpdir());
    assert_int_equal(run(args, out, sizeof out, err, sizeof err), 1);
    assert_int_equal(count_lines(err), 1);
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
