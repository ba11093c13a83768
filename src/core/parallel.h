/* The library's one parallel-for (parallel.c): a process-wide pool of
 * persistent worker threads, created on first use and grown on demand (up
 * to FT__PAR_MAX_THREADS - 1 workers), instead of a thread spawned and
 * joined per call. Private to the library. */
#ifndef FT_CORE_PARALLEL_H
#define FT_CORE_PARALLEL_H

#define FT__PAR_MAX_THREADS 64

/* Runs fn(ctx, i) once for every task i in [0, ntasks), on the calling
 * thread and up to threads - 1 pool workers, which take the tasks in
 * increasing order as they free up; returns when all have run. threads <= 1
 * (or a pool that cannot start a thread) runs everything on the calling
 * thread, in order. Tasks must be independent; fn must not call
 * ft__parallel_for itself. Safe to call from several threads at once. */
void ft__parallel_for(int ntasks, int threads, void (*fn)(void *ctx, int task),
                      void *ctx);

#endif
