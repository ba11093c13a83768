/* Test helper: libpng writing into memory (png_set_write_fn), for PNGs a
 * test builds chunk by chunk. */
#ifndef FT_TEST_PNG_H
#define FT_TEST_PNG_H

#include <png.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    uint8_t *buf;
    size_t len, cap;
} membuf;

static inline void mb_write(png_structp png, png_bytep d, png_size_t n)
{
    membuf *m = png_get_io_ptr(png);
    if (m->len + n > m->cap) {
        uint8_t *nb;
        m->cap = (m->len + n) * 2;
        nb = realloc(m->buf, m->cap);
        if (!nb)
            png_error(png, "out of memory");
        m->buf = nb;
    }
    memcpy(m->buf + m->len, d, n);
    m->len += n;
}

static inline void mb_flush(png_structp png)
{
    (void)png;
}

#endif
