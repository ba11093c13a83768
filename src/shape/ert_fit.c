/* The regression cascade at fit time: the box start, the cascade run from
 * one or several starts, on the image and on its mirror image, the passes
 * and re-tries of a fit (ft__ert_cfg; FT_FIT_AUTO's re-fit from the ASM's
 * result where the mirrored runs disagree), and tracking from the previous
 * frame's shape (ft_shape_track). No state outside the call: a model may
 * be shared by threads. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "facetoon/landmarks.h"
#include "ert_comp.h"
#include "kernels.h"

/* ---- grey samples ------------------------------------------------------- */

/* lut: ft__kern()->luma3 (the luma 0.299f * r + 0.587f * g + 0.114f * b
 * with its products looked up: the same float); NULL: the chroma
 * (ft__ert_chroma_plane) */
static inline float ft__ert_luma(const ft_image *img, const float (*lut)[256],
                                 int x, int y)
{
    const uint8_t *p = ft_image_px(img, x, y);
    if (!lut) {
        int c;
        if (img->channels < 3) /* (no p[1] to read) */
            return 128.0f;
        c = (int)p[0] - (int)p[1] + 128;
        return (float)(c < 0 ? 0 : c > 255 ? 255 : c);
    }
    if (img->channels < 3)
        return p[0];
    return lut[0][p[0]] + lut[1][p[1]] + lut[2][p[2]];
}

static inline float ft__ert_bilinear(const ft_image *img, const float (*lut)[256],
                                     double x, double y)
{
    int x0, y0, x1, y1;
    float fx, fy, a, b, c, d;
    double mx = img->width - 1, my = img->height - 1;
    if (!(x > 0)) x = 0;   /* NaN too */
    if (!(y > 0)) y = 0;
    if (x > mx) x = mx;
    if (y > my) y = my;
    x0 = (int)x;
    y0 = (int)y;
    fx = (float)(x - x0);
    fy = (float)(y - y0);
    x1 = x0 + 1 < img->width ? x0 + 1 : x0;
    y1 = y0 + 1 < img->height ? y0 + 1 : y0;
    a = ft__ert_luma(img, lut, x0, y0);
    b = ft__ert_luma(img, lut, x1, y0);
    c = ft__ert_luma(img, lut, x0, y1);
    d = ft__ert_luma(img, lut, x1, y1);
    return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy;
}

static inline float ft__ert_sample_l(const ft_image *img, const float (*lut)[256],
                                     double x, double y, int f, int flip)
{
    int n, i, j;
    double step, o;
    float s = 0;
    if (flip)
        x = (img->width - 1) - x;
    if (f <= 1)
        return ft__ert_bilinear(img, lut, x, y);
    n = f < 4 ? f : 4;
    step = (double)f / n;
    o = -0.5 * (n - 1) * step;
    for (j = 0; j < n; j++)
        for (i = 0; i < n; i++)
            s += ft__ert_bilinear(img, lut, x + o + i * step, y + o + j * step);
    return s / (float)(n * n);
}

float ft__ert_sample(const ft_image *img, double x, double y, int f, int flip)
{
    return ft__ert_sample_l(img, ft__kern()->luma3, x, y, f, flip);
}

float ft__ert_sample_chroma(const ft_image *img, double x, double y, int f, int flip)
{
    return ft__ert_sample_l(img, NULL, x, y, f, flip);
}

ft_status ft__ert_chroma_plane(const ft_image *img, ft_image **out)
{
    ft_status st;
    int x, y;
    *out = NULL;
    if (img->channels < 3)
        return FT_OK;
    st = ft_image_create(img->width, img->height, 1, out);
    if (st != FT_OK)
        return st;
    for (y = 0; y < img->height; y++) {
        uint8_t *o = ft_image_px(*out, 0, y);
        for (x = 0; x < img->width; x++)
            o[x] = (uint8_t)ft__ert_luma(img, NULL, x, y);
    }
    return FT_OK;
}

/* ---- the cascade ------------------------------------------------------- */

void ft__ert_realign(const ft_shape_model *m, double *shape)
{
    double mean[FT__SM_DIM];
    ft__sim t;
    int i;
    for (i = 0; i < FT__SM_DIM; i++)
        mean[i] = m->mean[i];
    t = ft__sim_fit(mean, shape, NULL, FT__SM_NPTS);
    for (i = 0; i < FT__SM_NPTS; i++)
        ft__sim_apply(&t, mean[2 * i], mean[2 * i + 1], &shape[2 * i],
                      &shape[2 * i + 1]);
}

ft__sim ft__ert_frame(const ft__ert *e, const double *mean, const double *shape)
{
    double w[FT__SM_NPTS];
    int i;
    if (!e->has_part)
        return ft__sim_fit(mean, shape, NULL, FT__SM_NPTS);
    for (i = 0; i < FT__SM_NPTS; i++)
        w[i] = e->part[i] ? 1.0 : 0.0;
    return ft__sim_fit(mean, shape, w, FT__SM_NPTS);
}

/* box filter size for a start shape */
static int ft__ert_filter(const ft_shape_model *m, const ft__ert *e,
                          const double *shape)
{
    double mean[FT__SM_DIM], r;
    ft__sim t0;
    int i;
    for (i = 0; i < FT__SM_DIM; i++)
        mean[i] = m->mean[i];
    t0 = ft__ert_frame(e, mean, shape);
    r = hypot(t0.a, t0.b) / e->radius_px;
    return r >= 2 ? (r < 64 ? (int)r : 64) : 1;
}

/* stages [s0, s1) with box filter f. A component cascade (e->has_part)
 * moves the points from its first to its last part point only: the others
 * feed none of its stages (its frame and feature anchors are its points'),
 * and its fit keeps its points alone (ert_comp_fit.c). */
static void ft__ert_stages(const ft_shape_model *m, const ft__ert *e,
                           const ft_image *img, int flip, int s0, int s1, int f,
                           double *shape)
{
    double mean[FT__SM_DIM], delta[FT__SM_DIM];
    float vals[FT__ERT_MAX_FEAT];
    int32_t acc[FT__SM_DIM];
    const int ns = (1 << e->depth) - 1, nl = 1 << e->depth, P = e->n_basis;
    const int n_luma = e->n_feat - e->n_chroma;
    const ft__shape_kernels *K = ft__kern();
    int s, i, k, p0 = 0, p1 = FT__SM_NPTS;
    for (i = 0; i < FT__SM_DIM; i++)
        mean[i] = m->mean[i];
    if (e->has_part) {
        for (p0 = 0; p0 < FT__SM_NPTS - 1 && !e->part[p0]; p0++)
            ;
        for (p1 = FT__SM_NPTS; p1 > p0 + 1 && !e->part[p1 - 1]; p1--)
            ;
    }
    for (s = s0; s < s1; s++) {
        const ft__ert_stage *t = &e->st[s];
        ft__sim T;
        if (t->flags & FT__ERT_RESTART)
            ft__ert_realign(m, shape);
        T = ft__ert_frame(e, mean, shape);
        i = K->ert_sample ? K->ert_sample(img, shape, t->anchor, t->off, n_luma,
                                          T.a, T.b, f, flip, vals)
                          : 0;
        for (; i < e->n_feat; i++) {
            int a = t->anchor[i];
            double ox = t->off[2 * i], oy = t->off[2 * i + 1];
            vals[i] = ft__ert_sample_l(img, i < n_luma ? K->luma3 : NULL,
                                     shape[2 * a] + T.a * ox - T.b * oy,
                                     shape[2 * a + 1] + T.b * ox + T.a * oy, f,
                                     flip);
        }
        memset(acc, 0, sizeof(int32_t) * (size_t)P);
        if (K->ert_leaves) {
            K->ert_leaves(vals, t->fa, t->fb, t->thr, t->leaf, t->n_trees,
                          e->depth, P, acc);
        } else {
            for (k = 0; k < t->n_trees; k++) {
                const uint16_t *fa = t->fa + (size_t)k * ns, *fb = t->fb + (size_t)k * ns;
                const float *thr = t->thr + (size_t)k * ns;
                const int16_t *lf;
                int node = 0, d;
                for (d = 0; d < e->depth; d++)
                    node = 2 * node + 1 + (vals[fa[node]] - vals[fb[node]] > thr[node]);
                lf = t->leaf + ((size_t)k * nl + (size_t)(node - ns)) * (size_t)P;
                for (i = 0; i < P; i++)
                    acc[i] += lf[i];
            }
        }
        memset(delta, 0, sizeof delta);
        if (K->ert_project) {
            /* the rows with a non-zero sum, in order */
            double c[FT__SM_DIM];
            int ks[FT__SM_DIM], nk = 0;
            for (k = 0; k < P; k++)
                if (acc[k] != 0) {
                    c[nk] = (double)acc[k] * t->leaf_scale;
                    ks[nk++] = k;
                }
            K->ert_project(c, ks, nk, t->basis, delta, 2 * p0, 2 * p1);
        } else {
            for (k = 0; k < P; k++) {
                const float *b = t->basis + (size_t)k * FT__SM_DIM;
                double c = (double)acc[k] * t->leaf_scale;
                if (acc[k] == 0)
                    continue;
                for (i = 2 * p0; i < 2 * p1; i++)
                    delta[i] += c * b[i];
            }
        }
        for (i = p0; i < p1; i++) {
            double dx = delta[2 * i], dy = delta[2 * i + 1];
            shape[2 * i] += T.a * dx - T.b * dy;
            shape[2 * i + 1] += T.b * dx + T.a * dy;
        }
    }
}

int ft__ert_filter_for(const ft__ert *e, const ft_shape_model *m,
                       const double *shape)
{
    return ft__ert_filter(m, e, shape);
}

void ft__ert_run_last(const ft_shape_model *m, const ft__ert *e, const ft_image *img,
                      int flip, int n, double *shape)
{
    if (n > e->n_stages)
        n = e->n_stages;
    if (n > 0)
        ft__ert_stages(m, e, img, flip, e->n_stages - n, e->n_stages,
                       ft__ert_filter(m, e, shape), shape);
}

void ft__ert_run(const ft_shape_model *m, const ft__ert *e, const ft_image *img,
                 int flip, int n_stages, double *shape)
{
    if (n_stages > e->n_stages)
        n_stages = e->n_stages;
    ft__ert_stages(m, e, img, flip, 0, n_stages, ft__ert_filter(m, e, shape),
                   shape);
}

/* ---- starts ------------------------------------------------------------- */

void ft__ert_box_start(const ft_shape_model *m, const ft_rect *box, int kind,
                       double angle_deg, double *shape)
{
    const ft__box_prior *pr = NULL;
    double cx, cy, r, bx, by, ca, sa;
    int i;
    for (i = 0; i < m->n_priors; i++)
        if ((int)m->priors[i].kind == kind)
            pr = &m->priors[i];
    if (!pr && m->n_priors > 0)
        pr = &m->priors[0];
    bx = box->x + box->w * 0.5;
    by = box->y + box->h * 0.5;
    if (pr) {
        cx = bx + pr->dx * box->w;
        cy = by + pr->dy * box->h;
        r = pr->scale * box->w;
    } else {
        cx = bx;
        cy = box->y + box->h * 0.55;
        r = 0.35 * box->w;
    }
    ca = cos(angle_deg * 0.017453292519943295);
    sa = sin(angle_deg * 0.017453292519943295);
    for (i = 0; i < FT__SM_NPTS; i++) {
        double x = cx + r * m->mean[2 * i] - bx, y = cy + r * m->mean[2 * i + 1] - by;
        shape[2 * i] = bx + ca * x - sa * y;
        shape[2 * i + 1] = by + sa * x + ca * y;
    }
}

static int ft__cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Run from `start`: the stages before the cascade's last restart once,
 * then the rest from that shape (restarted as the mean in its pose) and
 * from n - 1 copies shifted by shift x its RMS radius (right, left, down,
 * up, ...); with `whole` set, or without a restart, every run is the whole
 * cascade from a shifted start. out = coordinate-wise median of the runs (the mean of
 * the middle two for an even count); runs (n x FT__SM_DIM) keeps every
 * run's result. */
static void ft__ert_multi(const ft_shape_model *m, const ft__ert *e,
                          const ft_image *img, const double *start, int n,
                          double shift, int whole, double *runs, double *out)
{
    static const int dir[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1},
                                  {1, 1}, {-1, -1}, {1, -1}, {-1, 1}};
    double cx = 0, cy = 0, r = 0, col[FT__ERT_MAX_STARTS], base[FT__SM_DIM];
    int i, k, split = 0, f = ft__ert_filter(m, e, start);
    for (k = 1; k < e->n_stages && !whole; k++)
        if (e->st[k].flags & FT__ERT_RESTART)
            split = k;
    memcpy(base, start, sizeof base);
    if (split > 0) {
        ft__ert_stages(m, e, img, 0, 0, split, f, base);
        ft__ert_realign(m, base);
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        cx += base[2 * i] / FT__SM_NPTS;
        cy += base[2 * i + 1] / FT__SM_NPTS;
    }
    for (i = 0; i < FT__SM_NPTS; i++)
        r += ((base[2 * i] - cx) * (base[2 * i] - cx) +
              (base[2 * i + 1] - cy) * (base[2 * i + 1] - cy)) / FT__SM_NPTS;
    r = sqrt(r);
    for (k = 0; k < n; k++) {
        double *s = runs + (size_t)k * FT__SM_DIM;
        double dx = k ? dir[(k - 1) & 7][0] * shift * r : 0;
        double dy = k ? dir[(k - 1) & 7][1] * shift * r : 0;
        for (i = 0; i < FT__SM_NPTS; i++) {
            s[2 * i] = base[2 * i] + dx;
            s[2 * i + 1] = base[2 * i + 1] + dy;
        }
        ft__ert_stages(m, e, img, 0, split, e->n_stages, f, s);
    }
    for (i = 0; i < FT__SM_DIM; i++) {
        for (k = 0; k < n; k++)
            col[k] = runs[(size_t)k * FT__SM_DIM + i];
        if (n > 2)
            qsort(col, (size_t)n, sizeof col[0], ft__cmp_double);
        out[i] = (n & 1) ? col[n / 2] : 0.5 * (col[n / 2 - 1] + col[n / 2]);
    }
}

int ft__ert_wanted(const ft_shape_model *m, const ft_fit_opts *o, int tracking,
                   ft_status *st)
{
    *st = FT_OK;
    if (o->method == FT_FIT_ASM)
        return 0;
    if (!m->ert) {
        if (o->method == FT_FIT_ERT)
            *st = FT_ERR_UNSUPPORTED;
        return 0;
    }
    /* FT_FIT_AUTO: the cascade, re-fitted from the ASM where its mirrored
     * runs disagree (ft__ert_fit_box; held-out training faces:
     * doc/bench-shape-fit.md), from both box kinds (from 300-W boxes the
     * cascade alone is poor, it learned the detector's start, but the
     * re-fits catch that: held-out 0.044 against the ASM's 0.054), and
     * from the previous frame's shape */
    (void)tracking;
    return 1;
}

static void ft__ert_to_lm(const double *s, ft_landmarks *out)
{
    int i;
    for (i = 0; i < FT__SM_NPTS; i++) {
        out->pt[i].x = (float)s[2 * i];
        out->pt[i].y = (float)s[2 * i + 1];
    }
}

/* ---- mirrored fits ------------------------------------------------------ */

void ft__ert_flip(const double *s, int w, int origin, double *o)
{
    int i;
    for (i = 0; i < FT__SM_NPTS; i++) {
        int j = ft_shape_mirror_index(i);
        o[2 * i] = (w - 1 + 2 * origin) - s[2 * j];
        o[2 * i + 1] = s[2 * j + 1];
    }
}

/* One whole cascade run from shape (image coordinates, in place), on the
 * image or (flip) on its mirror image. */
static void ft__ert_run_or(const ft_shape_model *m, const ft__ert *e,
                           const ft_image *img, int flip, double *shape)
{
    double t[FT__SM_DIM];
    if (!flip) {
        ft__ert_run(m, e, img, 0, e->n_stages, shape);
        return;
    }
    ft__ert_flip(shape, img->width, e->origin, t);
    ft__ert_run(m, e, img, 1, e->n_stages, t);
    ft__ert_flip(t, img->width, e->origin, shape);
}

double ft__ert_disagree(const double *a, const double *b)
{
    double s = 0, io = hypot(0.5 * (a[72] + b[72]) - 0.5 * (a[90] + b[90]),
                             0.5 * (a[73] + b[73]) - 0.5 * (a[91] + b[91]));
    int i;
    for (i = 0; i < FT__SM_NPTS; i++)
        s += hypot(a[2 * i] - b[2 * i], a[2 * i + 1] - b[2 * i + 1]);
    s /= FT__SM_NPTS;
    return io > 1e-9 ? s / io : 1e9;
}

/* One pass from start into out: the cascade on the image (n_starts > 1:
 * ft__ert_multi's median of that many runs) and, when mirror, on its
 * mirror image too, averaged; *spread (when mirror) the two runs'
 * ft__ert_disagree, else 0. */
static void ft__ert_pass(const ft_shape_model *m, const ft__ert *e,
                         const ft_image *img, const double *start, int mirror,
                         int n_starts, double shift, double *out, double *spread)
{
    double b[FT__SM_DIM];
    int i;
    if (n_starts > 1) {
        double runs[FT__ERT_MAX_STARTS * FT__SM_DIM];
        ft__ert_multi(m, e, img, start,
                      n_starts < FT__ERT_MAX_STARTS ? n_starts : FT__ERT_MAX_STARTS,
                      shift, 0, runs, out);
    } else {
        memcpy(out, start, sizeof b);
        ft__ert_run_or(m, e, img, 0, out);
    }
    *spread = 0;
    if (!mirror)
        return;
    memcpy(b, start, sizeof b);
    ft__ert_run_or(m, e, img, 1, b);
    *spread = ft__ert_disagree(out, b);
    for (i = 0; i < FT__SM_DIM; i++)
        out[i] = 0.5 * (out[i] + b[i]);
}

void ft__ert_cfg_init(ft__ert_cfg *c)
{
    memset(c, 0, sizeof *c);
    c->passes = FT__ERT_PASSES;
    c->mirror = 1;
    c->n_starts = 1;
    c->asm_passes = 1;
    c->asm_pick = 1;
    c->asm_blend = FT__ERT_ASM_EYES;
    c->asm_blend_mask = 1u << FT_COMP_EYES;
    c->asm_refine_level = -1;
}

/* out := s turned by ang radians and scaled by sc about its mean point,
 * shifted by (dx, dy) x its RMS radius */
static void ft__ert_move(const double *s, double ang, double sc, double dx,
                         double dy, double *out)
{
    double cx = 0, cy = 0, r = 0, ca = cos(ang) * sc, sa = sin(ang) * sc;
    int i;
    for (i = 0; i < FT__SM_NPTS; i++) {
        cx += s[2 * i] / FT__SM_NPTS;
        cy += s[2 * i + 1] / FT__SM_NPTS;
    }
    for (i = 0; i < FT__SM_NPTS; i++)
        r += ((s[2 * i] - cx) * (s[2 * i] - cx) +
              (s[2 * i + 1] - cy) * (s[2 * i + 1] - cy)) / FT__SM_NPTS;
    r = sqrt(r);
    for (i = 0; i < FT__SM_NPTS; i++) {
        double x = s[2 * i] - cx, y = s[2 * i + 1] - cy;
        out[2 * i] = cx + ca * x - sa * y + dx * r;
        out[2 * i + 1] = cy + sa * x + ca * y + dy * r;
    }
}

/* shape := the mean mapped onto shape by their similarity over the points
 * [lo, hi] only (in place) */
static void ft__ert_realign_part(const ft_shape_model *m, double *shape, int lo,
                                 int hi)
{
    double mean[FT__SM_DIM], w[FT__SM_NPTS];
    ft__sim t;
    int i;
    for (i = 0; i < FT__SM_DIM; i++)
        mean[i] = m->mean[i];
    for (i = 0; i < FT__SM_NPTS; i++)
        w[i] = i >= lo && i <= hi;
    t = ft__sim_fit(mean, shape, w, FT__SM_NPTS);
    for (i = 0; i < FT__SM_NPTS; i++)
        ft__sim_apply(&t, mean[2 * i], mean[2 * i + 1], &shape[2 * i],
                      &shape[2 * i + 1]);
}

static double ft__ert_fit_one(const ft_shape_model *m, const ft__ert *e,
                              const ft_image *img, const double *start,
                              const ft__ert_cfg *c, double *out)
{
    static const int rlo[3] = {0, 17, 27}, rhi[3] = {67, 67, 47};
    double cur[FT__SM_DIM], sp = 0;
    int p, passes = c->passes < 1 ? 1 : c->passes;
    int ra = c->realign >= 0 && c->realign < 3 ? c->realign : 0;
    memcpy(cur, start, sizeof cur);
    for (p = 0; p < passes; p++) {
        int last = p == passes - 1;
        int mir = c->mirror >= 2 || (c->mirror == 1 && last);
        ft__ert_pass(m, e, img, cur, mir, last ? c->n_starts : 1, c->start_shift,
                     out, &sp);
        if (!last) {
            memcpy(cur, out, sizeof cur);
            ft__ert_realign_part(m, cur, rlo[ra], rhi[ra]);
        }
    }
    return sp;
}

/* Each component of mask (bit 0 eyes, 1 mouth, 2 brows, 3 nose) again:
 * one pass from the mean placed by the similarity of that component's
 * points alone, its points kept. */
static void ft__ert_refine(const ft_shape_model *m, const ft__ert *e,
                           const ft_image *img, const ft__ert_cfg *c,
                           double *res)
{
    static const int lo[4] = {36, 48, 17, 27}, hi[4] = {47, 67, 26, 35};
    double base[FT__SM_DIM], s[FT__SM_DIM], r[FT__SM_DIM], sp;
    int k, i;
    memcpy(base, res, sizeof base);
    for (k = 0; k < 4; k++) {
        if (!(c->refine & (1 << k)))
            continue;
        memcpy(s, base, sizeof s);
        ft__ert_realign_part(m, s, lo[k], hi[k]);
        ft__ert_pass(m, e, img, s, c->mirror != 0, 1, 0, r, &sp);
        for (i = lo[k]; i <= hi[k]; i++) {
            res[2 * i] = r[2 * i];
            res[2 * i + 1] = r[2 * i + 1];
        }
    }
}

void ft__ert_fit_cfg(const ft_shape_model *m, const ft__ert *e,
                     const ft_image *img, const double *start,
                     const ft__ert_cfg *c, double *out, double *spread)
{
    double sp = ft__ert_fit_one(m, e, img, start, c, out);
    int k;
    if (c->mirror && c->retry > 0 && sp > c->retry) {
        for (k = 0; k < c->n_alt && k < FT__ERT_MAX_ALT; k++) {
            double s2[FT__SM_DIM], r2[FT__SM_DIM], sp2;
            const float *a = c->alt[k];
            ft__ert_move(start, a[0] * 0.017453292519943295, a[1], a[2], a[3], s2);
            sp2 = ft__ert_fit_one(m, e, img, s2, c, r2);
            if (sp2 < sp) {
                sp = sp2;
                memcpy(out, r2, sizeof r2);
            }
        }
    }
    if (c->refine)
        ft__ert_refine(m, e, img, c, out);
    if (spread)
        *spread = sp;
}

/* ft__ert_fit_box_cfg from a given start; *spread0 the cascade's
 * disagreement before any re-fit, *cost the ASM's final match cost when a
 * re-fit ran (1e300 otherwise). */
static ft_status ft__ert_fit_start(const ft_shape_model *m, const ft_image *img,
                                   const ft_rect *box, const ft_point *eyes,
                                   const ft_fit_opts *o, const ft__ert_cfg *c,
                                   double *start, double *out, double *spread,
                                   double *spread0, double *cost)
{
    const ft__ert *e = m->ert;
    double sp;
    int from_box;
    *cost = 1e300;
    ft__ert_fit_cfg(m, e, img, start, c, out, &sp);
    *spread = *spread0 = sp;
    from_box = c->asm_retry > 0 && sp > c->asm_retry;
    if (c->mirror && (from_box || (c->asm_refine > 0 && sp > c->asm_refine))) {
        ft_fit_opts ao = *o;
        ft_landmarks lm;
        ft__ert_cfg c2 = *c;
        double r2[FT__SM_DIM], sp2, cst = 1e300;
        ft_status st;
        int i;
        ao.method = FT_FIT_ASM;
        if (c->asm_unweighted & (from_box ? 2u : 1u))
            ao.use_weights = 0;
        if (c->asm_iters > 0 && c->asm_iters < ao.max_iters)
            ao.max_iters = c->asm_iters;
        if (!from_box) {
            /* the ASM refining the cascade's points */
            ft_landmarks cur;
            for (i = 0; i < FT__SM_NPTS; i++) {
                cur.pt[i].x = (float)out[2 * i];
                cur.pt[i].y = (float)out[2 * i + 1];
            }
            st = ft__asm_fit_from(m, img, &cur, &ao, c->asm_refine_level,
                                  c->asm_refine_global, &lm, &cst);
        } else {
            st = ft__asm_fit_box(m, img, box, eyes, &ao, &lm);
        }
        if (st == FT_ERR_NOMEM)
            return st;
        if (st != FT_OK) /* no ASM fit here (a start too small): the
                            cascade's stands */
            return FT_OK;
        *cost = cst;
        for (i = 0; i < FT__SM_NPTS; i++) {
            start[2 * i] = lm.pt[i].x;
            start[2 * i + 1] = lm.pt[i].y;
        }
        ft__ert_realign(m, start);
        c2.passes = c->asm_passes > 0 ? c->asm_passes : 1;
        c2.retry = 0;
        ft__ert_fit_cfg(m, e, img, start, &c2, r2, &sp2);
        if (c->asm_pick == 2) {
            for (i = 0; i < FT__SM_DIM; i++)
                r2[i] = 0.5 * (r2[i] + out[i]);
            sp2 = 0.5 * (sp + sp2);
        }
        if (c->asm_pick || sp2 < sp) {
            memcpy(out, r2, sizeof r2);
            *spread = sp2;
            if (c->asm_blend > 0)
                for (i = 0; i < FT__SM_NPTS; i++)
                    if (c->asm_blend_mask & (1u << ft_shape_component(i))) {
                        out[2 * i] += c->asm_blend * (lm.pt[i].x - out[2 * i]);
                        out[2 * i + 1] += c->asm_blend * (lm.pt[i].y - out[2 * i + 1]);
                    }
        }
    }
    return FT_OK;
}

ft_status ft__ert_fit_box_cfg(const ft_shape_model *m, const ft_image *img,
                              const ft_rect *box, const ft_point *eyes,
                              const ft_fit_opts *o, const ft__ert_cfg *c,
                              double *out, double *spread)
{
    double start[FT__SM_DIM], box_start[FT__SM_DIM], sp, sp0, cost;
    ft_status st;
    int k;
    ft__ert_box_start(m, box, o->box_kind, o->angle, box_start);
    memcpy(start, box_start, sizeof start);
    st = ft__ert_fit_start(m, img, box, eyes, o, c, start, out, &sp, &sp0, &cost);
    if (st == FT_OK && c->mirror && c->lost > 0 &&
        (c->lost_first ? sp0 : sp) > c->lost && cost < 1e300) {
        /* lost: starts at other scales about the box start, each re-fitted
         * by the ASM, the lowest ASM match cost kept */
        ft__ert_cfg c2 = *c;
        c2.asm_refine = 1e-9f;
        c2.lost = 0;
        for (k = 0; k < c->n_lost && k < 4 && st == FT_OK; k++) {
            double r2[FT__SM_DIM], sp2, sp20, cost2;
            ft__ert_move(box_start, 0, c->lost_scale[k], 0, 0, start);
            st = ft__ert_fit_start(m, img, box, eyes, o, &c2, start, r2, &sp2, &sp20,
                                   &cost2);
            if (st == FT_OK && cost2 < cost) {
                cost = cost2;
                sp = sp2;
                memcpy(out, r2, sizeof r2);
            }
        }
    }
    for (k = 0; st == FT_OK && k < c->comp && m->comp; k++)
        ft__ertc_apply_flags(m, m->comp, img, c->comp_skip, out);
    if (spread)
        *spread = sp;
    return st;
}

ft_status ft__ert_fit_box(const ft_shape_model *m, const ft_image *img,
                          const ft_rect *box, const ft_point *eyes,
                          const ft_fit_opts *o, ft_landmarks *out)
{
    return ft__ert_fit_box_spread(m, img, box, eyes, o, out, NULL);
}

ft_status ft__ert_fit_box_spread(const ft_shape_model *m, const ft_image *img,
                                 const ft_rect *box, const ft_point *eyes,
                                 const ft_fit_opts *o, ft_landmarks *out,
                                 double *spread)
{
    ft__ert_cfg c;
    double res[FT__SM_DIM];
    ft_status st;
    ft__ert_cfg_init(&c);
    c.n_starts = m->ert->n_starts;
    c.start_shift = m->ert->start_shift;
    /* FT_FIT_AUTO: the ASM where the cascade is unsure (FT_FIT_ERT is the
     * cascade alone) */
    if (o->method == FT_FIT_AUTO) {
        static const float scales[] = FT__ERT_LOST_SCALES;
        size_t k;
        c.asm_refine = m->comp ? FT__ERT_COMP_REFINE : FT__ERT_ASM_REFINE;
        if (m->comp)
            c.asm_blend = FT__ERT_COMP_EYES;
        c.asm_refine_level = m->n_levels - 1;
        c.lost = FT__ERT_LOST;
        for (k = 0; k < sizeof scales / sizeof scales[0] && k < 4; k++)
            c.lost_scale[c.n_lost++] = scales[k];
        /* ... and the component cascades refine the kept fit (a model
         * without them: none) */
        c.comp = 1;
    }
    st = ft__ert_fit_box_cfg(m, img, box, eyes, o, &c, res, spread);
    if (st == FT_OK)
        ft__ert_to_lm(res, out);
    return st;
}

/* ---- tracking ----------------------------------------------------------- */

#define FT__TRACK_STARTS 3     /* runs per frame */
#define FT__TRACK_SHIFT 0.08   /* the extra runs' start shift, x RMS radius */
#define FT__TRACK_SPREAD 0.03  /* run spread (x eye-corner distance) at
                                  which the confidence is 0.5 */

/* Mean distance of the runs' points to the result, over the outer eye
 * corner distance of the result. */
static double ft__ert_spread(const double *runs, int n, const double *res)
{
    double s = 0, io = hypot(res[72] - res[90], res[73] - res[91]);
    int k, i;
    for (k = 0; k < n; k++)
        for (i = 0; i < FT__SM_NPTS; i++)
            s += hypot(runs[(size_t)k * FT__SM_DIM + 2 * i] - res[2 * i],
                       runs[(size_t)k * FT__SM_DIM + 2 * i + 1] - res[2 * i + 1]);
    s /= (double)n * FT__SM_NPTS;
    return io > 1e-9 ? s / io : 1e9;
}

static ft_status ft__shape_track_impl(const ft_shape_model *m, const ft_image *img,
                         const ft_landmarks *prev, const ft_fit_opts *opts,
                         ft_landmarks *out, float *confidence)
{
    ft_fit_opts o;
    double p[FT__SM_DIM], mean[FT__SM_DIM], start[FT__SM_DIM], res[FT__SM_DIM];
    double runs[FT__TRACK_STARTS * FT__SM_DIM], spread;
    ft__sim t;
    ft_status st;
    int i;
    if (confidence)
        *confidence = 0;
    if (!m || !img || !prev || !out || ft__image_check(img) != FT_OK)
        return FT_ERR_INVALID_ARG;
    if (opts)
        o = *opts;
    else
        ft_fit_opts_init(&o);
    if (o.method < FT_FIT_AUTO || o.method > FT_FIT_ASM)
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < FT__SM_NPTS; i++) {
        if (!isfinite(prev->pt[i].x) || !isfinite(prev->pt[i].y) ||
            fabsf(prev->pt[i].x) > 1e6f || fabsf(prev->pt[i].y) > 1e6f)
            return FT_ERR_RANGE;
        p[2 * i] = prev->pt[i].x;
        p[2 * i + 1] = prev->pt[i].y;
        mean[2 * i] = m->mean[2 * i];
        mean[2 * i + 1] = m->mean[2 * i + 1];
    }
    if (ft_landmarks_check(prev, img->width, img->height,
                           0.5f * (float)(img->width + img->height)) != FT_OK)
        return FT_ERR_RANGE;
    if (!ft__ert_wanted(m, &o, 1, &st)) {
        if (st != FT_OK)
            return st;
        st = ft_shape_fit_from(m, img, prev, &o, out);
        if (st == FT_OK && confidence) {
            /* no cascade to cross-check: how far the face moved, over its
             * eye-corner distance (a lost face jumps) */
            double mv = 0, io = hypot(p[72] - p[90], p[73] - p[91]);
            for (i = 0; i < FT__SM_NPTS; i++)
                mv += hypot(out->pt[i].x - p[2 * i], out->pt[i].y - p[2 * i + 1]) /
                      FT__SM_NPTS;
            mv = io > 1e-9 ? mv / io : 1e9;
            *confidence = (float)(1.0 / (1.0 + (mv / 0.25) * (mv / 0.25)));
        }
        return st;
    }
    /* the mean in prev's pose: the start distribution the cascade learned */
    t = ft__sim_fit(mean, p, NULL, FT__SM_NPTS);
    for (i = 0; i < FT__SM_NPTS; i++)
        ft__sim_apply(&t, mean[2 * i], mean[2 * i + 1], &start[2 * i],
                      &start[2 * i + 1]);
    ft__ert_multi(m, m->ert, img, start, FT__TRACK_STARTS, FT__TRACK_SHIFT, 1,
                  runs, res);
    spread = ft__ert_spread(runs, FT__TRACK_STARTS, res);
    /* FT_FIT_AUTO: the component cascades refine the kept shape, as after a
     * fit from a box (without them the track followed a closing eye 0.31
     * of the way, the fit 0.42: bench_lids); the confidence stays the
     * cascade runs' agreement */
    if (o.method == FT_FIT_AUTO && m->comp)
        ft__ertc_apply(m, m->comp, img, res);
    ft__ert_to_lm(res, out);
    if (confidence) {
        double q = spread / FT__TRACK_SPREAD;
        *confidence = (float)(1.0 / (1.0 + q * q));
    }
    return FT_OK;
}

ft_status ft_shape_track(const ft_shape_model *m, const ft_image *img,
                         const ft_landmarks *prev, const ft_fit_opts *opts,
                         ft_landmarks *out, float *confidence)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__shape_track_impl(m, img, prev, opts, out, confidence), seq);
}
