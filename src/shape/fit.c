/* ASM fitting: coarse-to-fine profile search along the normals (contour)
 * and over a small 2D window (inner points), then the weighted similarity
 * alignment and the weighted least-squares projection onto the shape
 * space with bounded parameters (DESIGN.md section 1). All state lives on
 * the stack or in per-call allocations: a model may be shared by threads. */
#include <math.h>
#include <string.h>

#include <lapacke.h>

#include "facetoon/landmarks.h"
#include "shape_internal.h"

#define FT__FIT_SEARCH_1D 1      /* normal offsets searched, level pixels */
#define FT__FIT_SEARCH_2D 3      /* 2D window radius above level 0 */
#define FT__FIT_GLOBAL 5         /* global shift search radius, coarsest level */
#define FT__FIT_GLOBAL_STEP 1    /* ... on a grid of this step (level px) */
#define FT__FIT_ROLL 0.35        /* roll hypotheses +-20 degrees from a box */
#define FT__FIT_ROLL_EVERY 2      /* ... judged on every 2nd point */
#define FT__FIT_ROLL_MARGIN 0.05  /* ... kept when this much better */
#define FT__FIT_BOUND 3.0        /* |b_k| <= 3 sqrt(lambda_k) */
#define FT__FIT_RIDGE 5e-3       /* prior term of the LS fit of b, level 0 */
#define FT__FIT_RIDGE_GROWTH 3.0 /* ... times this per coarser level */
#define FT__FIT_QUALITY 2.0      /* weight / (1 + a * excess match cost) */
#define FT__FIT_CONVERGED 0.1    /* mean move (level px) that ends a level */

void ft_fit_opts_init(ft_fit_opts *o)
{
    int i;
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->use_weights = 1;
    for (i = 0; i < 5; i++)
        o->weights[i] = ft__default_weights[i];
    o->max_iters = 6;
    o->box_kind = FT_BOX_DETECTOR;
}

typedef struct ft__fitter {
    const ft_shape_model *m;
    int k;                      /* modes */
    double w0[FT__SM_NPTS];     /* component weights, mean 1 */
    double w[FT__SM_NPTS];      /* point weights in use */
    double *chol;               /* k x k Cholesky factor of P^T W P + R */
    double *b;                  /* k */
    double *rhs;                /* k */
} ft__fitter;

/* (Re)build the Cholesky factor of P^T W P + ridge * Lambda^-1. */
static ft_status ft__fitter_ridge(ft__fitter *F, double ridge)
{
    const ft_shape_model *m = F->m;
    int k = F->k, i, j, p;
    for (i = 0; i < k; i++) {
        const float *pi = m->modes + (size_t)i * FT__SM_DIM;
        for (j = i; j < k; j++) {
            const float *pj = m->modes + (size_t)j * FT__SM_DIM;
            double s = 0;
            for (p = 0; p < FT__SM_NPTS; p++)
                s += F->w[p] * ((double)pi[2 * p] * pj[2 * p] +
                                (double)pi[2 * p + 1] * pj[2 * p + 1]);
            F->chol[i * k + j] = s;
        }
        for (j = 0; j < i; j++)
            F->chol[i * k + j] = 0;
        F->chol[i * k + i] += ridge / m->evals[i];
    }
    if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', k, F->chol, k) != 0)
        return FT_ERR_INTERNAL;
    return FT_OK;
}

static ft_status ft__fitter_init(ft__fitter *F, const ft_shape_model *m,
                                 const ft_fit_opts *o)
{
    int k = m->n_modes, p;
    double wsum = 0;
    ft_status st;
    memset(F, 0, sizeof *F);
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
    F->chol = ft__calloc((size_t)k * k + 2 * (size_t)k, sizeof(double));
    if (!F->chol)
        return FT_ERR_NOMEM;
    F->b = F->chol + (size_t)k * k;
    F->rhs = F->b + k;
    st = ft__fitter_ridge(F, FT__FIT_RIDGE);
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

static void ft__model_shape(const ft_shape_model *m, const double *b,
                            double *x)
{
    int j, q;
    for (j = 0; j < FT__SM_DIM; j++)
        x[j] = m->mean[j];
    for (q = 0; q < m->n_modes; q++) {
        const float *pq = m->modes + (size_t)q * FT__SM_DIM;
        double bq = b[q];
        if (bq == 0)
            continue;
        for (j = 0; j < FT__SM_DIM; j++)
            x[j] += bq * pq[j];
    }
}

/* Fit the model to suggested points Y (crop coordinates); result in X. */
static void ft__fit_shape(ft__fitter *F, const double *Y, double *X)
{
    const ft_shape_model *m = F->m;
    double x[FT__SM_DIM], y[FT__SM_DIM];
    ft__sim t = {1, 0, 0, 0}, ti;
    int it, j, q, p, k = F->k;
    for (it = 0; it < 3; it++) {
        ft__model_shape(m, F->b, x);
        t = ft__sim_fit(x, Y, F->w, FT__SM_NPTS);
        ti = ft__sim_inverse(&t);
        for (p = 0; p < FT__SM_NPTS; p++)
            ft__sim_apply(&ti, Y[2 * p], Y[2 * p + 1], &y[2 * p], &y[2 * p + 1]);
        for (q = 0; q < k; q++) {
            const float *pq = m->modes + (size_t)q * FT__SM_DIM;
            double s = 0;
            for (p = 0; p < FT__SM_NPTS; p++)
                s += F->w[p] * (pq[2 * p] * (y[2 * p] - m->mean[2 * p]) +
                                pq[2 * p + 1] * (y[2 * p + 1] - m->mean[2 * p + 1]));
            F->rhs[q] = s;
        }
        if (LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'U', k, 1, F->chol, k, F->rhs, 1) != 0)
            break;
        for (q = 0; q < k; q++) {
            double lim = FT__FIT_BOUND * sqrt(m->evals[q]);
            F->b[q] = F->rhs[q] > lim ? lim : (F->rhs[q] < -lim ? -lim : F->rhs[q]);
        }
    }
    ft__model_shape(m, F->b, x);
    t = ft__sim_fit(x, Y, F->w, FT__SM_NPTS);
    for (j = 0; j < FT__SM_NPTS; j++)
        ft__sim_apply(&t, x[2 * j], x[2 * j + 1], &X[2 * j], &X[2 * j + 1]);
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
static void ft__suggest(const ft_shape_model *m, const ft__level *L, int l,
                        const double *X, double *Y, double *q)
{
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
            int u0 = (int)lround(ls[2 * i]), v0 = (int)lround(ls[2 * i + 1]);
            int du, dv, bu = 0, bv = 0, c = S / 2, pass;
            double fu, fv;
            float bd;
            for (dv = 0; dv < S; dv++)
                for (du = 0; du < S; du++)
                    dist[dv][du] = -1;
#define FT__COST(DU, DV)                                                      \
    (dist[(DV) + c][(DU) + c] >= 0                                            \
         ? dist[(DV) + c][(DU) + c]                                           \
         : (ft__desc2d(m, L, u0 + (DU), v0 + (DV), g),                         \
            dist[(DV) + c][(DU) + c] = ft__prof_dist(p, g)))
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

/* The final global search uses every 2D-profiled point (every other one
 * costs 20% less time but 0.0017 more NME on 300-W val); comparing roll
 * hypotheses, every other point is enough (same NME, measured). */
#define FT__GLOBAL_POINT(m, l, i) (!ft__is_1d(m, l, i) && (i) % every == 0)

/* Global search at the coarsest level for the scale and shift of the
 * whole shape that best match the inner points' profile models: each
 * point's cost map over a window, normalised by its own mean so no point
 * dominates, summed (weighted) over the points for every candidate. */
static double ft__global_search(const ft_shape_model *m, const ft__level *L,
                                int l, const ft__fitter *F, double *X, int S,
                                int every, int apply)
{
    /* shifts -G..G and cost maps -M..M, both on a grid of step S (level
     * pixels); the local search that follows refines to the pixel. Returns
     * the best total (mean normalised cost); moves X when apply. */
    enum { G = FT__FIT_GLOBAL, NGMAX = 2 * G + 1 };
    /* margin 3 (level px) for the scale hypotheses' displacement */
    const int M = G + 2 + S, N = 2 * (M / S) + 1, NG = 2 * (G / S) + 1;
    static const double scales[] = {0.88, 0.94, 1.0, 1.06, 1.12};
    enum { NS = sizeof scales / sizeof scales[0] };
    float g[FT__SM_MAX_DESC];
    float *cost;
    double total[NS][NGMAX][NGMAX], cx = 0, cy = 0, best;
    int npts = 0;
    int i, k, si, a, b, bs = NS / 2, ba = NG / 2, bb = NG / 2,
        u0[FT__SM_NPTS], v0[FT__SM_NPTS];
    cost = ft__alloc_array((size_t)FT__SM_NPTS * N * N, sizeof *cost);
    if (!cost)
        return 1e30; /* keep the start; the local search still runs */
    memset(total, 0, sizeof total);
    for (i = 0; i < FT__SM_NPTS; i++) {
        cx += ft__to_level(X[2 * i], l) / FT__SM_NPTS;
        cy += ft__to_level(X[2 * i + 1], l) / FT__SM_NPTS;
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        const ft__profile *p = &m->prof[l * FT__SM_NPTS + i];
        float *c = cost + (size_t)i * N * N;
        double mean = 0;
        if (!FT__GLOBAL_POINT(m, l, i))
            continue;
        npts++;
        u0[i] = (int)lround(ft__to_level(X[2 * i], l));
        v0[i] = (int)lround(ft__to_level(X[2 * i + 1], l));
        for (k = 0; k < N * N; k++) {
            ft__desc2d(m, L, u0[i] + (k % N) * S - (M / S) * S,
                       v0[i] + (k / N) * S - (M / S) * S, g);
            c[k] = ft__prof_dist(p, g);
            mean += c[k];
        }
        mean = (double)N * N / (mean + 1e-9);
        for (k = 0; k < N * N; k++)
            c[k] = (float)(c[k] * mean * F->w[i]);
    }
    for (si = 0; si < NS; si++)
        for (i = 0; i < FT__SM_NPTS; i++) {
            const float *c = cost + (size_t)i * N * N;
            double x = ft__to_level(X[2 * i], l), y = ft__to_level(X[2 * i + 1], l);
            int su, sv, lim = M / S - G / S;
            if (!FT__GLOBAL_POINT(m, l, i))
                continue;
            /* where scaling moves the point, in grid steps */
            su = (int)lround((cx + scales[si] * (x - cx) - u0[i]) / S);
            sv = (int)lround((cy + scales[si] * (y - cy) - v0[i]) / S);
            su = ft__clampi(su, -lim, lim);
            sv = ft__clampi(sv, -lim, lim);
            for (b = 0; b < NG; b++)
                for (a = 0; a < NG; a++)
                    total[si][b][a] += c[(sv + b - NG / 2 + N / 2) * N +
                                         (su + a - NG / 2 + N / 2)];
        }
    best = total[bs][bb][ba];
    for (si = 0; si < NS; si++)
        for (b = 0; b < NG; b++)
            for (a = 0; a < NG; a++)
                if (total[si][b][a] < best) {
                    best = total[si][b][a];
                    bs = si;
                    ba = a;
                    bb = b;
                }
    ft__free(cost);
    if (apply) {
        double cx0 = ft__from_level(cx, l), cy0 = ft__from_level(cy, l);
        double du = (double)((ba - NG / 2) * S) * (1 << l);
        double dv = (double)((bb - NG / 2) * S) * (1 << l);
        for (i = 0; i < FT__SM_NPTS; i++) {
            X[2 * i] = cx0 + scales[bs] * (X[2 * i] - cx0) + du;
            X[2 * i + 1] = cy0 + scales[bs] * (X[2 * i + 1] - cy0) + dv;
        }
    }
    return npts ? best / npts : 1e30;
}

/* Fit from an initial shape (image coordinates) with the face rotated by
 * `angle` radians in the image (the crop undoes it). */
static ft_status ft__fit_core(const ft_shape_model *m, const ft_image *img,
                              const double *init, double angle,
                              int first_level, int global,
                              const ft_fit_opts *o, ft_landmarks *out)
{
    ft__fitter F;
    ft__pyr pyr;
    ft__src src;
    ft__sim t, ti;
    double s[FT__SM_DIM], X[FT__SM_DIM], Y[FT__SM_DIM], cx, cy, r;
    int i, l, it;
    ft_status st;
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
    st = ft__src_build(img, &t, m->crop_size, &src);
    if (st == FT_OK)
        st = ft__pyr_build(m, &src, &t, 0, 0, first_level, &pyr);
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
    if (first_level == m->n_levels - 1 && global) {
        /* roll hypotheses: the box says nothing about in-plane rotation and
         * the coarse profiles are upright; keep the crop rotation whose
         * (cheap, step-2) global search matches best */
        static const double rolls[] = {-FT__FIT_ROLL, FT__FIT_ROLL};
        double best = ft__global_search(m, &pyr.lv[first_level], first_level, &F,
                                        X, 2, FT__FIT_ROLL_EVERY, 0);
        size_t k;
        for (k = 0; k < sizeof rolls / sizeof rolls[0] && FT__FIT_ROLL > 0; k++) {
            double c = (m->crop_size - 1) * 0.5, v;
            ft__sim rot = {cos(rolls[k]), sin(rolls[k]), 0, 0}, ta;
            ft__pyr pa;
            rot.tx = c - (rot.a * c - rot.b * c);
            rot.ty = c - (rot.b * c + rot.a * c);
            ta = ft__sim_compose(&t, &rot);
            if (ft__pyr_build(m, &src, &ta, 0, first_level, first_level, &pa) != FT_OK)
                continue;
            v = ft__global_search(m, &pa.lv[first_level], first_level, &F, X, 2,
                                  FT__FIT_ROLL_EVERY, 0);
            if (v < best * (1 - FT__FIT_ROLL_MARGIN)) {
                best = v;
                ft__pyr_free(&pyr);
                pyr = pa;
                t = ta;
                ti = ft__sim_inverse(&t);
            } else {
                ft__pyr_free(&pa);
            }
        }
        ft__global_search(m, &pyr.lv[first_level], first_level, &F, X,
                          FT__FIT_GLOBAL_STEP, 1, 1);
    }
    for (l = first_level; l >= 0; l--) {
        double ridge = FT__FIT_RIDGE * pow(FT__FIT_RIDGE_GROWTH, l);
        for (it = 0; it < o->max_iters; it++) {
            double move = 0, Xn[FT__SM_DIM], q[FT__SM_NPTS];
            ft__suggest(m, &pyr.lv[l], l, X, Y, q);
            {
                /* scale each point's weight by its match quality: a cost
                 * above the descriptor length (the expected Mahalanobis
                 * distance of a true match) lowers the weight */
                for (i = 0; i < FT__SM_NPTS; i++) {
                    double e = q[i] - 1;
                    F.w[i] = F.w0[i] / (1 + FT__FIT_QUALITY * (e > 0 ? e : 0));
                }
                st = ft__fitter_ridge(&F, ridge);
                if (st != FT_OK)
                    break;
            }
            ft__fit_shape(&F, Y, Xn);
            for (i = 0; i < FT__SM_NPTS; i++)
                move += hypot(Xn[2 * i] - X[2 * i], Xn[2 * i + 1] - X[2 * i + 1]);
            memcpy(X, Xn, sizeof X);
            if (move / FT__SM_NPTS < FT__FIT_CONVERGED * (1 << l))
                break;
        }
        if (l > 0) {
            /* re-crop upright at the model's scale around the shape found:
             * the finer levels were trained on such crops */
            double Xi[FT__SM_DIM];
            for (i = 0; i < FT__SM_NPTS; i++)
                ft__sim_apply(&t, X[2 * i], X[2 * i + 1], &Xi[2 * i], &Xi[2 * i + 1]);
            t = ft__crop_for_shape(m, Xi);
            ti = ft__sim_inverse(&t);
            ft__pyr_free(&pyr);
            st = ft__pyr_build(m, &src, &t, 0, 0, l - 1, &pyr);
            if (st != FT_OK) {
                ft__src_free(&src);
                ft__fitter_free(&F);
                return st;
            }
            for (i = 0; i < FT__SM_NPTS; i++)
                ft__sim_apply(&ti, Xi[2 * i], Xi[2 * i + 1], &X[2 * i], &X[2 * i + 1]);
        }
    }
    for (i = 0; i < FT__SM_NPTS; i++) {
        double x, y;
        ft__sim_apply(&t, X[2 * i], X[2 * i + 1], &x, &y);
        out->pt[i].x = (float)x;
        out->pt[i].y = (float)y;
    }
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
    if (o->max_iters < 1 || o->max_iters > 50)
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < 5 && o->use_weights; i++)
        if (!(o->weights[i] > 0 && o->weights[i] < 1e3f))
            return FT_ERR_INVALID_ARG;
    return FT_OK;
}

ft_status ft_shape_fit(const ft_shape_model *m, const ft_image *img,
                       const ft_rect *box, const ft_point *eyes,
                       const ft_fit_opts *opts, ft_landmarks *out)
{
    ft_fit_opts o;
    const ft__box_prior *pr = NULL;
    double init[FT__SM_DIM], cx, cy, r, angle = 0;
    int i;
    ft_status st = ft__check_common(m, img, opts, &o, out);
    if (st != FT_OK)
        return st;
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
    for (i = 0; i < m->n_priors; i++)
        if (m->priors[i].kind == o.box_kind)
            pr = &m->priors[i];
    if (!pr && m->n_priors > 0)
        pr = &m->priors[0];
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
        init[2 * i] = cx + r * m->mean[2 * i];
        init[2 * i + 1] = cy + r * m->mean[2 * i + 1];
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
            }
        }
    }
    return ft__fit_core(m, img, init, angle, m->n_levels - 1, 1, &o, out);
}

ft_status ft_shape_fit_from(const ft_shape_model *m, const ft_image *img,
                            const ft_landmarks *start, const ft_fit_opts *opts,
                            ft_landmarks *out)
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
    return ft__fit_core(m, img, init, atan2(t.b, t.a),
                        m->n_levels > 1 ? 1 : 0, 0, &o, out);
}
