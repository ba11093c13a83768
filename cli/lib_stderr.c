/* Third-party libraries' own lines on stderr.
 *
 * Some libraries under the tool write to the C stream `stderr` themselves:
 * libx264's allocator prints "x264 [error]: malloc of size N failed" straight
 * to it (not through libav's log callback), OpenBLAS prints its warnings
 * there. The tool's rule is one line per failure, so main() points the
 * stdio variable `stderr` (a plain variable in glibc, documented as
 * assignable) at a stream that keeps the last line written instead of
 * printing it, and the CLI's own messages go to the real stream,
 * ft_cli_stderr(). A kept line is folded into the next failure message
 * ("... (x264 [error]: malloc of size 1193856 failed)"), where it names the
 * cause. File descriptor 2 is untouched: the sanitizers, glibc's abort
 * messages and child processes still write there directly. */
#define _GNU_SOURCE
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

static FILE *ft__real_stderr;
static pthread_mutex_t ft__lib_lock = PTHREAD_MUTEX_INITIALIZER;
static char ft__lib_line[256];   /* the line being written */
static size_t ft__lib_len;
static char ft__lib_last[256];   /* the last complete line */

FILE *ft_cli_stderr(void)
{
    return ft__real_stderr ? ft__real_stderr : stderr;
}

static ssize_t ft__lib_write(void *cookie, const char *buf, size_t n)
{
    size_t i;
    (void)cookie;
    pthread_mutex_lock(&ft__lib_lock);
    for (i = 0; i < n; i++) {
        char c = buf[i];
        if (c == '\n' || c == '\r') {
            if (ft__lib_len) {
                ft__lib_line[ft__lib_len] = '\0';
                memcpy(ft__lib_last, ft__lib_line, ft__lib_len + 1);
                ft__lib_len = 0;
            }
        } else if (ft__lib_len + 1 < sizeof ft__lib_line) {
            ft__lib_line[ft__lib_len++] = (c == '\t') ? ' ' : c;
        }
    }
    pthread_mutex_unlock(&ft__lib_lock);
    return (ssize_t)n;
}

void ft_cli_stderr_redirect(void)
{
    static const cookie_io_functions_t fns = {NULL, ft__lib_write, NULL, NULL};
    FILE *f;
    if (ft__real_stderr)
        return;
    f = fopencookie(NULL, "w", fns);
    if (!f)
        return; /* libraries keep printing: no worse than before */
    setvbuf(f, NULL, _IOLBF, 0);
    ft__real_stderr = stderr;
    stderr = f;
}

size_t ft_cli_library_message(char *buf, size_t cap)
{
    size_t n = 0;
    if (!cap)
        return 0;
    buf[0] = '\0';
    if (!ft__real_stderr)
        return 0;
    fflush(stderr); /* the capture stream: a line still in its buffer */
    pthread_mutex_lock(&ft__lib_lock);
    if (!ft__lib_last[0] && ft__lib_len) { /* a line without its newline */
        ft__lib_line[ft__lib_len] = '\0';
        memcpy(ft__lib_last, ft__lib_line, ft__lib_len + 1);
        ft__lib_len = 0;
    }
    if (ft__lib_last[0]) {
        n = strlen(ft__lib_last);
        if (n >= cap)
            n = cap - 1;
        memcpy(buf, ft__lib_last, n);
        buf[n] = '\0';
        ft__lib_last[0] = '\0';
    }
    pthread_mutex_unlock(&ft__lib_lock);
    return n;
}
