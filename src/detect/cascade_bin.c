/* The compiled form of a cascade (see detect_internal.h): parsing the 930 KB
 * Haar XML with libxml2 and strtod costs ~45 M instructions a run; reading
 * its compiled form, the same arrays as in memory, under 1 M.
 *
 * File layout (host byte order and structure layout: it is made at build
 * time by the same build that reads it; the header says which):
 *   "FTCASC01", u32 0x01020304, u32 sizeof ft__stage / ft__weak / ft__dnode /
 *   ft__haar_feat / ft__lbp_feat, u64 XML size, i64 XML mtime (s), i64 mtime
 *   (ns), u32 path length, path bytes (no NUL), padding to 4 bytes,
 *   i32 type, win_w, win_h, nstages, nweaks, nnodes, nleaves, nfeatures,
 *   then the arrays stages, weaks, nodes, leaves, subsets (LBP only: 8
 *   words a node), haar or lbp features.
 * stumps, has_tilted and rest_max are recomputed, and every count and index
 * is checked as ft__cascade_parse checks them, so a damaged file is refused
 * (and the XML read instead), never trusted. */
#define _POSIX_C_SOURCE 200809L /* st_mtim */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/ft_internal.h"
#include "detect/detect_internal.h"

#define FT__CB_MAGIC "FTCASC01"
#define FT__CB_BOM 0x01020304u
#define FT__CB_MAX_PATH 4096

typedef struct ft__cb_w {
    uint8_t *p;
    size_t n, cap;
    int ok;
} ft__cb_w;

static void ft__cb_put(ft__cb_w *w, const void *src, size_t len)
{
    if (!w->ok || len == 0)
        return;
    if (w->n + len > w->cap) {
        size_t ncap = w->cap ? w->cap : 4096;
        uint8_t *q;
        while (ncap < w->n + len)
            ncap *= 2;
        q = realloc(w->p, ncap);
        if (!q) {
            w->ok = 0;
            return;
        }
        w->p = q;
        w->cap = ncap;
    }
    memcpy(w->p + w->n, src, len);
    w->n += len;
}

static void ft__cb_u32(ft__cb_w *w, uint32_t v) { ft__cb_put(w, &v, sizeof v); }
static void ft__cb_i32(ft__cb_w *w, int32_t v) { ft__cb_put(w, &v, sizeof v); }
static void ft__cb_i64(ft__cb_w *w, int64_t v) { ft__cb_put(w, &v, sizeof v); }

static void ft__cb_sizes(ft__cb_w *w)
{
    ft__cb_u32(w, (uint32_t)sizeof(ft__stage));
    ft__cb_u32(w, (uint32_t)sizeof(ft__weak));
    ft__cb_u32(w, (uint32_t)sizeof(ft__dnode));
    ft__cb_u32(w, (uint32_t)sizeof(ft__haar_feat));
    ft__cb_u32(w, (uint32_t)sizeof(ft__lbp_feat));
}

ft_status ft__cascade_encode(const ft__cascade *c, const char *xml_path,
                             uint8_t **buf, size_t *len)
{
    ft__cb_w w = {NULL, 0, 0, 1};
    struct stat sb;
    size_t plen = strlen(xml_path);
    static const uint8_t zero[4] = {0};
    *buf = NULL;
    *len = 0;
    if (stat(xml_path, &sb) != 0)
        return FT_ERR_IO;
    if (plen > FT__CB_MAX_PATH)
        return FT_ERR_TOO_LARGE;
    ft__cb_put(&w, FT__CB_MAGIC, 8);
    ft__cb_u32(&w, FT__CB_BOM);
    ft__cb_sizes(&w);
    ft__cb_i64(&w, (int64_t)sb.st_size);
    ft__cb_i64(&w, (int64_t)sb.st_mtim.tv_sec);
    ft__cb_i64(&w, (int64_t)sb.st_mtim.tv_nsec);
    ft__cb_u32(&w, (uint32_t)plen);
    ft__cb_put(&w, xml_path, plen);
    ft__cb_put(&w, zero, (4 - plen % 4) % 4);
    ft__cb_i32(&w, c->type);
    ft__cb_i32(&w, c->win_w);
    ft__cb_i32(&w, c->win_h);
    ft__cb_i32(&w, c->nstages);
    ft__cb_i32(&w, c->nweaks);
    ft__cb_i32(&w, c->nnodes);
    ft__cb_i32(&w, c->nleaves);
    ft__cb_i32(&w, c->nfeatures);
    ft__cb_put(&w, c->stages, (size_t)c->nstages * sizeof *c->stages);
    ft__cb_put(&w, c->weaks, (size_t)c->nweaks * sizeof *c->weaks);
    ft__cb_put(&w, c->nodes, (size_t)c->nnodes * sizeof *c->nodes);
    ft__cb_put(&w, c->leaves, (size_t)c->nleaves * sizeof *c->leaves);
    if (c->type == FT__FEAT_LBP)
        ft__cb_put(&w, c->subsets,
                   (size_t)c->nnodes * FT__LBP_SUBSET_WORDS * sizeof *c->subsets);
    if (c->type == FT__FEAT_HAAR)
        ft__cb_put(&w, c->haar, (size_t)c->nfeatures * sizeof *c->haar);
    else
        ft__cb_put(&w, c->lbp, (size_t)c->nfeatures * sizeof *c->lbp);
    if (!w.ok) {
        free(w.p);
        return FT_ERR_NOMEM;
    }
    *buf = w.p;
    *len = w.n;
    return FT_OK;
}

typedef struct ft__cb_r {
    const uint8_t *p, *end;
} ft__cb_r;

static int ft__cb_get(ft__cb_r *r, void *dst, size_t len)
{
    if ((size_t)(r->end - r->p) < len)
        return 0;
    memcpy(dst, r->p, len);
    r->p += len;
    return 1;
}

/* a copy of the next n elements of size elem (NULL when short or n == 0) */
static void *ft__cb_array(ft__cb_r *r, size_t n, size_t elem)
{
    size_t bytes;
    void *a;
    if (n == 0 || !ft__mul_size(n, elem, &bytes) || (size_t)(r->end - r->p) < bytes)
        return NULL;
    a = ft__alloc_array(n, elem);
    if (a)
        ft__cb_get(r, a, bytes);
    return a;
}

static int ft__cb_finite(float v)
{
    return isfinite(v) && fabsf(v) <= 1e30f;
}

/* The checks of ft__cascade_parse, on decoded arrays; recomputes stumps and
 * has_tilted. */
static int ft__cb_check(ft__cascade *c)
{
    int i, k, W = c->win_w, H = c->win_h, weak = 0;
    c->stumps = 1;
    c->has_tilted = 0;
    for (i = 0; i < c->nstages; i++) {
        const ft__stage *s = &c->stages[i];
        if (s->weak0 != weak || s->nweak < 1 || s->nweak > c->nweaks - weak ||
            !ft__cb_finite(s->threshold))
            return 0;
        weak += s->nweak;
    }
    if (weak != c->nweaks)
        return 0;
    for (i = 0; i < c->nweaks; i++) {
        const ft__weak *wk = &c->weaks[i];
        int n = wk->nnodes;
        if (n < 1 || n > FT__CASCADE_MAX_TREE_NODES || wk->node0 < 0 ||
            wk->node0 > c->nnodes - n || wk->leaf0 < 0 || wk->leaf0 > c->nleaves - (n + 1))
            return 0;
        for (k = 0; k < n; k++) {
            const ft__dnode *nd = &c->nodes[wk->node0 + k];
            if (nd->left < -n || nd->left > n - 1 || nd->right < -n || nd->right > n - 1 ||
                (nd->left > 0 && nd->left <= k) || (nd->right > 0 && nd->right <= k) ||
                nd->feature < 0 || nd->feature >= c->nfeatures ||
                !ft__cb_finite(nd->threshold))
                return 0;
            if (n != 1 || nd->left != 0 || nd->right != -1)
                c->stumps = 0;
        }
        for (k = 0; k <= n; k++)
            if (!ft__cb_finite(c->leaves[wk->leaf0 + k]))
                return 0;
    }
    for (i = 0; i < c->nfeatures; i++) {
        if (c->type == FT__FEAT_LBP) {
            const ft__lbp_feat *f = &c->lbp[i];
            if (f->x < 0 || f->y < 0 || f->w < 1 || f->h < 1 ||
                f->w > FT__CASCADE_MAX_WIN || f->h > FT__CASCADE_MAX_WIN ||
                f->x > FT__CASCADE_MAX_WIN || f->y > FT__CASCADE_MAX_WIN ||
                f->x + 3 * f->w > W || f->y + 3 * f->h > H)
                return 0;
        } else {
            const ft__haar_feat *f = &c->haar[i];
            if (f->nrects < 1 || f->nrects > 3 || (f->tilted != 0 && f->tilted != 1))
                return 0;
            if (f->tilted)
                c->has_tilted = 1;
            for (k = 0; k < 3; k++) {
                const ft__haar_rect *r = &f->r[k];
                if (k >= f->nrects) {
                    if (r->x || r->y || r->w || r->h || r->weight != 0.f)
                        return 0;
                    continue;
                }
                if (r->x < 0 || r->y < 0 || r->w < 0 || r->h < 0 ||
                    r->x > FT__CASCADE_MAX_WIN || r->y > FT__CASCADE_MAX_WIN ||
                    r->w > FT__CASCADE_MAX_WIN || r->h > FT__CASCADE_MAX_WIN ||
                    !ft__cb_finite(r->weight))
                    return 0;
                if (f->tilted ? (r->x - r->h < 0 || r->x + r->w > W ||
                                 r->y + r->w + r->h > H)
                              : (r->x + r->w > W || r->y + r->h > H))
                    return 0;
            }
        }
    }
    return 1;
}

ft_status ft__cascade_decode(const uint8_t *buf, size_t len,
                             const char *xml_path, ft__cascade *c)
{
    ft__cb_r r = {buf, buf + len};
    char magic[8], path[FT__CB_MAX_PATH + 1];
    uint32_t bom, sz[5], plen;
    int64_t xsize, xsec, xnsec;
    int32_t hd[8];
    ft__cb_w want = {NULL, 0, 0, 1};
    ft_status st = FT_ERR_CORRUPT;
    int ok;

    memset(c, 0, sizeof *c);
    if (!ft__cb_get(&r, magic, 8) || memcmp(magic, FT__CB_MAGIC, 8) != 0)
        return FT_ERR_FORMAT;
    if (!ft__cb_get(&r, &bom, 4) || bom != FT__CB_BOM || !ft__cb_get(&r, sz, sizeof sz))
        return FT_ERR_VERSION;
    ft__cb_sizes(&want);
    ok = want.ok && memcmp(want.p, sz, sizeof sz) == 0;
    free(want.p);
    if (!ok)
        return FT_ERR_VERSION;
    if (!ft__cb_get(&r, &xsize, 8) || !ft__cb_get(&r, &xsec, 8) ||
        !ft__cb_get(&r, &xnsec, 8) || !ft__cb_get(&r, &plen, 4) ||
        plen > FT__CB_MAX_PATH || !ft__cb_get(&r, path, plen))
        return FT_ERR_TRUNCATED;
    path[plen] = '\0';
    r.p += (4 - plen % 4) % 4;
    if (r.p > r.end)
        return FT_ERR_TRUNCATED;
    if (xml_path) {
        /* made from this file as it is now? */
        struct stat sb;
        if (strcmp(path, xml_path) != 0 || stat(xml_path, &sb) != 0 ||
            (int64_t)sb.st_size != xsize || (int64_t)sb.st_mtim.tv_sec != xsec ||
            (int64_t)sb.st_mtim.tv_nsec != xnsec)
            return FT_ERR_VERSION;
    }
    if (!ft__cb_get(&r, hd, sizeof hd))
        return FT_ERR_TRUNCATED;
    c->type = hd[0];
    c->win_w = hd[1];
    c->win_h = hd[2];
    c->nstages = hd[3];
    c->nweaks = hd[4];
    c->nnodes = hd[5];
    c->nleaves = hd[6];
    c->nfeatures = hd[7];
    if ((c->type != FT__FEAT_HAAR && c->type != FT__FEAT_LBP) || c->win_w < 3 ||
        c->win_w > FT__CASCADE_MAX_WIN || c->win_h < 3 || c->win_h > FT__CASCADE_MAX_WIN ||
        c->nstages < 1 || c->nstages > FT__CASCADE_MAX_STAGES || c->nweaks < 1 ||
        c->nweaks > FT__CASCADE_MAX_WEAKS || c->nnodes < 1 || c->nleaves < 2 ||
        c->nfeatures < 1 || c->nfeatures > FT__CASCADE_MAX_FEATURES)
        goto fail;
    c->stages = ft__cb_array(&r, (size_t)c->nstages, sizeof *c->stages);
    c->weaks = ft__cb_array(&r, (size_t)c->nweaks, sizeof *c->weaks);
    c->nodes = ft__cb_array(&r, (size_t)c->nnodes, sizeof *c->nodes);
    c->leaves = ft__cb_array(&r, (size_t)c->nleaves, sizeof *c->leaves);
    if (c->type == FT__FEAT_LBP)
        c->subsets = ft__cb_array(&r, (size_t)c->nnodes * FT__LBP_SUBSET_WORDS,
                                  sizeof *c->subsets);
    if (c->type == FT__FEAT_HAAR)
        c->haar = ft__cb_array(&r, (size_t)c->nfeatures, sizeof *c->haar);
    else
        c->lbp = ft__cb_array(&r, (size_t)c->nfeatures, sizeof *c->lbp);
    if (!c->stages || !c->weaks || !c->nodes || !c->leaves ||
        (c->type == FT__FEAT_LBP && (!c->subsets || !c->lbp)) ||
        (c->type == FT__FEAT_HAAR && !c->haar) || r.p != r.end)
        goto fail;
    if (!ft__cb_check(c))
        goto fail;
    c->rest_max = ft__alloc_array((size_t)c->nweaks, sizeof *c->rest_max);
    if (!c->rest_max) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    ft__cascade_rest_max(c);
    return FT_OK;
fail:
    ft__cascade_free(c);
    return st;
}

int ft__cascade_compiled_path(const char *xml_path, char *out, size_t cap)
{
    char rel[600];
    const char *base = strrchr(xml_path, '/');
    size_t n;
    base = base ? base + 1 : xml_path;
    n = strlen(base);
    if (n > 4 && strcmp(base + n - 4, ".xml") == 0)
        n -= 4;
    if (n == 0 || n > 500)
        return 0;
    snprintf(rel, sizeof rel, "/cascades/%.*s.ftc", (int)n, base);
    return ft__data_file(rel, out, cap);
}

ft_status ft__cascade_load_compiled(const char *xml_path, ft__cascade *c)
{
    char path[4700];
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_status st;
    memset(c, 0, sizeof *c);
    if (!xml_path || xml_path[0] != '/' || !ft__cascade_compiled_path(xml_path, path, sizeof path))
        return FT_ERR_IO;
    st = ft_read_file(path, FT__CASCADE_MAX_BYTES, &buf, &len);
    if (st != FT_OK)
        return st;
    st = ft__cascade_decode(buf, len, xml_path, c);
    free(buf);
    return st;
}
