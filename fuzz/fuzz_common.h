/* Helpers shared by the fuzz targets. A target aborts (so libFuzzer and the
 * replay tests report it) when the library breaks one of its contracts;
 * rejecting an input with an error status is fine. */
#ifndef FT_FUZZ_COMMON_H
#define FT_FUZZ_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facetoon/facetoon.h"

#define FT_FUZZ_CHECK(cond)                                                   \
    do {                                                                      \
        if (!(cond)) {                                                        \
            fprintf(stderr, "%s:%d: contract broken: %s\n", __FILE__,         \
                    __LINE__, #cond);                                         \
            abort();                                                          \
        }                                                                     \
    } while (0)

/* Read every byte (so ASan/MSan/valgrind see uninitialised or freed memory)
 * and fold it into a value the compiler cannot drop. */
static inline void ft_fuzz_touch(const void *p, size_t n)
{
    const uint8_t *b = p;
    uint8_t acc = 0;
    size_t i;
    for (i = 0; i < n; i++)
        acc = (uint8_t)(acc * 31u + b[i]);
    {
        volatile uint8_t sink = acc;
        (void)sink;
    }
}

/* An error status must be a known code with a message. */
static inline void ft_fuzz_check_status(ft_status st)
{
    FT_FUZZ_CHECK((int)st >= 0 && st < FT_STATUS_COUNT);
    FT_FUZZ_CHECK(ft_strerror(st) != NULL);
}

/* A detail buffer must come back NUL-terminated. */
/* After a failed call: the thread's detail is a non-empty, terminated
 * one-line message. */
static inline void ft_fuzz_check_error(void)
{
    const char *e = ft_last_error();
    FT_FUZZ_CHECK(e != NULL && e[0] != '\0');
    FT_FUZZ_CHECK(memchr(e, '\0', 512) != NULL);
    FT_FUZZ_CHECK(strchr(e, '\n') == NULL);
}

#endif
