/* ASM fitting: coarse-to-fine profile search along the normals (contour)
 * and over a small 2D window (inner points), then the weighted similarity
 * alignment and the weighted least-squares projection onto the shape
 * space with bounded parameters (DESIGN.md section 1); a fit that ends
 * with a poor match is re-run from other placements (ft__fit_checked). All
 * state lives on the stack or in per-call allocations: a model may be
 * shared by threads. */
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "shape/lapack.h"

#include "facetoon/landmarks.h"
#include "ert_internal.h"
#include "kernels.h"

#define FT__FIT_SEARCH_1D 1      /* normal offsets searched, level pixels */
#define FT__FIT_SEARCH_2D 3      /* 2D window radius */
#define FT__FIT_GLOBAL 7         /* global shift search radius, coarsest level */
#define FT__FIT_FINE 1           /* ... refined this far round the coarse best */
#define FT__FIT_ROLL 0.35        /* roll hypotheses +-20 degrees from a box */
#define FT__FIT_ROLL_EVERY 2     /* ... judged on every 2nd point */
#define FT__FIT_ROLL_MARGIN 0.05 /* ... kept when this much better */
#define FT__FIT_ROLL_SKIP 0.55   /* ... not tried below this upright cost */
#define FT__FIT_ALT_SHIFT 4.0    /* a second start this far from the best */
#define FT__FIT_ALT_TRIAL 3      /* ... compared after this many iterations */
#define FT__FIT_ALT_WITHIN 1.1   /* ... when its total is within 10% */
#define FT__FIT_SHAPE_ITERS 2    /* alignment / projection rounds per fit of b */
#define FT__FIT_BOUND 3.0        /* |b_k| <= 3 sqrt(lambda_k) */
#define FT__FIT_RIDGE 5e-3       /* prior term of the LS fit of b, level 0 */
#define FT__FIT_RIDGE_GROWTH 3.0 /* ... times this per coarser level */
#define FT__FIT_QUALITY 2.0      /* weight / (1 + a * excess match cost) */
#define FT__FIT_CACHE_R_COARSE 12 /* cost window radius, coarsest level */
#define FT__FIT_CACHE_R 6        /* ... finer levels */
#define FT__FIT_ROI_DRIFT 12     /* level-0 cells this far past the points */
#define FT__FIT_REFACTOR 0.05    /* a weight change that updates P^T W P */
#define FT__FIT_RETRY 1.1        /* final match cost that tries other starts */
#define FT__FIT_CONVERGED 0.1    /* mean move (level px) that ends a level */

/* memset byte for "cost not computed yet": every float of 0x80808080 is
 * -1.2e-38, below any cost (costs are >= 0) */
#define FT__UNKNOWN 0x80

/* lround without the libm call: nearest, halves away from zero (|x| is
 * far below INT_MAX here) */
static inline int ft__iround(double x)
{
    return x >= 0 ? (int)(x + 0.5) : -(int)(0.5 - x);
}

#if defined(__GNUC__) || defined(__clang__)
typedef double ft__v2d __attribute__((vector_size(16)));
#endif

void ft_fit_opts_init(ft_fit_opts *o)
{
    int i;
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->use_weights = 1;
    for (i = 0; i < 5; i++)
        o->weights[i] = ft__default_weights[i];
    o->max_iters = 8;
    o->box_kind = FT_BOX_DETECTOR;
}

typedef struct ft__fitter {
    const ft_shape_model *m;
    int k;                      /* modes */
    double w0[FT__SM_NPTS];     /* component weights, mean 1 */
    double w[FT__SM_NPTS];      /* point weights in use */
    double wf[FT__SM_NPTS];     /* ... in gram, and factored with ridge: */
    double wf_ridge;
    double *gram;               /* k x k P^T W P for wf, upper, row-major */
    double *chol;               /* k x k Cholesky factor of gram + R */
    double *pt;                 /* FT__SM_DIM x k: the modes, point-major */
    double *pd;                 /* k x FT__SM_DIM: the modes in double */
    double *ws;                 /* FT__SM_DIM x k scratch */
    /* kernels for this CPU (kernels.h) */
    void (*axpy)(double *x, double a, const double *p);
    double (*dot)(const double *a, const double *b);
    void (*gram4)(const double *pt, const double *w, int k, double *A, double *ws);
    double *b;                  /* k */
    double *rhs;                /* k */
} ft__fitter;

/* A += sum over the rows r of P (point-major copy pt) of w_{r/2} times the
 * row's outer product, upper triangle (row-major); rows of k doubles.
 * Points of weight 0 are skipped. */
static void ft__gram_portable(const double *pt, const double *w, int k,
                              double *A)
{
    int r, i, j;
    for (r = 0; r < FT__SM_DIM; r++) {
        const double *row = pt + (size_t)r * k;
        double wr = w[r / 2];
        if (wr == 0)
            continue; /* the updates leave most points out */
        for (i = 0; i < k; i++) {
            double a = wr * row[i];
            double *Ai = A + (size_t)i * k;
            j = i;
#if defined(__GNUC__) || defined(__clang__)
            {
                /* two at a time (SSE2 on x86-64), unaligned */
                ft__v2d av = {a, a};
                for (; j + 2 <= k; j += 2) {
                    ft__v2d x, y;
                    memcpy(&x, Ai + j, sizeof x);
                    memcpy(&y, row + j, sizeof y);
                    x += av * y;
                    memcpy(Ai + j, &x, sizeof x);
                }
            }
#endif
            for (; j < k; j++)
                Ai[j] += a * row[j];
        }
    }
}

/* The Cholesky factor of P^T W P + ridge * Lambda^-1 from gram.
 * Row-major upper is column-major lower for LAPACK. */
static ft_status ft__fitter_factor(ft__fitter *F, double ridge)
{
    const ft_shape_model *m = F->m;
    int k = F->k, i;
    memcpy(F->chol, F->gram, (size_t)k * k * sizeof *F->chol);
    for (i = 0; i < k; i++)
        F->chol[i * k + i] += ridge / m->evals[i];
    if (LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', k, F->chol, k) != 0)
        return FT_ERR_INTERNAL;
    F->wf_ridge = ridge;
    return FT_OK;
}

/* P^T W P for the weights w (then in wf) from scratch: the sum over the
 * rows of P, each adding w_p times its outer product. */
static void ft__fitter_gram(ft__fitter *F)
{
    int k = F->k, i;
    for (i = 0; i < k * k; i++)
        F->gram[i] = 0;
    if (k % 4 == 0 && F->gram4)
        F->gram4(F->pt, F->w, k, F->gram, F->ws);
    else
        ft__gram_portable(F->pt, F->w, k, F->gram);
    memcpy(F->wf, F->w, sizeof F->wf);
}

/* New weights w: the points whose weight moved by more than
 * FT__FIT_REFACTOR of itself since gram took them update gram by the
 * change (two rank-1 terms each) and refactor; the others keep their
 * weight in gram. On return w = wf, the weights the factor holds. */
static ft_status ft__fitter_reweight(ft__fitter *F, double ridge)
{
    double d[FT__SM_NPTS];
    int i, n = 0;
    for (i = 0; i < FT__SM_NPTS; i++) {
        d[i] = 0;
        if (fabs(F->w[i] - F->wf[i]) > FT__FIT_REFACTOR * F->wf[i]) {
            d[i] = F->w[i] - F->wf[i];
            F->wf[i] = F->w[i];
            n++;
        }
    }
    memcpy(F->w, F->wf, sizeof F->w);
    if (n > 0)
        ft__gram_portable(F->pt, d, F->k, F->gram);
    return n > 0 || F->wf_ridge != ridge ? ft__fitter_factor(F, ridge) : FT_OK;
}

/* x += a p and the dot product a . b over the FT__SM_DIM (even) shape
 * coordinates, two doubles at a time where the compiler allows it */
#if defined(__GNUC__) || defined(__clang__)
static void ft__axpy_dim(double *x, double a, const double *p)
{
    ft__v2d av = {a, a};
    int j;
    for (j = 0; j < FT__SM_DIM; j += 2) {
        ft__v2d u, v;
        memcpy(&u, x + j, sizeof u);
        memcpy(&v, p + j, sizeof v);
        u += av * v;
        memcpy(x + j, &u, sizeof u);
    }
}
static double ft__dot_dim(const double *a, const double *b)
{
    ft__v2d s0 = {0, 0}, s1 = {0, 0};
    int j;
    for (j = 0; j + 4 <= FT__SM_DIM; j += 4) {
        ft__v2d u0, v0, u1, v1;
        memcpy(&u0, a + j, sizeof u0);
        memcpy(&v0, b + j, sizeof v0);
        memcpy(&u1, a + j + 2, sizeof u1);
        memcpy(&v1, b + j + 2, sizeof v1);
        s0 += u0 * v0;
        s1 += u1 * v1;
    }
    s0 += s1;
    return s0[0] + s0[1] + (j < FT__SM_DIM ? a[j] * b[j] + a[j + 1] * b[j + 1] : 0);
}
#else
static void ft__axpy_dim(double *x, double a, const double *p)
{
    int j;
    for (j = 0; j < FT__SM_DIM; j++)
        x[j] += a * p[j];
}
static double ft__dot_dim(const double *a, const double *b)
{
    double s = 0;
    int j;
    for (j = 0; j < FT__SM_DIM; j++)
        s += a[j] * b[j];
    return s;
}
#endif

static ft_status ft__fitter_init(ft__fitter *F, const ft_shape_model *m,
                                 const ft_fit_opts *o)
{
    const ft__shape_kernels *K = ft__kern();
    int k = m->n_modes, p;
    double wsum = 0;
    ft_status st;
    memset(F, 0, sizeof *F);
    st = ft__lapack_load(NULL, 0);
    if (st != FT_OK)
        return st;
    F->m = m;
    F->k = k;
    for (p = 0; p < FT__SM_NPTS; p++) {
        F->w[p] = o->use_weights ? o->weights[ft_shape_component(p)] : 1.0;
        wsum += F->w[p];
    }
    /* mean weight 1 so the ridge means the same with and without weights */
    for (p = 0; p < FT__SM_NPTS; p++) {
        F->w[p] *= FT__SM_NPTS / wsum;
        F->w0[p] = F->w[p];
    }
    /* every array is written before it is read, but b (zero: the mean) */
    F->chol = ft__alloc_array(2 * (size_t)k * k + 2 * (size_t)k + 3 * (size_t)FT__SM_DIM * k,
                              sizeof(double));
    if (!F->chol)
        return FT_ERR_NOMEM;
    F->gram = F->chol + (size_t)k * k;
    F->b = F->gram + (size_t)k * k;
    F->rhs = F->b + k;
    F->pt = F->rhs + k;
    F->pd = F->pt + (size_t)FT__SM_DIM * k;
    F->ws = F->pd + (size_t)FT__SM_DIM * k;
    memset(F->b, 0, (size_t)k * sizeof *F->b);
    F->axpy = K->axpy_dim ? K->axpy_dim : ft__axpy_dim;
    F->dot = K->dot_dim ? K->dot_dim : ft__dot_dim;
    F->gram4 = K->gram4;
    for (p = 0; p < FT__SM_DIM; p++) {
        int q;
        for (q = 0; q < k; q++) {
            F->pt[(size_t)p * k + q] = m->modes[(size_t)q * FT__SM_DIM + p];
            F->pd[(size_t)q * FT__SM_DIM + p] = m->modes[(size_t)q * FT__SM_DIM + p];
        }
    }
    ft__fitter_gram(F);
    st = ft__fitter_factor(F, FT__FIT_RIDGE);
    if (st != FT_OK) {
        ft__free(F->chol);
        F->chol = NULL;
    }
    return st;
}

static void ft__fitter_free(ft__fitter *F)
{
    ft__free(F->chol);
    F->chol = NULL;
}

/* x = mean + P b */
static void ft__model_shape(const ft__fitter *F, const double *b, double *x)
{
    int j, q;
    for (j = 0; j < FT__SM_DIM; j++)
        x[j] = F->m->mean[j];
    for (q = 0; q < F->k; q++)
        if (b[q] != 0)
            F->axpy(x, b[q], F->pd + (size_t)q * FT__SM_DIM);
}

/* Fit the model to suggested points Y (crop coordinates); result in X:
 * rounds of the weighted similarity alignment of the model shape onto Y
 * and the weighted least-squares fit of b to Y brought into the model
 * frame, b bounded. */
static void ft__fit_shape(ft__fitter *F, const double *Y, double *X)
{
    const ft_shape_model *m = F->m;
    double x[FT__SM_DIM], z[FT__SM_DIM];
    ft__sim t = {1, 0, 0, 0}, ti;
    int it, j, q, p, k = F->k;
    for (it = 0; it < FT__FIT_SHAPE_ITERS; it++) {
        ft__model_shape(F, F->b, x);
        t = ft__sim_fit(x, Y, F->w, FT__SM_NPTS);
        ti = ft__sim_inverse(&t);
        for (p = 0; p < FT__SM_NPTS; p++) {
            double yx, yy;
            ft__sim_apply(&ti, Y[2 * p], Y[2 * p + 1], &yx, &yy);
            z[2 * p] = F->w[p] * (yx - m->mean[2 * p]);
            z[2 * p + 1] = F->w[p] * (yy - m->mean[2 * p + 1]);
        }
        for (q = 0; q < k; q++)
            F->rhs[q] = F->dot(F->pd + (size_t)q * FT__SM_DIM, z);
        if (LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'L', k, 1, F->chol, k, F->rhs, k) != 0)
            break;
        for (q = 0; q < k; q++) {
            double lim = FT__FIT_BOUND * sqrt(m->evals[q]);
            F->b[q] = F->rhs[q] > lim ? lim : (F->rhs[q] < -lim ? -lim : F->rhs[q]);
        }
    }
    ft__model_shape(F, F->b, x);
    t = ft__sim_fit(x, Y, F->w, FT__SM_NPTS);
    for (j = 0; j < FT__SM_NPTS; j++)
        ft__sim_apply(&t, x[2 * j], x[2 * j + 1], &X[2 * j], &X[2 * j + 1]);
}

/* Profile costs of the 2D-profiled points at one level of one crop, with
 * two caches: a lazily filled descriptor map of the level (coarse levels,
 * where the global search puts many points' windows over the same pixels)
 * and each point's costs on a window around where the level started (the
 * iterations of a level revisit the same pixels as the shape settles). */
#define FT__EVAL_DESC_MAX 64 /* descriptor map for levels up to this side */
typedef struct ft__eval {
    const ft_shape_model *m;
    const ft__level *L;
    int l, d;
    float *desc;              /* w * h * d, or NULL */
    unsigned char *have;      /* w * h */
    int r, side;              /* cost window radius and side */
    int cu[FT__SM_NPTS], cv[FT__SM_NPTS];
    float *cost;              /* FT__SM_NPTS * side^2, < 0 unknown, or NULL */
    ft__dist_fn dist;         /* kernels for this CPU */
    ft__desc_fn desc2d;
} ft__eval;

static void ft__eval_free(ft__eval *E)
{
    ft__free(E->desc);
    ft__free(E->have);
    ft__free(E->cost);
    E->desc = NULL;
    E->have = NULL;
    E->cost = NULL;
}

/* Start evaluating on level l of a pyramid, cost windows of radius r
 * (0: none) centred on shape X (crop coordinates). On allocation failure
 * the caches are simply absent: the costs are the same, only slower. */
static void ft__eval_begin(ft__eval *E, const ft_shape_model *m,
                           const ft__level *L, int l, const double *X, int r)
{
    size_t np = (size_t)L->w * (size_t)L->h;
    int i, d = m->patch_cells * m->patch_cells * m->patch_bins;
    ft__eval_free(E);
    ft__pick_kernels2d(m, &E->dist, &E->desc2d);
    E->m = m;
    E->L = L;
    E->l = l;
    E->d = d;
    if (L->w <= FT__EVAL_DESC_MAX && L->h <= FT__EVAL_DESC_MAX) {
        E->desc = ft__alloc_array(np * (size_t)d, sizeof(float));
        E->have = ft__calloc(np, 1);
        if (!E->desc || !E->have) {
            ft__free(E->desc);
            ft__free(E->have);
            E->desc = NULL;
            E->have = NULL;
        }
    }
    E->r = r;
    E->side = 2 * r + 1;
    if (r > 0) {
        size_t n = (size_t)FT__SM_NPTS * (size_t)E->side * (size_t)E->side;
        E->cost = ft__alloc_array(n, sizeof(float));
        if (E->cost)
            memset(E->cost, FT__UNKNOWN, n * sizeof *E->cost);
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        E->cu[i] = ft__iround(ft__to_level(X[2 * i], l));
        E->cv[i] = ft__iround(ft__to_level(X[2 * i + 1], l));
    }
}

/* The descriptor at integer pixel (u, v) of the level: from the map when
 * there is one (computed on first use), else computed into buf. */
static const float *ft__eval_desc(ft__eval *E, int u, int v, float *buf)
{
    if (E->desc && u >= 0 && v >= 0 && u < E->L->w && v < E->L->h) {
        size_t k = (size_t)v * E->L->w + u;
        float *dst = E->desc + k * (size_t)E->d;
        if (!E->have[k]) {
            E->desc2d(E->m, E->L, u, v, dst);
            E->have[k] = 1;
        }
        return dst;
    }
    E->desc2d(E->m, E->L, u, v, buf);
    return buf;
}

/* The cost when it is not in the window: descriptor, then distance. */
static float ft__eval_miss(ft__eval *E, int i, int u, int v, float *slot)
{
    const ft__profile *p = &E->m->prof[E->l * FT__SM_NPTS + i];
    float buf[FT__SM_MAX_DESC], c = E->dist(p, ft__eval_desc(E, u, v, buf));
    if (slot)
        *slot = c;
    return c;
}

/* Cost of 2D-profiled point i at integer pixel (u, v) of the level: the
 * window lookup inline, the rest out of line. */
static inline float ft__eval_cost(ft__eval *E, int i, int u, int v)
{
    int du = u - E->cu[i], dv = v - E->cv[i];
    float *slot = NULL;
    if (E->cost && du >= -E->r && du <= E->r && dv >= -E->r && dv <= E->r) {
        slot = E->cost + ((size_t)i * E->side + (size_t)(dv + E->r)) * E->side +
               (du + E->r);
        if (*slot >= 0)
            return *slot;
    }
    return ft__eval_miss(E, i, u, v, slot);
}

/* Parabolic sub-sample offset of a minimum from its neighbours. */
static double ft__parabola(double dm, double d0, double dp)
{
    double den = dm - 2 * d0 + dp;
    double o;
    if (!(den > 1e-12))
        return 0;
    o = 0.5 * (dm - dp) / den;
    return o > 0.5 ? 0.5 : (o < -0.5 ? -0.5 : o);
}

/* Suggest a position for every point at level l; X and Y crop coords. */
static void ft__suggest(ft__eval *E, const double *X, double *Y, double *q)
{
    const ft_shape_model *m = E->m;
    const ft__level *L = E->L;
    int l = E->l;
    double ls[FT__SM_DIM];
    int i, R = FT__FIT_SEARCH_2D;
    for (i = 0; i < FT__SM_DIM; i++)
        ls[i] = ft__to_level(X[i], l);
    for (i = 0; i < FT__SM_NPTS; i++) {
        const ft__profile *p = &m->prof[l * FT__SM_NPTS + i];
        float g[FT__SM_MAX_DESC];
        if (ft__is_1d(m, l, i)) {
            float strip[96], dist[2 * FT__FIT_SEARCH_1D + 1];
            double nx, ny, off;
            int len = 2 * (m->prof_half + FT__FIT_SEARCH_1D + 1) + 1, o,
                best = -FT__FIT_SEARCH_1D;
            ft__contour_normal(ls, i, &nx, &ny);
            ft__strip_sample(L, ls[2 * i], ls[2 * i + 1], nx, ny, len, strip);
            for (o = -FT__FIT_SEARCH_1D; o <= FT__FIT_SEARCH_1D; o++) {
                ft__prof1d_at(strip, m->prof_half, len / 2 + o, g);
                dist[o + FT__FIT_SEARCH_1D] = ft__prof_dist(p, g);
                if (dist[o + FT__FIT_SEARCH_1D] < dist[best + FT__FIT_SEARCH_1D])
                    best = o;
            }
            off = best;
            if (best > -FT__FIT_SEARCH_1D && best < FT__FIT_SEARCH_1D)
                off += ft__parabola(dist[best + FT__FIT_SEARCH_1D - 1],
                                    dist[best + FT__FIT_SEARCH_1D],
                                    dist[best + FT__FIT_SEARCH_1D + 1]);
            q[i] = dist[best + FT__FIT_SEARCH_1D] / p->dim;
            Y[2 * i] = ft__from_level(ls[2 * i] + off * nx, l);
            Y[2 * i + 1] = ft__from_level(ls[2 * i + 1] + off * ny, l);
        } else {
            /* coarse-to-fine window search: a step-2 grid over +-R, then the
             * 8 neighbours of its best, then the best's 4 neighbours for the
             * sub-pixel parabolas; every cost is computed at most once */
            enum { S = 2 * FT__FIT_SEARCH_2D + 3 };
            float dist[S][S];
            int u0 = ft__iround(ls[2 * i]), v0 = ft__iround(ls[2 * i + 1]);
            int du, dv, bu = 0, bv = 0, c = S / 2, pass;
            double fu, fv;
            float bd;
            memset(dist, FT__UNKNOWN, sizeof dist);
#define FT__COST(DU, DV)                                                      \
    (dist[(DV) + c][(DU) + c] >= 0                                            \
         ? dist[(DV) + c][(DU) + c]                                           \
         : (dist[(DV) + c][(DU) + c] =                                       \
                ft__eval_cost(E, i, u0 + (DU), v0 + (DV))))
            bd = FT__COST(0, 0);
            for (pass = 0; pass < 2; pass++) {
                int step = pass == 0 ? 2 : 1, cu = bu, cv = bv;
                int lo = pass == 0 ? -(R / 2) * 2 : -1, hi = -lo;
                if (pass == 0 && R == 1)
                    continue;
                for (dv = lo; dv <= hi; dv += step)
                    for (du = lo; du <= hi; du += step) {
                        int uu = cu + du, vv = cv + dv;
                        float d;
                        if (uu < -R || uu > R || vv < -R || vv > R)
                            continue;
                        d = FT__COST(uu, vv);
                        if (d < bd) {
                            bd = d;
                            bu = uu;
                            bv = vv;
                        }
                    }
            }
            fu = bu;
            fv = bv;
            fu += ft__parabola(FT__COST(bu - 1, bv), bd, FT__COST(bu + 1, bv));
            fv += ft__parabola(FT__COST(bu, bv - 1), bd, FT__COST(bu, bv + 1));
#undef FT__COST
            q[i] = bd / p->dim;
            Y[2 * i] = ft__from_level(u0 + fu, l);
            Y[2 * i + 1] = ft__from_level(v0 + fv, l);
        }
    }
}

/* The global search uses every 2D-profiled point; comparing roll
 * hypotheses, every other point (measured: the same NME on 300-W val and
 * on 300 held-out training faces). */
#define FT__GLOBAL_POINT(m, l, i) (!ft__is_1d(m, l, i) && (i) % every == 0)

/* out = X (level-0 crop coordinates) scaled by s about the level-l point
 * (cx, cy) and shifted by (du, dv) level-l pixels; out may be X. */
static void ft__scale_shift(const double *X, double cx, double cy, int l, double s,
                            int du, int dv, double *out)
{
    double cx0 = ft__from_level(cx, l), cy0 = ft__from_level(cy, l);
    double sdu = (double)du * (1 << l), sdv = (double)dv * (1 << l);
    int i;
    for (i = 0; i < FT__SM_NPTS; i++) {
        out[2 * i] = cx0 + s * (X[2 * i] - cx0) + sdu;
        out[2 * i + 1] = cy0 + s * (X[2 * i + 1] - cy0) + sdv;
    }
}

/* Global search at the coarsest level for the scale and shift of the
 * whole shape that best match the inner points' profile models: each
 * point's costs, normalised by their mean over shifts round the start so
 * no point dominates, summed (weighted) over the points for every
 * candidate. Coarse to fine: every scale with shifts and scale
 * displacements on a 2-pixel grid, then the best scale and its two
 * neighbours with the shifts next to the best, to the pixel (when
 * refine). A point's costs are computed when a candidate needs them, and
 * a candidate's sum (heaviest points first) stops once it can no longer
 * be the best or, with alt, near it. Returns
 * the best coarse total (mean normalised cost); moves X when apply. */
static double ft__global_search(ft__eval *E, const ft__fitter *F, double *X,
                                int every, int refine, int apply, double *alt,
                                int *alt_ok)
{
    const ft_shape_model *m = E->m;
    const int l = E->l;
    /* shifts -G..G, scale displacements -D..D, maps -M..M (level px) */
    enum { G = FT__FIT_GLOBAL, D = 4, M = G + D, N = 2 * M + 1, GC = G / 2 };
    static const double scales[] = {0.88, 0.94, 1.0, 1.06, 1.12};
    enum { NS = sizeof scales / sizeof scales[0] };
    float *cost;
    double total[NS][2 * GC + 1][2 * GC + 1], norm[FT__SM_NPTS], cx = 0, cy = 0,
        best, fbest;
    int npts = 0, i, k, si, a, b, bs = NS / 2, ba = 0, bb = 0;
    /* the roll check (refine 0) compares crops at the start's scale */
    const int s_lo = refine ? 0 : NS / 2, s_hi = refine ? NS - 1 : NS / 2;
    int u0[FT__SM_NPTS], v0[FT__SM_NPTS], du[NS][FT__SM_NPTS], dv[NS][FT__SM_NPTS];
    int eu[NS][FT__SM_NPTS], ev[NS][FT__SM_NPTS], ord[FT__SM_NPTS], nord = 0;
    const double bound = alt && alt_ok ? FT__FIT_ALT_WITHIN : 1.0;
    cost = ft__alloc_array((size_t)FT__SM_NPTS * N * N, sizeof *cost);
    if (!cost)
        return 1e30; /* keep the start; the local search still runs */
#define FT__MAP(i, x, y) cost[((size_t)(i) * N + (size_t)((y) + M)) * N + (size_t)((x) + M)]
#define FT__MAP_COST(i, x, y)                                                 \
    (FT__MAP(i, x, y) >= 0                                                    \
         ? FT__MAP(i, x, y)                                                   \
         : (FT__MAP(i, x, y) = ft__eval_cost(E, (i), u0[i] + (x), v0[i] + (y))))
    for (i = 0; i < FT__SM_NPTS; i++) {
        cx += ft__to_level(X[2 * i], l) / FT__SM_NPTS;
        cy += ft__to_level(X[2 * i + 1], l) / FT__SM_NPTS;
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        double mean = 0, nmean = 0, x, y;
        int y0;
        if (!FT__GLOBAL_POINT(m, l, i))
            continue;
        npts++;
        x = ft__to_level(X[2 * i], l);
        y = ft__to_level(X[2 * i + 1], l);
        u0[i] = ft__iround(x);
        v0[i] = ft__iround(y);
        memset(cost + (size_t)i * N * N, FT__UNKNOWN, (size_t)N * N * sizeof *cost);
        /* where scaling moves the point, to the pixel and to the coarse
         * grid */
        for (si = 0; si < NS; si++) {
            du[si][i] = ft__clampi(ft__iround(cx + scales[si] * (x - cx) - u0[i]), -D, D);
            dv[si][i] = ft__clampi(ft__iround(cy + scales[si] * (y - cy) - v0[i]), -D, D);
            eu[si][i] = 2 * ft__iround(du[si][i] * 0.5);
            ev[si][i] = 2 * ft__iround(dv[si][i] * 0.5);
        }
        /* the mean cost over every other coarse shift (a checkerboard of
         * 25 of the 49) at the start's scale normalises */
        for (y0 = -GC; y0 <= GC; y0++)
            for (k = -GC + ((y0 + GC) & 1); k <= GC; k += 2) {
                mean += FT__MAP_COST(i, eu[NS / 2][i] + 2 * k, ev[NS / 2][i] + 2 * y0);
                nmean++;
            }
        norm[i] = nmean * F->w[i] / (mean + 1e-9);
        /* points in order of weight, for the bound below */
        for (k = nord; k > 0 && F->w[ord[k - 1]] < F->w[i]; k--)
            ord[k] = ord[k - 1];
        ord[k] = i;
        nord++;
    }
    /* coarse: displacements and shifts even. A candidate's sum stops once
     * it passes bound x the best so far (costs are >= 0): it can then be
     * neither the best nor, with alt, within FT__FIT_ALT_WITHIN of it, and
     * keeps 1e300; the start's candidate goes first */
    for (si = 0; si < NS; si++)
        for (b = 0; b <= 2 * GC; b++)
            for (a = 0; a <= 2 * GC; a++)
                total[si][b][a] = 1e300;
    best = 1e300;
    for (k = -1; k < (s_hi - s_lo + 1) * (2 * GC + 1) * (2 * GC + 1); k++) {
        double t = 0, lim;
        int j;
        if (k < 0) {
            si = NS / 2;
            a = b = 0;
        } else {
            si = s_lo + k / ((2 * GC + 1) * (2 * GC + 1));
            b = k / (2 * GC + 1) % (2 * GC + 1) - GC;
            a = k % (2 * GC + 1) - GC;
            if (si == NS / 2 && a == 0 && b == 0)
                continue;
        }
        lim = best * bound;
        for (j = 0; j < nord && t < lim; j++) {
            i = ord[j];
            t += norm[i] * FT__MAP_COST(i, eu[si][i] + 2 * a, ev[si][i] + 2 * b);
        }
        if (j == nord && t < lim) {
            total[si][b + GC][a + GC] = t;
            if (t < best)
                best = t;
        }
    }
    best = total[bs][GC][GC];
    for (si = 0; si < NS; si++)
        for (b = -GC; b <= GC; b++)
            for (a = -GC; a <= GC; a++)
                if (total[si][b + GC][a + GC] < best) {
                    best = total[si][b + GC][a + GC];
                    bs = si;
                    ba = 2 * a;
                    bb = 2 * b;
                }
    if (alt && alt_ok) {
        /* the best coarse candidate in another basin: a scale two steps
         * away or a shift at least FT__FIT_ALT_SHIFT pixels away */
        double ab = 1e300;
        int as = -1, aa = 0, abb = 0;
        for (si = s_lo; si <= s_hi; si++)
            for (b = -GC; b <= GC; b++)
                for (a = -GC; a <= GC; a++) {
                    double t = total[si][b + GC][a + GC];
                    int far = abs(si - bs) >= 2 ||
                              hypot(2 * a - ba, 2 * b - bb) >= FT__FIT_ALT_SHIFT;
                    if (far && t < ab) {
                        ab = t;
                        as = si;
                        aa = 2 * a;
                        abb = 2 * b;
                    }
                }
        *alt_ok = as >= 0 && ab < best * FT__FIT_ALT_WITHIN;
        if (*alt_ok)
            ft__scale_shift(X, cx, cy, l, scales[as], aa, abb, alt);
    }
    fbest = 1e300;
    if (refine) {
        /* fine: exact displacements, neighbouring scales and shifts */
        int s0 = bs, a0 = ba, b0 = bb, sj;
        for (sj = s0 - 1; sj <= s0 + 1; sj++) {
            if (sj < 0 || sj >= NS)
                continue;
            for (b = b0 - FT__FIT_FINE; b <= b0 + FT__FIT_FINE; b++)
                for (a = a0 - FT__FIT_FINE; a <= a0 + FT__FIT_FINE; a++) {
                    double t = 0;
                    int j;
                    if (a < -G || a > G || b < -G || b > G)
                        continue;
                    for (j = 0; j < nord && t < fbest; j++) {
                        i = ord[j];
                        t += norm[i] * FT__MAP_COST(i, du[sj][i] + a, dv[sj][i] + b);
                    }
                    if (t < fbest) {
                        fbest = t;
                        bs = sj;
                        ba = a;
                        bb = b;
                    }
                }
        }
    }
#undef FT__MAP_COST
#undef FT__MAP
    ft__free(cost);
    if (apply)
        ft__scale_shift(X, cx, cy, l, scales[bs], ba, bb, X);
    return npts ? best / npts : 1e30;
}

/* The iterations of one level from shape X (crop coordinates, updated):
 * profile search, match-quality weights, weighted shape fit, until the
 * mean move is below FT__FIT_CONVERGED level pixels. cost (may be NULL)
 * gets the last search's mean match cost weighted by the component
 * weights. */
static ft_status ft__level_iterate(ft__fitter *F, ft__eval *E, double ridge,
                                   int max_iters, double *X, double *Y,
                                   double *cost)
{
    int it, i, l = E->l;
    ft_status st = FT_OK;
    double c = 0;
    for (it = 0; it < max_iters; it++) {
        double move = 0, wsum = 0, Xn[FT__SM_DIM], q[FT__SM_NPTS];
        ft__suggest(E, X, Y, q);
        /* scale each point's weight by its match quality: a cost above
         * the descriptor length (the expected Mahalanobis distance of a
         * true match) lowers the weight */
        c = 0;
        for (i = 0; i < FT__SM_NPTS; i++) {
            double e = q[i] - 1;
            F->w[i] = F->w0[i] / (1 + FT__FIT_QUALITY * (e > 0 ? e : 0));
            c += F->w0[i] * q[i];
            wsum += F->w0[i];
        }
        c /= wsum;
        st = ft__fitter_reweight(F, ridge);
        if (st != FT_OK)
            break;
        ft__fit_shape(F, Y, Xn);
        for (i = 0; i < FT__SM_NPTS; i++) {
            double dx = Xn[2 * i] - X[2 * i], dy = Xn[2 * i + 1] - X[2 * i + 1];
            move += sqrt(dx * dx + dy * dy);
        }
        memcpy(X, Xn, sizeof Xn);
        if (move / FT__SM_NPTS < FT__FIT_CONVERGED * (1 << l))
            break;
    }
    if (cost)
        *cost = c;
    return st;
}

/* The cells level l needs around shape X (level-0 crop coordinates): the
 * box of its 2D-profiled points, widened by the descriptor's extent, the
 * search window and FT__FIT_ROI_DRIFT for the moves of the level's
 * iterations. */
static void ft__cell_roi(const ft_shape_model *m, int l, const double *X,
                         int *roi)
{
    double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
    int i, half = m->patch_cells * m->patch_cell_px / 2, n = 0;
    int before = half + FT__FIT_SEARCH_2D + 1 + FT__FIT_ROI_DRIFT;
    int after = (m->patch_cells - 1) * m->patch_cell_px - half +
                FT__FIT_SEARCH_2D + 1 + FT__FIT_ROI_DRIFT;
    for (i = 0; i < FT__SM_NPTS; i++) {
        double x = ft__to_level(X[2 * i], l), y = ft__to_level(X[2 * i + 1], l);
        if (ft__is_1d(m, l, i))
            continue;
        n++;
        x0 = x < x0 ? x : x0;
        x1 = x > x1 ? x : x1;
        y0 = y < y0 ? y : y0;
        y1 = y > y1 ? y : y1;
    }
    if (!n || !(x1 - x0 < 1e6 && y1 - y0 < 1e6)) {
        roi[0] = roi[1] = 0;
        roi[2] = roi[3] = INT_MAX / 2; /* all of it */
        return;
    }
    roi[0] = (int)floor(x0) - before;
    roi[1] = (int)floor(y0) - before;
    roi[2] = (int)ceil(x1) + after;
    roi[3] = (int)ceil(y1) + after;
}

/* Fit from an initial shape (image coordinates) with the face rotated by
 * `angle` radians in the image (the crop undoes it), levels first_level
 * down to last_level (0: the whole fit). */
static ft_status ft__fit_core(const ft_shape_model *m, const ft_image *img,
                              const double *init, const double *init2,
                              double angle, int first_level, int last_level,
                              int global, const ft_fit_opts *o,
                              ft_landmarks *out, double *cost)
{
    ft__fitter F;
    ft__eval E;
    ft__pyr pyr;
    ft__src src;
    ft__sim t, ti;
    double s[FT__SM_DIM], X[FT__SM_DIM], Y[FT__SM_DIM], cx, cy, r;
    double Xalt[FT__SM_DIM], X2[FT__SM_DIM], b0[FT__SM_DIM], b1[FT__SM_DIM]; /* k <= 136 */
    int i, l, alt_ok = 0, has2 = 0;
    double cfin = 0; /* the last level's final match cost */
    ft_status st;
    memset(&E, 0, sizeof E);
    memcpy(s, init, sizeof s);
    r = ft__shape_normalise(s, &cx, &cy);
    if (!(r > 0.5))
        return FT_ERR_RANGE;
    t.a = cos(angle) * r / m->crop_scale;
    t.b = sin(angle) * r / m->crop_scale;
    {
        double hx, hy;
        ft__sim c0 = t;
        c0.tx = c0.ty = 0;
        ft__sim_apply(&c0, (m->crop_size - 1) * 0.5, (m->crop_size - 1) * 0.5,
                      &hx, &hy);
        t.tx = cx - hx;
        t.ty = cy - hy;
    }
    ti = ft__sim_inverse(&t);
    st = ft__fitter_init(&F, m, o);
    if (st != FT_OK)
        return st;
    /* one grey source for every crop of this fit */
    st = ft__src_build(img, &t, m->crop_size, m->n_levels, &src);
    if (st == FT_OK)
        st = ft__pyr_build(m, &src, &t, 0, first_level, first_level, NULL, &pyr);
    if (st != FT_OK) {
        ft__src_free(&src);
        ft__fitter_free(&F);
        return st;
    }
    for (i = 0; i < FT__SM_NPTS; i++)
        ft__sim_apply(&ti, init[2 * i], init[2 * i + 1], &Y[2 * i], &Y[2 * i + 1]);
    /* start from the closest valid shape */
    ft__fit_shape(&F, Y, X);
    if (first_level > m->n_levels - 1)
        first_level = m->n_levels - 1;
    ft__eval_begin(&E, m, &pyr.lv[first_level], first_level, X,
                   FT__FIT_CACHE_R_COARSE);
    if (first_level == m->n_levels - 1 && global) {
        /* roll hypotheses: the box says nothing about in-plane rotation and
         * the coarse profiles are upright; keep the crop rotation whose
         * coarse global search at the start's scale matches best */
        static const double rolls[] = {-FT__FIT_ROLL, FT__FIT_ROLL};
        double best = ft__global_search(&E, &F, X, FT__FIT_ROLL_EVERY, 0, 0, NULL, NULL);
        size_t k;
        /* an upright match this clear never lost to a roll on 524 faces
         * (300-W val and 300 held-out training faces): skip them */
        for (k = 0; k < sizeof rolls / sizeof rolls[0] && FT__FIT_ROLL > 0 &&
                    best >= FT__FIT_ROLL_SKIP;
             k++) {
            double c = (m->crop_size - 1) * 0.5, v;
            ft__sim rot = {cos(rolls[k]), sin(rolls[k]), 0, 0}, ta;
            ft__pyr pa;
            ft__eval Ea;
            rot.tx = c - (rot.a * c - rot.b * c);
            rot.ty = c - (rot.b * c + rot.a * c);
            ta = ft__sim_compose(&t, &rot);
            if (ft__pyr_build(m, &src, &ta, 0, first_level, first_level, NULL, &pa) != FT_OK)
                continue;
            memset(&Ea, 0, sizeof Ea);
            ft__eval_begin(&Ea, m, &pa.lv[first_level], first_level, X, 0);
            v = ft__global_search(&Ea, &F, X, FT__FIT_ROLL_EVERY, 0, 0, NULL, NULL);
            ft__eval_free(&Ea);
            if (v < best * (1 - FT__FIT_ROLL_MARGIN)) {
                best = v;
                ft__pyr_free(&pyr);
                pyr = pa;
                t = ta;
                ti = ft__sim_inverse(&t);
                ft__eval_begin(&E, m, &pyr.lv[first_level], first_level, X,
                               FT__FIT_CACHE_R_COARSE);
            } else {
                ft__pyr_free(&pa);
            }
        }
        ft__global_search(&E, &F, X, 1, 1, 1, Xalt, &alt_ok);
        if (init2) {
            /* the other prior's placement, as the closest valid shape in
             * this crop (b restored: the starts begin alike) */
            double Y2[FT__SM_DIM];
            memcpy(b0, F.b, (size_t)F.k * sizeof *b0);
            for (i = 0; i < FT__SM_NPTS; i++)
                ft__sim_apply(&ti, init2[2 * i], init2[2 * i + 1], &Y2[2 * i], &Y2[2 * i + 1]);
            ft__fit_shape(&F, Y2, X2);
            memcpy(F.b, b0, (size_t)F.k * sizeof *b0);
            has2 = 1;
        }
    }
    for (l = first_level; l >= last_level; l--) {
        double ridge = FT__FIT_RIDGE * pow(FT__FIT_RIDGE_GROWTH, l);
        if (l == first_level && (alt_ok || has2)) {
            /* several starts (the global search's best, its best in another
             * basin, the other box prior's placement): a few iterations of
             * each, then the one with the better weighted match cost goes
             * on to convergence */
            double *cand[3], best_c = 1e300, c;
            int nc = 0, q, bq = 0;
            int trial = o->max_iters < FT__FIT_ALT_TRIAL ? o->max_iters : FT__FIT_ALT_TRIAL;
            cand[nc++] = X;
            if (alt_ok)
                cand[nc++] = Xalt;
            if (has2)
                cand[nc++] = X2;
            memcpy(b0, F.b, (size_t)F.k * sizeof *b0);
            for (q = 0; q < nc && st == FT_OK; q++) {
                memcpy(F.b, b0, (size_t)F.k * sizeof *b0);
                st = ft__level_iterate(&F, &E, ridge, trial, cand[q], Y, &c);
                if (st == FT_OK && c < best_c) {
                    best_c = c;
                    bq = q;
                    memcpy(b1, F.b, (size_t)F.k * sizeof *b1);
                }
            }
            if (st == FT_OK) {
                if (bq > 0)
                    memcpy(X, cand[bq], sizeof X);
                memcpy(F.b, b1, (size_t)F.k * sizeof *b1);
                cfin = best_c;
                if (o->max_iters > trial)
                    st = ft__level_iterate(&F, &E, ridge, o->max_iters - trial, X, Y, &cfin);
            }
        } else {
            st = ft__level_iterate(&F, &E, ridge, o->max_iters, X, Y, &cfin);
        }
        if (st != FT_OK)
            break;
        if (l > last_level) {
            /* re-crop upright at the model's scale around the shape found:
             * the finer levels were trained on such crops */
            double Xi[FT__SM_DIM];
            int roi[4];
            for (i = 0; i < FT__SM_NPTS; i++)
                ft__sim_apply(&t, X[2 * i], X[2 * i + 1], &Xi[2 * i], &Xi[2 * i + 1]);
            t = ft__crop_for_shape(m, Xi);
            ti = ft__sim_inverse(&t);
            for (i = 0; i < FT__SM_NPTS; i++)
                ft__sim_apply(&ti, Xi[2 * i], Xi[2 * i + 1], &X[2 * i], &X[2 * i + 1]);
            ft__pyr_free(&pyr);
            ft__cell_roi(m, l - 1, X, roi);
            st = ft__pyr_build(m, &src, &t, 0, l - 1, l - 1, roi, &pyr);
            if (st != FT_OK) {
                ft__eval_free(&E);
                ft__src_free(&src);
                ft__fitter_free(&F);
                return st;
            }
            ft__eval_begin(&E, m, &pyr.lv[l - 1], l - 1, X, FT__FIT_CACHE_R);
        }
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        double x, y;
        ft__sim_apply(&t, X[2 * i], X[2 * i + 1], &x, &y);
        out->pt[i].x = (float)x;
        out->pt[i].y = (float)y;
    }
    if (cost)
        *cost = cfin;
    ft__eval_free(&E);
    ft__pyr_free(&pyr);
    ft__src_free(&src);
    ft__fitter_free(&F);
    return st;
}

static ft_status ft__check_common(const ft_shape_model *m, const ft_image *img,
                                  const ft_fit_opts *opts, ft_fit_opts *o,
                                  ft_landmarks *out)
{
    int i;
    if (!m || !img || !out || !img->data || img->width < 1 || img->height < 1 ||
        (img->channels != 1 && img->channels != 3 && img->channels != 4))
        return FT_ERR_INVALID_ARG;
    if (opts)
        *o = *opts;
    else
        ft_fit_opts_init(o);
    if (o->max_iters < 1 || o->max_iters > 50 || o->method < FT_FIT_AUTO ||
        o->method > FT_FIT_ASM || !(fabsf(o->angle) <= 180))
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < 5 && o->use_weights; i++)
        if (!(o->weights[i] > 0 && o->weights[i] < 1e3f))
            return FT_ERR_INVALID_ARG;
    return FT_OK;
}

/* The mean shape placed in a face box by a box prior (pr NULL: a generic
 * placement); centre and radius out when asked. */
static void ft__prior_place(const ft_shape_model *m, const ft__box_prior *pr,
                            const ft_rect *box, double *shape, double *ocx,
                            double *ocy, double *or_)
{
    double cx, cy, r;
    int i;
    if (pr) {
        cx = box->x + box->w * 0.5 + pr->dx * box->w;
        cy = box->y + box->h * 0.5 + pr->dy * box->h;
        r = pr->scale * box->w;
    } else {
        cx = box->x + box->w * 0.5;
        cy = box->y + box->h * 0.55;
        r = 0.35 * box->w;
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        shape[2 * i] = cx + r * m->mean[2 * i];
        shape[2 * i + 1] = cy + r * m->mean[2 * i + 1];
    }
    if (ocx) {
        *ocx = cx;
        *ocy = cy;
        *or_ = r;
    }
}

/* Fit from a box's placements (init, and init2 or NULL), then check the
 * result: a final match cost above FT__FIT_RETRY (2% of the good fits on
 * 300-W val and on 300 held-out training faces end there, a third of the
 * failures do) re-runs the whole fit from init2 alone and from init
 * scaled by 0.8 and 1.25 (beyond the global search's scales), and keeps
 * the fit that matches best. */
static ft_status ft__fit_checked(const ft_shape_model *m, const ft_image *img,
                                 const double *init, const double *init2,
                                 double angle, const ft_fit_opts *o,
                                 ft_landmarks *out)
{
    static const double rescale[] = {0.8, 1.25};
    double c, cr, re[FT__SM_DIM];
    ft_landmarks alt;
    size_t k;
    ft_status st = ft__fit_core(m, img, init, init2, angle, m->n_levels - 1, 0, 1,
                                o, out, &c);
    if (st != FT_OK)
        return st;
    /* a retry that cannot run (a start too small, no memory) leaves the
     * first fit standing */
    for (k = 0; k <= sizeof rescale / sizeof rescale[0] && c > FT__FIT_RETRY; k++) {
        const double *from = re;
        if (k == 0) {
            if (!init2)
                continue;
            from = init2;
        } else {
            /* about the start's mean point (level 0: image coordinates) */
            double mx = 0, my = 0;
            int i;
            for (i = 0; i < FT__SM_NPTS; i++) {
                mx += init[2 * i] / FT__SM_NPTS;
                my += init[2 * i + 1] / FT__SM_NPTS;
            }
            ft__scale_shift(init, mx, my, 0, rescale[k - 1], 0, 0, re);
        }
        if (ft__fit_core(m, img, from, NULL, angle, m->n_levels - 1, 0, 1, o, &alt,
                         &cr) == FT_OK &&
            cr < c) {
            c = cr;
            *out = alt;
        }
    }
    return FT_OK;
}

/* The ASM's starts from a box (and eyes or NULL): init, init2 (the other
 * box prior's placement, when *has2) and the roll angle in radians. */
static void ft__asm_starts(const ft_shape_model *m, const ft_rect *box,
                           const ft_point *eyes, const ft_fit_opts *o,
                           double *init, double *init2, int *has2_out,
                           double *angle_out)
{
    const ft__box_prior *pr = NULL;
    double cx, cy, r, angle = 0;
    int i, has2 = 0;
    for (i = 0; i < m->n_priors; i++)
        if (m->priors[i].kind == o->box_kind)
            pr = &m->priors[i];
    if (!pr && m->n_priors > 0)
        pr = &m->priors[0];
    ft__prior_place(m, pr, box, init, &cx, &cy, &r);
    if (pr && o->box_kind == FT_BOX_DETECTOR) {
        /* the detector's boxes vary more with the face than the 300-W
         * ones: the 300-W prior's placement is another start */
        for (i = 0; i < m->n_priors && !has2; i++)
            if (m->priors[i].kind != o->box_kind) {
                ft__prior_place(m, &m->priors[i], box, init2, NULL, NULL, NULL);
                has2 = 1;
            }
    }
    if (eyes && isfinite(eyes[0].x) && isfinite(eyes[0].y) &&
        isfinite(eyes[1].x) && isfinite(eyes[1].y)) {
        /* mean eye centres aligned to the given eyes, when consistent */
        double src[4] = {0, 0, 0, 0}, dst[4];
        ft__sim te;
        for (i = 36; i < 42; i++) {
            src[0] += m->mean[2 * i] / 6;
            src[1] += m->mean[2 * i + 1] / 6;
            src[2] += m->mean[2 * (i + 6)] / 6;
            src[3] += m->mean[2 * (i + 6) + 1] / 6;
        }
        dst[0] = eyes[0].x; dst[1] = eyes[0].y;
        dst[2] = eyes[1].x; dst[3] = eyes[1].y;
        te = ft__sim_fit(src, dst, NULL, 2);
        {
            double sc = hypot(te.a, te.b), ang = atan2(te.b, te.a);
            double ecx, ecy;
            ft__sim_apply(&te, 0, 0, &ecx, &ecy);
            if (sc > 0.7 * r && sc < 1.4 * r && fabs(ang) < 0.6 &&
                hypot(ecx - cx, ecy - cy) < 0.25 * box->w) {
                for (i = 0; i < FT__SM_NPTS; i++)
                    ft__sim_apply(&te, m->mean[2 * i], m->mean[2 * i + 1],
                                  &init[2 * i], &init[2 * i + 1]);
                angle = ang;
                has2 = 0; /* the eyes place the face well enough */
            }
        }
    }
    *has2_out = has2;
    *angle_out = angle;
}

/* The box checks of ft_shape_fit. */
static ft_status ft__check_box(const ft_image *img, const ft_rect *box)
{
    if (!box)
        return FT_ERR_INVALID_ARG;
    if (!(isfinite(box->x) && isfinite(box->y) && isfinite(box->w) &&
          isfinite(box->h)) || !(box->w >= 4 && box->h >= 4))
        return FT_ERR_RANGE;
    /* the box must overlap the image by at least half of its area */
    {
        double x0 = box->x > 0 ? box->x : 0, y0 = box->y > 0 ? box->y : 0;
        double x1 = box->x + box->w, y1 = box->y + box->h;
        if (x1 > img->width) x1 = img->width;
        if (y1 > img->height) y1 = img->height;
        if (x1 <= x0 || y1 <= y0 ||
            (x1 - x0) * (y1 - y0) < 0.5 * (double)box->w * box->h)
            return FT_ERR_RANGE;
    }
    return FT_OK;
}

ft_status ft__asm_fit_levels(const ft_shape_model *m, const ft_image *img,
                             const ft_rect *box, const ft_point *eyes,
                             const ft_fit_opts *opts, int last_level,
                             ft_landmarks *out)
{
    ft_fit_opts o;
    double init[FT__SM_DIM], init2[FT__SM_DIM], angle;
    int has2;
    ft_status st = ft__check_common(m, img, opts, &o, out);
    if (st == FT_OK)
        st = ft__check_box(img, box);
    if (st != FT_OK)
        return st;
    if (last_level < 0)
        last_level = 0;
    if (last_level > m->n_levels - 1)
        last_level = m->n_levels - 1;
    ft__asm_starts(m, box, eyes, &o, init, init2, &has2, &angle);
    return ft__fit_core(m, img, init, has2 ? init2 : NULL, angle, m->n_levels - 1,
                        last_level, 1, &o, out, NULL);
}

ft_status ft__asm_fit_box(const ft_shape_model *m, const ft_image *img,
                          const ft_rect *box, const ft_point *eyes,
                          const ft_fit_opts *o, ft_landmarks *out)
{
    double init[FT__SM_DIM], init2[FT__SM_DIM], angle;
    int has2;
    ft__asm_starts(m, box, eyes, o, init, init2, &has2, &angle);
    return ft__fit_checked(m, img, init, has2 ? init2 : NULL, angle, o, out);
}

static ft_status ft__shape_fit_impl(const ft_shape_model *m, const ft_image *img,
                       const ft_rect *box, const ft_point *eyes,
                       const ft_fit_opts *opts, ft_landmarks *out, double *spread)
{
    ft_fit_opts o;
    ft_status st = ft__check_common(m, img, opts, &o, out);
    if (spread)
        *spread = -1;
    if (st != FT_OK)
        return st;
    st = ft__check_box(img, box);
    if (st != FT_OK)
        return st;
    if (ft__ert_wanted(m, &o, 0, &st))
        return ft__ert_fit_box_spread(m, img, box, eyes, &o, out, spread);
    if (st != FT_OK)
        return st;
    return ft__asm_fit_box(m, img, box, eyes, &o, out);
}

ft_status ft__shape_fit_spread(const ft_shape_model *m, const ft_image *img,
                               const ft_rect *box, const ft_point *eyes,
                               const ft_fit_opts *opts, ft_landmarks *out,
                               double *spread)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__shape_fit_impl(m, img, box, eyes, opts, out, spread), seq);
}

ft_status ft_shape_fit(const ft_shape_model *m, const ft_image *img,
                       const ft_rect *box, const ft_point *eyes,
                       const ft_fit_opts *opts, ft_landmarks *out)
{
    if (ft__image_check(img) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__shape_fit_spread(m, img, box, eyes, opts, out, NULL);
}

ft_status ft__asm_fit_from(const ft_shape_model *m, const ft_image *img,
                           const ft_landmarks *start, const ft_fit_opts *opts,
                           int first_level, int global, ft_landmarks *out,
                           double *cost)
{
    ft_fit_opts o;
    double init[FT__SM_DIM], src[FT__SM_DIM];
    ft__sim t;
    int i;
    ft_status st = ft__check_common(m, img, opts, &o, out);
    if (st != FT_OK)
        return st;
    if (!start)
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < FT__SM_NPTS; i++) {
        if (!isfinite(start->pt[i].x) || !isfinite(start->pt[i].y) ||
            fabsf(start->pt[i].x) > 1e6f || fabsf(start->pt[i].y) > 1e6f)
            return FT_ERR_RANGE;
        init[2 * i] = start->pt[i].x;
        init[2 * i + 1] = start->pt[i].y;
        src[2 * i] = m->mean[2 * i];
        src[2 * i + 1] = m->mean[2 * i + 1];
    }
    if (ft_landmarks_check(start, img->width, img->height,
                           0.5f * (float)(img->width + img->height)) != FT_OK)
        return FT_ERR_RANGE;
    t = ft__sim_fit(src, init, NULL, FT__SM_NPTS);
    /* a good start needs no coarse search: begin one level above the finest */
    if (first_level < 0 || first_level > m->n_levels - 1)
        first_level = m->n_levels > 1 ? 1 : 0;
    return ft__fit_core(m, img, init, NULL, atan2(t.b, t.a), first_level, 0,
                        global && first_level == m->n_levels - 1, &o, out, cost);
}

ft_status ft_shape_fit_from(const ft_shape_model *m, const ft_image *img,
                            const ft_landmarks *start, const ft_fit_opts *opts,
                            ft_landmarks *out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__asm_fit_from(m, img, start, opts, -1, 0, out, NULL), seq);
}
