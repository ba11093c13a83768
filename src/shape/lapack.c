/* LAPACKE loaded on first use: see lapack.h. */
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>

#include "core/ft_internal.h"
#include "shape/lapack.h"

#define FT__LAPACKE_SONAME "liblapacke.so.3"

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
    void *h = dlopen(FT__LAPACKE_SONAME, RTLD_NOW | RTLD_LOCAL);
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

ft_status ft__lapack_load(char *detail, size_t cap)
{
    pthread_once(&ft__lapack_once, ft__lapack_open);
    if (ft__lapack_ok)
        return FT_OK;
    ft__set_detail(detail, cap, "%s", ft__lapack_why);
    return FT_ERR_UNSUPPORTED;
}
