/* Little-endian field access for the model file (src/shape/model.c and
 * the cascade section, src/shape/ert_model.c): bytes to host values and
 * back, whatever the host's byte order, and the growing buffer both
 * writers fill. Not installed. */
#ifndef FT_SHAPE_LE_H
#define FT_SHAPE_LE_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static inline uint16_t ft__le_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | p[1] << 8);
}

static inline uint32_t ft__le_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
           (uint32_t)p[3] << 24;
}

static inline uint64_t ft__le_u64(const uint8_t *p)
{
    return (uint64_t)ft__le_u32(p) | (uint64_t)ft__le_u32(p + 4) << 32;
}

static inline float ft__le_f32(const uint8_t *p)
{
    uint32_t u = ft__le_u32(p);
    float f;
    memcpy(&f, &u, 4);
    return f;
}

static inline void ft__le_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static inline void ft__le_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static inline void ft__le_put_u64(uint8_t *p, uint64_t v)
{
    ft__le_put_u32(p, (uint32_t)v);
    ft__le_put_u32(p + 4, (uint32_t)(v >> 32));
}

/* A growing output buffer; after a failed allocation every write is
 * dropped and oom stays set (the caller frees p and reports it). */
typedef struct ft__le_wr {
    uint8_t *p;
    size_t len, cap;
    int oom;
} ft__le_wr;

/* Room for n more bytes at w->p + w->len (NULL after a failure). */
static inline uint8_t *ft__le_wr_room(ft__le_wr *w, size_t n)
{
    if (w->oom)
        return NULL;
    if (w->len + n > w->cap) {
        size_t nc = w->cap ? w->cap : 65536;
        uint8_t *np;
        while (nc < w->len + n)
            nc *= 2;
        np = realloc(w->p, nc);
        if (!np) {
            w->oom = 1;
            return NULL;
        }
        w->p = np;
        w->cap = nc;
    }
    w->len += n;
    return w->p + w->len - n;
}

static inline void ft__le_wr_u16(ft__le_wr *w, uint16_t v)
{
    uint8_t *q = ft__le_wr_room(w, 2);
    if (q)
        ft__le_put_u16(q, v);
}

static inline void ft__le_wr_u32(ft__le_wr *w, uint32_t v)
{
    uint8_t *q = ft__le_wr_room(w, 4);
    if (q)
        ft__le_put_u32(q, v);
}

static inline void ft__le_wr_f32(ft__le_wr *w, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    ft__le_wr_u32(w, u);
}

#endif
