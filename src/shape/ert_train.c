/* Training of the regression cascade (Kazemi & Sullivan 2014): gradient
 * boosting of depth-d regression trees on shape-indexed pixel differences,
 * one ensemble per cascade stage. Each training face gives `oversample`
 * starts per orientation (itself and its mirror): the start facetoon's
 * detector gave (when it found the face), and the face's own pose composed
 * with the pose error of another face's detector start (the empirical start
 * distribution), jittered, carrying another face's shape (shape_starts).
 * Half of each stage's feature points lie around the landmarks in a disc
 * that shrinks over the stages (local_frac, as in LBF), the rest anywhere
 * on the face. The residuals are weighted by the component weights
 * (eyes > brows > contour > mouth, nose) and expressed in the stage's
 * principal basis of the weighted residuals (n_basis of the 136
 * coordinates): the trees regress those coefficients, so the weights act
 * on the split choice and on the basis. Every split is chosen on all the
 * samples of its node. Optionally (n_aug) synthetic variants of each face
 * (warped with its points, relit, blurred, noised: ft__aug_render) add
 * their own starts, and (leaf_reg) the leaves and split scores are
 * regularised by the node's sample count. Deterministic for a seed: one
 * random stream (the variants: one per variant, from the seed and its
 * index), and the threads only split sums over samples, which are added in
 * a fixed order. doc/bench-shape.md measures each choice on held-out
 * faces. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/parallel.h"
#include "shape/lapack.h"

#include "ert_internal.h"
#include "kernels.h"

void ft__ert_train_opts_init(ft__ert_train_opts *o)
{
    memset(o, 0, sizeof *o);
    o->n_stages = 10;
    o->n_trees = 500;
    o->depth = 4;
    o->n_feat = 400;
    o->n_basis = 40;
    o->n_cand = 20;
    o->oversample = 20;
    o->shrink = 0.1f;
    o->lambda = 0.3f;
    o->mirror = 1;
    o->use_weights = 1;
    o->local_frac = 0.5f;
    o->local_r0 = 0.6;
    o->local_r1 = 0.15;
    o->shape_starts = 1;
    o->seed = 1;
    o->threads = 2;
    o->radius_px = 40.0f;
    o->aug_oversample = 5;
    o->aug_amount = 1.0f;
}

/* training's feature values: grey x FT__ERT_VQ in int16 */
#define FT__ERT_VQ 64

/* the split of a node is chosen on at most this many of its samples (all:
 * a cap of 6000 was 0.0017 NME worse on the held-out split, at a third of
 * the training time; doc/bench-shape.md) */
#define FT__ERT_SPLIT_SAMPLES (1 << 30)

/* ---- samples ------------------------------------------------------------ */

typedef ft__ert_start ft__sample;

static void ft__mean_d(const ft_shape_model *m, double *mean)
{
    int i;
    for (i = 0; i < FT__SM_DIM; i++)
        mean[i] = m->mean[i];
}

static void ft__apply_shape(const ft__sim *t, const double *src, double *dst)
{
    int i;
    for (i = 0; i < FT__SM_NPTS; i++)
        ft__sim_apply(t, src[2 * i], src[2 * i + 1], &dst[2 * i], &dst[2 * i + 1]);
}

/* ---- threads ------------------------------------------------------------ */

typedef struct ft__job ft__job;
typedef void (*ft__job_fn)(ft__job *j);

typedef struct ft__tctx ft__tctx;

struct ft__job {
    ft__tctx *c;
    int lo, hi;        /* range of the work items */
    double *acc;       /* per-thread sums */
    int *cnt;
    double mx;         /* the stage's largest |coefficient| over the range */
    ft__job_fn fn;
};

struct ft__tctx {
    const ft_shape_model *m;
    const ft__ert *e;
    const ft__ert_face *faces;
    ft__sample *smp;
    int n, F, P, nc;
    const ft__ert_stage *stage;
    int16_t *vals;     /* n x F grey values x FT__ERT_VQ (fixed point: half
                          the memory the split sums stream through) */
    float *targ;       /* n x P */
    int *idx;          /* samples ordered by node */
    int *eval;         /* the samples that choose the level's splits */
    int *node;         /* node of each sample (within the level) */
    /* the level's candidates: n_nodes x nc */
    int n_nodes;
    uint16_t *cu, *cv;
    int *ct;           /* thresholds, FT__ERT_VQ units */
    /* the level's nodes: their ranges in eval and idx, target sums, the
     * chosen splits; the samples' sides */
    int elo[256], ehi[256], lo[256], hi[256];
    double *tot;       /* 256 x P */
    int sfa[128], sfb[128], sthr[128];
    uint8_t *right;    /* n: idx[q] goes right */
    /* the leaves: the tree's leaf table, the stage's scale, the shrinkage */
    int16_t *leaf;
    float leaf_scale;
    double shrink, leaf_reg;
    int n_tot_parts;   /* coefficient parts per node of the sums */
    /* the stage's residuals, basis, coefficients (ft__job_residuals ...) */
    const double *sw, *mean;
    double *rw, *coef0;
    const double *U;
    int step;          /* the basis's second moments: every step-th sample */
    double *C;
    ft__ert_stage *sg;
    /* the stage's split pair prior: exp(-distance / lambda) of features
     * u, v at pprior[u F + v] */
    double *pprior;
    double lambda;
};

static void ft__job_task(void *ctx, int t)
{
    ft__job *jobs = ctx;
    jobs[t].fn(&jobs[t]);
}

/* Run fn over [0, n) in `threads` contiguous parts on the library's
 * parallel-for (the parts, hence the results, depend only on `threads`). */
static void ft__parallel(ft__tctx *c, ft__job_fn fn, int n, int threads,
                         ft__job *jobs)
{
    int t;
    if (threads < 1)
        threads = 1;
    if (threads > 8)
        threads = 8;
    for (t = 0; t < threads; t++) {
        jobs[t].c = c;
        jobs[t].fn = fn;
        jobs[t].lo = (int)((long long)n * t / threads);
        jobs[t].hi = (int)((long long)n * (t + 1) / threads);
    }
    ft__parallel_for(threads, threads, ft__job_task, jobs);
}

/* feature values of samples lo..hi */
static void ft__job_values(ft__job *j)
{
    ft__tctx *c = j->c;
    double mean[FT__SM_DIM];
    int s, i;
    ft__mean_d(c->m, mean);
    for (s = j->lo; s < j->hi; s++) {
        const ft__sample *S = &c->smp[s];
        const ft_image *img = c->faces[S->face].grey;
        ft__sim T = ft__ert_frame(c->e, mean, S->cur);
        const ft_image *cimg = c->faces[S->face].chroma;
        const int n_luma = c->F - c->e->n_chroma;
        int16_t *v = c->vals + (size_t)s * c->F;
        for (i = 0; i < c->F; i++) {
            int a = c->stage->anchor[i];
            double ox = c->stage->off[2 * i], oy = c->stage->off[2 * i + 1];
            double x = S->cur[2 * a] + T.a * ox - T.b * oy;
            double y = S->cur[2 * a + 1] + T.b * ox + T.a * oy;
            /* the chroma points read the face's plane (none: a grey photo,
             * 128 as ft__ert_sample_chroma reads it) */
            float g = i < n_luma ? ft__ert_sample(img, x, y, S->f, S->flip)
                      : cimg     ? ft__ert_sample(cimg, x, y, S->f, S->flip)
                                 : 128.0f;
            v[i] = (int16_t)lrintf(g * FT__ERT_VQ); /* 0..255 x 64 */
        }
    }
}

/* a memory read hint where the compiler has one (the training's hot loops
 * read rows of megabyte tables far apart) */
#if defined(__GNUC__) || defined(__clang__)
#define FT__PREFETCH(p) __builtin_prefetch(p)
#else
#define FT__PREFETCH(p) ((void)(p))
#endif

/* the feature values and targets of sample eval[q] (q < hi) towards the
 * cache: the split sums read them a block later, rows far apart */
static inline void ft__prefetch_sample(const ft__tctx *c, int q, int hi)
{
    if (q < hi) {
        int s = c->eval[q];
        const char *r = (const char *)(c->vals + (size_t)s * c->F);
        const char *t = (const char *)(c->targ + (size_t)s * c->P);
        size_t b, nv = sizeof(int16_t) * (size_t)c->F, nt = sizeof(float) * (size_t)c->P;
        for (b = 0; b < nv; b += 64)
            FT__PREFETCH(r + b);
        FT__PREFETCH(r + nv - 1);
        for (b = 0; b < nt; b += 64)
            FT__PREFETCH(t + b);
        FT__PREFETCH(t + nt - 1);
    }
}

/* right-side sums of every candidate of every node, over eval[lo..hi):
 * blocks of consecutive samples of one node (eval is ordered by node), a
 * candidate at a time (ft__ert_split_add: each sum gets the same adds in
 * the same order as sample by sample) */
static void ft__job_split_sums(ft__job *j)
{
    ft__tctx *c = j->c;
    const int P = c->P, nc = c->nc, F = c->F;
    const ft__shape_kernels *K = ft__kern();
    double tb[FT__ERT_SPLIT_BLOCK * FT__SM_DIM]; /* the block's targets in double */
    ptrdiff_t offs[FT__ERT_SPLIT_BLOCK];
    int q, p, b, nb;
    memset(j->acc, 0, sizeof(double) * (size_t)c->n_nodes * nc * P);
    memset(j->cnt, 0, sizeof(int) * (size_t)c->n_nodes * nc);
    for (q = j->lo; q < j->hi; q += nb) {
        int nd = c->node[c->eval[q]];
        for (nb = 0; nb < FT__ERT_SPLIT_BLOCK && q + nb < j->hi; nb++) {
            int s = c->eval[q + nb];
            const float *tf = c->targ + (size_t)s * P;
            if (c->node[s] != nd)
                break;
            offs[nb] = (ptrdiff_t)s * F;
            ft__prefetch_sample(c, q + nb + FT__ERT_SPLIT_BLOCK, j->hi);
            for (p = 0; p < P; p++)
                tb[nb * P + p] = tf[p];
        }
        b = nd * nc;
        (K->ert_split_add ? K->ert_split_add : ft__ert_split_add)(
            c->vals, offs, tb, nb, P, c->cu + b, c->cv + b, c->ct + b, nc,
            j->acc + (size_t)b * P, j->cnt + b);
    }
}

/* The level's target sums over eval of node task / n_tot_parts, its part
 * task % n_tot_parts of the coefficients: each sum in the samples' order,
 * as one loop over the node would make it. */
static void ft__task_tot(void *ctx, int task)
{
    ft__tctx *c = ctx;
    const int P = c->P, nd = task / c->n_tot_parts, part = task % c->n_tot_parts;
    const int p0 = P * part / c->n_tot_parts, p1 = P * (part + 1) / c->n_tot_parts;
    double *tot = c->tot + (size_t)nd * P;
    int q, p;
    for (p = p0; p < p1; p++)
        tot[p] = 0;
    for (q = c->elo[nd]; q < c->ehi[nd]; q++) {
        const float *tg = c->targ + (size_t)c->eval[q] * P;
        if (q + 8 < c->ehi[nd]) {
            const float *tn = c->targ + (size_t)c->eval[q + 8] * P;
            FT__PREFETCH(tn + p0);
            FT__PREFETCH(tn + p1 - 1);
        }
        for (p = p0; p < p1; p++)
            tot[p] += tg[p];
    }
}

/* the sides of idx[lo..hi) on their nodes' chosen splits */
static void ft__job_sides(ft__job *j)
{
    ft__tctx *c = j->c;
    int q;
    for (q = j->lo; q < j->hi; q++) {
        int sm = c->idx[q], nd = c->node[sm];
        const int16_t *vv = c->vals + (size_t)sm * c->F;
        if (q + 8 < j->hi) {
            int s8 = c->idx[q + 8], n8 = c->node[s8];
            const int16_t *v8 = c->vals + (size_t)s8 * c->F;
            FT__PREFETCH(v8 + c->sfa[n8]);
            FT__PREFETCH(v8 + c->sfb[n8]);
        }
        c->right[q] = vv[c->sfa[nd]] - vv[c->sfb[nd]] > c->sthr[nd];
    }
}

/* Leaf `task`: its shrunk mean, quantised, and its samples' targets lose
 * it. */
static void ft__task_leaf(void *ctx, int task)
{
    ft__tctx *c = ctx;
    const int P = c->P;
    double sum[FT__SM_DIM];
    int16_t *lf = c->leaf + (size_t)task * P;
    int cntl = c->hi[task] - c->lo[task], q, p;
    const double lreg = c->leaf_reg;
    memset(sum, 0, sizeof(double) * (size_t)P);
    for (q = c->lo[task]; q < c->hi[task]; q++) {
        const float *tg = c->targ + (size_t)c->idx[q] * P;
        for (p = 0; p < P; p++)
            sum[p] += tg[p];
    }
    for (p = 0; p < P; p++) {
        double v = lreg > 0 ? c->shrink * sum[p] / (cntl + lreg) / c->leaf_scale
                   : cntl ? c->shrink * sum[p] / cntl / c->leaf_scale
                          : 0;
        long iv = lround(v);
        if (iv > 32767) iv = 32767;
        if (iv < -32767) iv = -32767;
        lf[p] = (int16_t)iv;
    }
    for (q = c->lo[task]; q < c->hi[task]; q++) {
        float *tg = c->targ + (size_t)c->idx[q] * P;
        for (p = 0; p < P; p++)
            tg[p] -= (float)(lf[p] * (double)c->leaf_scale);
    }
}

/* ---- one stage ---------------------------------------------------------- */

/* Rows [i0, i1) of the second-moment matrix of every step-th residual
 * (upper triangle), each entry summed over the samples in order. */
static void ft__moment_rows(ft__tctx *c, int i0, int i1)
{
    int s, i, j;
    for (s = 0; s < c->n; s += c->step) {
        const double *r = c->rw + (size_t)s * FT__SM_DIM;
        for (i = i0; i < i1; i++) {
            double ri = r[i];
            double *row = c->C + (size_t)i * FT__SM_DIM;
            for (j = i; j < FT__SM_DIM; j++)
                row[j] += ri * r[j];
        }
    }
}

/* task t of FT__MOMENT_TASKS: rows of about equal triangle areas */
#define FT__MOMENT_TASKS 4
static int ft__moment_row(int t)
{
    /* rows [0, i) hold 136 i - i (i - 1) / 2 entries: the first i with at
     * least t / tasks of the triangle */
    double all = FT__SM_DIM * (FT__SM_DIM + 1) / 2.0;
    int i = 0;
    while (i < FT__SM_DIM &&
           FT__SM_DIM * (double)i - i * (i - 1) / 2.0 < all * t / FT__MOMENT_TASKS)
        i++;
    return i;
}

static void ft__task_moments(void *ctx, int t)
{
    ft__moment_rows(ctx, ft__moment_row(t), ft__moment_row(t + 1));
}

/* Principal basis of the weighted residuals c->rw: the n_basis leading
 * eigenvectors of their second-moment matrix (over at most 20000
 * samples), as columns of U (FT__SM_DIM x P, column-major by k). */
static ft_status ft__stage_basis(ft__tctx *c, int P, int threads, double *U)
{
    double *C = ft__calloc((size_t)FT__SM_DIM * FT__SM_DIM, sizeof(double));
    double ev[FT__SM_DIM];
    int n = c->n, i, j, k;
    lapack_int info;
    if (!C)
        return FT_ERR_NOMEM;
    c->step = n > 20000 ? (n + 19999) / 20000 : 1;
    c->C = C;
    ft__parallel_for(FT__MOMENT_TASKS, threads, ft__task_moments, c);
    c->C = NULL;
    for (i = 0; i < FT__SM_DIM; i++)
        for (j = 0; j < i; j++)
            C[(size_t)i * FT__SM_DIM + j] = C[(size_t)j * FT__SM_DIM + i];
    info = LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', FT__SM_DIM, C, FT__SM_DIM, ev);
    if (info != 0) {
        ft__free(C);
        return FT_ERR_INTERNAL;
    }
    /* ascending eigenvalues: the leading ones are the last columns; a
     * fixed sign (largest |component| positive) for reproducibility */
    for (k = 0; k < P; k++) {
        int col = FT__SM_DIM - 1 - k, big = 0;
        double sg;
        for (i = 1; i < FT__SM_DIM; i++)
            if (fabs(C[(size_t)i * FT__SM_DIM + col]) >
                fabs(C[(size_t)big * FT__SM_DIM + col]))
                big = i;
        sg = C[(size_t)big * FT__SM_DIM + col] < 0 ? -1 : 1;
        for (i = 0; i < FT__SM_DIM; i++)
            U[(size_t)k * FT__SM_DIM + i] = sg * C[(size_t)i * FT__SM_DIM + col];
    }
    ft__free(C);
    return FT_OK;
}

/* weighted residuals of samples lo..hi in the mean frame */
static void ft__job_residuals(ft__job *j)
{
    ft__tctx *c = j->c;
    int s, i;
    for (s = j->lo; s < j->hi; s++) {
        ft__sample *S = &c->smp[s];
        ft__sim Tm = ft__ert_frame(c->e, c->mean, S->cur);
        double q = Tm.a * Tm.a + Tm.b * Tm.b;
        double *r = c->rw + (size_t)s * FT__SM_DIM;
        for (i = 0; i < FT__SM_NPTS; i++) {
            double dx = S->gt[2 * i] - S->cur[2 * i];
            double dy = S->gt[2 * i + 1] - S->cur[2 * i + 1];
            r[2 * i] = c->sw[i] * (Tm.a * dx + Tm.b * dy) / q;
            r[2 * i + 1] = c->sw[i] * (-Tm.b * dx + Tm.a * dy) / q;
        }
    }
}

/* the residuals of samples lo..hi in the basis: the targets; their
 * largest |coefficient| in j->mx */
static void ft__job_project(ft__job *j)
{
    ft__tctx *c = j->c;
    const int P = c->P;
    double cmax = 0;
    int s, k, i;
    for (s = j->lo; s < j->hi; s++) {
        const double *r = c->rw + (size_t)s * FT__SM_DIM;
        for (k = 0; k < P; k++) {
            const double *u = c->U + (size_t)k * FT__SM_DIM;
            double v = 0;
            for (i = 0; i < FT__SM_DIM; i++)
                v += u[i] * r[i];
            c->coef0[(size_t)s * P + k] = v;
            c->targ[(size_t)s * P + k] = (float)v;
            if (fabs(v) > cmax)
                cmax = fabs(v);
        }
    }
    j->mx = cmax;
}

/* move starts lo..hi by what the stage predicts (the same sums the fit
 * makes, up to float rounding) */
static void ft__job_move(ft__job *j)
{
    ft__tctx *c = j->c;
    const int P = c->P;
    int s, k, i;
    for (s = j->lo; s < j->hi; s++) {
        ft__sample *S = &c->smp[s];
        ft__sim Tm = ft__ert_frame(c->e, c->mean, S->cur);
        double delta[FT__SM_DIM];
        memset(delta, 0, sizeof delta);
        for (k = 0; k < P; k++) {
            double v = c->coef0[(size_t)s * P + k] - c->targ[(size_t)s * P + k];
            const float *b = c->sg->basis + (size_t)k * FT__SM_DIM;
            for (i = 0; i < FT__SM_DIM; i++)
                delta[i] += v * b[i];
        }
        for (i = 0; i < FT__SM_NPTS; i++) {
            double dx = delta[2 * i], dy = delta[2 * i + 1];
            S->cur[2 * i] += Tm.a * dx - Tm.b * dy;
            S->cur[2 * i + 1] += Tm.b * dx + Tm.a * dy;
        }
    }
}

typedef struct ft__trainer {
    const ft_shape_model *m;
    const ft__ert_train_opts *o;
    ft__ert *e;
    ft__tctx c;
    ft__job jobs[8];
    double *acc_all;   /* threads x nodes x nc x P */
    int *cnt_all;
    double sw[FT__SM_NPTS]; /* sqrt of the point weights */
    double mean[FT__SM_DIM];
    float mbox[4];     /* mean shape's bounding box, padded */
    ft__rng rng;
} ft__trainer;

/* Feature points [i0, i1) of stage stg: the first local_frac of them
 * around the landmarks (as in LBF: landmark i mod 68, uniform in a disc
 * whose radius shrinks from local_r0 on stage 0 to local_r1 on the last
 * stage, mean units), the rest uniform in the mean shape's padded bounding
 * box, anchored to the nearest landmark (Kazemi & Sullivan). */
static void ft__stage_feature_range(ft__trainer *T, ft__ert_stage *st, int stg,
                                    int i0, int i1)
{
    const ft_shape_model *m = T->m;
    const ft__ert_train_opts *o = T->o;
    int i, k, n_local = i0 + (int)(o->local_frac * (i1 - i0)), np = 0;
    int pl[FT__SM_NPTS];
    double rs = o->local_r0;
    for (k = 0; k < FT__SM_NPTS; k++)
        if (!o->part || o->part[k])
            pl[np++] = k;
    if (T->e->n_stages > 1)
        rs = o->local_r0 * pow(o->local_r1 / o->local_r0,
                               (double)stg / (T->e->n_stages - 1));
    for (i = i0; i < n_local; i++) {
        double rr = rs * sqrt(ft__rng_uniform(&T->rng));
        double th = 6.283185307179586 * ft__rng_uniform(&T->rng);
        st->anchor[i] = (uint8_t)pl[(i - i0) % np];
        st->off[2 * i] = (float)(rr * cos(th));
        st->off[2 * i + 1] = (float)(rr * sin(th));
    }
    for (i = n_local; i < i1; i++) {
        double x = T->mbox[0] + ft__rng_uniform(&T->rng) * (T->mbox[2] - T->mbox[0]);
        double y = T->mbox[1] + ft__rng_uniform(&T->rng) * (T->mbox[3] - T->mbox[1]);
        int best = pl[0];
        double bd = 1e30;
        for (k = 0; k < np; k++) {
            int q = pl[k];
            double d = (x - m->mean[2 * q]) * (x - m->mean[2 * q]) +
                       (y - m->mean[2 * q + 1]) * (y - m->mean[2 * q + 1]);
            if (d < bd) {
                bd = d;
                best = q;
            }
        }
        st->anchor[i] = (uint8_t)best;
        st->off[2 * i] = (float)(x - m->mean[2 * best]);
        st->off[2 * i + 1] = (float)(y - m->mean[2 * best + 1]);
    }
}

/* Feature points of stage stg: the luma's, then the chroma's, each laid
 * out alike */
static void ft__stage_features(ft__trainer *T, ft__ert_stage *st, int stg)
{
    int n_luma = T->e->n_feat - T->e->n_chroma;
    ft__stage_feature_range(T, st, stg, 0, n_luma);
    if (T->e->n_chroma)
        ft__stage_feature_range(T, st, stg, n_luma, T->e->n_feat);
}

/* mean-frame position of feature i of a stage */
static void ft__feat_pos(const ft_shape_model *m, const ft__ert_stage *st, int i,
                         double *x, double *y)
{
    *x = m->mean[2 * st->anchor[i]] + st->off[2 * i];
    *y = m->mean[2 * st->anchor[i] + 1] + st->off[2 * i + 1];
}

/* row u = task of the stage's split pair prior */
static void ft__task_prior(void *ctx, int u)
{
    ft__tctx *c = ctx;
    double ux, uy, vx, vy;
    int v, n_luma = c->F - c->e->n_chroma;
    ft__feat_pos(c->m, c->stage, u, &ux, &uy);
    for (v = 0; v < c->F; v++) {
        ft__feat_pos(c->m, c->stage, v, &vx, &vy);
        /* a pair reads one plane: a luma less a chroma means nothing */
        c->pprior[(size_t)u * c->F + v] =
            (u < n_luma) == (v < n_luma) ? exp(-hypot(ux - vx, uy - vy) / c->lambda) : 0;
    }
}

/* One tree of stage st (tree index k) on the current targets. Serial: the
 * random draws and the choice of the splits; on the threads, each with the
 * sums in the order a single loop makes them: the split sums (samples in
 * contiguous parts, added in order), the nodes' target sums (a node and
 * part of the coefficients per task), the samples' sides, the leaves (a
 * leaf per task). */
static void ft__grow_tree(ft__trainer *T, ft__ert_stage *st, int k)
{
    ft__tctx *c = &T->c;
    const ft__ert *e = T->e;
    const int P = c->P, nc = c->nc, n = c->n, depth = e->depth;
    const int ns = (1 << depth) - 1, nl = 1 << depth;
    const double lreg = T->o->leaf_reg;
    const int threads = T->o->threads;
    int *lo = c->lo, *hi = c->hi; /* node ranges in idx at the current level */
    int *elo = c->elo, *ehi = c->ehi; /* ... in eval */
    int d, nd, q, t, cand, s, thr;
    lo[0] = 0;
    hi[0] = n;
    for (s = 0; s < n; s++)
        c->node[c->idx[s]] = 0;
    for (d = 0; d < depth; d++) {
        int nn = 1 << d, first = nn - 1;
        c->n_nodes = nn;
        /* candidates */
        for (nd = 0; nd < nn; nd++)
            for (cand = 0; cand < nc; cand++) {
                int u = 0, v = 0, tries;
                size_t ci = (size_t)nd * nc + cand;
                for (tries = 0; tries < 1000; tries++) {
                    u = ft__rng_int(&T->rng, e->n_feat);
                    v = ft__rng_int(&T->rng, e->n_feat);
                    if (u == v)
                        continue;
                    if (ft__rng_uniform(&T->rng) < c->pprior[(size_t)u * c->F + v])
                        break;
                }
                c->cu[ci] = (uint16_t)u;
                c->cv[ci] = (uint16_t)v;
                if (hi[nd] > lo[nd]) {
                    int smp = c->idx[lo[nd] + ft__rng_int(&T->rng, hi[nd] - lo[nd])];
                    const int16_t *vv = c->vals + (size_t)smp * c->F;
                    c->ct[ci] = vv[u] - vv[v];
                } else {
                    c->ct[ci] = 0;
                }
            }
        /* sums, over at most FT__ERT_SPLIT_SAMPLES evenly spread samples of
         * each node */
        {
            int ne = 0;
            for (nd = 0; nd < nn; nd++) {
                int cntn = hi[nd] - lo[nd];
                int stride = cntn > FT__ERT_SPLIT_SAMPLES
                                 ? (cntn + FT__ERT_SPLIT_SAMPLES - 1) / FT__ERT_SPLIT_SAMPLES
                                 : 1;
                elo[nd] = ne;
                for (q = lo[nd]; q < hi[nd]; q += stride)
                    c->eval[ne++] = c->idx[q];
                ehi[nd] = ne;
            }
            for (t = 0; t < threads; t++) {
                T->jobs[t].acc = T->acc_all + (size_t)t * 256 * nc * P;
                T->jobs[t].cnt = T->cnt_all + (size_t)t * 256 * nc;
            }
            ft__parallel(c, ft__job_split_sums, ne, threads, T->jobs);
        }
        for (t = 1; t < threads; t++) {
            for (q = 0; q < nn * nc * P; q++)
                T->jobs[0].acc[q] += T->jobs[t].acc[q];
            for (q = 0; q < nn * nc; q++)
                T->jobs[0].cnt[q] += T->jobs[t].cnt[q];
        }
        /* the nodes' target sums: with fewer nodes than threads, parts of
         * the coefficients too */
        c->n_tot_parts = nn >= threads ? 1 : (threads + nn - 1) / nn;
        if (c->n_tot_parts > P)
            c->n_tot_parts = P;
        ft__parallel_for(nn * c->n_tot_parts, threads, ft__task_tot, c);
        /* pick the best split of each node */
        for (nd = 0; nd < nn; nd++) {
            const double *tot = c->tot + (size_t)nd * P;
            double bestv = -1;
            int bc = -1, ntot = ehi[nd] - elo[nd], p;
            size_t si = (size_t)k * ns + first + nd;
            for (cand = 0; cand < nc && ntot > 0; cand++) {
                const double *R = T->jobs[0].acc + ((size_t)nd * nc + cand) * P;
                int nr = T->jobs[0].cnt[nd * nc + cand], nlft = ntot - nr;
                double sr = 0, sl = 0, score;
                for (p = 0; p < P; p++) {
                    sr += R[p] * R[p];
                    sl += (tot[p] - R[p]) * (tot[p] - R[p]);
                }
                if (lreg > 0)
                    score = sr / (nr + lreg) + sl / (nlft + lreg);
                else
                    score = (nr ? sr / nr : 0) + (nlft ? sl / nlft : 0);
                if (score > bestv) {
                    bestv = score;
                    bc = cand;
                }
            }
            if (bc < 0) {
                st->fa[si] = 0;
                st->fb[si] = 0;
                thr = 0;
            } else {
                size_t ci = (size_t)nd * nc + bc;
                st->fa[si] = c->cu[ci];
                st->fb[si] = c->cv[ci];
                thr = c->ct[ci];
            }
            st->thr[si] = (float)thr / FT__ERT_VQ;
            c->sfa[nd] = st->fa[si];
            c->sfb[nd] = st->fb[si];
            c->sthr[nd] = thr;
        }
        /* the samples' sides (threads), then the stable partition of each
         * node's range: left then right */
        ft__parallel(c, ft__job_sides, n, threads, T->jobs);
        for (nd = 0; nd < nn; nd++) {
            int *right = c->node + n; /* scratch after node[] */
            int b = 0, w = lo[nd];
            for (q = lo[nd]; q < hi[nd]; q++) { /* (w <= q: no branch) */
                int sm = c->idx[q], r = c->right[q];
                right[b] = sm;
                c->idx[w] = sm;
                b += r;
                w += 1 - r;
            }
            memcpy(c->idx + w, right, sizeof(int) * (size_t)b);
            /* children ranges, stored after this level's (processed in
             * order, so write into a second array) */
            lo[nn + 2 * nd] = lo[nd];
            hi[nn + 2 * nd] = w;
            lo[nn + 2 * nd + 1] = w;
            hi[nn + 2 * nd + 1] = hi[nd];
        }
        for (nd = 0; nd < 2 * nn; nd++) {
            lo[nd] = lo[nn + nd];
            hi[nd] = hi[nn + nd];
            for (q = lo[nd]; q < hi[nd]; q++)
                c->node[c->idx[q]] = nd;
        }
    }
    /* leaves: shrunk means, quantised; the targets lose what the tree says */
    c->leaf = st->leaf + (size_t)k * nl * P;
    c->leaf_scale = st->leaf_scale;
    c->shrink = T->o->shrink;
    c->leaf_reg = lreg;
    ft__parallel_for(nl, threads, ft__task_leaf, c);
}

/* ---- synthetic variants of the training faces --------------------------- */

/* A variant's canvas: a square of this many of the face's RMS radii (the
 * feature points and the sampled starts stay inside; beyond, the samples
 * repeat the border as on a photo's edge). */
#define FT__AUG_CANVAS 4.6

/* The random amounts, each scaled by aug_amount: an affine map (turn,
 * scale, a stretch along the face's axes, shift in the canvas) of the face
 * and its points, then on the grey values [1 2 1] blur passes, a light
 * gradient across the face, gamma, contrast and brightness, sensor noise. */
typedef struct ft__aug_params {
    double rot;      /* degrees, uniform in +-rot */
    double scale;    /* log scale, uniform in +-scale */
    double aspect;   /* log width / height ratio, gaussian sd */
    double shift;    /* face centre in the canvas, uniform in +-shift RMS radii */
    double blur;     /* probability of each of two blur passes */
    double light;    /* log gain per RMS radius along a random direction, sd */
    double gamma;    /* log gamma, sd */
    double contrast; /* log contrast about the canvas mean, sd */
    double bright;   /* grey levels, sd */
    double noise;    /* noise sd uniform in [0, noise] grey levels */
} ft__aug_params;

static const ft__aug_params ft__aug_params_def = {
    15.0, 0.10, 0.05, 0.10, 0.35, 0.20, 0.25, 0.20, 10.0, 5.0,
};

/* [1 2 1] / 4 along rows then columns, edges repeated */
static void ft__aug_blur(float *v, float *tmp, int w, int h)
{
    int x, y;
    for (y = 0; y < h; y++) {
        const float *r = v + (size_t)y * w;
        float *o = tmp + (size_t)y * w;
        for (x = 0; x < w; x++)
            o[x] = 0.25f * (r[x > 0 ? x - 1 : 0] + 2 * r[x] + r[x + 1 < w ? x + 1 : x]);
    }
    for (y = 0; y < h; y++) {
        const float *a = tmp + (size_t)(y > 0 ? y - 1 : 0) * w;
        const float *b = tmp + (size_t)y * w;
        const float *c = tmp + (size_t)(y + 1 < h ? y + 1 : y) * w;
        float *o = v + (size_t)y * w;
        for (x = 0; x < w; x++)
            o[x] = 0.25f * (a[x] + 2 * b[x] + c[x]);
    }
}

/* v (W x W) := the plane src sampled through the variant's map: pixel
 * (x, y) reads src at G.t + Ai (x - ox, y - oy) */
static void ft__aug_warp(const ft_image *src, const ft__sim *G, const double *Ai,
                         double ox, double oy, int W, float *v)
{
    int x, y;
    for (y = 0; y < W; y++)
        for (x = 0; x < W; x++) {
            double dx = x - ox, dy = y - oy;
            v[(size_t)y * W + x] =
                ft__ert_sample(src, G->tx + Ai[0] * dx + Ai[1] * dy,
                               G->ty + Ai[2] * dx + Ai[3] * dy, 1, 0);
        }
}

/* One variant of src (grey image, points) into dst, drawn from *r. */
static ft_status ft__aug_render(const ft__ert_face *src, const double *mean,
                                double amount, int origin, ft__rng *r,
                                ft__ert_face *dst)
{
    const ft__aug_params *P = &ft__aug_params_def;
    ft__sim G = ft__sim_fit(mean, src->gt, NULL, FT__SM_NPTS);
    double R = hypot(G.a, G.b), phi = atan2(G.b, G.a);
    double th = amount * P->rot * (2 * ft__rng_uniform(r) - 1) * 3.141592653589793 / 180;
    double ls = amount * P->scale * (2 * ft__rng_uniform(r) - 1);
    double la = amount * P->aspect * ft__rng_gauss(r);
    double sx = exp(ls + 0.5 * la), sy = exp(ls - 0.5 * la), Ro, A[4], Ai[4], det;
    double cp = cos(phi), sp = sin(phi), ct = cos(th), st = sin(th), ox, oy, ux, uy;
    double gain, gam, con, bri, nsd, mv = 0;
    float *v = NULL, *tmp = NULL;
    int W, x, y, i, pass, blurred[2];
    ft_status s;
    /* A = turn(th) . turn(phi) . diag(sx, sy) . turn(-phi) */
    {
        double m00 = cp * cp * sx + sp * sp * sy, m01 = cp * sp * (sx - sy);
        double m11 = sp * sp * sx + cp * cp * sy;
        A[0] = ct * m00 - st * m01;
        A[1] = ct * m01 - st * m11;
        A[2] = st * m00 + ct * m01;
        A[3] = st * m01 + ct * m11;
    }
    det = A[0] * A[3] - A[1] * A[2];
    Ai[0] = A[3] / det;
    Ai[1] = -A[1] / det;
    Ai[2] = -A[2] / det;
    Ai[3] = A[0] / det;
    Ro = R * exp(ls);
    W = (int)ceil(FT__AUG_CANVAS * Ro);
    if (W < 16)
        W = 16;
    if (W > 4096)
        W = 4096;
    ox = 0.5 * W + amount * P->shift * Ro * (2 * ft__rng_uniform(r) - 1);
    oy = 0.5 * W + amount * P->shift * Ro * (2 * ft__rng_uniform(r) - 1);
    memset(dst, 0, sizeof *dst);
    /* the pixel grid's mapping (0-based) applied to the points (their
     * top-left pixel centre at (origin, origin)) */
    for (i = 0; i < FT__SM_NPTS; i++) {
        double dx = src->gt[2 * i] - origin - G.tx, dy = src->gt[2 * i + 1] - origin - G.ty;
        dst->gt[2 * i] = origin + ox + A[0] * dx + A[1] * dy;
        dst->gt[2 * i + 1] = origin + oy + A[2] * dx + A[3] * dy;
    }
    v = ft__alloc_array((size_t)W * W, sizeof *v);
    tmp = ft__alloc_array((size_t)W * W, sizeof *tmp);
    if (!v || !tmp) {
        ft__free(v);
        ft__free(tmp);
        return FT_ERR_NOMEM;
    }
    ft__aug_warp(src->grey, &G, Ai, ox, oy, W, v);
    for (pass = 0; pass < 2; pass++) {
        blurred[pass] = ft__rng_uniform(r) < amount * P->blur;
        if (blurred[pass])
            ft__aug_blur(v, tmp, W, W);
    }
    gain = amount * P->light * ft__rng_gauss(r);
    {
        double a = 6.283185307179586 * ft__rng_uniform(r);
        ux = cos(a) * gain / Ro;
        uy = sin(a) * gain / Ro;
    }
    gam = exp(amount * P->gamma * ft__rng_gauss(r));
    con = exp(amount * P->contrast * ft__rng_gauss(r));
    bri = amount * P->bright * ft__rng_gauss(r);
    nsd = amount * P->noise * ft__rng_uniform(r);
    for (y = 0; y < W; y++)
        for (x = 0; x < W; x++) {
            float *p = &v[(size_t)y * W + x];
            double g = *p * exp((x - ox) * ux + (y - oy) * uy);
            g = 255 * pow(fmin(fmax(g / 255, 0), 1), gam);
            *p = (float)g;
            mv += g;
        }
    mv /= (double)W * W;
    s = ft_image_create(W, W, 1, &dst->grey);
    if (s != FT_OK) {
        ft__free(v);
        ft__free(tmp);
        return s;
    }
    for (y = 0; y < W; y++) {
        uint8_t *o = ft_image_px(dst->grey, 0, y);
        for (x = 0; x < W; x++) {
            double g = mv + con * (v[(size_t)y * W + x] - mv) + bri;
            if (nsd > 0)
                g += nsd * ft__rng_gauss(r);
            o[x] = (uint8_t)(g < 0 ? 0 : g > 255 ? 255 : lrint(g));
        }
    }
    /* the chroma plane moved and blurred the same way (not relit: the
     * luma's draws alone) */
    if (src->chroma) {
        ft__aug_warp(src->chroma, &G, Ai, ox, oy, W, v);
        for (pass = 0; pass < 2; pass++)
            if (blurred[pass])
                ft__aug_blur(v, tmp, W, W);
        s = ft_image_create(W, W, 1, &dst->chroma);
        if (s != FT_OK) {
            ft_image_destroy(dst->grey);
            dst->grey = NULL;
            ft__free(v);
            ft__free(tmp);
            return s;
        }
        for (y = 0; y < W; y++) {
            uint8_t *o = ft_image_px(dst->chroma, 0, y);
            for (x = 0; x < W; x++)
                o[x] = (uint8_t)lrintf(v[(size_t)y * W + x]);
        }
    }
    ft__free(v);
    ft__free(tmp);
    return FT_OK;
}

typedef struct ft__aug_ctx {
    const ft__ert_face *faces; /* the n originals */
    ft__ert_face *out;         /* n x n_aug variants, face-major */
    ft_status *st;
    const double *mean;
    int n_aug;
    double amount;
    int origin;
    unsigned seed;
} ft__aug_ctx;

ft_status ft__ert_aug_face(const ft__ert_face *src, const double *mean, double amount,
                           int origin, unsigned seed, int index, ft__ert_face *dst)
{
    ft__rng r = ft__rng_at(0xA06Du, seed, index);
    return ft__aug_render(src, mean, amount, origin, &r, dst);
}

/* variant `task` (of face task / n_aug) */
static void ft__aug_task(void *ctx, int task)
{
    ft__aug_ctx *c = ctx;
    c->st[task] = ft__ert_aug_face(&c->faces[task / c->n_aug], c->mean, c->amount,
                                   c->origin, c->seed, task, &c->out[task]);
}

ft_status ft__ert_aug_make(const ft__ert_face *faces, int n, int n_aug,
                           double amount, int origin, unsigned seed,
                           int threads, const double *mean, ft__ert_face **all)
{
    ft__aug_ctx c;
    int nt = n * n_aug, i;
    ft_status st = FT_OK;
    *all = ft__calloc((size_t)(n + nt), sizeof **all);
    if (!*all)
        return FT_ERR_NOMEM;
    memcpy(*all, faces, sizeof **all * (size_t)n);
    if (nt == 0)
        return FT_OK;
    c.faces = faces;
    c.out = *all + n;
    c.mean = mean;
    c.n_aug = n_aug;
    c.amount = amount;
    c.origin = origin;
    c.seed = seed;
    c.st = ft__alloc_array((size_t)nt, sizeof *c.st);
    if (!c.st) {
        ft__free(*all);
        *all = NULL;
        return FT_ERR_NOMEM;
    }
    ft__parallel_for(nt, threads, ft__aug_task, &c);
    for (i = 0; i < nt; i++)
        if (c.st[i] != FT_OK)
            st = c.st[i];
    ft__free(c.st);
    if (st != FT_OK) {
        ft__ert_aug_free(*all, n, n_aug);
        *all = NULL;
    }
    return st;
}

void ft__ert_aug_free(ft__ert_face *all, int n, int n_aug)
{
    int i;
    if (!all)
        return;
    for (i = n; i < n + n * n_aug; i++)
        ft__ert_face_free_planes(&all[i]);
    ft__free(all);
}

void ft__ert_face_free_planes(ft__ert_face *f)
{
    ft_image_destroy(f->grey);
    ft_image_destroy(f->chroma);
    f->grey = NULL;
    f->chroma = NULL;
}

/* ---- the whole cascade -------------------------------------------------- */

/* the options a cascade can be trained with */
static int ft__train_opts_ok(const ft__ert_train_opts *o)
{
    return !(o->n_stages < 1 || o->n_stages > FT__ERT_MAX_STAGES ||
             o->n_trees < 1 || o->n_trees > FT__ERT_MAX_TREES || o->depth < 1 ||
             o->depth > 7 || o->n_feat < 2 || o->n_feat > FT__ERT_MAX_FEAT ||
             o->n_basis < 1 || o->n_basis > FT__SM_DIM || o->n_cand < 1 ||
             o->n_cand > 256 || o->oversample < 1 || o->oversample > 100 ||
             !(o->shrink > 0 && o->shrink <= 1) || !(o->lambda > 0) ||
             !(o->local_frac >= 0 && o->local_frac <= 1) || !(o->local_r0 > 0) ||
             !(o->local_r1 > 0) || !(o->shape_starts >= 0 && o->shape_starts <= 1) ||
             o->n_aug < 0 || o->n_aug > FT__AUG_MAX || o->aug_oversample < 1 ||
             o->aug_oversample > 100 || !(o->aug_amount >= 0 && o->aug_amount <= 3) ||
             !(o->leaf_reg >= 0 && o->leaf_reg <= 1e6) || o->n_chroma < 0 ||
             o->n_chroma > o->n_feat - 2 || o->n_again < 0 ||
             o->n_again > FT__ERT_MAX_STAGES ||
             (o->pts_origin != 0 && o->pts_origin != 1) || o->threads < 1 ||
             o->threads > 8);
}

ft_status ft__ert_train(const ft_shape_model *m, const ft__ert_face *faces,
                        int n, const ft__ert_train_opts *o, ft__ert **out,
                        char *detail, size_t cap)
{
    ft__trainer T;
    ft__sample *smp = NULL;
    ft__ert_face *all = NULL; /* the faces, then their variants */
    double (*err)[4] = NULL;
    int n_err = 0, ns, f, flip, j, s, n_orient, n_all = n;
    ft_status st = FT_OK;
    *out = NULL;
    memset(&T, 0, sizeof T);
    if (n < 1 || o->part || !ft__train_opts_ok(o)) {
        ft__set_detail(detail, cap, "bad cascade training options");
        return FT_ERR_INVALID_ARG;
    }
    T.rng.s = 0x5EEDull * 1000003ull + o->seed;
    ft__mean_d(m, T.mean);

    /* the empirical start errors: gt pose^-1 o detector start pose */
    err = ft__calloc((size_t)n, sizeof *err);
    n_orient = o->mirror ? 2 : 1;
    ns = n * n_orient * o->oversample;
    if (o->n_aug > 0) {
        n_all = n + n * o->n_aug;
        ns += n * o->n_aug * n_orient * o->aug_oversample;
    }
    smp = ft__alloc_array((size_t)ns, sizeof *smp);
    if (!err || !smp) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    st = ft__ert_aug_make(faces, n, o->n_aug, o->aug_amount, o->pts_origin, o->seed,
                          o->threads, T.mean, &all);
    if (st != FT_OK)
        goto fail;
    for (f = 0; f < n; f++) {
        ft__sim G, S, E, Gi;
        double start[FT__SM_DIM];
        if (!faces[f].has_box)
            continue;
        ft__ert_box_start(m, &faces[f].box, FT_BOX_DETECTOR, faces[f].angle, start);
        G = ft__sim_fit(T.mean, faces[f].gt, NULL, FT__SM_NPTS);
        S = ft__sim_fit(T.mean, start, NULL, FT__SM_NPTS);
        Gi = ft__sim_inverse(&G);
        E = ft__sim_compose(&Gi, &S);
        err[n_err][0] = E.a;
        err[n_err][1] = E.b;
        err[n_err][2] = E.tx;
        err[n_err][3] = E.ty;
        n_err++;
    }
    /* starts */
    /* starts: oversample per face and orientation, then aug_oversample per
     * variant and orientation (its own face's index `orig` for the other
     * face's shape) */
    s = 0;
    for (f = 0; f < n_all; f++) {
        int w = all[f].grey->width, orig = f < n ? f : (f - n) / o->n_aug;
        int count = f < n ? o->oversample : o->aug_oversample;
        for (flip = 0; flip < n_orient; flip++) {
            double gt[FT__SM_DIM];
            ft__sim G;
            if (flip)
                ft__ert_flip(all[f].gt, w, o->pts_origin, gt);
            else
                memcpy(gt, all[f].gt, sizeof gt);
            G = ft__sim_fit(T.mean, gt, NULL, FT__SM_NPTS);
            for (j = 0; j < count; j++, s++) {
                ft__sample *S = &smp[s];
                S->face = f;
                S->flip = flip;
                memcpy(S->gt, gt, sizeof gt);
                if (j == 0 && f < n && faces[f].has_box) {
                    double start[FT__SM_DIM];
                    ft__ert_box_start(m, &faces[f].box, FT_BOX_DETECTOR,
                                      faces[f].angle, start);
                    if (flip)
                        ft__ert_flip(start, w, o->pts_origin, S->cur);
                    else
                        memcpy(S->cur, start, sizeof S->cur);
                } else {
                    ft__sim E, P2;
                    double sc, an, ca, sa;
                    if (n_err > 0) {
                        int q = ft__rng_int(&T.rng, n_err);
                        E.a = err[q][0];
                        E.b = err[q][1];
                        E.tx = err[q][2];
                        E.ty = err[q][3];
                        if (flip) { /* the mirrored error */
                            E.b = -E.b;
                            E.tx = -E.tx;
                        }
                    } else {
                        E.a = 1;
                        E.b = 0;
                        E.tx = E.ty = 0;
                    }
                    /* jitter: 3% scale and shift, 2 degrees; more without
                     * measured errors */
                    {
                        double js = n_err > 0 ? 0.03 : 0.08;
                        sc = hypot(E.a, E.b) * exp(js * ft__rng_gauss(&T.rng));
                        an = atan2(E.b, E.a) + (n_err > 0 ? 0.035 : 0.1) *
                                                   ft__rng_gauss(&T.rng);
                        ca = cos(an);
                        sa = sin(an);
                        E.a = sc * ca;
                        E.b = sc * sa;
                        E.tx += js * ft__rng_gauss(&T.rng);
                        E.ty += js * ft__rng_gauss(&T.rng);
                    }
                    P2 = ft__sim_compose(&G, &E);
                    if (o->shape_starts > 0 && n > 1) {
                        /* the start's shape: the mean moved shape_starts of
                         * the way to another face's shape (mirrored at
                         * random) in the mean frame (Kazemi & Sullivan
                         * start from other faces' shapes; the fit starts
                         * from the mean) */
                        int q = ft__rng_int(&T.rng, n), qf = ft__rng_int(&T.rng, 2), ii;
                        double sh[FT__SM_DIM], al[FT__SM_DIM];
                        ft__sim A, Ai;
                        if (q == orig)
                            q = (q + 1) % n;
                        if (qf)
                            ft__ert_flip(faces[q].gt, faces[q].grey->width, o->pts_origin, sh);
                        else
                            memcpy(sh, faces[q].gt, sizeof sh);
                        A = ft__sim_fit(T.mean, sh, NULL, FT__SM_NPTS);
                        Ai = ft__sim_inverse(&A);
                        ft__apply_shape(&Ai, sh, al);
                        for (ii = 0; ii < FT__SM_DIM; ii++)
                            al[ii] = T.mean[ii] + o->shape_starts * (al[ii] - T.mean[ii]);
                        ft__apply_shape(&P2, al, S->cur);
                    } else {
                        ft__apply_shape(&P2, T.mean, S->cur);
                    }
                }
                {
                    ft__sim t0 = ft__sim_fit(T.mean, S->cur, NULL, FT__SM_NPTS);
                    double r = hypot(t0.a, t0.b) / 40.0;
                    S->f = r >= 2 ? (r < 64 ? (int)r : 64) : 1;
                }
            }
        }
    }
    ft__free(err);
    err = NULL;

    st = ft__ert_train_samples(m, all, o, smp, ns, &T.rng.s, out, detail, cap);
fail:
    if (st != FT_OK && detail && cap && !detail[0])
        ft__set_detail(detail, cap, "%s", st == FT_ERR_NOMEM ? "out of memory"
                                                             : ft_strerror(st));
    ft__ert_aug_free(all, n, o->n_aug);
    ft__free(err);
    ft__free(smp);
    return st;
}

ft_status ft__ert_train_samples(const ft_shape_model *m, const ft__ert_face *faces,
                                const ft__ert_train_opts *o, ft__ert_start *smp,
                                int ns, uint64_t *rng, ft__ert **out,
                                char *detail, size_t cap)
{
    ft__trainer T;
    ft__ert *e = NULL;
    double *rw = NULL, *U = NULL, *coef0 = NULL;
    int s, i, k, p, stg;
    ft_status st = FT_OK;
    *out = NULL;
    memset(&T, 0, sizeof T);
    if (ns < 1 || !ft__train_opts_ok(o) || !(o->radius_px >= 1 && o->radius_px <= 1000) ||
        !(o->box_pad >= 0 && o->box_pad <= 2)) {
        ft__set_detail(detail, cap, "bad cascade training options");
        return FT_ERR_INVALID_ARG;
    }
    T.m = m;
    T.o = o;
    T.rng.s = *rng;
    ft__mean_d(m, T.mean);
    {
        double wsum = 0, wp[FT__SM_NPTS];
        int np = 0;
        for (i = 0; i < FT__SM_NPTS; i++) {
            int in = !o->part || o->part[i];
            wp[i] = !in ? 0 : o->use_weights ? ft__default_weights[ft_shape_component(i)] : 1;
            wsum += wp[i];
            np += in;
        }
        for (i = 0; i < FT__SM_NPTS; i++)
            T.sw[i] = wsum > 0 ? sqrt(wp[i] * np / wsum) : 0;
    }
    {
        float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f, px, py;
        for (i = 0; i < FT__SM_NPTS; i++) {
            if (o->part && !o->part[i])
                continue;
            x0 = fminf(x0, m->mean[2 * i]);
            x1 = fmaxf(x1, m->mean[2 * i]);
            y0 = fminf(y0, m->mean[2 * i + 1]);
            y1 = fmaxf(y1, m->mean[2 * i + 1]);
        }
        if (o->part) {
            px = py = o->box_pad * fmaxf(x1 - x0, y1 - y0);
        } else {
            px = 0.1f * (x1 - x0);
            py = 0.1f * (y1 - y0);
        }
        T.mbox[0] = x0 - px;
        T.mbox[1] = y0 - py;
        T.mbox[2] = x1 + px;
        T.mbox[3] = y1 + py;
    }
    e = ft__calloc(1, sizeof *e);
    if (!e) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    if (o->part) {
        e->has_part = 1;
        for (i = 0; i < FT__SM_NPTS; i++)
            e->part[i] = o->part[i] ? 1 : 0;
    }
    e->n_stages = o->n_stages;
    e->depth = o->depth;
    e->n_feat = o->n_feat;
    e->n_basis = o->n_basis;
    e->n_chroma = o->n_chroma;
    e->n_again = o->n_again < o->n_stages ? o->n_again : o->n_stages;
    e->radius_px = o->radius_px;
    e->n_starts = 1;
    e->start_shift = 0.05f;
    e->st = ft__calloc((size_t)e->n_stages, sizeof *e->st);
    if (!e->st) {
        e->n_stages = 0;
        st = FT_ERR_NOMEM;
        goto fail;
    }
    for (stg = 0; stg < e->n_stages; stg++) {
        e->st[stg].n_trees = o->n_trees;
        e->st[stg].flags = stg > 0 && (o->restart_mask >> stg & 1u) ? FT__ERT_RESTART : 0;
    }
    e->origin = o->pts_origin;
    st = ft__ert_alloc_stages(e);
    if (st != FT_OK)
        goto fail;
    T.e = e;
    T.c.m = m;
    T.c.e = e;
    T.c.faces = faces;
    T.c.smp = smp;
    T.c.n = ns;
    T.c.F = e->n_feat;
    T.c.P = e->n_basis;
    T.c.nc = o->n_cand;
    T.c.vals = ft__alloc_array((size_t)ns * e->n_feat, sizeof(int16_t));
    T.c.targ = ft__alloc_array((size_t)ns * e->n_basis, sizeof(float));
    T.c.idx = ft__alloc_array((size_t)ns, sizeof(int));
    T.c.node = ft__alloc_array((size_t)ns * 2, sizeof(int));
    T.c.eval = ft__alloc_array((size_t)ns, sizeof(int));
    T.c.cu = ft__alloc_array((size_t)256 * o->n_cand, sizeof(uint16_t));
    T.c.cv = ft__alloc_array((size_t)256 * o->n_cand, sizeof(uint16_t));
    T.c.ct = ft__alloc_array((size_t)256 * o->n_cand, sizeof(int));
    T.c.tot = ft__alloc_array((size_t)256 * e->n_basis, sizeof(double));
    T.c.right = ft__alloc_array((size_t)ns, 1);
    T.c.pprior = ft__alloc_array((size_t)e->n_feat * e->n_feat, sizeof(double));
    T.acc_all = ft__alloc_array((size_t)o->threads * 256 * o->n_cand * e->n_basis,
                                sizeof(double));
    T.cnt_all = ft__alloc_array((size_t)o->threads * 256 * o->n_cand, sizeof(int));
    rw = ft__alloc_array((size_t)ns, FT__SM_DIM * sizeof(double));
    coef0 = ft__alloc_array((size_t)ns * e->n_basis, sizeof(double));
    U = ft__alloc_array((size_t)e->n_basis, FT__SM_DIM * sizeof(double));
    if (!T.c.vals || !T.c.targ || !T.c.idx || !T.c.node || !T.c.eval || !T.c.cu || !T.c.cv ||
        !T.c.ct || !T.c.tot || !T.c.right || !T.c.pprior || !T.acc_all || !T.cnt_all || !rw || !coef0 || !U) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    for (stg = 0; stg < e->n_stages; stg++) {
        ft__ert_stage *sg = &e->st[stg];
        double cmax = 0;
        if (sg->flags & FT__ERT_RESTART)
            for (s = 0; s < ns; s++)
                ft__ert_realign(m, smp[s].cur);
        /* weighted residuals in the mean frame, their basis, the targets */
        T.c.sw = T.sw;
        T.c.mean = T.mean;
        T.c.rw = rw;
        T.c.coef0 = coef0;
        T.c.U = U;
        T.c.sg = sg;
        ft__parallel(&T.c, ft__job_residuals, ns, o->threads, T.jobs);
        st = ft__stage_basis(&T.c, e->n_basis, o->threads, U);
        if (st != FT_OK) {
            ft__set_detail(detail, cap, "cascade stage %d: LAPACK failure", stg);
            goto fail;
        }
        for (k = 0; k < e->n_basis; k++)
            for (i = 0; i < FT__SM_DIM; i++)
                sg->basis[(size_t)k * FT__SM_DIM + i] =
                    T.sw[i / 2] > 0
                        ? (float)(U[(size_t)k * FT__SM_DIM + i] / T.sw[i / 2])
                        : 0.0f;
        ft__parallel(&T.c, ft__job_project, ns, o->threads, T.jobs);
        for (i = 0; i < o->threads && i < 8; i++)
            if (T.jobs[i].mx > cmax)
                cmax = T.jobs[i].mx;
        sg->leaf_scale = (float)(2.0 * o->shrink * (cmax > 1e-6 ? cmax : 1e-6) / 32767);
        if (!(sg->leaf_scale < 1))
            sg->leaf_scale = 0.5f;
        ft__stage_features(&T, sg, stg);
        T.c.stage = sg;
        T.c.lambda = o->lambda;
        ft__parallel_for(e->n_feat, o->threads, ft__task_prior, &T.c);
        ft__parallel(&T.c, ft__job_values, ns, o->threads, T.jobs);
        for (s = 0; s < ns; s++)
            T.c.idx[s] = s;
        for (k = 0; k < sg->n_trees; k++) {
            ft__grow_tree(&T, sg, k);
            if (o->progress)
                o->progress(o->user, stg * o->n_trees + k + 1,
                            e->n_stages * o->n_trees);
        }
        ft__parallel(&T.c, ft__job_move, ns, o->threads, T.jobs);
        (void)p;
    }
    ft__ert_quantize(e); /* the leaves as a version 7 file holds them */
    *out = e;
    e = NULL;
    *rng = T.rng.s;
fail:
    if (st != FT_OK && detail && cap && !detail[0])
        ft__set_detail(detail, cap, "%s", st == FT_ERR_NOMEM ? "out of memory"
                                                             : ft_strerror(st));
    ft__free(T.c.vals);
    ft__free(T.c.targ);
    ft__free(T.c.idx);
    ft__free(T.c.node);
    ft__free(T.c.eval);
    ft__free(T.c.cu);
    ft__free(T.c.cv);
    ft__free(T.c.ct);
    ft__free(T.c.tot);
    ft__free(T.c.right);
    ft__free(T.c.pprior);
    ft__free(T.acc_all);
    ft__free(T.cnt_all);
    ft__free(rw);
    ft__free(coef0);
    ft__free(U);
    ft__ert_free(e);
    return st;
}
