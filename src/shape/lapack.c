/* LAPACKE loaded on first use: see lapack.h. */
#define _GNU_SOURCE /* RTLD_DEEPBIND; MAP_ANONYMOUS, MAP_NORESERVE */
#include <dlfcn.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <sys/mman.h>

#include "core/ft_internal.h"
#include "shape/lapack.h"

#define FT__LAPACKE_SONAME "liblapacke.so.3"

/* OpenBLAS (Debian's LAPACK backend) takes a 128 MB work buffer on its first
 * call (BUFFER_SIZE = 32 << 22, plus alignment), and when the address space
 * cannot hold it blas_memory_alloc retries forever: the process spins
 * instead of failing. So, until one call has gone through, the space is
 * probed first (mapped without being touched, then unmapped) and a job that
 * cannot hold it fails with FT_ERR_NOMEM. */
#define FT__BLAS_BUFFER_BYTES ((size_t)136 << 20)

/* OpenBLAS (under liblapacke) has ~16 000 symbolic relocations, nearly all
 * to its own symbols: with RTLD_DEEPBIND they are looked up in its own
 * objects first instead of after every object of the program (2x fewer
 * instructions for the dlopen in the tool). Not under AddressSanitizer or
 * ThreadSanitizer, whose interceptors a deep-bound library would bypass
 * (their runtimes refuse it). */
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define FT__LAPACK_DL_FLAGS (RTLD_NOW | RTLD_LOCAL)
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define FT__LAPACK_DL_FLAGS (RTLD_NOW | RTLD_LOCAL)
#endif
#endif
#ifndef FT__LAPACK_DL_FLAGS
#define FT__LAPACK_DL_FLAGS (RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND)
#endif

static lapack_int ft__no_potrf(int l, char u, lapack_int n, double *a,
                               lapack_int lda)
{
    (void)l, (void)u, (void)n, (void)a, (void)lda;
    return -1;
}

static lapack_int ft__no_potrs(int l, char u, lapack_int n, lapack_int nrhs,
                               const double *a, lapack_int lda, double *b,
                               lapack_int ldb)
{
    (void)l, (void)u, (void)n, (void)nrhs, (void)a, (void)lda, (void)b, (void)ldb;
    return -1;
}

static lapack_int ft__no_syev(int l, char j, char u, lapack_int n, double *a,
                              lapack_int lda, double *w)
{
    (void)l, (void)j, (void)u, (void)n, (void)a, (void)lda, (void)w;
    return -1;
}

static ft__lapack_table ft__lapack_fns = {ft__no_potrf, ft__no_potrs,
                                          ft__no_potrf, ft__no_potrf,
                                          ft__no_syev};
static pthread_once_t ft__lapack_once = PTHREAD_ONCE_INIT;
static int ft__lapack_ok;
static char ft__lapack_why[512];
static atomic_int ft__lapack_warm;

#define FT__SYM(field, name)                                                  \
    do {                                                                      \
        void *s_ = dlsym(h, name);                                            \
        if (!s_) {                                                            \
            ft__set_detail(ft__lapack_why, sizeof ft__lapack_why,             \
                           FT__LAPACKE_SONAME " lacks %s", name);             \
            return;                                                           \
        }                                                                     \
        *(void **)&t.field = s_;                                              \
    } while (0)

static void ft__lapack_open(void)
{
    ft__lapack_table t;
    void *h = dlopen(FT__LAPACKE_SONAME, FT__LAPACK_DL_FLAGS);
    if (!h) {
        const char *e = dlerror();
        ft__set_detail(ft__lapack_why, sizeof ft__lapack_why,
                       "cannot load LAPACKE: %s", e ? e : FT__LAPACKE_SONAME);
        return;
    }
    FT__SYM(dpotrf_work, "LAPACKE_dpotrf_work");
    FT__SYM(dpotrs_work, "LAPACKE_dpotrs_work");
    FT__SYM(dpotrf, "LAPACKE_dpotrf");
    FT__SYM(dpotri, "LAPACKE_dpotri");
    FT__SYM(dsyev, "LAPACKE_dsyev");
    ft__lapack_fns = t; /* stays loaded */
    ft__lapack_ok = 1;
}

const ft__lapack_table *ft__lapack(void)
{
    pthread_once(&ft__lapack_once, ft__lapack_open);
    return &ft__lapack_fns;
}

static int ft__blas_buffer_fits(void)
{
    void *p = mmap(NULL, FT__BLAS_BUFFER_BYTES, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (p == MAP_FAILED)
        return 0;
    munmap(p, FT__BLAS_BUFFER_BYTES);
    return 1;
}

ft_status ft__lapack_load(char *detail, size_t cap)
{
    char why[sizeof ft__lapack_why];
    ft_status st;
    pthread_once(&ft__lapack_once, ft__lapack_open);
    if (!ft__lapack_ok) {
        st = FT_ERR_UNSUPPORTED;
        snprintf(why, sizeof why, "%s", ft__lapack_why);
    } else if (atomic_load(&ft__lapack_warm)) {
        return FT_OK;
    } else if (ft__blas_buffer_fits()) {
        atomic_store(&ft__lapack_warm, 1);
        return FT_OK;
    } else {
        st = FT_ERR_NOMEM;
        snprintf(why, sizeof why, "out of memory: the linear-algebra library needs "
                 "%zu MB of address space for its work buffer",
                 FT__BLAS_BUFFER_BYTES >> 20);
    }
    ft__set_detail(detail, cap, "%s", why);
    return ft__fail_detail(st, why);
}
