/* The tool's signal clean-up (safety.h): a signal removes the temporaries
 * of the writes in progress, on a thread of its own that takes the
 * termination signals while every other thread blocks them. */
#define _GNU_SOURCE
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "facetoon/output.h"
#include "progress.h"
#include "safety.h"

/* The termination signals the tool cleans up after. SIGXCPU: a CPU time
 * limit (ulimit -t) whose soft limit is under the hard one; its default
 * action would leave the temporaries behind. */
static const int ft__sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGXCPU};
#define FT__NSIGS ((int)(sizeof ft__sigs / sizeof ft__sigs[0]))

/* Taken by the signal thread for the clean-up and never given back (the
 * process ends holding it); held by the other threads for what must not
 * overlap it: the made folder's record, the hooks. */
static pthread_mutex_t ft__sig_mu = PTHREAD_MUTEX_INITIALIZER;
static sigset_t ft__sig_set;         /* the signals the thread waits for */
static int ft__sig_thread_on;        /* 0: handlers (the fallback) */

/* A folder the run made (a batch's output folder), removed at a signal
 * when nothing is left in it once the temporaries are gone. */
static char ft__made_dir[4096];
static volatile sig_atomic_t ft__made_dir_set;

/* Per signal: a command's own use of it instead of the clean-up. */
static void (*_Atomic ft__hooks[FT__NSIGS])(int sig);

static int ft__sig_index(int sig)
{
    int i;
    for (i = 0; i < FT__NSIGS; i++)
        if (ft__sigs[i] == sig)
            return i;
    return -1;
}

static void ft__forget_dir(void)
{
    ft__made_dir_set = 0;
}

void ft_cli_remove_on_signal(const char *dir)
{
    pthread_mutex_lock(&ft__sig_mu);
    ft__forget_dir();
    if (dir && strlen(dir) < sizeof ft__made_dir) {
        memcpy(ft__made_dir, dir, strlen(dir) + 1);
        ft__made_dir_set = 1;
    }
    pthread_mutex_unlock(&ft__sig_mu);
}

int ft_cli_mkdir_removed_on_signal(const char *dir)
{
    int rc;
    pthread_mutex_lock(&ft__sig_mu);
    rc = mkdir(dir, 0755);
    if (rc == 0 && strlen(dir) < sizeof ft__made_dir) {
        memcpy(ft__made_dir, dir, strlen(dir) + 1);
        ft__made_dir_set = 1;
    }
    pthread_mutex_unlock(&ft__sig_mu);
    return rc;
}

void ft_cli_rmdir_made(const char *dir)
{
    pthread_mutex_lock(&ft__sig_mu);
    rmdir(dir); /* only when empty */
    ft__forget_dir();
    pthread_mutex_unlock(&ft__sig_mu);
}

void ft_cli_on_signal(int sig, void (*fn)(int sig))
{
    int k = ft__sig_index(sig);
    if (k < 0)
        return;
    pthread_mutex_lock(&ft__sig_mu);
    ft__hooks[k] = fn;
    pthread_mutex_unlock(&ft__sig_mu);
}

/* End the process of sig, as its default action does. */
static void ft__die_of(int sig)
{
    sigset_t one;
    signal(sig, SIG_DFL);
    sigemptyset(&one);
    sigaddset(&one, sig);
    pthread_sigmask(SIG_UNBLOCK, &one, NULL);
    raise(sig);
    _exit(128 + sig); /* not reached: the four end a process */
}

/* The fallback when the signal thread cannot start: a handler, on
 * whichever thread the signal lands. Only async-signal-safe calls: unlink
 * and rmdir, write (a progress bar's newline), signal, raise; the hooks
 * are async-signal-safe too. A file another thread makes while it runs
 * can stay. */
static void ft__on_signal(int sig)
{
    int k = ft__sig_index(sig);
    void (*fn)(int) = k >= 0 ? ft__hooks[k] : NULL;
    if (fn) {
        fn(sig);
        return;
    }
    ft_output_remove_temps();
    if (ft__made_dir_set)
        rmdir(ft__made_dir); /* only when empty */
    ft_progress_end_line_in_handler();
    signal(sig, SIG_DFL);
    raise(sig);
}

/* The one thread that takes the signals. The clean-up runs here, outside
 * any handler: ft_output_stop waits for a file being made in a temporary
 * and lets no other be made (the writers wait from then on), so the sweep
 * leaves nothing, whatever the other threads are writing; the made folder
 * goes when it is empty then (nothing can be renamed into it any more).
 * A progress bar on the terminal gets its newline (the shell's prompt
 * would follow on its line), and no bar is drawn after it. The process
 * then dies of the signal with ft__sig_mu held: a thread that exits
 * meanwhile waits for that (ft__exit_waits). */
static void *ft__sig_thread(void *arg)
{
    (void)arg;
    for (;;) {
        void (*fn)(int);
        int sig = 0, k;
        if (sigwait(&ft__sig_set, &sig) != 0)
            continue;
        k = ft__sig_index(sig);
        pthread_mutex_lock(&ft__sig_mu);
        fn = k >= 0 ? ft__hooks[k] : NULL;
        if (fn) {
            fn(sig);
            pthread_mutex_unlock(&ft__sig_mu);
            continue;
        }
        ft_output_stop();
        if (ft__made_dir_set)
            rmdir(ft__made_dir); /* only when empty */
        ft_progress_end_line_at_signal();
        ft__die_of(sig);
    }
    return NULL;
}

/* exit() (main's return too) while the clean-up runs: it waits for the
 * end by the signal, so the process dies of it as it would have. */
static void ft__exit_waits(void)
{
    pthread_mutex_lock(&ft__sig_mu);
    pthread_mutex_unlock(&ft__sig_mu);
}

void ft_cli_install_signal_cleanup(void)
{
    struct sigaction sa;
    pthread_attr_t a;
    pthread_t t;
    int i, n = 0;
    /* A file size limit (ulimit -f) is an error like a full disk: the write
     * fails with EFBIG and the command says "cannot write FILE: File too
     * large", removing its temporary; SIGXFSZ's default action kills it
     * with no message and leaves the temporary behind. */
    signal(SIGXFSZ, SIG_IGN);
    sigemptyset(&ft__sig_set);
    for (i = 0; i < FT__NSIGS; i++) {
        struct sigaction old;
        /* a signal ignored by the parent (nohup) stays ignored (and is
         * not blocked: a blocked ignored signal would be kept pending) */
        if (sigaction(ft__sigs[i], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
            continue;
        sigaddset(&ft__sig_set, ft__sigs[i]);
        n++;
    }
    if (n == 0)
        return;
    /* Blocked here, before any other thread exists: every thread the tool,
     * the library or FFmpeg starts inherits the mask, and only the signal
     * thread takes them. */
    if (pthread_sigmask(SIG_BLOCK, &ft__sig_set, NULL) == 0 &&
        pthread_attr_init(&a) == 0) {
        pthread_attr_setdetachstate(&a, PTHREAD_CREATE_DETACHED);
        pthread_attr_setstacksize(&a, 64 * 1024);
        ft__sig_thread_on = pthread_create(&t, &a, ft__sig_thread, NULL) == 0;
        pthread_attr_destroy(&a);
    }
    if (ft__sig_thread_on) {
        atexit(ft__exit_waits);
        return;
    }
    /* no thread (a limit on threads or memory): handlers, unblocked */
    pthread_sigmask(SIG_UNBLOCK, &ft__sig_set, NULL);
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = ft__on_signal;
    sigfillset(&sa.sa_mask); /* no second handler runs inside the first */
    for (i = 0; i < FT__NSIGS; i++)
        if (sigismember(&ft__sig_set, ft__sigs[i]))
            sigaction(ft__sigs[i], &sa, NULL);
}
