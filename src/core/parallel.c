/* The parallel-for of parallel.h. A call posts a job (on the caller's
 * stack) to the pool's list and asks for up to threads - 1 helpers; the
 * caller and the helpers take task numbers from the job's counter until
 * none is left; the caller returns once every helper that joined has left
 * the job. Workers sleep on a condition variable between jobs. Workers
 * block the termination signals (ft__par_grow). */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>

#include "core/ft_internal.h"
#include "core/parallel.h"

typedef struct ft__par_job {
    void (*fn)(void *ctx, int task);
    void *ctx;
    int ntasks;
    atomic_int next;       /* next task to take */
    int wanted;            /* helpers still wanted (under the pool lock) */
    int active;            /* helpers working on it (under the pool lock) */
    pthread_cond_t done;   /* signalled when active drops to 0 */
    struct ft__par_job *link;
} ft__par_job;

static pthread_mutex_t ft__par_mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t ft__par_wake = PTHREAD_COND_INITIALIZER;
static ft__par_job *ft__par_jobs;   /* jobs that want helpers */
static int ft__par_workers;         /* started so far */

static void ft__par_run(ft__par_job *j)
{
    int t;
    while ((t = atomic_fetch_add_explicit(&j->next, 1, memory_order_relaxed)) <
           j->ntasks)
        j->fn(j->ctx, t);
}

static void ft__par_unlink(ft__par_job *j)
{
    ft__par_job **p;
    for (p = &ft__par_jobs; *p; p = &(*p)->link)
        if (*p == j) {
            *p = j->link;
            return;
        }
}

static void *ft__par_worker(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&ft__par_mu);
    for (;;) {
        ft__par_job *j;
        while (!ft__par_jobs)
            pthread_cond_wait(&ft__par_wake, &ft__par_mu);
        j = ft__par_jobs;
        if (--j->wanted <= 0)
            ft__par_unlink(j);
        j->active++;
        pthread_mutex_unlock(&ft__par_mu);
        ft__par_run(j);
        pthread_mutex_lock(&ft__par_mu);
        if (--j->active == 0)
            pthread_cond_signal(&j->done);
    }
    return NULL;
}

/* Starts workers until there are n (or one cannot start). Under the lock.
 * A worker starts with SIGINT, SIGTERM, SIGHUP, SIGQUIT and SIGXCPU
 * blocked (the library installs no handler and takes no signal): sent to
 * the process, they go to one of the program's own threads, which may be
 * the one thread that takes them (sigwait) or run a handler there, never
 * beside the program's writes on a worker. */
static void ft__par_grow(int n)
{
    sigset_t block, old;
    int masked;
    if (ft__par_workers >= n)
        return;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGHUP);
    sigaddset(&block, SIGQUIT);
    sigaddset(&block, SIGXCPU);
    masked = pthread_sigmask(SIG_BLOCK, &block, &old) == 0; /* inherited */
    while (ft__par_workers < n) {
        pthread_t t;
        pthread_attr_t a;
        int ok;
        if (pthread_attr_init(&a) != 0)
            break;
        pthread_attr_setdetachstate(&a, PTHREAD_CREATE_DETACHED);
        ok = pthread_create(&t, &a, ft__par_worker, NULL) == 0;
        pthread_attr_destroy(&a);
        if (!ok)
            break;
        ft__par_workers++;
    }
    if (masked)
        pthread_sigmask(SIG_SETMASK, &old, NULL);
}

void ft__parallel_for(int ntasks, int threads, void (*fn)(void *ctx, int task),
                      void *ctx)
{
    ft__par_job j;
    int helpers, t, posted;
    if (ntasks <= 0)
        return;
    helpers = ft__clampi(threads, 1, FT__PAR_MAX_THREADS) - 1;
    if (helpers > ntasks - 1)
        helpers = ntasks - 1;
    if (helpers <= 0) {
        for (t = 0; t < ntasks; t++)
            fn(ctx, t);
        return;
    }
    j.fn = fn;
    j.ctx = ctx;
    j.ntasks = ntasks;
    atomic_init(&j.next, 0);
    j.active = 0;
    j.link = NULL;
    pthread_mutex_lock(&ft__par_mu);
    ft__par_grow(helpers);
    j.wanted = helpers < ft__par_workers ? helpers : ft__par_workers;
    posted = j.wanted > 0;
    if (posted) {
        pthread_cond_init(&j.done, NULL);
        j.link = ft__par_jobs;
        ft__par_jobs = &j;
        if (j.wanted == 1)
            pthread_cond_signal(&ft__par_wake);
        else
            pthread_cond_broadcast(&ft__par_wake);
    }
    pthread_mutex_unlock(&ft__par_mu);

    ft__par_run(&j);

    if (posted) {
        pthread_mutex_lock(&ft__par_mu);
        /* no more helpers for a job whose tasks are all taken */
        if (j.wanted > 0)
            ft__par_unlink(&j);
        j.wanted = 0;
        while (j.active > 0)
            pthread_cond_wait(&j.done, &ft__par_mu);
        pthread_mutex_unlock(&ft__par_mu);
        pthread_cond_destroy(&j.done);
    }
}
