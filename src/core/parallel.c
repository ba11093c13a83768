/* The parallel-for of parallel.h. A call posts a job (on the caller's
 * stack) to the pool's list and asks for up to threads - 1 helpers; the
 * caller and the helpers take task numbers from the job's counter until
 * none is left; the caller returns once every helper that joined has left
 * the job. Between jobs a worker first polls for a new one for a short
 * while (FT__PAR_SPIN_US), then sleeps on a condition variable; a caller
 * waiting for its helpers polls the same while before it sleeps. A frame
 * posts a few jobs of a millisecond or so back to back (map nodes, map
 * cells, remap): a wake-up from sleep costs tens to hundreds of
 * microseconds on a virtual machine, which is what kept two threads from
 * gaining anything. */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <sched.h>
#include <stdatomic.h>
#include <time.h>

#include "core/ft_internal.h"
#include "core/parallel.h"

typedef struct ft__par_job {
    void (*fn)(void *ctx, int task);
    void *ctx;
    int ntasks;
    atomic_int next;       /* next task to take */
    int wanted;            /* helpers still wanted (under the pool lock) */
    atomic_int active;     /* helpers working on it (changed under the lock) */
    pthread_cond_t done;   /* signalled when active drops to 0 */
    struct ft__par_job *link;
} ft__par_job;

static pthread_mutex_t ft__par_mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t ft__par_wake = PTHREAD_COND_INITIALIZER;
static ft__par_job *ft__par_jobs;   /* jobs that want helpers */
static atomic_int ft__par_njobs;    /* their number, for polling without the lock */
static int ft__par_workers;         /* started so far */

/* How long a worker polls for the next job, and a caller for its helpers,
 * before sleeping. */
#define FT__PAR_SPIN_US 200

static long long ft__par_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static inline void ft__par_relax(void)
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
}

/* Polls until *v != 0 (want_zero 0) or *v == 0 (want_zero 1), for at most
 * FT__PAR_SPIN_US; returns 1 when it happened. Yields the CPU now and then
 * (a loaded machine gets it back for its other threads). */
static int ft__par_poll(atomic_int *v, int want_zero)
{
    long long t0 = 0;
    int i;
    for (i = 0;; i++) {
        int x = atomic_load_explicit(v, memory_order_acquire);
        if ((x == 0) == want_zero)
            return 1;
        if ((i & 63) == 63) {
            long long now = ft__par_now_us();
            if (!t0)
                t0 = now;
            else if (now - t0 > FT__PAR_SPIN_US)
                return 0;
            sched_yield();
        } else
            ft__par_relax();
    }
}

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
            atomic_fetch_sub_explicit(&ft__par_njobs, 1, memory_order_relaxed);
            return;
        }
}

static void *ft__par_worker(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&ft__par_mu);
    for (;;) {
        ft__par_job *j;
        int polled = 0;
        while (!ft__par_jobs) {
            if (polled) {
                pthread_cond_wait(&ft__par_wake, &ft__par_mu);
                continue;
            }
            /* the next job usually follows within microseconds */
            pthread_mutex_unlock(&ft__par_mu);
            ft__par_poll(&ft__par_njobs, 0);
            pthread_mutex_lock(&ft__par_mu);
            polled = 1;
        }
        j = ft__par_jobs;
        if (--j->wanted <= 0)
            ft__par_unlink(j);
        atomic_fetch_add_explicit(&j->active, 1, memory_order_relaxed);
        pthread_mutex_unlock(&ft__par_mu);
        ft__par_run(j);
        pthread_mutex_lock(&ft__par_mu);
        if (atomic_fetch_sub_explicit(&j->active, 1, memory_order_release) == 1)
            pthread_cond_signal(&j->done);
    }
    return NULL;
}

/* Starts workers until there are n (or one cannot start). Under the lock. */
static void ft__par_grow(int n)
{
    while (ft__par_workers < n) {
        pthread_t t;
        pthread_attr_t a;
        int ok;
        if (pthread_attr_init(&a) != 0)
            return;
        pthread_attr_setdetachstate(&a, PTHREAD_CREATE_DETACHED);
        ok = pthread_create(&t, &a, ft__par_worker, NULL) == 0;
        pthread_attr_destroy(&a);
        if (!ok)
            return;
        ft__par_workers++;
    }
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
    atomic_init(&j.active, 0);
    j.link = NULL;
    pthread_mutex_lock(&ft__par_mu);
    ft__par_grow(helpers);
    j.wanted = helpers < ft__par_workers ? helpers : ft__par_workers;
    posted = j.wanted > 0;
    if (posted) {
        pthread_cond_init(&j.done, NULL);
        j.link = ft__par_jobs;
        ft__par_jobs = &j;
        atomic_fetch_add_explicit(&ft__par_njobs, 1, memory_order_release);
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
        if (atomic_load_explicit(&j.active, memory_order_acquire) > 0) {
            /* the helpers are finishing their last tasks */
            pthread_mutex_unlock(&ft__par_mu);
            ft__par_poll(&j.active, 1);
            pthread_mutex_lock(&ft__par_mu);
        }
        while (atomic_load_explicit(&j.active, memory_order_acquire) > 0)
            pthread_cond_wait(&j.done, &ft__par_mu);
        pthread_mutex_unlock(&ft__par_mu);
        pthread_cond_destroy(&j.done);
    }
}
