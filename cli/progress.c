/* Progress reporting on stderr: a bar on terminals, plain lines otherwise.
 * See progress.h. */
#define _GNU_SOURCE
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "progress.h"

struct ft_progress {
    pthread_mutex_t lock;
    ft_progress_opts o;
    char label[64];
    int total, done;
    double t0, last;     /* ms */
    int shown;           /* something was printed */
    int bar_len;         /* characters of the bar line on screen (under
                          * ft__line_mu: ft_progress_end_line zeroes it) */
};

/* The terminal line a bar is drawn on, without its newline until the bar
 * is cleared or replaced by its closing line. One for all bars (there is
 * one terminal). ft__line_mu is held for every write of a bar and orders
 * them with ft_progress_end_line*; ft__line_owner is the bar whose line is
 * open (under the lock), ft__line_fd its descriptor, -1 when no line is
 * open: set before the bar is written and cleared after its line is
 * closed, so that the fallback signal handler, which takes no lock, ends
 * a line that is being written too. */
static pthread_mutex_t ft__line_mu = PTHREAD_MUTEX_INITIALIZER;
static ft_progress *ft__line_owner;
static atomic_int ft__line_fd = -1;
_Static_assert(ATOMIC_INT_LOCK_FREE == 2,
               "ft__line_fd is read in a signal handler: it must be lock-free");

/* p's line is closed (cleared, or ended by a newline). ft__line_mu held. */
static void ft__line_closed(ft_progress *p)
{
    p->bar_len = 0;
    if (ft__line_owner == p) {
        ft__line_owner = NULL;
        atomic_store(&ft__line_fd, -1);
    }
}

void ft_progress_end_line(void)
{
    pthread_mutex_lock(&ft__line_mu);
    if (ft__line_owner) {
        FILE *out = ft__line_owner->o.out;
        fputc('\n', out);
        fflush(out);
        ft__line_closed(ft__line_owner);
    }
    pthread_mutex_unlock(&ft__line_mu);
}

/* The newline only where the terminal takes it within 0.1 s: one whose
 * output is stopped (Ctrl-S) would hold the write, and the process with
 * it, until the output resumes (poll and write are async-signal-safe). */
void ft_progress_end_line_in_handler(void)
{
    int fd = atomic_exchange(&ft__line_fd, -1);
    struct pollfd p;
    if (fd < 0)
        return;
    p.fd = fd;
    p.events = POLLOUT;
    p.revents = 0;
    if (poll(&p, 1, 100) == 1 && (p.revents & POLLOUT)) {
        ssize_t w = write(fd, "\n", 1);
        (void)w;
    }
}

void ft_progress_end_line_at_signal(void)
{
    struct timespec until;
    /* a bar stuck in its write (a terminal stopped with Ctrl-S) holds the
     * lock: the process dies without the newline rather than waiting */
    clock_gettime(CLOCK_REALTIME, &until);
    until.tv_nsec += 500 * 1000 * 1000;
    if (until.tv_nsec >= 1000 * 1000 * 1000) {
        until.tv_sec++;
        until.tv_nsec -= 1000 * 1000 * 1000;
    }
    if (pthread_mutex_timedlock(&ft__line_mu, &until) != 0)
        return;
    ft_progress_end_line_in_handler(); /* the bar's bytes are flushed */
    /* ft__line_mu is never unlocked: no bar is drawn again */
}

static double ft_prog_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

void ft_progress_opts_init(ft_progress_opts *o)
{
    memset(o, 0, sizeof *o);
    o->out = NULL;
    o->tty = -1;
    o->delay_ms = 1000;
    o->interval_ms = -1;
}

static int ft_prog_columns(FILE *f)
{
    struct winsize ws;
    const char *c = getenv("COLUMNS");
    if (ioctl(fileno(f), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0)
        return ws.ws_col;
    if (c && atoi(c) > 0)
        return atoi(c);
    return 80;
}

ft_progress *ft_progress_start_opts(const char *label, int total,
                                    const ft_progress_opts *o)
{
    ft_progress *p;
    if (!o || o->quiet)
        return NULL;
    p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    p->o = *o;
    if (!p->o.out)
        p->o.out = ft_cli_stderr();
    if (p->o.tty < 0)
        p->o.tty = isatty(fileno(p->o.out));
    if (p->o.interval_ms < 0)
        p->o.interval_ms = p->o.tty ? 100 : 1000;
    if (p->o.width <= 0)
        p->o.width = p->o.tty ? ft_prog_columns(p->o.out) : 80;
    snprintf(p->label, sizeof p->label, "%s", label ? label : "working");
    p->total = total > 0 ? total : 1;
    p->t0 = ft_prog_now();
    p->last = -1e30;
    pthread_mutex_init(&p->lock, NULL);
    return p;
}

ft_progress *ft_progress_start(const char *label, int total, int quiet)
{
    ft_progress_opts o;
    ft_progress_opts_init(&o);
    o.quiet = quiet;
    return ft_progress_start_opts(label, total, &o);
}

static void ft_prog_fmt_time(char *buf, size_t cap, double ms)
{
    long s = (long)(ms / 1000.0 + 0.5);
    if (s < 60)
        snprintf(buf, cap, "%lds", s);
    else
        snprintf(buf, cap, "%ldm%02lds", s / 60, s % 60);
}

/* Caller holds the lock. */
static void ft_prog_draw(ft_progress *p, double now)
{
    double el = now - p->t0;
    int pct = (int)(100.0 * p->done / p->total);
    char eta[32] = "";
    if (p->done > 0 && p->done < p->total) {
        char t[24];
        ft_prog_fmt_time(t, sizeof t, el * (p->total - p->done) / p->done);
        snprintf(eta, sizeof eta, "  %s left", t);
    }
    if (p->o.tty) {
        char line[512], tail[96];
        int bw, fill, i, n;
        /* the bar's width stays the same while the tail changes */
        n = snprintf(tail, sizeof tail, " %d/%d 100%%  00m00s left", p->total,
                     p->total);
        bw = p->o.width - 1 - 10 - (int)strlen(p->label) - 1 - 2 - n;
        snprintf(tail, sizeof tail, " %d/%d %3d%%%s", p->done, p->total, pct,
                 eta);
        if (bw > 40)
            bw = 40;
        if (bw < 5)
            bw = 0;
        n = snprintf(line, sizeof line, "facetoon: %s ", p->label);
        if (bw > 0 && n + bw + 3 < (int)sizeof line) {
            fill = bw * p->done / p->total;
            line[n++] = '[';
            for (i = 0; i < bw; i++)
                line[n++] = i < fill ? '#' : '.';
            line[n++] = ']';
            line[n] = 0;
        }
        snprintf(line + n, sizeof line - (size_t)n, "%s", tail);
        n = (int)strlen(line);
        if (n > p->o.width - 1 && p->o.width > 1) {
            n = p->o.width - 1;
            line[n] = 0;
        }
        /* \r then the line, padded over a longer previous one */
        pthread_mutex_lock(&ft__line_mu);
        atomic_store(&ft__line_fd, fileno(p->o.out));
        ft__line_owner = p;
        fprintf(p->o.out, "\r%s%*s", line,
                p->bar_len > n ? p->bar_len - n : 0, "");
        fflush(p->o.out);
        p->bar_len = n;
        pthread_mutex_unlock(&ft__line_mu);
    } else {
        fprintf(p->o.out, "facetoon: %s: %d/%d (%d%%)%s\n", p->label, p->done,
                p->total, pct, eta);
    }
    fflush(p->o.out);
    p->shown = 1;
    p->last = now;
}

static void ft_prog_maybe(ft_progress *p)
{
    double now = ft_prog_now();
    if (now - p->t0 < p->o.delay_ms || now - p->last < p->o.interval_ms)
        return;
    ft_prog_draw(p, now);
}

void ft_progress_step(ft_progress *p, int n)
{
    if (!p)
        return;
    pthread_mutex_lock(&p->lock);
    p->done += n;
    if (p->done > p->total)
        p->done = p->total;
    ft_prog_maybe(p);
    pthread_mutex_unlock(&p->lock);
}

void ft_progress_tick(ft_progress *p)
{
    if (!p)
        return;
    pthread_mutex_lock(&p->lock);
    ft_prog_maybe(p);
    pthread_mutex_unlock(&p->lock);
}

void ft_progress_message(ft_progress *p, FILE *fallback, const char *line)
{
    if (!p) {
        if (fallback) {
            fprintf(fallback, "%s\n", line);
            fflush(fallback);
        }
        return;
    }
    int redraw;
    pthread_mutex_lock(&p->lock);
    pthread_mutex_lock(&ft__line_mu);
    redraw = p->o.tty && p->bar_len > 0;
    if (redraw)
        fprintf(p->o.out, "\r%*s\r", p->bar_len, "");
    fprintf(p->o.out, "%s\n", line);
    fflush(p->o.out);
    ft__line_closed(p);
    pthread_mutex_unlock(&ft__line_mu);
    if (redraw)
        ft_prog_draw(p, ft_prog_now());
    pthread_mutex_unlock(&p->lock);
}

void ft_progress_end(ft_progress *p, int ok)
{
    char t[24];
    if (!p)
        return;
    pthread_mutex_lock(&p->lock);
    pthread_mutex_lock(&ft__line_mu);
    if (p->shown) {
        double el = ft_prog_now() - p->t0;
        if (el < 10000)
            snprintf(t, sizeof t, "%.1fs", el / 1000.0);
        else
            ft_prog_fmt_time(t, sizeof t, el);
        if (p->o.tty)
            fprintf(p->o.out, "\r%*s\r", p->bar_len, "");
        fprintf(p->o.out, "facetoon: %s: %s %d/%d in %s\n", p->label,
                ok ? "done" : "stopped at", p->done, p->total, t);
        fflush(p->o.out);
    }
    ft__line_closed(p); /* and p is no longer the line's owner */
    pthread_mutex_unlock(&ft__line_mu);
    pthread_mutex_unlock(&p->lock);
    pthread_mutex_destroy(&p->lock);
    free(p);
}
