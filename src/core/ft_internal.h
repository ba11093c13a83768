/* Private helpers shared by the library's modules. Not installed. */
#ifndef FT_INTERNAL_H
#define FT_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "facetoon/core.h"

/* a * b into *out; returns 0 on overflow. */
static inline int ft__mul_size(size_t a, size_t b, size_t *out)
{
    if (a != 0 && b > SIZE_MAX / a)
        return 0;
    *out = a * b;
    return 1;
}

/* a + b into *out; returns 0 on overflow. */
static inline int ft__add_size(size_t a, size_t b, size_t *out)
{
    if (b > SIZE_MAX - a)
        return 0;
    *out = a + b;
    return 1;
}

/* calloc-shaped allocation with overflow check (NULL on overflow or failure).
 * All library allocations go through ft__malloc/ft__calloc/ft__free so that
 * tests can inject failures (see tests/alloc_fail.c). */
void *ft__malloc(size_t size);
void *ft__calloc(size_t n, size_t size);
void *ft__alloc_array(size_t n, size_t size);  /* uninitialised, checked */
void *ft__realloc(void *p, size_t size);
void ft__free(void *p);
char *ft__strdup(const char *s);
/* size zeroed bytes for a large table written once and then read at random
 * (the landmark model's trees): from FT__HUGE_PAGE bytes on, the block
 * starts on a 2 MB boundary and asks for transparent huge pages (Linux's
 * MADV_HUGEPAGE, a hint), so that it is faulted in 2 MB at a time instead
 * of 4 KB and costs fewer TLB misses. *block is what ft__free releases. */
#define FT__HUGE_PAGE ((size_t)2 << 20)
void *ft__calloc_big(size_t size, void **block);

/* The thread-local error detail read by ft_last_error() (src/core/error.c).
 * Every failing public function sets it on the calling thread before it
 * returns: ft__fail formats a message, ft__fail_detail copies detail (or,
 * when detail is NULL or "", the status's ft_strerror text); both return st
 * and do nothing for FT_OK. Work done on other threads (workers, encoder
 * helpers, the av module's callbacks) keeps its message in its object and
 * the public function hands it over on the calling thread. */
#define FT__ERR_CAP 512
ft_status ft__fail(ft_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
ft_status ft__fail_detail(ft_status st, const char *detail);
ft_status ft__fail_status(ft_status st);
/* For a public function that may fail without a message of its own:
 * seq = ft__error_seq() on entry, then return ft__fail_new(st, seq), which
 * sets the status's text only when nothing set a detail during the call
 * (a deeper failing call's detail is kept). */
unsigned ft__error_seq(void);
ft_status ft__fail_new(ft_status st, unsigned seq);
void ft__error_clear(void);

/* fd itself, or, when it is 0, 1 or 2 (a program started with a standard
 * stream closed), a copy of it from 3 up with fd closed (-1 and errno when
 * that fails): a file the library opens must not become the program's
 * stdout or stderr, where its own output (or a '-o -' copy) would land. */
int ft__fd_above_std(int fd);

/* FT_OK for NULL (the caller's own check answers it) or an image with data,
 * 1..FT_MAX_DIM pixels a side, 1, 3 or 4 channels and a stride of at least
 * a row; else FT_ERR_INVALID_ARG with a detail (a public ft_image may be
 * filled in by hand). */
struct ft_image;
ft_status ft__image_check(const struct ft_image *img);

/* An 8-bit colour value c under alpha a, composited onto white: what a
 * viewer shows of a transparent pixel on a white page. */
static inline uint8_t ft__over_white(unsigned c, unsigned a)
{
    return (uint8_t)((c * a + 255u * (255u - a) + 127u) / 255u);
}

/* Copy a formatted message into a fixed per-object detail buffer. */
void ft__set_detail(char *buf, size_t cap, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The folder of the object holding libfacetoon's code (the shared library,
 * or the program linked with the static one), without a trailing '/';
 * returns 0 (buf = "") when it cannot be told. */
int ft__self_dir(char *buf, size_t cap);

/* The path of rel (e.g. "/cascades/x.ftc") in the data folder, searched as
 * for the shape model ($FACETOON_DATA_DIR only, when set; else share/facetoon
 * next to, BINDIR/../ or LIBDIR/../ relative to libfacetoon's folder; else
 * the configured DATADIR/facetoon) into out; 1 when it exists there. */
int ft__data_file(const char *rel, char *out, size_t cap);

/* Intersection over union of two rectangles (0 when they do not overlap
 * or both are empty), in double. */
static inline double ft__rect_iou(const ft_rect *a, const ft_rect *b)
{
    double x0 = a->x > b->x ? a->x : b->x, y0 = a->y > b->y ? a->y : b->y;
    double x1 = a->x + a->w < b->x + b->w ? a->x + a->w : b->x + b->w;
    double y1 = a->y + a->h < b->y + b->h ? a->y + a->h : b->y + b->h;
    double in = (x1 > x0 && y1 > y0) ? (x1 - x0) * (y1 - y0) : 0;
    double un = (double)a->w * a->h + (double)b->w * b->h - in;
    return un > 0 ? in / un : 0;
}

/* v in [lo, hi]; NaN gives lo (an int conversion of it must stay in range) */
static inline float ft__clampf(float v, float lo, float hi)
{
    return !(v >= lo) ? lo : (v > hi ? hi : v);
}

/* The 2x2 cell of a bilinear sample at (x, y) in a w x h grid, clamped
 * to it: corners (x0, y0) and (x1, y1) (x1 = x0 in the last column, y1 =
 * y0 in the last row) and the far corners' weights fx, fy. */
typedef struct ft__bl_cell {
    int x0, y0, x1, y1;
    float fx, fy;
} ft__bl_cell;

static inline ft__bl_cell ft__bl_cell_at(float x, float y, int w, int h)
{
    ft__bl_cell c;
    x = ft__clampf(x, 0.0f, (float)(w - 1));
    y = ft__clampf(y, 0.0f, (float)(h - 1));
    c.x0 = (int)x;
    c.y0 = (int)y;
    c.x1 = c.x0 + 1 < w ? c.x0 + 1 : c.x0;
    c.y1 = c.y0 + 1 < h ? c.y0 + 1 : c.y0;
    c.fx = x - (float)c.x0;
    c.fy = y - (float)c.y0;
    return c;
}

static inline int ft__clampi(int v, int lo, int hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

#endif
