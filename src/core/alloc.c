#include <stdarg.h>
#include <stdio.h>
#include <string.h>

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
