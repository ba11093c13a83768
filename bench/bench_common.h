/* Small helpers shared by the benchmark programs. */
#ifndef FT_BENCH_COMMON_H
#define FT_BENCH_COMMON_H

#include <time.h>

static inline double ft_bench_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* CPU time of the calling thread: on a machine whose cores are shared,
 * wall time also measures the neighbours. */
static inline double ft_bench_cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

#endif
