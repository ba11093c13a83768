#define _GNU_SOURCE
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "progress.h"

/* Per-thread message capture (batch workers); inactive when buf is NULL. */
static _Thread_local struct {
    char *buf;
    size_t cap;
    const char *subject;
} ft__capture;

void ft_cli_capture_begin(char *buf, size_t cap, const char *subject)
{
    ft__capture.buf = cap ? buf : NULL;
    ft__capture.cap = cap;
    ft__capture.subject = subject;
    if (ft__capture.buf)
        ft__capture.buf[0] = '\0';
}

void ft_cli_capture_end(void)
{
    ft__capture.buf = NULL;
}

/* 1 when msg is a library's "cannot <verb> <what>: <reason>" */
static int ft__names(const char *msg, const char *what, size_t wl)
{
    const char *p;
    if (strncmp(msg, "cannot ", 7) != 0)
        return 0;
    for (p = strstr(msg, what); p; p = strstr(p + 1, what))
        if (p > msg && p[-1] == ' ' && p[wl] == ':')
            return 1;
    return 0;
}

/* Print (or capture) "facetoon: <what>: <message><tail>". A message that
 * already starts with "<what>: " (a library detail naming its path) does
 * not repeat it, and one that names it inside ("cannot write <what>: No
 * space left on device") is printed without the "<what>: " in front. */
static void ft__emit(const char *what, const char *tail, const char *fmt,
                     va_list ap)
{
    char msg[1024];
    const char *m = msg;
    size_t wl = what ? strlen(what) : 0;
    int named = 0;
    vsnprintf(msg, sizeof msg, fmt, ap);
    if (wl && strncmp(msg, what, wl) == 0 && msg[wl] == ':' && msg[wl + 1] == ' ')
        m = msg + wl + 2;
    else if (wl && ft__names(msg, what, wl))
        named = 1;
    else if (what && strcmp(what, "-") == 0 && ft__names(msg, "standard output", 15))
        named = 1; /* "-" as the library names it */
    if (ft__capture.buf) {
        size_t n = 0;
        if (ft__capture.buf[0])   /* keep the first message */
            return;
        if (!named && (!ft__capture.subject || !what ||
                       strcmp(what, ft__capture.subject) != 0))
            n = (size_t)snprintf(ft__capture.buf, ft__capture.cap, "%s: ",
                                 what ? what : "error");
        if (n < ft__capture.cap)
            snprintf(ft__capture.buf + n, ft__capture.cap - n, "%s", m);
        return;
    }
    {
        char lib[256];
        FILE *err = ft_cli_stderr();
        const char *w = named ? "" : what ? what : "error", *sep = named ? "" : ": ";
        /* not on the line of a progress bar (drive's "interrupted" at
         * Ctrl-C, a full disk mid-animation) */
        ft_progress_end_line();
        /* a line a library printed itself on the way to this failure
         * names its cause: keep it, on the same line */
        if (strcmp(tail, "\n") == 0 && ft_cli_library_message(lib, sizeof lib))
            fprintf(err, "facetoon: %s%s%s (%s)\n", w, sep, m, lib);
        else
            fprintf(err, "facetoon: %s%s%s%s", w, sep, m, tail);
    }
}

int ft_cli_fail(const char *what, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    ft__emit(what, "\n", fmt, ap);
    va_end(ap);
    return FT_EXIT_FAIL;
}

int ft_cli_fail_detail(const char *what, ft_status st)
{
    const char *d = ft_last_error();
    return ft_cli_fail(what, "%s", d && *d ? d : ft_strerror(st));
}

int ft_cli_fail_status(const char *what, ft_status st)
{
    /* "cannot read or write file" says nothing: name the reason the path
     * has (missing, a folder, not readable) when it has one */
    if (st == FT_ERR_IO && what && strcmp(what, "-") != 0) {
        struct stat sb;
        if (stat(what, &sb) != 0)
            return ft_cli_fail(what, "%s", strerror(errno));
        if (S_ISDIR(sb.st_mode))
            return ft_cli_fail(what, "%s", strerror(EISDIR));
        if (access(what, R_OK) != 0)
            return ft_cli_fail(what, "%s", strerror(errno));
    }
    if (st == FT_ERR_TOO_LARGE && what && access(what, F_OK) == 0) {
        /* not every file is an image: a size limit for the others */
        const char *dot = strrchr(what, '.');
        if (dot && (strcasecmp(dot, ".pts") == 0 || strcasecmp(dot, ".json") == 0 ||
                    strcasecmp(dot, ".txt") == 0))
            return ft_cli_fail(what, "file too large (over the size limit for "
                                     "a %s file)", dot + 1);
    }
    return ft_cli_fail_detail(what, st);
}

int ft_cli_usage(const char *cmd, const char *fmt, ...)
{
    char tail[96];
    va_list ap;
    snprintf(tail, sizeof tail, " (see 'facetoon %s --help')\n", cmd);
    va_start(ap, fmt);
    ft__emit(cmd, tail, fmt, ap);
    va_end(ap);
    return FT_EXIT_USAGE;
}

int ft_cli_parse_method(const char *s, int *method)
{
    if (!strcmp(s, "ert"))
        *method = FT_FIT_ERT;
    else if (!strcmp(s, "asm"))
        *method = FT_FIT_ASM;
    else
        return -1;
    return 0;
}

int ft_cli_parse_int(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    /* strtol / strtod skip leading blanks: " 5" is refused as "5 " is */
    if (!s || !*s || isspace((unsigned char)*s))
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
    /* strtol / strtod skip leading blanks: " 5" is refused as "5 " is */
    if (!s || !*s || isspace((unsigned char)*s))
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

void ft_cli_detect_every_size(ft_detect_opts *o, const ft_image *img)
{
    int side = img->width < img->height ? img->width : img->height;
    if (o->min_size == 0) {
        o->min_size = (int)lrintf(FT_DETECT_AUTO_MIN_FRAC2 * (float)side);
        if (o->min_size < 1)
            o->min_size = 1;
    }
}

int ft_cli_one_image(const char *cmd, int argc, char **argv, int optind_,
                     const char **path)
{
    if (optind_ >= argc)
        return ft_cli_usage(cmd, "missing IMAGE");
    if (argc - optind_ > 1)
        return ft_cli_usage(cmd, "one IMAGE expected, got %d arguments", argc - optind_);
    *path = argv[optind_];
    return FT_EXIT_OK;
}

int ft_cli_parse_face(const char *cmd, const char *arg, int *index)
{
    long v;
    if (!ft_cli_parse_int(arg, 0, FT_CLI_MAX_FACE, &v))
        return ft_cli_usage(cmd, "--face must be an integer in 0..100000, not '%s'", arg);
    *index = (int)v;
    return FT_EXIT_OK;
}

int ft_cli_bad_option(const char *cmd, char **argv, int optind_, int optopt_)
{
    if (optopt_)
        return ft_cli_usage(cmd, "option '-%c' is unknown or lacks its value", optopt_);
    return ft_cli_usage(cmd, "unknown option or missing value: '%s'", argv[optind_ - 1]);
}
