/* Running the built facetoon tool (FT_CLI) from a test. popen needs POSIX:
 * define _POSIX_C_SOURCE 200809L before the first #include. */
#ifndef FT_TEST_CLI_H
#define FT_TEST_CLI_H

#include <sys/wait.h>

#include "ft_test.h"

/* Run `FT_CLI <args>` through the shell: its stdout into out and its stderr
 * into err (NUL-terminated, cut to the capacities; the rest of stdout is
 * read and dropped so the tool never blocks on a full pipe). Returns the
 * exit code, or -1 when the tool did not exit normally. */
static inline int ft_test_run_cli(const char *args, char *out, size_t outcap,
                                  char *err, size_t errcap)
{
    char cmd[4096], errpath[600], drop[4096];
    FILE *p, *e;
    size_t n;
    int status;
    snprintf(errpath, sizeof errpath, "%s/stderr.txt", ft_test_tmpdir());
    snprintf(cmd, sizeof cmd, "'%s' %s 2>'%s'", FT_CLI, args, errpath);
    p = popen(cmd, "r");
    assert_non_null(p);
    n = fread(out, 1, outcap - 1, p);
    out[n] = '\0';
    while (fread(drop, 1, sizeof drop, p) > 0)
        ;
    status = pclose(p);
    e = fopen(errpath, "r");
    n = e ? fread(err, 1, errcap - 1, e) : 0;
    err[n] = '\0';
    if (e)
        fclose(e);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static inline int ft_test_count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

#endif
