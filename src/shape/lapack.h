/* LAPACKE, loaded on first use (lapack.c). Linking liblapacke pulls in
 * OpenBLAS, libgfortran and libgomp, whose start-up (relocations, OpenBLAS's
 * buffers and threads) cost ~6 ms of CPU in every run of the tool, also in
 * the runs that fit no shape (--version, detect, GIF encoding of given
 * points). The shape code includes this header instead of <lapacke.h>: the
 * LAPACKE_* calls below go through a table filled by dlopen()ing
 * liblapacke.so.3 once (thread-safe); until it loads, or when it cannot,
 * every entry returns -1 (the callers' LAPACK failure path). Call
 * ft__lapack_load first to report a missing library clearly. */
#ifndef FT_SHAPE_LAPACK_H
#define FT_SHAPE_LAPACK_H

#include <lapacke.h>
#include <stddef.h>

#include "facetoon/core.h"

typedef struct ft__lapack_table {
    lapack_int (*dpotrf_work)(int layout, char uplo, lapack_int n, double *a,
                              lapack_int lda);
    lapack_int (*dpotrs_work)(int layout, char uplo, lapack_int n,
                              lapack_int nrhs, const double *a, lapack_int lda,
                              double *b, lapack_int ldb);
    lapack_int (*dpotrf)(int layout, char uplo, lapack_int n, double *a,
                         lapack_int lda);
    lapack_int (*dpotri)(int layout, char uplo, lapack_int n, double *a,
                         lapack_int lda);
    lapack_int (*dsyev)(int layout, char jobz, char uplo, lapack_int n,
                        double *a, lapack_int lda, double *w);
} ft__lapack_table;

/* The table (loading the library on the first call; never NULL). */
const ft__lapack_table *ft__lapack(void);

/* FT_OK once LAPACKE is loaded (and, before its first call, once the
 * address space can hold OpenBLAS's work buffer: else FT_ERR_NOMEM);
 * FT_ERR_UNSUPPORTED with a reason in detail (and in ft_last_error)
 * (may be NULL) when it cannot be. */
ft_status ft__lapack_load(char *detail, size_t cap);

#define LAPACKE_dpotrf_work(...) (ft__lapack()->dpotrf_work(__VA_ARGS__))
#define LAPACKE_dpotrs_work(...) (ft__lapack()->dpotrs_work(__VA_ARGS__))
#define LAPACKE_dpotrf(...) (ft__lapack()->dpotrf(__VA_ARGS__))
#define LAPACKE_dpotri(...) (ft__lapack()->dpotri(__VA_ARGS__))
#define LAPACKE_dsyev(...) (ft__lapack()->dsyev(__VA_ARGS__))

#endif
