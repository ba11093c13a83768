/* Batch runs over many photos: a pthread pool pulling inputs from a shared
 * counter. See batch.h. */
#define _GNU_SOURCE
#include <errno.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "batch.h"
#include "cli.h"
#include "safety.h"
#include "facetoon/encode.h"
#include "progress.h"

void ft_batch_opts_init(ft_batch_opts *o)
{
    memset(o, 0, sizeof *o);
    o->label = "batch";
    o->progress_tty = -1;
}

static int ft_batch_cpus(void)
{
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n < 1 ? 1 : (n > 256 ? 256 : (int)n);
}

int ft_batch_workers(const ft_batch_opts *o, int n)
{
    int t = o && o->threads > 0 ? o->threads : ft_batch_cpus();
    if (t > n)
        t = n;
    return t < 1 ? 1 : t;
}

int ft_batch_job_threads(const ft_batch_opts *o, int n)
{
    int all = o && o->threads > 0 ? o->threads : ft_batch_cpus();
    int t = all / ft_batch_workers(o, n);
    return t < 1 ? 1 : t;
}

typedef struct {
    const char *const *inputs;
    char *const *outputs;
    int n;
    ft_batch_job job;
    void *ctx;
    const ft_batch_opts *o;
    FILE *err;
    ft_progress *prog;
    pthread_mutex_t lock;
    int next;
    int failed;
    char *first_failed;   /* base name of the first failed input */
} ft_batch_state;

static const char *ft_batch_base(const char *p)
{
    const char *s = strrchr(p, '/');
    return s ? s + 1 : p;
}

/* How the summary names a failed input: its base name, or the whole
 * argument when that is empty ("a/", "/"). */
static const char *ft_batch_label(const char *p)
{
    const char *b = ft_batch_base(p);
    return *b ? b : (*p ? p : "''");
}

static void *ft_batch_worker(void *arg)
{
    ft_batch_state *s = arg;
    char reason[512];
    for (;;) {
        int i, rc;
        pthread_mutex_lock(&s->lock);
        i = s->next < s->n ? s->next++ : -1;
        pthread_mutex_unlock(&s->lock);
        if (i < 0)
            break;
        reason[0] = 0;
        rc = s->job(s->ctx, i, s->inputs[i], s->outputs ? s->outputs[i] : NULL,
                    reason, sizeof reason);
        if (rc != 0) {
            pthread_mutex_lock(&s->lock);
            s->failed++;
            if (!s->first_failed)
                s->first_failed = strdup(ft_batch_label(s->inputs[i]));
            pthread_mutex_unlock(&s->lock);
            {
                char line[700];
                snprintf(line, sizeof line, "facetoon: %s: %s", s->inputs[i],
                         reason[0] ? reason : "failed");
                ft_progress_message(s->prog, s->err, line);
            }
        }
        ft_progress_step(s->prog, 1);
    }
    return NULL;
}

int ft_batch_run(const char *const *inputs, char *const *outputs, int n,
                 ft_batch_job job, void *ctx, const ft_batch_opts *o)
{
    ft_batch_state s;
    ft_batch_opts def;
    ft_progress_opts po;
    pthread_t *tids;
    int nw, i, started = 0;
    struct timespec t0, t1;
    double el;

    if (!o) {
        ft_batch_opts_init(&def);
        o = &def;
    }
    memset(&s, 0, sizeof s);
    s.inputs = inputs;
    s.outputs = outputs;
    s.n = n;
    s.job = job;
    s.ctx = ctx;
    s.o = o;
    s.err = o->err ? o->err : ft_cli_stderr();
    if (n <= 0 || !job)
        return n == 0 ? 0 : 1;
    pthread_mutex_init(&s.lock, NULL);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    ft_progress_opts_init(&po);
    po.out = s.err;
    po.quiet = o->quiet;
    po.tty = o->progress_tty;
    if (n > 1)
        s.prog = ft_progress_start_opts(o->label, n, &po);
    nw = ft_batch_workers(o, n);
    tids = calloc((size_t)nw, sizeof *tids);
    for (i = 0; tids && i < nw; i++) {
        if (pthread_create(&tids[i], NULL, ft_batch_worker, &s) != 0)
            break;
        started++;
    }
    if (started == 0) /* no threads: do the work here */
        ft_batch_worker(&s);
    for (i = 0; i < started; i++)
        pthread_join(tids[i], NULL);
    free(tids);
    ft_progress_end(s.prog, s.failed == 0);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    el = (double)(t1.tv_sec - t0.tv_sec) + (t1.tv_nsec - t0.tv_nsec) / 1e9;
    if (n > 1 && (!o->quiet || s.failed)) {
        if (s.failed == 0)
            fprintf(s.err, "facetoon: %s: %d of %d photos done in %.1fs\n",
                    o->label, n, n, el);
        else if (s.failed == 1)
            fprintf(s.err,
                    "facetoon: %s: %d of %d photos done, 1 failed (%s) in %.1fs\n",
                    o->label, n - 1, n, s.first_failed ? s.first_failed : "?",
                    el);
        else
            fprintf(s.err,
                    "facetoon: %s: %d of %d photos done, %d failed (first: %s) "
                    "in %.1fs\n",
                    o->label, n - s.failed, n, s.failed,
                    s.first_failed ? s.first_failed : "?", el);
        fflush(s.err);
    }
    free(s.first_failed);
    pthread_mutex_destroy(&s.lock);
    return s.failed ? 1 : 0;
}

void ft_batch_remove_made_dir(const char *outdir, int *made)
{
    if (!made || !*made)
        return;
    /* rmdir removes an empty folder only: whatever is in it stays; the
     * signal clean-up forgets it */
    ft_cli_rmdir_made(outdir);
    *made = 0;
}

void ft_batch_free_paths(char **outs, int n)
{
    int i;
    if (!outs)
        return;
    for (i = 0; i < n; i++)
        free(outs[i]);
    free(outs);
}

int ft_batch_output_paths(const char *const *inputs, int n, const char *outdir,
                          const char *ext, char ***outsp, int *made, char *err,
                          size_t cap)
{
    char **outs;
    struct stat sb;
    size_t dl;
    int i, j;

    *outsp = NULL;
    if (made)
        *made = 0;
    if (!outdir || !*outdir) {
        snprintf(err, cap, "no output folder");
        return -1;
    }
    if (!ext)
        ext = "";
    if (stat(outdir, &sb) != 0 && errno == ENOTDIR) {
        /* "afile/" where afile is a file */
        snprintf(err, cap, "not a folder");
        return -1;
    }
    if (stat(outdir, &sb) != 0) {
        /* recorded for the signal clean-up (removed again when empty) */
        if (ft_cli_mkdir_removed_on_signal(outdir) != 0) {
            snprintf(err, cap, "cannot create the folder: %s", strerror(errno));
            return -1;
        }
        if (made)
            *made = 1;
    } else if (!S_ISDIR(sb.st_mode)) {
        snprintf(err, cap, "not a folder");
        return -1;
    }
    dl = strlen(outdir);
    while (dl > 1 && outdir[dl - 1] == '/')
        dl--;
    outs = calloc((size_t)(n > 0 ? n : 1), sizeof *outs);
    if (!outs) {
        snprintf(err, cap, "out of memory");
        ft_batch_remove_made_dir(outdir, made);
        return -1;
    }
    for (i = 0; i < n; i++) {
        const char *b = ft_batch_base(inputs[i]);
        const char *dot = strrchr(b, '.');
        size_t bl = dot && dot != b ? (size_t)(dot - b) : strlen(b);
        size_t len = dl + bl + strlen(ext) + 16;
        int k;
        if (strcmp(inputs[i], "-") == 0) {
            b = "stdin";
            bl = 5;
        }
        for (k = 1;; k++) {
            char *p = malloc(len);
            int clash = 0;
            if (!p) {
                ft_batch_free_paths(outs, n);
                snprintf(err, cap, "out of memory");
                ft_batch_remove_made_dir(outdir, made);
                return -1;
            }
            if (k == 1)
                snprintf(p, len, "%.*s/%.*s%s%s", (int)dl, outdir, (int)bl, b,
                         ext, *ext ? "" : "/");
            else
                snprintf(p, len, "%.*s/%.*s-%d%s%s", (int)dl, outdir, (int)bl,
                         b, k, ext, *ext ? "" : "/");
            for (j = 0; j < i; j++)
                if (strcmp(outs[j], p) == 0)
                    clash = 1;
            /* nor any photo of the batch (a PNG named a.gif is read by
             * its content): that name is skipped, the next one taken */
            for (j = 0; j < n && !clash; j++)
                if (strcmp(inputs[j], "-") != 0 && ft_cli_same_file(p, inputs[j]))
                    clash = 1;
            if (!clash) {
                outs[i] = p;
                break;
            }
            free(p);
        }
    }
    *outsp = outs;
    return 0;
}

int ft_batch_resolve_format(const char *path, const char *format_opt,
                            int fallback, int *out, char *err, size_t cap)
{
    ft_anim_format f = FT_ANIM_UNKNOWN;
    int to_stdout = path && strcmp(path, "-") == 0;
    if (format_opt) {
        f = ft_anim_format_from_name(format_opt);
        if (f == FT_ANIM_UNKNOWN) {
            snprintf(err, cap,
                     "unknown format '%s' (gif, mp4, webm, webp or png)",
                     format_opt);
            return -1;
        }
    } else if (to_stdout) {
        f = (ft_anim_format)fallback;
        if (f == FT_ANIM_UNKNOWN) {
            snprintf(err, cap, "writing to stdout needs --format");
            return -1;
        }
    } else {
        f = ft_anim_format_from_path(path);
        if (f == FT_ANIM_UNKNOWN) {
            snprintf(err, cap,
                     "cannot tell the format of '%s' (use .gif, .mp4, .webm, "
                     ".webp, a folder/ or --format)",
                     path ? path : "");
            return -1;
        }
    }
    if (to_stdout && !ft_anim_format_supports_stdout(f)) {
        snprintf(err, cap, "%s output cannot go to stdout",
                 ft_anim_format_name(f));
        return -1;
    }
    *out = (int)f;
    return 0;
}
