/* The component cascades' section of the model file (version 6,
 * doc/model-format.md): per part its flags, its points and one cascade
 * section in the face cascade's own format (ft__ert_encode), every field
 * validated on decode. */
#include <stdlib.h>
#include <string.h>

#include "ert_comp.h"
#include "le.h"

void ft__ertc_free(ft__ertc *c)
{
    int k;
    if (!c)
        return;
    for (k = 0; k < c->n; k++)
        ft__ert_free(c->p[k].e);
    ft__free(c->block);
    ft__free(c);
}

ft_status ft__ertc_encode(const ft__ertc *c, int version, uint8_t **buf,
                          size_t *len)
{
    ft__le_wr w = {NULL, 0, 0, 0};
    int k, i, n = c ? c->n : 0;
    ft_status st = FT_ERR_NOMEM;
    *buf = NULL;
    *len = 0;
    ft__le_wr_u32(&w, FT__ERTC_TAG);
    ft__le_wr_u32(&w, (uint32_t)n);
    for (k = 0; k < n && !w.oom; k++) {
        const ft__ert *e = c->p[k].e;
        uint32_t mask[3] = {0, 0, 0};
        uint8_t *eb, *q;
        size_t el;
        for (i = 0; i < FT__SM_NPTS; i++)
            if (e->part[i])
                mask[i / 32] |= 1u << (i % 32);
        ft__le_wr_u32(&w, c->p[k].flags);
        for (i = 0; i < 3; i++)
            ft__le_wr_u32(&w, mask[i]);
        st = ft__ert_encode(e, version, &eb, &el);
        if (st != FT_OK) {
            w.oom = 1;
            break;
        }
        ft__le_wr_u32(&w, (uint32_t)el);
        q = ft__le_wr_room(&w, el);
        if (q)
            memcpy(q, eb, el);
        free(eb);
    }
    if (w.oom) {
        free(w.p);
        return st == FT_OK ? FT_ERR_NOMEM : st; /* (a version without room for
                                                   a cascade's fields) */
    }
    *buf = w.p;
    *len = w.len;
    return FT_OK;
}

/* The header of part k at p (left bytes): flags, points, cascade length;
 * checks all but the cascade's bytes. */
static ft_status ft__ertc_part_head(const uint8_t *p, size_t left, int k,
                                    int version, unsigned *flags, unsigned char *part,
                                    size_t *elen, char *detail, size_t cap)
{
    uint32_t mask[3];
    int i, np = 0;
    if (left < 20) {
        ft__set_detail(detail, cap, "truncated component %d", k);
        return FT_ERR_TRUNCATED;
    }
    *flags = ft__le_u32(p);
    for (i = 0; i < 3; i++)
        mask[i] = ft__le_u32(p + 4 + 4 * i);
    *elen = ft__le_u32(p + 16);
    if (*flags & ~(FT__ERTC_TWIN | FT__ERTC_AVG |
                   (version >= FT__SM_VERSION_Q8 ? FT__ERTC_PTS1 : 0u))) {
        ft__set_detail(detail, cap, "component %d: bad flags 0x%x", k, *flags);
        return FT_ERR_CORRUPT;
    }
    if (mask[2] >> (FT__SM_NPTS - 64)) {
        ft__set_detail(detail, cap, "component %d: point beyond 67", k);
        return FT_ERR_CORRUPT;
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        part[i] = (unsigned char)(mask[i / 32] >> (i % 32) & 1u);
        np += part[i];
    }
    if (np < 2) {
        ft__set_detail(detail, cap, "component %d: %d points", k, np);
        return FT_ERR_CORRUPT;
    }
    if (*flags & FT__ERTC_TWIN)
        for (i = 0; i < FT__SM_NPTS; i++)
            if (part[i] && part[ft_shape_mirror_index(i)]) {
                ft__set_detail(detail, cap,
                               "component %d: twin holds a point and its mirror", k);
                return FT_ERR_CORRUPT;
            }
    if (*elen & 3u || *elen < 32) {
        ft__set_detail(detail, cap, "component %d: bad cascade length", k);
        return FT_ERR_CORRUPT;
    }
    if (*elen > left - 20) {
        ft__set_detail(detail, cap, "truncated component %d", k);
        return FT_ERR_TRUNCATED;
    }
    return FT_OK;
}

/* c NULL: the sizes alone; else every part decoded into c, its arrays
 * from pool (may be NULL) */
static ft_status ft__ertc_walk(const uint8_t *buf, size_t len, int version,
                               ft__ertc *c, ft__ert_pool *pool, char *detail,
                               size_t cap)
{
    size_t off = 8;
    uint32_t n;
    int k;
    ft_status st;
    if (len < 8) {
        ft__set_detail(detail, cap, "truncated component section");
        return FT_ERR_TRUNCATED;
    }
    if (ft__le_u32(buf) != FT__ERTC_TAG) {
        ft__set_detail(detail, cap, "unknown section after the cascade");
        return FT_ERR_CORRUPT;
    }
    n = ft__le_u32(buf + 4);
    /* version 7 writes an empty section for a model without components */
    if (n < (version >= FT__SM_VERSION_Q8 ? 0u : 1u) || n > FT__ERTC_MAX) {
        ft__set_detail(detail, cap, "bad component count %u", (unsigned)n);
        return FT_ERR_CORRUPT;
    }
    for (k = 0; k < (int)n; k++) {
        unsigned flags;
        unsigned char part[FT__SM_NPTS];
        size_t el;
        st = ft__ertc_part_head(buf + off, len - off, k, version, &flags, part, &el,
                                detail, cap);
        if (st != FT_OK)
            return st;
        off += 20;
        if (!c) {
            st = ft__ert_check_size(buf + off, el, version, NULL, detail, cap);
        } else {
            ft__ert *e = NULL;
            int i, a;
            st = ft__ert_decode_in(buf + off, el, version, pool, &e, detail, cap);
            if (st == FT_OK) {
                c->p[c->n].flags = flags;
                c->p[c->n].e = e;
                c->n++;
                e->has_part = 1;
                memcpy(e->part, part, sizeof part);
                for (a = 0; a < e->n_stages; a++) {
                    if (e->st[a].flags || e->origin) {
                        ft__set_detail(detail, cap, "component %d: stage flags", k);
                        return FT_ERR_CORRUPT;
                    }
                    for (i = 0; i < e->n_feat; i++)
                        if (!part[e->st[a].anchor[i]]) {
                            ft__set_detail(detail, cap,
                                           "component %d: feature anchored off it", k);
                            return FT_ERR_CORRUPT;
                        }
                }
            }
        }
        if (st != FT_OK)
            return st;
        off += el;
    }
    if (off != len) {
        ft__set_detail(detail, cap, "%zu unexpected bytes after the components",
                       len - off);
        return FT_ERR_CORRUPT;
    }
    return FT_OK;
}

ft_status ft__ertc_check_size(const uint8_t *buf, size_t len, int version,
                              char *detail, size_t cap)
{
    return ft__ertc_walk(buf, len, version, NULL, NULL, detail, cap);
}

ft_status ft__ertc_decode(const uint8_t *buf, size_t len, int version,
                          ft__ertc **out, char *detail, size_t cap)
{
    ft__ertc *c = ft__calloc(1, sizeof *c);
    ft__ert_pool pool = {NULL, 0, 0};
    ft_status st;
    *out = NULL;
    /* The parts' arrays in one pool: each part alone is under 2 MB, so
     * blocks of their own would get no huge pages. A cascade's arrays take
     * at most 3 times its section's bytes (int8 leaves and 4-byte splits
     * widen to 2x; a stage of at least 568 bytes adds at most 448 bytes of
     * alignment); a part that does not fit gets a block of its own. */
    if (c && ft__mul_size(len, 3, &pool.cap))
        pool.base = ft__calloc_big(pool.cap, &c->block);
    if (!c || !pool.base) {
        ft__ertc_free(c);
        ft__set_detail(detail, cap, "out of memory");
        return FT_ERR_NOMEM;
    }
    st = ft__ertc_walk(buf, len, version, c, &pool, detail, cap);
    if (st != FT_OK || c->n == 0) { /* an empty section: no components */
        ft__ertc_free(c);
        return st;
    }
    *out = c;
    return FT_OK;
}
