#define _DEFAULT_SOURCE /* realpath */
/* The shape model file: versioned, explicit little-endian, validated on
 * load (doc/model-format.md), and the model's mean-shape services. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "facetoon/image.h"
#include "ert_comp.h"
#include "le.h"

#define FT__SM_MAGIC "FTSM"
#define FT__SM_HEADER_BYTES (4 + 15 * 4)

/* ---- allocation --------------------------------------------------------- */

static void ft__model_free_arrays(ft_shape_model *m)
{
    int i, n;
    if (m->prof) {
        n = m->n_levels * FT__SM_NPTS;
        for (i = 0; i < n; i++) {
            ft__free(m->prof[i].mean);
            ft__free(m->prof[i].icov);
            ft__free(m->prof[i].evec);
            ft__free(m->prof[i].ieval);
        }
    }
    ft__free(m->prof);
    ft__free(m->evals);
    ft__free(m->modes);
    m->prof = NULL;
    m->evals = NULL;
    m->modes = NULL;
}

ft_status ft__model_alloc(ft_shape_model *m)
{
    int l, i;
    m->evals = ft__calloc((size_t)(m->n_modes > 0 ? m->n_modes : 1), sizeof(float));
    m->modes = ft__calloc((size_t)(m->n_modes > 0 ? m->n_modes : 1) * FT__SM_DIM,
                          sizeof(float));
    m->prof = ft__calloc((size_t)m->n_levels * FT__SM_NPTS, sizeof(ft__profile));
    if (!m->evals || !m->modes || !m->prof)
        goto fail;
    for (l = 0; l < m->n_levels; l++)
        for (i = 0; i < FT__SM_NPTS; i++) {
            ft__profile *p = &m->prof[l * FT__SM_NPTS + i];
            p->dim = ft__desc_dim(m, l, i);
            p->mean = ft__calloc((size_t)p->dim, sizeof(float));
            if (!p->mean)
                goto fail;
            if (ft__is_1d(m, l, i)) {
                p->kind = FT__PROF_1D;
                p->icov = ft__calloc((size_t)p->dim * (size_t)p->dim, sizeof(float));
                if (!p->icov)
                    goto fail;
            } else {
                p->kind = FT__PROF_2D;
                p->rank = m->patch_rank;
                p->evec = ft__calloc((size_t)p->rank * (size_t)p->dim + 1,
                                     sizeof(float));
                p->ieval = ft__calloc((size_t)p->rank + 1, sizeof(float));
                if (!p->evec || !p->ieval)
                    goto fail;
            }
        }
    return FT_OK;
fail:
    ft__model_free_arrays(m);
    return FT_ERR_NOMEM;
}

void ft_shape_model_destroy(ft_shape_model *m)
{
    if (!m)
        return;
    ft__model_free_arrays(m);
    ft__ert_free(m->ert);
    ft__ertc_free(m->comp);
    ft__free(m);
}

/* ---- little-endian reader/writer --------------------------------------- */

typedef struct ft__rd {
    const uint8_t *p;
    size_t left;
    int bad;           /* 1: ran past the end */
} ft__rd;

static uint32_t ft__rd_u32(ft__rd *r)
{
    uint32_t v;
    if (r->left < 4) {
        r->bad = 1;
        r->left = 0;
        return 0;
    }
    v = ft__le_u32(r->p);
    r->p += 4;
    r->left -= 4;
    return v;
}

static float ft__rd_f32(ft__rd *r)
{
    uint32_t u = ft__rd_u32(r);
    float f;
    memcpy(&f, &u, 4);
    return f;
}

/* Read n floats, all finite, after checking that they are there. */
static int ft__rd_f32s(ft__rd *r, float *dst, size_t n, int *nonfinite)
{
    size_t i, bytes;
    if (!ft__mul_size(n, 4, &bytes) || bytes > r->left) {
        r->bad = 1;
        return 0;
    }
    for (i = 0; i < n; i++) {
        dst[i] = ft__le_f32(r->p + 4 * i);
        if (!isfinite(dst[i]))
            *nonfinite = 1;
    }
    r->p += bytes;
    r->left -= bytes;
    return 1;
}

static void ft__wr_f32s(ft__le_wr *w, const float *f, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        ft__le_wr_f32(w, f[i]);
}

/* Append a section encoded on its own (st: its encoder's status; buf is
 * freed here). */
static void ft__wr_section(ft__le_wr *w, ft_status st, uint8_t *buf, size_t len)
{
    uint8_t *q;
    if (st != FT_OK) {
        w->oom = 1;
        return;
    }
    q = ft__le_wr_room(w, len);
    if (q)
        memcpy(q, buf, len);
    free(buf);
}

/* the version a model is written in: 9 only where a cascade runs its
 * last stages again, 8 only where one reads the chroma, so that every
 * other model keeps its version 7 (or 8) bytes */
static int ft__sm_version_for(const ft_shape_model *m)
{
    const ft__ertc *c = ft__model_ertc(m);
    int k, again, chroma;
    if (!m->ert)
        return FT__SM_VERSION_XXH;
    again = m->ert->n_again > 0;
    chroma = m->ert->n_chroma > 0;
    for (k = 0; c && k < c->n; k++) {
        again |= c->p[k].e->n_again > 0;
        chroma |= c->p[k].e->n_chroma > 0;
    }
    return again ? FT__SM_VERSION_AGAIN : chroma ? FT__SM_VERSION_CHROMA : FT__SM_VERSION_Q8;
}

ft_status ft__shape_model_encode_version(const ft_shape_model *m, int version,
                                         uint8_t **buf, size_t *len)
{
    ft__le_wr w = {NULL, 0, 0, 0};
    int l, i, need;
    if (!m || !buf || !len)
        return FT_ERR_INVALID_ARG;
    *buf = NULL;
    *len = 0;
    if ((version != FT__SM_VERSION_XXH && version != FT__SM_VERSION_COMP &&
         version != FT__SM_VERSION_Q8 && version != FT__SM_VERSION_CHROMA &&
         version != FT__SM_VERSION_AGAIN) ||
        (version == FT__SM_VERSION_COMP && !(m->ert && m->comp)))
        return FT_ERR_INVALID_ARG;
    /* no version before 8 knows chroma points, none before 9 second runs */
    need = m->ert ? ft__sm_version_for(m) : 0;
    if (need > FT__SM_VERSION_Q8 && version < need)
        return FT_ERR_INVALID_ARG;
    /* version 6 knows no 1-based points */
    for (i = 0; version == FT__SM_VERSION_COMP && i < m->comp->n; i++)
        if (m->comp->p[i].flags & FT__ERTC_PTS1)
            return FT_ERR_INVALID_ARG;
    /* an ASM-only model: version 5 (nothing to quantise) */
    if (!m->ert)
        version = FT__SM_VERSION_XXH;
    /* magic as bytes, then little-endian fields */
    ft__le_wr_u32(&w, (uint32_t)'F' | (uint32_t)'T' << 8 | (uint32_t)'S' << 16 |
                       (uint32_t)'M' << 24);
    ft__le_wr_u32(&w, (uint32_t)version);
    ft__le_wr_u32(&w, (uint32_t)m->flags);
    ft__le_wr_u32(&w, FT__SM_NPTS);
    ft__le_wr_u32(&w, (uint32_t)m->n_modes);
    ft__le_wr_u32(&w, (uint32_t)m->n_levels);
    ft__le_wr_u32(&w, (uint32_t)m->crop_size);
    ft__le_wr_f32(&w, m->crop_scale);
    ft__le_wr_u32(&w, (uint32_t)m->prof_half);
    ft__le_wr_u32(&w, (uint32_t)m->patch_cells);
    ft__le_wr_u32(&w, (uint32_t)m->patch_cell_px);
    ft__le_wr_u32(&w, (uint32_t)m->patch_bins);
    ft__le_wr_u32(&w, (uint32_t)m->patch_rank);
    ft__le_wr_f32(&w, m->variance_kept);
    ft__le_wr_u32(&w, (uint32_t)m->n_train);
    ft__le_wr_u32(&w, (uint32_t)m->n_priors);
    ft__wr_f32s(&w, m->mean, FT__SM_DIM);
    ft__wr_f32s(&w, m->evals, (size_t)m->n_modes);
    ft__wr_f32s(&w, m->modes, (size_t)m->n_modes * FT__SM_DIM);
    for (i = 0; i < m->n_priors; i++) {
        ft__le_wr_u32(&w, (uint32_t)m->priors[i].kind);
        ft__le_wr_f32(&w, m->priors[i].dx);
        ft__le_wr_f32(&w, m->priors[i].dy);
        ft__le_wr_f32(&w, m->priors[i].scale);
    }
    for (l = 0; l < m->n_levels; l++)
        for (i = 0; i < FT__SM_NPTS; i++) {
            const ft__profile *p = &m->prof[l * FT__SM_NPTS + i];
            ft__le_wr_u32(&w, (uint32_t)p->kind);
            ft__le_wr_u32(&w, (uint32_t)p->dim);
            ft__le_wr_u32(&w, (uint32_t)p->rank);
            ft__wr_f32s(&w, p->mean, (size_t)p->dim);
            if (p->kind == FT__PROF_1D) {
                ft__wr_f32s(&w, p->icov, (size_t)p->dim * (size_t)p->dim);
            } else {
                ft__wr_f32s(&w, p->ieval, (size_t)p->rank);
                ft__wr_f32s(&w, p->evec, (size_t)p->rank * (size_t)p->dim);
                ft__le_wr_f32(&w, p->iresid);
            }
        }
    if (m->ert && !w.oom) {
        uint8_t *eb = NULL;
        size_t el = 0;
        ft_status est;
        /* the cascade section: a multiple of 4 bytes */
        est = ft__ert_encode(m->ert, version, &eb, &el);
        ft__wr_section(&w, est, eb, el);
        /* versions 6 and 7: the component section (7: empty without
         * components) */
        if (version >= FT__SM_VERSION_COMP && !w.oom) {
            est = ft__ertc_encode(m->comp, version, &eb, &el);
            ft__wr_section(&w, est, eb, el);
        }
    }
    if (!w.oom) { /* version 5: XXH3-64 of every byte before it */
        uint64_t sum = ft__sm_xxh3(w.p, w.len);
        uint8_t *q = ft__le_wr_room(&w, 8);
        if (q)
            ft__le_put_u64(q, sum);
    }
    if (w.oom) {
        free(w.p);
        return FT_ERR_NOMEM;
    }
    *buf = w.p;
    *len = w.len;
    return FT_OK;
}

ft_status ft_shape_model_encode(const ft_shape_model *m, uint8_t **buf,
                                size_t *len)
{
    unsigned seq = ft__error_seq();
    if (!m || !buf || !len)
        return ft__fail_new(FT_ERR_INVALID_ARG, seq);
    return ft__fail_new(ft__shape_model_encode_version(m, ft__sm_version_for(m), buf, len),
                        seq);
}

static ft_status ft__shape_model_save_impl(const ft_shape_model *m, const char *path)
{
    uint8_t *buf;
    size_t len;
    ft_status st;
    if (!path)
        return FT_ERR_INVALID_ARG;
    st = ft_shape_model_encode(m, &buf, &len);
    if (st != FT_OK)
        return st;
    st = ft_write_file_atomic(path, buf, len);
    free(buf);
    return st;
}

ft_status ft_shape_model_save(const ft_shape_model *m, const char *path)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__shape_model_save_impl(m, path), seq);
}

#define FT__FAIL(code, ...)                                                   \
    do {                                                                      \
        ft__set_detail(detail, cap, __VA_ARGS__);                             \
        st = (code);                                                          \
        goto fail;                                                            \
    } while (0)

static ft_status ft__shape_model_load_mem_d(const uint8_t *buf, size_t len,
                                  ft_shape_model **out, char *detail,
                                  size_t cap)
{
    ft__rd r;
    ft_shape_model *m = NULL;
    ft_status st = FT_OK;
    size_t extra = 0, ert_len = 0;
    uint32_t version, npts, v;
    size_t sum_bytes;
    int nonfinite = 0, l, i;
    if (detail && cap)
        detail[0] = '\0';
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!buf || len == 0) {
        ft__set_detail(detail, cap, "empty model file");
        return FT_ERR_EMPTY;
    }
    if (len < 4 || memcmp(buf, FT__SM_MAGIC, 4) != 0) {
        ft__set_detail(detail, cap, "not a facetoon shape model (bad magic)");
        return len < 4 ? FT_ERR_TRUNCATED : FT_ERR_FORMAT;
    }
    if (len > FT__SM_MAX_BYTES) {
        ft__set_detail(detail, cap, "model file larger than %zu bytes",
                       (size_t)FT__SM_MAX_BYTES);
        return FT_ERR_TOO_LARGE;
    }
    r.p = buf + 4;
    r.left = len - 4;
    r.bad = 0;
    version = ft__rd_u32(&r);
    if (r.bad) {
        ft__set_detail(detail, cap, "truncated model header");
        return FT_ERR_TRUNCATED;
    }
    if (version < FT__SM_VERSION_ASM_ONLY || version > FT__SM_VERSION) {
        ft__set_detail(detail, cap,
                       "model format version %u, this build reads versions %d to %d",
                       (unsigned)version, FT__SM_VERSION_ASM_ONLY, FT__SM_VERSION);
        return FT_ERR_VERSION;
    }
    sum_bytes = FT__SM_SUM_BYTES(version);
    if (len < FT__SM_HEADER_BYTES + sum_bytes) {
        ft__set_detail(detail, cap, "truncated model header (%zu bytes)", len);
        return FT_ERR_TRUNCATED;
    }
    m = ft__calloc(1, sizeof *m);
    if (!m)
        return FT_ERR_NOMEM;
    v = ft__rd_u32(&r);
    if (v & ~(uint32_t)FT__SM_FLAG_CONTOUR_2D) {
        ft__set_detail(detail, cap, "unknown model flags 0x%x", (unsigned)v);
        ft_shape_model_destroy(m);
        return FT_ERR_UNSUPPORTED;
    }
    m->flags = (int)v;
    npts = ft__rd_u32(&r);
    m->n_modes = (int)(v = ft__rd_u32(&r));
    if (npts != FT__SM_NPTS)
        FT__FAIL(FT_ERR_CORRUPT, "model has %u points, expected %d",
                 (unsigned)npts, FT__SM_NPTS);
    if (v < 1 || v > FT__SM_DIM)
        FT__FAIL(FT_ERR_CORRUPT, "bad mode count %u", (unsigned)v);
    v = ft__rd_u32(&r);
    if (v < 1 || v > FT__SM_MAX_LEVELS)
        FT__FAIL(FT_ERR_CORRUPT, "bad pyramid level count %u", (unsigned)v);
    m->n_levels = (int)v;
    v = ft__rd_u32(&r);
    if (v < 16 || v > 1024 || (v % (1u << m->n_levels)) != 0)
        FT__FAIL(FT_ERR_CORRUPT, "bad crop size %u", (unsigned)v);
    m->crop_size = (int)v;
    m->crop_scale = ft__rd_f32(&r);
    if (!(m->crop_scale > 1 && m->crop_scale < (float)m->crop_size))
        FT__FAIL(FT_ERR_CORRUPT, "bad crop scale");
    m->prof_half = (int)ft__rd_u32(&r);
    m->patch_cells = (int)ft__rd_u32(&r);
    m->patch_cell_px = (int)ft__rd_u32(&r);
    m->patch_bins = (int)ft__rd_u32(&r);
    m->patch_rank = (int)ft__rd_u32(&r);
    if (m->prof_half < 1 || m->prof_half > 32 || m->patch_cells < 1 ||
        m->patch_cells > 8 || m->patch_cell_px < 1 || m->patch_cell_px > 8 ||
        m->patch_bins < 2 || m->patch_bins > 16 ||
        m->patch_cells * m->patch_cells * m->patch_bins > FT__SM_MAX_DESC ||
        m->patch_rank < 0 ||
        m->patch_rank > m->patch_cells * m->patch_cells * m->patch_bins)
        FT__FAIL(FT_ERR_CORRUPT, "bad profile geometry");
    m->variance_kept = ft__rd_f32(&r);
    m->n_train = (int)ft__rd_u32(&r);
    v = ft__rd_u32(&r);
    if (v > FT__SM_MAX_PRIORS)
        FT__FAIL(FT_ERR_CORRUPT, "bad box prior count %u", (unsigned)v);
    m->n_priors = (int)v;
    if (r.bad)
        FT__FAIL(FT_ERR_TRUNCATED, "truncated model header");
    /* the remaining length must hold exactly what the sizes announce */
    {
        size_t need = 0, t;
        int ok = 1;
        size_t d1 = (size_t)(2 * m->prof_half + 1);
        size_t d2 = (size_t)(m->patch_cells * m->patch_cells * m->patch_bins);
        size_t rk = (size_t)m->patch_rank;
        size_t n1 = (m->flags & FT__SM_FLAG_CONTOUR_2D) ? 0 : 17;
        size_t per_level = n1 * (3 + d1 + d1 * d1) +
                           (FT__SM_NPTS - n1) * (3 + d2 + rk + rk * d2 + 1);
        size_t level0 = 17 * (3 + d1 + d1 * d1) + 51 * (3 + d2 + rk + rk * d2 + 1);
        need = FT__SM_DIM + (size_t)m->n_modes * (1 + FT__SM_DIM) +
               (size_t)m->n_priors * 4;
        ok = ft__mul_size(per_level, (size_t)(m->n_levels - 1), &t) &&
             ft__add_size(t, level0, &t) &&
             ft__add_size(need, t, &need) && ft__mul_size(need, 4, &need) &&
             ft__add_size(need, sum_bytes, &need);
        if (!ok)
            FT__FAIL(FT_ERR_CORRUPT, "model sizes overflow");
        if (r.left < need)
            FT__FAIL(FT_ERR_TRUNCATED,
                     "truncated model: %zu bytes left, sizes need %zu",
                     r.left, need);
        /* version 3: what follows the ASM data is the cascade section */
        if (r.left > need && version == FT__SM_VERSION_ASM_ONLY)
            FT__FAIL(FT_ERR_CORRUPT,
                     "%zu unexpected bytes after the model data",
                     r.left - need);
        extra = r.left - need;
        if (extra == 0 && version >= FT__SM_VERSION_COMP)
            FT__FAIL(FT_ERR_TRUNCATED,
                     "truncated model: no cascade and components after the ASM data");
        if (extra > 0) {
            st = ft__ert_check_size(r.p + (need - sum_bytes), extra, (int)version,
                                    version >= FT__SM_VERSION_COMP ? &ert_len : NULL,
                                    detail, cap);
            if (version < FT__SM_VERSION_COMP)
                ert_len = extra;
            else if (st == FT_OK && ert_len == extra)
                FT__FAIL(FT_ERR_TRUNCATED,
                         "truncated model: no component section after the cascade");
            if (st == FT_OK && ert_len < extra)
                st = ft__ertc_check_size(r.p + (need - sum_bytes) + ert_len,
                                         extra - ert_len, (int)version, detail, cap);
            if (st != FT_OK)
                goto fail;
        }
    }
    /* version 5: XXH3-64; before: FNV-1a 32 (the same bytes covered) */
    if (sum_bytes == 8 ? ft__sm_xxh3(buf, len - 8) != ft__le_u64(buf + len - 8)
                       : ft__sm_fnv1a(buf, len - 4) != ft__le_u32(buf + len - 4))
        FT__FAIL(FT_ERR_CORRUPT, "model checksum mismatch");
    st = ft__model_alloc(m);
    if (st != FT_OK)
        FT__FAIL(st, "out of memory");
    ft__rd_f32s(&r, m->mean, FT__SM_DIM, &nonfinite);
    ft__rd_f32s(&r, m->evals, (size_t)m->n_modes, &nonfinite);
    ft__rd_f32s(&r, m->modes, (size_t)m->n_modes * FT__SM_DIM, &nonfinite);
    for (i = 0; i < m->n_modes; i++)
        if (!(m->evals[i] > 0))
            FT__FAIL(FT_ERR_CORRUPT, "shape eigenvalue %d is not positive", i);
    for (i = 0; i < m->n_priors; i++) {
        ft__box_prior *p = &m->priors[i];
        uint32_t kind = ft__rd_u32(&r);
        p->kind = kind == FT_BOX_300W ? FT_BOX_300W : FT_BOX_DETECTOR;
        p->dx = ft__rd_f32(&r);
        p->dy = ft__rd_f32(&r);
        p->scale = ft__rd_f32(&r);
        if ((kind != FT_BOX_DETECTOR && kind != FT_BOX_300W) ||
            !(fabsf(p->dx) < 1 && fabsf(p->dy) < 1 && p->scale > 0.01f &&
              p->scale < 10))
            FT__FAIL(FT_ERR_CORRUPT, "bad box prior %d", i);
    }
    for (l = 0; l < m->n_levels; l++)
        for (i = 0; i < FT__SM_NPTS; i++) {
            ft__profile *p = &m->prof[l * FT__SM_NPTS + i];
            uint32_t kind = ft__rd_u32(&r), dim = ft__rd_u32(&r),
                     rank = ft__rd_u32(&r);
            if (kind != (uint32_t)p->kind || dim != (uint32_t)p->dim ||
                rank != (uint32_t)p->rank)
                FT__FAIL(FT_ERR_CORRUPT,
                         "profile %d of level %d: kind/dim/rank %u/%u/%u",
                         i, l, (unsigned)kind, (unsigned)dim, (unsigned)rank);
            ft__rd_f32s(&r, p->mean, (size_t)p->dim, &nonfinite);
            if (p->kind == FT__PROF_1D) {
                ft__rd_f32s(&r, p->icov, (size_t)p->dim * (size_t)p->dim,
                            &nonfinite);
            } else {
                ft__rd_f32s(&r, p->ieval, (size_t)p->rank, &nonfinite);
                ft__rd_f32s(&r, p->evec, (size_t)p->rank * (size_t)p->dim,
                            &nonfinite);
                p->iresid = ft__rd_f32(&r);
                if (!(p->iresid > 0))
                    nonfinite = 1;
            }
        }
    if (r.bad)
        FT__FAIL(FT_ERR_TRUNCATED, "truncated model data");
    if (nonfinite)
        FT__FAIL(FT_ERR_CORRUPT, "model holds non-finite or invalid numbers");
    if (extra > 0) {
        st = ft__ert_decode(r.p, ert_len, (int)version, &m->ert, detail, cap);
        if (st == FT_OK && ert_len < extra)
            st = ft__ertc_decode(r.p + ert_len, extra - ert_len, (int)version,
                                 &m->comp, detail, cap);
        if (st != FT_OK)
            goto fail;
    }
    m->file_version = (int)version;
    *out = m;
    return FT_OK;
fail:
    ft_shape_model_destroy(m);
    return st;
}

ft_status ft_shape_model_load_mem(const uint8_t *buf, size_t len,
                                  ft_shape_model **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__shape_model_load_mem_d(buf, len, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

/* The shipped model: $FACETOON_DATA_DIR/models/, else the data folder
 * found relative to libfacetoon's folder: share/facetoon (the build tree's
 * copy, next to its programs), BINDIR/../share/facetoon (an installed
 * program; also tests/ and bench/ of the build tree) or
 * LIBDIR/../share/facetoon (the installed library), else the configured
 * DATADIR/facetoon. Never the
 * source tree. Computed once (the environment is read once). */
#define FT__MODEL_REL "/models/shape68.ftsm"

static char ft__model_path[4200];
static pthread_once_t ft__model_once = PTHREAD_ONCE_INIT;

static void ft__find_model(void)
{
    char cand[4200];
    const char *env = getenv("FACETOON_DATA_DIR");
    char *real;
    if (!ft__data_file(FT__MODEL_REL, cand, sizeof cand))
        return;
    /* an explicit folder is named as given; a found one without its ".." */
    real = env && *env ? NULL : realpath(cand, NULL);
    snprintf(ft__model_path, sizeof ft__model_path, "%s", real ? real : cand);
    free(real);
}

const char *ft_shape_default_model_path(void)
{
    pthread_once(&ft__model_once, ft__find_model);
    return ft__model_path[0] ? ft__model_path : NULL;
}

static ft_status ft__shape_model_load_d(const char *path, ft_shape_model **out,
                              char *detail, size_t cap)
{
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_status st;
    if (detail && cap)
        detail[0] = '\0';
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!path) {
        path = ft_shape_default_model_path();
        if (!path) {
            const char *env = getenv("FACETOON_DATA_DIR");
            if (env && *env)
                ft__set_detail(detail, cap, "default model %s" FT__MODEL_REL
                               " not found (FACETOON_DATA_DIR)", env);
            else
                ft__set_detail(detail, cap,
                               "default model models/shape68.ftsm not found in "
                               "the installed data folder (" FT_DATADIR
                               " or ../share/facetoon from libfacetoon); set "
                               "FACETOON_DATA_DIR");
            return FT_ERR_IO;
        }
    }
    {
        /* a regular file is mapped (the 5 MB model read into a buffer
         * costs a copy and a page fault every 4 KB); anything else, and
         * every error, goes through ft_read_file */
        int fd = open(path, O_RDONLY | O_CLOEXEC);
        struct stat sb;
        void *map = MAP_FAILED;
        if (fd >= 0) {
            if (fstat(fd, &sb) == 0 && S_ISREG(sb.st_mode) && sb.st_size > 0 &&
                (uint64_t)sb.st_size <= FT__SM_MAX_BYTES)
                map = mmap(NULL, (size_t)sb.st_size, PROT_READ,
                           MAP_PRIVATE | MAP_POPULATE, fd, 0);
            close(fd);
        }
        if (map != MAP_FAILED) {
            st = ft__shape_model_load_mem_d(map, (size_t)sb.st_size, out, detail, cap);
            munmap(map, (size_t)sb.st_size);
            return st;
        }
    }
    st = ft_read_file(path, FT__SM_MAX_BYTES, &buf, &len);
    if (st != FT_OK) {
        ft__set_detail(detail, cap, "%s: %s", path,
                       st == FT_ERR_IO && errno ? strerror(errno)
                                                : ft_strerror(st));
        return st;
    }
    st = ft__shape_model_load_mem_d(buf, len, out, detail, cap);
    free(buf);
    return st;
}

ft_status ft_shape_model_load(const char *path, ft_shape_model **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__shape_model_load_d(path, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

/* ---- mean shape --------------------------------------------------------- */

void ft_shape_model_mean(const ft_shape_model *m, ft_landmarks *mean)
{
    int i;
    if (!mean)
        return;
    memset(mean, 0, sizeof *mean);
    if (!m)
        return;
    for (i = 0; i < FT__SM_NPTS; i++) {
        mean->pt[i].x = m->mean[2 * i];
        mean->pt[i].y = m->mean[2 * i + 1];
    }
}

void ft_shape_align_mean(const ft_shape_model *m, const ft_landmarks *face,
                         ft_landmarks *aligned)
{
    double src[FT__SM_DIM], dst[FT__SM_DIM], w[FT__SM_NPTS];
    ft__sim t;
    int i;
    if (!aligned)
        return;
    if (!m || !face) {
        memset(aligned, 0, sizeof *aligned);
        return;
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        src[2 * i] = m->mean[2 * i];
        src[2 * i + 1] = m->mean[2 * i + 1];
        dst[2 * i] = face->pt[i].x;
        dst[2 * i + 1] = face->pt[i].y;
        w[i] = ft__default_weights[ft_shape_component(i)];
    }
    t = ft__sim_fit(src, dst, w, FT__SM_NPTS);
    for (i = 0; i < FT__SM_NPTS; i++) {
        double x, y;
        ft__sim_apply(&t, src[2 * i], src[2 * i + 1], &x, &y);
        aligned->pt[i].x = (float)x;
        aligned->pt[i].y = (float)y;
    }
}

void ft_shape_model_get_info(const ft_shape_model *m, ft_shape_model_info *info)
{
    if (!info)
        return;
    memset(info, 0, sizeof *info);
    if (!m)
        return;
    /* a model not read from a file: the version it is written in */
    info->version = m->file_version ? m->file_version : ft__sm_version_for(m);
    if (m->ert) {
        info->ert_stages = m->ert->n_stages;
        info->ert_trees = m->ert->st[0].n_trees;
        info->ert_depth = m->ert->depth;
    }
    info->n_points = FT__SM_NPTS;
    info->n_modes = m->n_modes;
    info->n_levels = m->n_levels;
    info->crop_size = m->crop_size;
    info->variance_kept = m->variance_kept;
    info->n_train = m->n_train;
}
