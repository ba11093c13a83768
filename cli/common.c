#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"

int ft_cli_fail(const char *what, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "facetoon: %s: ", what ? what : "error");
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
    return FT_EXIT_FAIL;
}

int ft_cli_fail_status(const char *what, ft_status st)
{
    return ft_cli_fail(what, "%s", ft_strerror(st));
}

int ft_cli_usage(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "facetoon: %s: ", cmd);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, " (see 'facetoon %s --help')\n", cmd);
    return FT_EXIT_USAGE;
}

int ft_cli_parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    if (!s || !*s)
        return 0;
    errno = 0;
    v = strtol(s, &end, 10);
    if (errno || *end || v < lo || v > hi)
        return 0;
    *out = v;
    return 1;
}

int ft_cli_parse_float(const char *s, double lo, double hi, double *out)
{
    char *end;
    double v;
    if (!s || !*s)
        return 0;
    errno = 0;
    v = strtod(s, &end);
    if (errno || *end || !isfinite(v) || v < lo || v > hi)
        return 0;
    *out = v;
    return 1;
}

const char *ft_cli_sample_path(void)
{
    static const char *const candidates[] = {
        FT_SOURCE_DIR "/data/astronaut.png",
        FT_DATADIR "/astronaut.png",
    };
    size_t i;
    for (i = 0; i < sizeof candidates / sizeof candidates[0]; i++)
        if (access(candidates[i], R_OK) == 0)
            return candidates[i];
    return NULL;
}
