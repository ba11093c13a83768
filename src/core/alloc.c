#define _DEFAULT_SOURCE /* madvise */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>

#include "ft_internal.h"

void *ft__malloc(size_t size)
{
    return malloc(size ? size : 1);
}

void *ft__calloc(size_t n, size_t size)
{
    size_t total;
    if (!ft__mul_size(n, size, &total))
        return NULL;
    return calloc(total ? total : 1, 1);
}

void *ft__alloc_array(size_t n, size_t size)
{
    size_t total;
    if (!ft__mul_size(n, size, &total))
        return NULL;
    return malloc(total ? total : 1);
}

void *ft__realloc(void *p, size_t size)
{
    return realloc(p, size ? size : 1);
}

void ft__free(void *p)
{
    free(p);
}

void *ft__calloc_big(size_t size, void **block)
{
    const size_t huge = FT__HUGE_PAGE;
    uintptr_t a;
    size_t total;
    *block = NULL;
    if (size < huge) {
        *block = ft__calloc(size, 1);
        return *block;
    }
    if (!ft__add_size(size, huge, &total) || !(*block = ft__calloc(total, 1)))
        return NULL;
    a = ((uintptr_t)*block + huge - 1) & ~(uintptr_t)(huge - 1);
#ifdef MADV_HUGEPAGE
    /* only a hint: where the kernel has no huge pages, 4 KB ones */
    (void)madvise((void *)a, size & ~(huge - 1), MADV_HUGEPAGE);
#endif
    return (void *)a;
}

void ft_free(void *p)
{
    ft__free(p);
}

char *ft__strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = ft__malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

void ft__set_detail(char *buf, size_t cap, const char *fmt, ...)
{
    va_list ap;
    if (!buf || cap == 0)
        return;
    va_start(ap, fmt);
    vsnprintf(buf, cap, fmt, ap);
    va_end(ap);
}
