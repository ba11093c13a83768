/* The regression cascade's arrays and its section of the model file
 * (doc/model-format.md): explicit little-endian, every size, count, index
 * and number validated on decode. */
#include <math.h>
#include <string.h>

#include "ert_internal.h"
#include "le.h"

static size_t ft__ert_nsplit(const ft__ert *e) { return ((size_t)1 << e->depth) - 1; }
static size_t ft__ert_nleaf(const ft__ert *e) { return (size_t)1 << e->depth; }

const ft__ert *ft__model_ert(const ft_shape_model *m)
{
    return m ? m->ert : NULL;
}

void ft__ert_free(ft__ert *e)
{
    if (!e)
        return;
    ft__free(e->block);
    ft__free(e->st);
    ft__free(e);
}

/* one array of n x size bytes at *at in the block (64-byte aligned) */
static int ft__ert_carve(size_t n, size_t size, size_t *at, size_t *off)
{
    size_t bytes, end;
    if (!ft__mul_size(n, size, &bytes) || !ft__add_size(*at, bytes, &end) ||
        !ft__add_size(end, 63, &end))
        return 0;
    *off = *at;
    *at = end & ~(size_t)63;
    return 1;
}

/* Every stage's arrays laid out one after the other: *bytes gets their
 * total (0: a size overflows) and, where base is not NULL, the stages'
 * pointers are set into it. */
static int ft__ert_lay_out(ft__ert *e, uint8_t *base, size_t *bytes)
{
    size_t at = 0, o[7];
    int s;
    for (s = 0; s < e->n_stages; s++) {
        ft__ert_stage *t = &e->st[s];
        size_t ns, nl;
        if (!ft__mul_size((size_t)t->n_trees, ft__ert_nsplit(e), &ns) ||
            !ft__mul_size((size_t)t->n_trees, ft__ert_nleaf(e), &nl) ||
            !ft__mul_size(nl, (size_t)e->n_basis, &nl) ||
            !ft__ert_carve((size_t)e->n_feat, 1, &at, &o[0]) ||
            !ft__ert_carve((size_t)e->n_feat * 2, sizeof(float), &at, &o[1]) ||
            !ft__ert_carve((size_t)e->n_basis * FT__SM_DIM, sizeof(float), &at, &o[2]) ||
            !ft__ert_carve(ns, sizeof(uint16_t), &at, &o[3]) ||
            !ft__ert_carve(ns, sizeof(uint16_t), &at, &o[4]) ||
            !ft__ert_carve(ns, sizeof(float), &at, &o[5]) ||
            !ft__ert_carve(nl, sizeof(int16_t), &at, &o[6]))
            return 0;
        if (!base)
            continue;
        t->anchor = base + o[0];
        t->off = (float *)(void *)(base + o[1]);
        t->basis = (float *)(void *)(base + o[2]);
        t->fa = (uint16_t *)(void *)(base + o[3]);
        t->fb = (uint16_t *)(void *)(base + o[4]);
        t->thr = (float *)(void *)(base + o[5]);
        t->leaf = (int16_t *)(void *)(base + o[6]);
    }
    *bytes = at;
    return 1;
}

/* Every stage's arrays carved from the pool's room (pool may be NULL) or
 * else from one zeroed block of their own (ft__calloc_big: the face
 * cascade's 12 MB of trees in huge pages). */
static ft_status ft__ert_alloc_stages_in(ft__ert *e, ft__ert_pool *pool)
{
    uint8_t *base;
    size_t at;
    if (!ft__ert_lay_out(e, NULL, &at))
        return FT_ERR_NOMEM;
    if (pool && at <= pool->cap - pool->used) {
        base = pool->base + pool->used;
        pool->used += at;
    } else if (!(base = ft__calloc_big(at, &e->block))) {
        return FT_ERR_NOMEM;
    }
    ft__ert_lay_out(e, base, &at);
    return FT_OK;
}

ft_status ft__ert_alloc_stages(ft__ert *e)
{
    return ft__ert_alloc_stages_in(e, NULL);
}

/* ---- leaves of version 7: int8 times a multiplier per tree and basis
 * coefficient ---------------------------------------------------------- */

static int ft__ert_gcd(int a, int b)
{
    while (b) {
        int t = a % b;
        a = b;
        b = t;
    }
    return a;
}

/* The largest multiplier 1..255 that represents n values exactly as int8
 * (-127..127) times it: the largest divisor of their gcd g that is at
 * least ceil(mx / 127); 0 when there is none (1 for all zero). */
static int ft__ert_qexact(int g, int mx)
{
    int d, lo = (mx + FT__ERT_QMAX - 1) / FT__ERT_QMAX;
    if (g == 0)
        return 1;
    for (d = g < 255 ? g : 255; d >= lo && d >= 1; d--)
        if (g % d == 0)
            return d;
    return 0;
}

/* One tree's coefficient over its n leaves v[0], v[step], ...: its
 * multiplier and int8 values q. Values one multiplier represents exactly
 * are kept (the largest such multiplier: a function of the values, so a
 * file re-encodes to itself); else each becomes the nearest multiple
 * (halves away from 0, at most 127 times) of ceil(M / 127) for M their
 * largest magnitude (at most 255), and the multiplier is then that of the
 * rounded values. */
static int ft__ert_qgroup(const int16_t *v, size_t n, size_t step, int *q)
{
    int mx = 0, g = 0, m;
    size_t i;
    for (i = 0; i < n; i++) {
        int a = v[i * step] < 0 ? -v[i * step] : v[i * step];
        mx = a > mx ? a : mx;
        g = ft__ert_gcd(a, g);
    }
    m = ft__ert_qexact(g, mx);
    if (m > 0) {
        for (i = 0; i < n; i++)
            q[i] = v[i * step] / m;
        return m;
    }
    m = (mx + FT__ERT_QMAX - 1) / FT__ERT_QMAX;
    m = m > 255 ? 255 : m;
    for (i = 0, mx = 0, g = 0; i < n; i++) {
        int x = v[i * step], a = x < 0 ? -x : x, r = (2 * a + m) / (2 * m);
        r = r > FT__ERT_QMAX ? FT__ERT_QMAX : r;
        q[i] = r * m; /* the rounded value, for now */
        mx = q[i] > mx ? q[i] : mx;
        g = ft__ert_gcd(q[i], g);
        if (x < 0)
            q[i] = -q[i];
    }
    m = ft__ert_qexact(g, mx); /* >= the rounding's multiplier */
    for (i = 0; i < n; i++)
        q[i] /= m;
    return m;
}

void ft__ert_quantize(ft__ert *e)
{
    const size_t nl = ft__ert_nleaf(e), P = (size_t)e->n_basis;
    int q[1 << FT__ERT_MAX_DEPTH];
    int s, t;
    size_t k, j;
    for (s = 0; s < e->n_stages; s++)
        for (t = 0; t < e->st[s].n_trees; t++)
            for (k = 0; k < P; k++) {
                int16_t *v = e->st[s].leaf + (size_t)t * nl * P + k;
                int m = ft__ert_qgroup(v, nl, P, q);
                for (j = 0; j < nl; j++)
                    v[j * P] = (int16_t)(q[j] * m);
            }
}

/* one stage's leaves in the version 7 form: T x Q u8 multipliers, then
 * T x 2^D x Q int8, padded with 0 to 4 bytes */
static void ft__ert_wr_qleaves(ft__le_wr *w, const ft__ert *e, const ft__ert_stage *t)
{
    const size_t nl = ft__ert_nleaf(e), P = (size_t)e->n_basis;
    size_t nb = (size_t)t->n_trees * P * (1 + nl), k, j;
    uint8_t *b = ft__le_wr_room(w, (nb + 3) & ~(size_t)3), *mul, *lv;
    int q[1 << FT__ERT_MAX_DEPTH], tr;
    if (!b)
        return;
    memset(b, 0, (nb + 3) & ~(size_t)3);
    mul = b;
    lv = b + (size_t)t->n_trees * P;
    for (tr = 0; tr < t->n_trees; tr++)
        for (k = 0; k < P; k++) {
            const int16_t *v = t->leaf + (size_t)tr * nl * P + k;
            int m = ft__ert_qgroup(v, nl, P, q);
            mul[(size_t)tr * P + k] = (uint8_t)m;
            for (j = 0; j < nl; j++)
                lv[((size_t)tr * nl + j) * P + k] = (uint8_t)(int8_t)q[j];
        }
}

/* Version 7 splits: the threshold as int16 in 1/64 grey (training's own
 * fixed point, so a trained threshold is exact), the feature indices as
 * u8 when there are at most 256 features; 4 or 6 bytes, the block padded
 * to 4 bytes. Before: u16, u16, f32. */
#define FT__ERT_TQ 64.0f
static size_t ft__ert_split_bytes(size_t nsplit, size_t nfeat, int v7)
{
    if (!v7)
        return nsplit * 8;
    return (nsplit * (nfeat <= 256 ? 4 : 6) + 3) & ~(size_t)3;
}

/* ---- writer ------------------------------------------------------------- */

/* the bytes of one stage's leaves in the file */
static size_t ft__ert_leaf_bytes(size_t n_trees, size_t nl, size_t nbasis, int v7)
{
    size_t nleafv = n_trees * nl * nbasis;
    if (v7)
        return (n_trees * nbasis + nleafv + 3) & ~(size_t)3;
    return (nleafv + (nleafv & 1)) * 2;
}

static uint32_t ft__ert_tag_for(int version);

ft_status ft__ert_encode(const ft__ert *e, int version, uint8_t **buf, size_t *len)
{
    ft__le_wr w = {NULL, 0, 0, 0};
    size_t ns = ft__ert_nsplit(e), nl = ft__ert_nleaf(e), k;
    int s, i;
    *buf = NULL;
    *len = 0;
    if (e->origin && version < FT__SM_VERSION_Q8)
        return FT_ERR_INVALID_ARG; /* no place for the origin before 7 */
    if (e->n_chroma && version < FT__SM_VERSION_CHROMA)
        return FT_ERR_INVALID_ARG; /* ... nor for chroma features before 8 */
    if (e->n_again && version < FT__SM_VERSION_AGAIN)
        return FT_ERR_INVALID_ARG; /* ... nor for second runs before 9 */
    ft__le_wr_u32(&w, ft__ert_tag_for(version));
    ft__le_wr_u32(&w, (uint32_t)e->n_stages);
    ft__le_wr_u32(&w, (uint32_t)e->depth);
    ft__le_wr_u32(&w, (uint32_t)e->n_feat);
    ft__le_wr_u32(&w, (uint32_t)e->n_basis);
    ft__le_wr_f32(&w, e->radius_px);
    ft__le_wr_u32(&w, (uint32_t)e->n_starts);
    ft__le_wr_f32(&w, e->start_shift);
    if (version >= FT__SM_VERSION_CHROMA)
        ft__le_wr_u32(&w, (uint32_t)e->n_chroma);
    if (version >= FT__SM_VERSION_AGAIN)
        ft__le_wr_u32(&w, (uint32_t)e->n_again);
    for (s = 0; s < e->n_stages; s++) {
        const ft__ert_stage *t = &e->st[s];
        size_t nsplit = (size_t)t->n_trees * ns;
        size_t nleafv = (size_t)t->n_trees * nl * (size_t)e->n_basis;
        ft__le_wr_u32(&w, (uint32_t)t->n_trees);
        ft__le_wr_f32(&w, t->leaf_scale);
        ft__le_wr_u32(&w, (uint32_t)t->flags | (s == 0 && e->origin ? FT__ERT_PTS1 : 0u));
        for (i = 0; i < e->n_feat; i++) {
            ft__le_wr_u32(&w, t->anchor[i]);
            ft__le_wr_f32(&w, t->off[2 * i]);
            ft__le_wr_f32(&w, t->off[2 * i + 1]);
        }
        for (k = 0; k < (size_t)e->n_basis * FT__SM_DIM; k++)
            ft__le_wr_f32(&w, t->basis[k]);
        if (version >= FT__SM_VERSION_Q8) {
            size_t nb = ft__ert_split_bytes(nsplit, (size_t)e->n_feat, 1);
            uint8_t *q = ft__le_wr_room(&w, nb);
            if (q) {
                memset(q, 0, nb);
                for (k = 0; k < nsplit; k++) {
                    float tq = t->thr[k] * FT__ERT_TQ;
                    long iv = lrintf(tq > 32767 ? 32767 : tq < -32767 ? -32767 : tq);
                    if (e->n_feat <= 256) {
                        q[0] = (uint8_t)t->fa[k];
                        q[1] = (uint8_t)t->fb[k];
                        q += 2;
                    } else {
                        ft__le_put_u16(q, t->fa[k]);
                        ft__le_put_u16(q + 2, t->fb[k]);
                        q += 4;
                    }
                    ft__le_put_u16(q, (uint16_t)(int16_t)iv);
                    q += 2;
                }
            }
        } else {
            for (k = 0; k < nsplit; k++) {
                ft__le_wr_u16(&w, t->fa[k]);
                ft__le_wr_u16(&w, t->fb[k]);
                ft__le_wr_f32(&w, t->thr[k]);
            }
        }
        if (version >= FT__SM_VERSION_Q8) {
            ft__ert_wr_qleaves(&w, e, t);
            continue;
        }
        for (k = 0; k < nleafv; k++)
            ft__le_wr_u16(&w, (uint16_t)t->leaf[k]);
        if (nleafv & 1)
            ft__le_wr_u16(&w, 0); /* pad to 4 bytes */
    }
    if (w.oom) {
        free(w.p);
        return FT_ERR_NOMEM;
    }
    *buf = w.p;
    *len = w.len;
    return FT_OK;
}

/* ---- reader ------------------------------------------------------------- */

typedef struct ft__er {
    const uint8_t *p;
    size_t left;
} ft__er;

/* (the sizes are checked against r->left before the fields are read) */
static uint32_t ft__er_u32(ft__er *r)
{
    uint32_t v = ft__le_u32(r->p);
    r->p += 4;
    r->left -= 4;
    return v;
}

static float ft__er_f32(ft__er *r)
{
    float f = ft__le_f32(r->p);
    r->p += 4;
    r->left -= 4;
    return f;
}

static uint16_t ft__er_u16(ft__er *r)
{
    uint16_t v = ft__le_u16(r->p);
    r->p += 2;
    r->left -= 2;
    return v;
}

/* the counts after the fixed header in a section with this tag: the
 * chroma feature count (ERT4 on), the second-run stage count (ERT5) */
static size_t ft__ert_count_bytes(uint32_t tag)
{
    return tag >= FT__ERT_TAG5 ? 8 : tag >= FT__ERT_TAG4 ? 4 : 0;
}

/* the section's tag in a file of this version */
static uint32_t ft__ert_tag_for(int version)
{
    return version >= FT__SM_VERSION_AGAIN    ? FT__ERT_TAG5
           : version >= FT__SM_VERSION_CHROMA ? FT__ERT_TAG4
           : version >= FT__SM_VERSION_Q8   ? FT__ERT_TAG3
           : version >= 4                   ? FT__ERT_TAG2
                                            : FT__ERT_TAG;
}

#define FT__EFAIL(code, ...)                                                  \
    do {                                                                      \
        ft__set_detail(detail, cap, __VA_ARGS__);                             \
        st = (code);                                                          \
        goto fail;                                                            \
    } while (0)

ft_status ft__ert_check_size(const uint8_t *buf, size_t len, int version,
                             size_t *used, char *detail, size_t cap)
{
    ft__er q = {buf, len};
    uint32_t ns_, depth, nfeat, nbasis, v, tag;
    size_t ns, nl, hdr;
    uint32_t s;
    if (len < 32) {
        ft__set_detail(detail, cap, "truncated regression cascade header");
        return FT_ERR_TRUNCATED;
    }
    tag = ft__er_u32(&q);
    if (tag != ft__ert_tag_for(version)) {
        ft__set_detail(detail, cap, "unknown section after the shape model");
        return FT_ERR_CORRUPT;
    }
    hdr = tag == FT__ERT_TAG ? 8 : 12;
    ns_ = ft__er_u32(&q);
    depth = ft__er_u32(&q);
    nfeat = ft__er_u32(&q);
    nbasis = ft__er_u32(&q);
    if (ns_ < 1 || ns_ > FT__ERT_MAX_STAGES || depth < 1 || depth > FT__ERT_MAX_DEPTH ||
        nfeat < 2 || nfeat > FT__ERT_MAX_FEAT || nbasis < 1 || nbasis > FT__SM_DIM) {
        ft__set_detail(detail, cap, "bad regression cascade sizes");
        return FT_ERR_CORRUPT;
    }
    q.p += 12;
    q.left -= 12;
    if (tag >= FT__ERT_TAG4) {
        if (q.left < ft__ert_count_bytes(tag)) {
            ft__set_detail(detail, cap, "truncated regression cascade header");
            return FT_ERR_TRUNCATED;
        }
        v = ft__er_u32(&q);
        if (v > nfeat - 2) {
            ft__set_detail(detail, cap, "bad chroma feature count %u", (unsigned)v);
            return FT_ERR_CORRUPT;
        }
        if (tag >= FT__ERT_TAG5 && (v = ft__er_u32(&q)) > ns_) {
            ft__set_detail(detail, cap, "bad second-run stage count %u", (unsigned)v);
            return FT_ERR_CORRUPT;
        }
    }
    ns = ((size_t)1 << depth) - 1;
    nl = (size_t)1 << depth;
    for (s = 0; s < ns_; s++) {
        size_t fixed;
        if (q.left < hdr) {
            ft__set_detail(detail, cap, "truncated cascade stage %u", (unsigned)s);
            return FT_ERR_TRUNCATED;
        }
        v = ft__er_u32(&q);
        if (v < 1 || v > FT__ERT_MAX_TREES) {
            ft__set_detail(detail, cap, "stage %u: bad tree count %u", (unsigned)s,
                           (unsigned)v);
            return FT_ERR_CORRUPT;
        }
        (void)ft__er_u32(&q);
        if (hdr == 12)
            (void)ft__er_u32(&q);
        fixed = (size_t)nfeat * 12 + (size_t)nbasis * FT__SM_DIM * 4 +
                ft__ert_split_bytes((size_t)v * ns, nfeat, tag >= FT__ERT_TAG3) +
                ft__ert_leaf_bytes(v, nl, nbasis, tag >= FT__ERT_TAG3);
        if (q.left < fixed) {
            ft__set_detail(detail, cap, "truncated cascade stage %u", (unsigned)s);
            return FT_ERR_TRUNCATED;
        }
        q.p += fixed;
        q.left -= fixed;
    }
    if (used) {
        *used = len - q.left;
        return FT_OK;
    }
    if (q.left) {
        ft__set_detail(detail, cap, "%zu unexpected bytes after the cascade", q.left);
        return FT_ERR_CORRUPT;
    }
    return FT_OK;
}

ft_status ft__ert_decode(const uint8_t *buf, size_t len, int version,
                         ft__ert **out, char *detail, size_t cap)
{
    return ft__ert_decode_in(buf, len, version, NULL, out, detail, cap);
}

ft_status ft__ert_decode_in(const uint8_t *buf, size_t len, int version,
                            ft__ert_pool *pool, ft__ert **out, char *detail, size_t cap)
{
    ft__er r = {buf, len};
    ft__ert *e = NULL;
    ft_status st = FT_OK;
    size_t ns, nl, k, hdr;
    uint32_t v, tag;
    int s, i;
    *out = NULL;
    if (len < 32)
        return ft__set_detail(detail, cap, "truncated regression cascade header"),
               FT_ERR_TRUNCATED;
    tag = ft__er_u32(&r);
    if (tag != ft__ert_tag_for(version))
        return ft__set_detail(detail, cap, "unknown section after the shape model"),
               FT_ERR_CORRUPT;
    hdr = tag == FT__ERT_TAG ? 8 : 12;
    e = ft__calloc(1, sizeof *e);
    if (!e)
        return FT_ERR_NOMEM;
    e->n_stages = (int)(v = ft__er_u32(&r));
    if (v < 1 || v > FT__ERT_MAX_STAGES) {
        e->n_stages = 0;
        FT__EFAIL(FT_ERR_CORRUPT, "bad cascade stage count %u", (unsigned)v);
    }
    v = ft__er_u32(&r);
    if (v < 1 || v > FT__ERT_MAX_DEPTH)
        FT__EFAIL(FT_ERR_CORRUPT, "bad tree depth %u", (unsigned)v);
    e->depth = (int)v;
    v = ft__er_u32(&r);
    if (v < 2 || v > FT__ERT_MAX_FEAT)
        FT__EFAIL(FT_ERR_CORRUPT, "bad feature count %u", (unsigned)v);
    e->n_feat = (int)v;
    v = ft__er_u32(&r);
    if (v < 1 || v > FT__SM_DIM)
        FT__EFAIL(FT_ERR_CORRUPT, "bad basis size %u", (unsigned)v);
    e->n_basis = (int)v;
    e->radius_px = ft__er_f32(&r);
    if (!(e->radius_px >= 1 && e->radius_px <= 1000))
        FT__EFAIL(FT_ERR_CORRUPT, "bad filter radius");
    v = ft__er_u32(&r);
    if (v < 1 || v > FT__ERT_MAX_STARTS)
        FT__EFAIL(FT_ERR_CORRUPT, "bad start count %u", (unsigned)v);
    e->n_starts = (int)v;
    e->start_shift = ft__er_f32(&r);
    if (!(e->start_shift >= 0 && e->start_shift <= 1))
        FT__EFAIL(FT_ERR_CORRUPT, "bad start shift");
    if (tag >= FT__ERT_TAG4) {
        if (r.left < ft__ert_count_bytes(tag))
            FT__EFAIL(FT_ERR_TRUNCATED, "truncated regression cascade header");
        v = ft__er_u32(&r);
        if (v > (uint32_t)e->n_feat - 2)
            FT__EFAIL(FT_ERR_CORRUPT, "bad chroma feature count %u", (unsigned)v);
        e->n_chroma = (int)v;
        if (tag >= FT__ERT_TAG5) {
            v = ft__er_u32(&r);
            if (v > (uint32_t)e->n_stages)
                FT__EFAIL(FT_ERR_CORRUPT, "bad second-run stage count %u", (unsigned)v);
            e->n_again = (int)v;
        }
    }
    e->st = ft__calloc((size_t)e->n_stages, sizeof *e->st);
    if (!e->st) {
        e->n_stages = 0;
        FT__EFAIL(FT_ERR_NOMEM, "out of memory");
    }
    ns = ft__ert_nsplit(e);
    nl = ft__ert_nleaf(e);
    /* sizes first: the whole section must be there before anything is
     * allocated for it */
    {
        ft__er q = r;
        for (s = 0; s < e->n_stages; s++) {
            size_t fixed;
            if (q.left < hdr)
                FT__EFAIL(FT_ERR_TRUNCATED, "truncated cascade stage %d", s);
            v = ft__er_u32(&q);
            if (v < 1 || v > FT__ERT_MAX_TREES)
                FT__EFAIL(FT_ERR_CORRUPT, "stage %d: bad tree count %u", s,
                          (unsigned)v);
            e->st[s].n_trees = (int)v;
            (void)ft__er_u32(&q);
            if (hdr == 12)
                (void)ft__er_u32(&q);
            fixed = (size_t)e->n_feat * 12 + (size_t)e->n_basis * FT__SM_DIM * 4 +
                    ft__ert_split_bytes((size_t)v * ns, (size_t)e->n_feat,
                                        tag >= FT__ERT_TAG3) +
                    ft__ert_leaf_bytes(v, nl, (size_t)e->n_basis, tag >= FT__ERT_TAG3);
            if (q.left < fixed)
                FT__EFAIL(FT_ERR_TRUNCATED, "truncated cascade stage %d", s);
            q.p += fixed;
            q.left -= fixed;
        }
        if (q.left)
            FT__EFAIL(FT_ERR_CORRUPT, "%zu unexpected bytes after the cascade",
                      q.left);
    }
    st = ft__ert_alloc_stages_in(e, pool);
    if (st != FT_OK)
        FT__EFAIL(st, "out of memory");
    for (s = 0; s < e->n_stages; s++) {
        ft__ert_stage *t = &e->st[s];
        size_t nsplit, nleafv;
        (void)ft__er_u32(&r);
        t->leaf_scale = ft__er_f32(&r);
        if (!(t->leaf_scale > 0 && t->leaf_scale < 1))
            FT__EFAIL(FT_ERR_CORRUPT, "stage %d: bad leaf scale", s);
        if (hdr == 12) {
            v = ft__er_u32(&r);
            if (s == 0 && version >= FT__SM_VERSION_Q8 && v == FT__ERT_PTS1) {
                e->origin = 1; /* the cascade's, not a stage's */
                v = 0;
            }
            if (v & ~FT__ERT_RESTART || (s == 0 && v))
                FT__EFAIL(FT_ERR_CORRUPT, "stage %d: bad flags 0x%x", s, (unsigned)v);
            t->flags = v;
        }
        for (i = 0; i < e->n_feat; i++) {
            v = ft__er_u32(&r);
            if (v >= FT__SM_NPTS)
                FT__EFAIL(FT_ERR_CORRUPT, "stage %d: feature %d anchor %u", s, i,
                          (unsigned)v);
            t->anchor[i] = (uint8_t)v;
            t->off[2 * i] = ft__er_f32(&r);
            t->off[2 * i + 1] = ft__er_f32(&r);
            if (!(fabsf(t->off[2 * i]) <= 10 && fabsf(t->off[2 * i + 1]) <= 10))
                FT__EFAIL(FT_ERR_CORRUPT, "stage %d: feature %d offset", s, i);
        }
        for (k = 0; k < (size_t)e->n_basis * FT__SM_DIM; k++) {
            t->basis[k] = ft__er_f32(&r);
            if (!(fabsf(t->basis[k]) <= 1e3f))
                FT__EFAIL(FT_ERR_CORRUPT, "stage %d: basis value", s);
        }
        nsplit = (size_t)t->n_trees * ns;
        if (tag >= FT__ERT_TAG3) {
            const size_t nb = ft__ert_split_bytes(nsplit, (size_t)e->n_feat, 1);
            const uint8_t *q = r.p;
            for (k = 0; k < nsplit; k++) {
                if (e->n_feat <= 256) {
                    t->fa[k] = q[0];
                    t->fb[k] = q[1];
                    q += 2;
                } else {
                    t->fa[k] = ft__le_u16(q);
                    t->fb[k] = ft__le_u16(q + 2);
                    q += 4;
                }
                t->thr[k] = (float)(int16_t)ft__le_u16(q) / FT__ERT_TQ;
                q += 2;
                if (t->fa[k] >= e->n_feat || t->fb[k] >= e->n_feat)
                    FT__EFAIL(FT_ERR_CORRUPT, "stage %d: split %zu feature index", s, k);
            }
            for (; q < r.p + nb; q++)
                if (*q)
                    FT__EFAIL(FT_ERR_CORRUPT, "stage %d: split padding", s);
            r.p += nb;
            r.left -= nb;
        } else {
            for (k = 0; k < nsplit; k++) {
                t->fa[k] = ft__er_u16(&r);
                t->fb[k] = ft__er_u16(&r);
                t->thr[k] = ft__er_f32(&r);
                if (t->fa[k] >= e->n_feat || t->fb[k] >= e->n_feat)
                    FT__EFAIL(FT_ERR_CORRUPT, "stage %d: split %zu feature index", s, k);
                if (!(fabsf(t->thr[k]) <= 1024))
                    FT__EFAIL(FT_ERR_CORRUPT, "stage %d: split %zu threshold", s, k);
            }
        }
        nleafv = (size_t)t->n_trees * ft__ert_nleaf(e) * (size_t)e->n_basis;
        if (tag >= FT__ERT_TAG3) {
            /* multipliers 1..255, int8 values -127..127 (-128 never
             * written), padding 0 */
            const size_t P = (size_t)e->n_basis, nq = (size_t)t->n_trees * P;
            const size_t nb = ft__ert_leaf_bytes((size_t)t->n_trees, nl, P, 1);
            const uint8_t *mul = r.p, *lv = r.p + nq;
            for (k = 0; k < nq; k++)
                if (mul[k] == 0)
                    FT__EFAIL(FT_ERR_CORRUPT, "stage %d: leaf multiplier 0", s);
            {
                /* A tree's nl x P values times its P multipliers, repeated
                 * nl times in mm: one flat loop the compiler vectorises
                 * (P alone is shorter than a vector). The leaves are most
                 * of a model's bytes and of its load time. */
                uint8_t mm[(1 << FT__ERT_MAX_DEPTH) * FT__SM_DIM];
                const size_t nv = nl * P;
                const int8_t *restrict q = (const int8_t *)lv;
                int16_t *restrict o = t->leaf;
                uint8_t bad = 0;
                size_t tr, have;
                for (tr = 0; tr < (size_t)t->n_trees; tr++, q += nv, o += nv) {
                    memcpy(mm, mul + tr * P, P);
                    for (have = P; have < nv; have *= 2)
                        memcpy(mm + have, mm, have < nv - have ? have : nv - have);
                    for (k = 0; k < nv; k++) {
                        int8_t x = q[k];
                        bad |= (uint8_t)(x == -128);
                        o[k] = (int16_t)(x * mm[k]);
                    }
                }
                if (bad)
                    FT__EFAIL(FT_ERR_CORRUPT, "stage %d: leaf value -128", s);
            }
            for (k = nq + nleafv; k < nb; k++)
                if (r.p[k])
                    FT__EFAIL(FT_ERR_CORRUPT, "stage %d: leaf padding", s);
            r.p += nb;
            r.left -= nb;
            continue;
        }
        for (k = 0; k < nleafv; k++)
            t->leaf[k] = (int16_t)ft__er_u16(&r);
        if (nleafv & 1)
            (void)ft__er_u16(&r);
    }
    *out = e;
    return FT_OK;
fail:
    ft__ert_free(e);
    return st;
}
