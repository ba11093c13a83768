/* Progress reporting of long commands on stderr.
 *
 *     ft_progress *p = ft_progress_start("animate", nframes, quiet);
 *     for (i = 0; i < nframes; i++) { ...; ft_progress_step(p, 1); }
 *     ft_progress_end(p, ok);
 *
 * Nothing is shown for work that ends within a second. After that: on a
 * terminal, one bar redrawn in place (at most 10 times a second) with the
 * count, percentage and time left; otherwise (a pipe, a log file) a plain
 * line at most once a second. ft_progress_end replaces the bar by one
 * closing line, only if something was shown. quiet silences everything.
 * All calls are thread-safe (batch workers report from several threads);
 * every call accepts NULL (a failed start) and does nothing. */
#ifndef FT_CLI_PROGRESS_H
#define FT_CLI_PROGRESS_H

#include <stdio.h>

typedef struct ft_progress ft_progress;

typedef struct ft_progress_opts {
    FILE *out;        /* default stderr */
    int quiet;        /* 1: report nothing */
    int tty;          /* -1: isatty(out); 0: plain lines; 1: bar */
    int delay_ms;     /* show nothing before this; default 1000 */
    int interval_ms;  /* bar: min redraw interval (100); lines: 1000 */
    int width;        /* terminal columns; 0: $COLUMNS / TIOCGWINSZ / 80 */
} ft_progress_opts;

void ft_progress_opts_init(ft_progress_opts *o);

/* label: what is being done ("animate", "a.jpg"); total: steps (>= 1). */
ft_progress *ft_progress_start(const char *label, int total, int quiet);
ft_progress *ft_progress_start_opts(const char *label, int total,
                                    const ft_progress_opts *o);
/* n more steps done. */
void ft_progress_step(ft_progress *p, int n);
/* Redraw if due (also called by step); lets a long single step show up. */
void ft_progress_tick(ft_progress *p);
/* Print one line (a message, no newline needed) without breaking the bar:
 * the bar is cleared, the line printed, the bar redrawn. With p NULL the
 * line goes to `fallback` (e.g. stderr). */
void ft_progress_message(ft_progress *p, FILE *fallback, const char *line);
/* Finish: ok = 0 says the work failed. Frees p. */
void ft_progress_end(ft_progress *p, int ok);

/* A bar drawn on a terminal stays on its line, without a newline, until it
 * is redrawn, cleared or ended. When such a line is open (and only then),
 * these end it with "\n", so that what is printed next (a message, the
 * shell's prompt after a death by signal) starts a line of its own.
 * ft_progress_end_line: before a message of the tool's (ft_cli_fail); the
 * bar, if its work goes on, is drawn again on the next line.
 * ft_progress_end_line_at_signal: on the signal thread, just before the
 * process dies of a signal; no bar is drawn after it (it keeps the lock
 * the bars are written under).
 * ft_progress_end_line_in_handler: the same in a signal handler (the
 * fallback when the signal thread could not start): async-signal-safe, no
 * lock (one atomic exchange, poll(2) and write(2)); a bar being drawn on
 * another thread meanwhile may leave part of itself after the newline.
 * Both write the newline only where the terminal takes it within 0.1 s (a
 * terminal whose output is stopped does not hold the dying process). */
void ft_progress_end_line(void);
void ft_progress_end_line_at_signal(void);
void ft_progress_end_line_in_handler(void);

#endif
