/* Run one job per input photo on all cores (`facetoon animate a.jpg b.jpg
 * -o outdir/`).
 *
 *     char **outs;
 *     int made;
 *     if (ft_batch_output_paths(inputs, n, "outdir/", ".gif", &outs, &made,
 *                               err, sizeof err) != 0) ...;
 *     ft_batch_opts bo;  ft_batch_opts_init(&bo);  bo.label = "animate";
 *     int rc = ft_batch_run(inputs, outs, n, job, ctx, &bo);
 *     if (rc != 0)
 *         ft_batch_remove_made_dir("outdir/", &made); // nothing in it: gone
 *     ft_batch_free_paths(outs, n);
 *     return rc;
 *
 * Jobs run on a pool of bo.threads workers (0 = one per online CPU, never
 * more than the inputs). One failing photo does not stop the others: its
 * reason is printed at once as "facetoon: <input>: <reason>", and the run
 * ends with one summary line on stderr, e.g.
 *     facetoon: animate: 3 of 4 photos done, 1 failed (b.jpg) in 2.4s
 * (silenced by bo.quiet only when nothing failed). Progress over the photos
 * goes through progress.h. The exit code is 0 when every job succeeded,
 * 1 (FT_EXIT_FAIL) otherwise. */
#ifndef FT_CLI_BATCH_H
#define FT_CLI_BATCH_H

#include <stddef.h>
#include <stdio.h>

/* One photo. Returns 0 on success; otherwise writes a one-line reason into
 * err (cap bytes) and returns non-zero. Runs on worker threads, several at
 * once: it must not touch shared mutable state. index is the input's
 * position. A job that itself uses threads should use 1 when the batch
 * runs more than one worker (ft_batch_job_threads). */
typedef int (*ft_batch_job)(void *ctx, int index, const char *input,
                            const char *output, char *err, size_t cap);

typedef struct ft_batch_opts {
    int threads;        /* workers; 0 = online CPUs */
    int quiet;          /* no progress; no summary unless something failed */
    const char *label;  /* command name for messages, e.g. "animate" */
    FILE *err;          /* messages; default stderr */
    int progress_tty;   /* -1 auto (isatty), 0 plain lines, 1 bar */
} ft_batch_opts;

void ft_batch_opts_init(ft_batch_opts *o);

/* Number of workers ft_batch_run would start for n inputs. */
int ft_batch_workers(const ft_batch_opts *o, int n);

/* Threads each job may use so that workers * job threads ~ the threads in
 * all: o->threads, or the online CPUs when 0 (>= 1). */
int ft_batch_job_threads(const ft_batch_opts *o, int n);

int ft_batch_run(const char *const *inputs, char *const *outputs, int n,
                 ft_batch_job job, void *ctx, const ft_batch_opts *o);

/* Output paths: outdir/<input's base name without extension><ext>, one per
 * input, made unique with "-2", "-3", ... when inputs share a base name
 * (a/x.jpg, b/x.jpg -> x.gif, x-2.gif). ext "" (PNG frame folders) gives
 * folder names ending in '/'. Creates outdir when absent (one level);
 * *made (when not NULL) says whether it did, and a signal's clean-up then
 * removes it if it is empty (ft_cli_mkdir_removed_on_signal; forgotten by
 * ft_batch_remove_made_dir or ft_cli_remove_on_signal(NULL)). Returns 0,
 * or -1 with a reason in err (a folder it made is removed again). *outs
 * (n malloc'ed strings) is freed with ft_batch_free_paths. */
int ft_batch_output_paths(const char *const *inputs, int n, const char *outdir,
                          const char *ext, char ***outs, int *made, char *err,
                          size_t cap);
void ft_batch_free_paths(char **outs, int n);
/* A run that failed: when *made (outdir was created by
 * ft_batch_output_paths), remove outdir if it is still empty (a folder
 * that holds anything, the photos that did succeed or a file put there
 * meanwhile, stays); *made is then 0. A folder that was there before the
 * run is never touched. */
void ft_batch_remove_made_dir(const char *outdir, int *made);

/* The output format of a command: --format NAME when given (format_opt not
 * NULL), else from the output path's extension ("x.gif", "dir/" = PNG
 * frames); "-" (stdout) needs --format, or takes `fallback` when that is
 * not FT_ANIM_UNKNOWN, and must be a format that can stream (not PNG
 * frames). Returns 0 with *out set, or -1 with a usage message in err. */
int ft_batch_resolve_format(const char *path, const char *format_opt,
                            int fallback, int *out, char *err, size_t cap);

#endif
