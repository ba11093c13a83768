/* The CLI's progress reporting (cli/progress.c) and batch runner
 * (cli/batch.c, with cli/same_file.c and cli/signals.c), compiled in
 * here: they are part of the facetoon tool, not of the library. */
#define _GNU_SOURCE
#include <sys/wait.h>

#include "../cli/progress.c"
#include "../cli/batch.c"
#include "../cli/same_file.c"
#include "../cli/signals.c"
#include "../cli/lib_stderr.c"

#include "ft_test.h"

static char *slurp(FILE *f)
{
    long n;
    char *s;
    fflush(f);
    n = ftell(f);
    s = calloc((size_t)n + 1, 1);
    rewind(f);
    assert_int_equal(fread(s, 1, (size_t)n, f), (size_t)n);
    return s;
}

static void test_progress_lines(void **state)
{
    FILE *f = tmpfile();
    ft_progress_opts o;
    ft_progress *p;
    char *s;
    (void)state;
    ft_progress_opts_init(&o);
    o.out = f;
    o.tty = 0;
    o.delay_ms = 0;
    o.interval_ms = 0;
    p = ft_progress_start_opts("frames", 4, &o);
    assert_non_null(p);
    ft_progress_step(p, 1);
    ft_progress_step(p, 2);
    ft_progress_step(p, 5); /* clamps at the total */
    ft_progress_end(p, 1);
    s = slurp(f);
    assert_non_null(strstr(s, "facetoon: frames: 1/4 (25%)"));
    assert_non_null(strstr(s, "facetoon: frames: 3/4 (75%)"));
    assert_non_null(strstr(s, "facetoon: frames: 4/4 (100%)"));
    assert_non_null(strstr(s, "facetoon: frames: done 4/4 in "));
    assert_null(strchr(s, '\r'));
    free(s);
    fclose(f);
}

static void test_progress_short_work_is_silent(void **state)
{
    FILE *f = tmpfile();
    ft_progress_opts o;
    ft_progress *p;
    (void)state;
    ft_progress_opts_init(&o);
    o.out = f;
    o.tty = 1;
    o.delay_ms = 60000; /* nothing before a minute */
    p = ft_progress_start_opts("frames", 10, &o);
    ft_progress_step(p, 3);
    ft_progress_tick(p);
    ft_progress_end(p, 1);
    assert_int_equal(ftell(f), 0);
    fclose(f);
    /* quiet: no object, every call a no-op */
    assert_null(ft_progress_start("x", 3, 1));
    ft_progress_step(NULL, 1);
    ft_progress_tick(NULL);
    ft_progress_end(NULL, 0);
}

/* A bar on f drawn at every step from the first, 60 columns wide. */
static void bar_opts(ft_progress_opts *o, FILE *f)
{
    ft_progress_opts_init(o);
    o->out = f;
    o->tty = 1;
    o->delay_ms = 0;
    o->interval_ms = 0;
    o->width = 60;
}

static void test_progress_bar(void **state)
{
    FILE *f = tmpfile();
    ft_progress_opts o;
    ft_progress *p;
    char *s, *line;
    int i;
    (void)state;
    bar_opts(&o, f);
    p = ft_progress_start_opts("animate", 20, &o);
    for (i = 0; i < 20; i++) {
        ft_progress_step(p, 1);
        if (i == 9)
            ft_progress_message(p, NULL, "facetoon: b.jpg: no face found");
    }
    ft_progress_end(p, 1);
    s = slurp(f);
    assert_non_null(strstr(s, "\rfacetoon: animate ["));
    assert_non_null(strstr(s, "] 10/20  50%"));
    assert_non_null(strstr(s, "[###############] 20/20 100%"));
    assert_non_null(strstr(s, "\rfacetoon: animate: done 20/20 in "));
    /* the message sits on a line of its own */
    assert_non_null(strstr(s, "\rfacetoon: b.jpg: no face found\n"));
    /* no drawn segment is wider than the terminal */
    for (line = strtok(s, "\r\n"); line; line = strtok(NULL, "\r\n")) {
        size_t n = strlen(line);
        while (n > 0 && line[n - 1] == ' ')
            n--;
        assert_true(n < 60);
    }
    free(s);
    fclose(f);
}

/* A bar's open line is ended by one "\n" before a message, and then drawn
 * again below it; with no line open (the bar ended), nothing is added. The
 * fallback signal handler (ft__on_signal, run here in a child that dies of
 * it) ends an open line too, and only an open one. */
static void test_progress_end_line(void **state)
{
    FILE *f = tmpfile();
    ft_progress_opts o;
    ft_progress *p;
    char *s, *last;
    int mode;
    (void)state;
    bar_opts(&o, f);
    p = ft_progress_start_opts("animate", 4, &o);
    ft_progress_end_line(); /* nothing drawn yet: nothing */
    ft_progress_step(p, 1);
    ft_progress_end_line();
    ft_progress_end_line(); /* no second one */
    ft_progress_step(p, 1);
    ft_progress_end(p, 1);
    ft_progress_end_line(); /* ended: nothing */
    s = slurp(f);
    last = strstr(s, "] 1/4  25%");
    assert_non_null(last);
    /* its line ended, the bar drawn again on the next one */
    last += strcspn(last, "\n\r");
    assert_int_equal(strncmp(last, "\n\rfacetoon: animate [", 21), 0);
    /* two lines: that one and the closing line */
    assert_true(strchr(s, '\n') == last && strchr(last + 1, '\n') == s + strlen(s) - 1);
    assert_int_equal(s[strlen(s) - 1], '\n');
    free(s);
    fclose(f);

    for (mode = 0; mode < 2; mode++) { /* 0: the bar open, 1: ended */
        char path[600];
        int status = 0;
        pid_t pid;
        ft_test_tmp_path(path, sizeof path, "handler-bar.txt");
        pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            o.out = fopen(path, "w");
            p = ft_progress_start_opts("animate", 4, &o);
            ft_progress_step(p, 1);
            if (mode == 1)
                ft_progress_end(p, 0);
            ft__on_signal(SIGTERM); /* as if it had landed here */
            _exit(3);
        }
        assert_int_equal(waitpid(pid, &status, 0), pid);
        assert_true(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM);
        f = fopen(path, "rb");
        assert_non_null(f);
        assert_int_equal(fseek(f, 0, SEEK_END), 0);
        s = slurp(f);
        fclose(f);
        last = strrchr(s, '\r');
        assert_non_null(last);
        if (mode == 0)
            assert_non_null(strstr(last, "] 1/4  25%"));
        else
            assert_non_null(strstr(last, "animate: stopped at 1/4 in "));
        /* one "\n", at the end */
        assert_true(strchr(last, '\n') == s + strlen(s) - 1);
        free(s);
        unlink(path);
    }
}

/* ---- batch ------------------------------------------------------------ */

typedef struct {
    pthread_mutex_t lock;
    int runs[16];
    int active, max_active;
    int sleep_ms;
} job_ctx;

static int job(void *vctx, int index, const char *input, const char *output,
               char *err, size_t cap)
{
    job_ctx *c = vctx;
    pthread_mutex_lock(&c->lock);
    c->runs[index]++;
    if (++c->active > c->max_active)
        c->max_active = c->active;
    pthread_mutex_unlock(&c->lock);
    if (c->sleep_ms)
        usleep((useconds_t)c->sleep_ms * 1000);
    pthread_mutex_lock(&c->lock);
    c->active--;
    pthread_mutex_unlock(&c->lock);
    assert_non_null(output);
    if (strstr(input, "bad")) {
        snprintf(err, cap, "no face found");
        return 1;
    }
    return 0;
}

static void test_batch_failures(void **state)
{
    const char *in[6] = {"p0.jpg", "p1.jpg", "bad2.jpg", "p3.jpg", "bad4.jpg",
                         "p5.jpg"};
    char *out[6] = {"o0", "o1", "o2", "o3", "o4", "o5"};
    job_ctx c;
    ft_batch_opts bo;
    FILE *f = tmpfile();
    char *s;
    int i;
    (void)state;
    memset(&c, 0, sizeof c);
    pthread_mutex_init(&c.lock, NULL);
    c.sleep_ms = 30;
    ft_batch_opts_init(&bo);
    bo.threads = 3;
    bo.label = "animate";
    bo.err = f;
    bo.progress_tty = 0;
    assert_int_equal(ft_batch_workers(&bo, 6), 3);
    assert_int_equal(ft_batch_workers(&bo, 2), 2);
    assert_int_equal(ft_batch_job_threads(&bo, 6), 1);  /* 3 threads in all */
    assert_int_equal(ft_batch_job_threads(&bo, 1), 3);  /* one photo takes them */
    assert_int_equal(ft_batch_run(in, out, 6, job, &c, &bo), 1);
    for (i = 0; i < 6; i++)
        assert_int_equal(c.runs[i], 1); /* everyone ran, once */
    assert_true(c.max_active >= 2);     /* in parallel */
    assert_true(c.max_active <= 3);
    s = slurp(f);
    assert_non_null(strstr(s, "facetoon: bad2.jpg: no face found\n"));
    assert_non_null(strstr(s, "facetoon: bad4.jpg: no face found\n"));
    assert_non_null(strstr(s, "facetoon: animate: 4 of 6 photos done, 2 failed (first: bad"));
    free(s);
    fclose(f);

    /* all good: exit 0, one summary; quiet: nothing at all */
    memset(c.runs, 0, sizeof c.runs);
    c.sleep_ms = 0;
    f = tmpfile();
    bo.err = f;
    assert_int_equal(ft_batch_run(in, out, 2, job, &c, &bo), 0);
    s = slurp(f);
    assert_non_null(strstr(s, "facetoon: animate: 2 of 2 photos done in "));
    free(s);
    fclose(f);
    f = tmpfile();
    bo.err = f;
    bo.quiet = 1;
    assert_int_equal(ft_batch_run(in, out, 2, job, &c, &bo), 0);
    assert_int_equal(ftell(f), 0);
    /* quiet still reports failures */
    assert_int_equal(ft_batch_run(in + 2, out, 2, job, &c, &bo), 1);
    s = slurp(f);
    assert_non_null(strstr(s, "bad2.jpg: no face found"));
    assert_non_null(strstr(s, "1 of 2 photos done, 1 failed (bad2.jpg)"));
    free(s);
    fclose(f);
    pthread_mutex_destroy(&c.lock);
}

static void test_batch_paths(void **state)
{
    const char *in[6] = {"a/x.jpg", "b/x.jpg", "y.png", "noext", "d.d/z",
                         "a/x.JPG"};
    char dir[512], file[600], err[1024]; /* > dir + message: no -Wformat-truncation */
    char **outs;
    FILE *fp;
    struct stat sb;
    int made = -1;
    (void)state;
    snprintf(dir, sizeof dir, "%s/out", ft_test_tmpdir());
    ft_test_rm_tree(dir, 0);
    assert_int_equal(ft_batch_output_paths(in, 6, dir, ".gif", &outs, &made, err,
                                           sizeof err), 0);
    assert_int_equal(made, 1);
    snprintf(file, sizeof file, "%s/x.gif", dir);
    assert_string_equal(outs[0], file);
    snprintf(file, sizeof file, "%s/x-2.gif", dir);
    assert_string_equal(outs[1], file);
    snprintf(file, sizeof file, "%s/y.gif", dir);
    assert_string_equal(outs[2], file);
    snprintf(file, sizeof file, "%s/noext.gif", dir);
    assert_string_equal(outs[3], file);
    snprintf(file, sizeof file, "%s/z.gif", dir);
    assert_string_equal(outs[4], file);
    snprintf(file, sizeof file, "%s/x-3.gif", dir);
    assert_string_equal(outs[5], file);
    ft_batch_free_paths(outs, 6);
    assert_int_equal(stat(dir, &sb), 0); /* created */
    assert_true(S_ISDIR(sb.st_mode));
    /* a failed run removes the folder it made while it is empty, and only
     * then */
    snprintf(file, sizeof file, "%s/x.gif", dir);
    ft_test_write_text(file, "done\n");
    ft_batch_remove_made_dir(dir, &made);
    assert_int_equal(made, 0);
    assert_int_equal(stat(file, &sb), 0);
    unlink(file);
    made = 1;
    ft_batch_remove_made_dir(dir, &made);
    assert_int_equal(stat(dir, &sb), -1);
    /* PNG frame folders; a trailing '/' on outdir; a folder that is there
     * is not "made", nor removed */
    assert_int_equal(mkdir(dir, 0755), 0);
    snprintf(file, sizeof file, "%s/", dir);
    assert_int_equal(ft_batch_output_paths(in, 1, file, "", &outs, &made, err,
                                           sizeof err), 0);
    assert_int_equal(made, 0);
    ft_batch_remove_made_dir(file, &made);
    assert_int_equal(stat(dir, &sb), 0);
    snprintf(file, sizeof file, "%s/x/", dir);
    assert_string_equal(outs[0], file);
    ft_batch_free_paths(outs, 1);
    /* outdir is a file */
    snprintf(file, sizeof file, "%s/plain", ft_test_tmpdir());
    fp = fopen(file, "w");
    assert_non_null(fp);
    fclose(fp);
    assert_int_equal(ft_batch_output_paths(in, 1, file, ".gif", &outs, &made, err,
                                           sizeof err), -1);
    assert_null(outs);
    assert_int_equal(made, 0);
    assert_non_null(strstr(err, "not a folder"));
}

static void test_resolve_format(void **state)
{
    char err[256];
    int f = -1;
    (void)state;
    assert_int_equal(ft_batch_resolve_format("a.gif", NULL, 0, &f, err,
                                             sizeof err), 0);
    assert_int_equal(f, FT_ANIM_GIF);
    assert_int_equal(ft_batch_resolve_format("a.gif", "webp", 0, &f, err,
                                             sizeof err), 0);
    assert_int_equal(f, FT_ANIM_WEBP); /* --format wins */
    assert_int_equal(ft_batch_resolve_format("frames/", NULL, 0, &f, err,
                                             sizeof err), 0);
    assert_int_equal(f, FT_ANIM_PNG_FRAMES);
    assert_int_equal(ft_batch_resolve_format("-", "mp4", 0, &f, err,
                                             sizeof err), 0);
    assert_int_equal(f, FT_ANIM_MP4);
    assert_int_equal(ft_batch_resolve_format("-", NULL, FT_ANIM_GIF, &f, err,
                                             sizeof err), 0);
    assert_int_equal(f, FT_ANIM_GIF);
    assert_int_equal(ft_batch_resolve_format("-", NULL, FT_ANIM_UNKNOWN, &f,
                                             err, sizeof err), -1);
    assert_non_null(strstr(err, "--format"));
    assert_int_equal(ft_batch_resolve_format("-", "png", 0, &f, err,
                                             sizeof err), -1);
    assert_non_null(strstr(err, "stdout"));
    assert_int_equal(ft_batch_resolve_format("a.avi", NULL, 0, &f, err,
                                             sizeof err), -1);
    assert_non_null(strstr(err, "a.avi"));
    assert_int_equal(ft_batch_resolve_format("a.gif", "bmp", 0, &f, err,
                                             sizeof err), -1);
    assert_non_null(strstr(err, "unknown format 'bmp'"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_progress_lines),
        cmocka_unit_test(test_progress_short_work_is_silent),
        cmocka_unit_test(test_progress_bar),
        cmocka_unit_test(test_progress_end_line),
        cmocka_unit_test(test_batch_failures),
        cmocka_unit_test(test_batch_paths),
        cmocka_unit_test(test_resolve_format),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
