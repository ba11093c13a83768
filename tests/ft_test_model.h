/* Test helpers for shape model files (doc/model-format.md): the two
 * checksums computed here independently of the library (FNV-1a 32 for
 * versions 2-4, XXH3-64 from libxxhash's header for version 5), resealing
 * a mutated file, and a version 4 copy of a version 5 file. */
#ifndef FT_TEST_MODEL_H
#define FT_TEST_MODEL_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

#include "shape/ert_comp.h"

/* m as a file before version 7 can hold it: the cascade and the
 * component cascades mirrored as for 0-based points (a version 5 or 6
 * form of a model trained on 300-W's 1-based points, for the tests of
 * those versions' loaders; its fit differs by the mirror axis). */
static inline void ft_test_model_origin0(ft_shape_model *m)
{
    int i;
    if (m->ert)
        m->ert->origin = 0;
    for (i = 0; m->comp && i < m->comp->n; i++)
        m->comp->p[i].flags &= ~FT__ERTC_PTS1;
}

/* m without second runs (every cascade's n_again 0: what versions 4 to 8
 * can hold); returns how many cascades had one. */
static inline int ft_test_model_no_again(ft_shape_model *m)
{
    int k, n = 0;
    if (m->ert && m->ert->n_again) {
        m->ert->n_again = 0;
        n++;
    }
    for (k = 0; m->comp && k < m->comp->n; k++)
        if (m->comp->p[k].e->n_again) {
            m->comp->p[k].e->n_again = 0;
            n++;
        }
    return n;
}

/* m without its component cascades that read the chroma and without
 * second runs (what versions 4 to 7 can hold; the face cascade's own
 * chroma is not dropped); returns how many parts were dropped. */
static inline int ft_test_model_luma_only(ft_shape_model *m)
{
    int k, n = 0, dropped = 0;
    ft_test_model_no_again(m);
    for (k = 0; m->comp && k < m->comp->n; k++) {
        if (m->comp->p[k].e->n_chroma) {
            ft__ert_free(m->comp->p[k].e); /* (a loaded part's arrays: the pool's) */
            dropped++;
            continue;
        }
        m->comp->p[n++] = m->comp->p[k];
    }
    if (m->comp)
        m->comp->n = n;
    return dropped;
}

static inline uint32_t ft_test_fnv1a(const uint8_t *p, size_t n)
{
    uint32_t h = 2166136261u;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 16777619u;
    }
    return h;
}

static inline void ft_test_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static inline uint32_t ft_test_get_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 |
           (uint32_t)p[3] << 24;
}

/* The checksum the file's version field asks for, over every byte before
 * it: version >= 5 the last 8 bytes (XXH3-64), else the last 4 (FNV-1a). */
static inline void ft_test_model_reseal(uint8_t *b, size_t len)
{
    if (ft_test_get_le32(b + 4) >= 5) {
        uint64_t h = (uint64_t)XXH3_64bits(b, len - 8);
        ft_test_le32(b + len - 8, (uint32_t)h);
        ft_test_le32(b + len - 4, (uint32_t)(h >> 32));
    } else {
        ft_test_le32(b + len - 4, ft_test_fnv1a(b, len - 4));
    }
}

/* A version 4 file with the content of the version 5 file v5 (malloc'ed,
 * 4 bytes shorter: the version field and the checksum differ). */
static inline uint8_t *ft_test_model_v4(const uint8_t *v5, size_t len, size_t *len4)
{
    uint8_t *b = malloc(len - 4);
    if (!b)
        return NULL;
    memcpy(b, v5, len - 8);
    ft_test_le32(b + 4, 4);
    *len4 = len - 4;
    ft_test_model_reseal(b, *len4);
    return b;
}

#endif
