/* ASM training: generalised Procrustes alignment, PCA of the shapes
 * (LAPACKE), box-to-shape priors, and per-landmark profile models at each
 * pyramid level (1D normal gradient profiles on the contour, 2D
 * gradient-orientation patches inside the face), mean + inverse covariance. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/parallel.h"
#include "shape/lapack.h"

#include "facetoon/detect.h"
#include "facetoon/image.h"
#include "facetoon/landmarks.h"
#include "ert_comp.h"

/* Geometry of the profiles (model parameters written into the file). */
#define FT__TR_CROP 192
#define FT__TR_CROP_SCALE 44.0f
#define FT__TR_PROF_HALF 4
#define FT__TR_CELLS 3
#define FT__TR_CELL_PX 6
#define FT__TR_BINS 8
#define FT__TR_RANK 12
#define FT__TR_MAX_FACES 100000

void ft_shape_train_opts_init(ft_shape_train_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->variance = 0.98f;
    o->n_levels = 3;
    o->mirror = 1;
    o->use_detector = 1;
    o->contour_2d = 1;
    o->cascade = 1;
    o->seed = 1;
    o->ert_stages = 10;
    o->ert_trees = 500;
    o->ert_depth = 4;
    o->ert_oversample = 20;
    o->ert_local = 50;
    o->ert_shape_starts = 1;
    o->ert_weights = 1;
    o->ert_restart = 0;
    o->threads = 2;
    o->components = 1;
    o->pts_origin = 1;
    o->ert_augment = 0;
    o->ert_augment_starts = 5;
    o->ert_augment_amount = 1.0f;
    o->ert_leaf_reg = 0.0f;
    o->closed_eyes = 2;
    o->chroma = 1;
    o->second_pass = 1;
}

/* opts->closed_eyes and chroma in range (both training entry points) */
static int ft__train_opts_in_range(const ft_shape_train_opts *o, char *detail, size_t cap)
{
    if (o->chroma != 0 && o->chroma != 1) {
        ft__set_detail(detail, cap, "chroma must be 0 or 1");
        return 0;
    }
    if (o->second_pass != 0 && o->second_pass != 1) {
        ft__set_detail(detail, cap, "second_pass must be 0 or 1");
        return 0;
    }
    if (o->ert_chroma < 0 || o->ert_chroma > 1024) {
        ft__set_detail(detail, cap, "cascade chroma points must be 0..1024");
        return 0;
    }
    if (o->closed_eyes >= 0 && o->closed_eyes <= FT__AUG_MAX)
        return 1;
    ft__set_detail(detail, cap, "closed-eye variants must be 0..%d", FT__AUG_MAX);
    return 0;
}

/* the face cascade's second run in the component refinement (ft__ert.n_again):
 * its last FT__ERT_AGAIN_FACE stages, all when it has fewer; none without
 * components or second_pass */
static int ft__face_again(int components, int second_pass, int n_stages)
{
    if (!components || !second_pass)
        return 0;
    return n_stages < FT__ERT_AGAIN_FACE ? n_stages : FT__ERT_AGAIN_FACE;
}

/* the component cascades of the training options (ert_comp_train.c) */
static ft_status ft__train_comp(ft_shape_model *m, const ft__ert_face *ef, int n,
                                const ft_shape_train_opts *o, char *detail,
                                size_t cap)
{
    ft__ertc_train_opts co;
    int k;
    ft__ertc_train_opts_init(&co);
    if (o->second_pass)
        ft__ertc_second_runs(&co);
    for (k = 0; k < 6 && !o->chroma; k++)
        co.size[k].n_chroma = 0;
    co.mirror = o->mirror;
    co.pts_origin = o->pts_origin;
    co.use_weights = o->ert_weights;
    co.n_closed = o->closed_eyes;
    co.seed = o->seed;
    co.threads = o->threads;
    co.progress = o->progress;
    co.user = o->user;
    return ft__ertc_train(m, ef, n, &co, &m->comp, detail, cap);
}

typedef struct ft__face_rec {
    char *name;        /* base name, no extension */
    char *img_path;
    double pts[FT__SM_DIM];
    int has_det;
    ft_rect det;       /* 300-W detector box */
} ft__face_rec;

static int ft__cmp_name(const void *a, const void *b)
{
    const ft__face_rec *x = a, *y = b;
    return strcmp(x->name, y->name);
}

static char *ft__join(const char *dir, const char *name, const char *ext)
{
    size_t n = strlen(dir) + strlen(name) + strlen(ext) + 2;
    char *s = ft__malloc(n);
    if (s)
        snprintf(s, n, "%s/%s%s", dir, name, ext);
    return s;
}

static void ft__free_faces(ft__face_rec *f, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        ft__free(f[i].name);
        ft__free(f[i].img_path);
    }
    ft__free(f);
}

/* index.csv: name,...,det_x0,det_y0,det_x1,det_y1 (last four columns). */
static void ft__read_index(const char *dir, ft__face_rec *f, int n)
{
    char *path = ft__join(dir, "index", ".csv"), line[1024];
    FILE *fp;
    if (!path)
        return;
    fp = fopen(path, "r");
    ft__free(path);
    if (!fp)
        return;
    while (fgets(line, sizeof line, fp)) {
        char *field[32], *p = line;
        double v[4];
        int nf = 0, k, lo = 0, hi = n - 1;
        while (nf < 32) {
            field[nf++] = p;
            p = strchr(p, ',');
            if (!p)
                break;
            *p++ = '\0';
        }
        if (nf < 5)
            continue;
        for (k = 0; k < 4; k++)
            v[k] = strtod(field[nf - 4 + k], NULL);
        while (lo <= hi) {
            int mid = (lo + hi) / 2, c = strcmp(f[mid].name, line);
            if (c == 0) {
                if (v[2] > v[0] && v[3] > v[1]) {
                    f[mid].has_det = 1;
                    f[mid].det.x = (float)v[0];
                    f[mid].det.y = (float)v[1];
                    f[mid].det.w = (float)(v[2] - v[0]);
                    f[mid].det.h = (float)(v[3] - v[1]);
                }
                break;
            }
            if (c < 0)
                lo = mid + 1;
            else
                hi = mid - 1;
        }
    }
    fclose(fp);
}

/* opts->skip, if any, told of a file not trained on */
static void ft__train_skip(const ft_shape_train_opts *o, const char *dir,
                           const char *name, const char *why)
{
    char path[4096];
    if (!o->skip)
        return;
    if (dir)
        snprintf(path, sizeof path, "%s%s%s", dir,
                 dir[0] && dir[strlen(dir) - 1] != '/' ? "/" : "", name);
    else
        snprintf(path, sizeof path, "%s", name);
    o->skip(o->user, path, why);
}

/* A file the listing skips, told to opts->skip once the listing is done
 * and some face is left (none left: the listing's own error says why). */
typedef struct ft__skip_rec {
    char *name, *why;
} ft__skip_rec;

typedef struct ft__skips {
    ft__skip_rec *v;
    int n, cap;
} ft__skips;

static int ft__skips_add(ft__skips *s, const char *name, const char *why)
{
    size_t ln = strlen(name) + 1, lw = strlen(why) + 1;
    char *a;
    if (s->n == s->cap) {
        int nc = s->cap ? 2 * s->cap : 16;
        ft__skip_rec *nv = ft__realloc(s->v, (size_t)nc * sizeof *nv);
        if (!nv)
            return 0;
        s->v = nv;
        s->cap = nc;
    }
    a = ft__malloc(ln + lw);
    if (!a)
        return 0;
    memcpy(a, name, ln);
    memcpy(a + ln, why, lw);
    s->v[s->n].name = a;
    s->v[s->n].why = a + ln;
    s->n++;
    return 1;
}

static int ft__cmp_skip(const void *a, const void *b)
{
    return strcmp(((const ft__skip_rec *)a)->name, ((const ft__skip_rec *)b)->name);
}

static void ft__skips_free(ft__skips *s)
{
    int i;
    for (i = 0; i < s->n; i++)
        ft__free(s->v[i].name);
    ft__free(s->v);
    s->v = NULL;
    s->n = s->cap = 0;
}

static ft_status ft__list_faces(const char *dir, const ft_shape_train_opts *o,
                                ft__face_rec **out, int *nout, char *detail,
                                size_t cap)
{
    int max_faces = o->max_faces;
    DIR *d = opendir(dir);
    struct dirent *e;
    ft__face_rec *f = NULL;
    ft__skips sk = {NULL, 0, 0};
    int n = 0, capn = 0, nbad = 0, nlone = 0;
    char bad[160] = "";   /* the first unreadable .pts and why */
    ft_status st;
    *out = NULL;
    *nout = 0;
    if (!d) {
        ft__set_detail(detail, cap, "cannot open training folder %s: %s", dir,
                       strerror(errno));
        return FT_ERR_IO;
    }
    while ((e = readdir(d)) != NULL) {
        size_t len = strlen(e->d_name);
        char *base, *pts_path, *img = NULL;
        ft_landmarks lm;
        int i;
        static const char *const exts[] = {".jpg", ".png", ".jpeg"};
        size_t k;
        if (len < 5 || strcmp(e->d_name + len - 4, ".pts") != 0)
            continue;
        if (n >= FT__TR_MAX_FACES)
            break;
        base = ft__malloc(len - 3);
        if (!base)
            goto nomem;
        memcpy(base, e->d_name, len - 4);
        base[len - 4] = '\0';
        pts_path = ft__join(dir, base, ".pts");
        if (!pts_path) {
            ft__free(base);
            goto nomem;
        }
        st = ft_landmarks_load(pts_path, 0, &lm, NULL);
        ft__free(pts_path);
        if (st == FT_ERR_NOMEM) {
            ft__free(base);
            goto nomem;
        }
        if (st != FT_OK) {
            /* not a face to train on: told to opts->skip, and said when no
             * face is left */
            if (nbad++ == 0)
                snprintf(bad, sizeof bad, "%s: %s", e->d_name, ft_last_error());
            if (o->skip && !ft__skips_add(&sk, e->d_name, ft_last_error())) {
                ft__free(base);
                goto nomem;
            }
            ft__free(base);
            continue;
        }
        for (k = 0; k < sizeof exts / sizeof exts[0] && !img; k++) {
            FILE *fp;
            img = ft__join(dir, base, exts[k]);
            if (img && (fp = fopen(img, "rb")) != NULL) {
                fclose(fp);
            } else {
                ft__free(img);
                img = NULL;
            }
        }
        if (!img) {
            char why[4200];
            nlone++;
            snprintf(why, sizeof why, "no %s.jpg, .png or .jpeg beside it", base);
            if (o->skip && !ft__skips_add(&sk, e->d_name, why)) {
                ft__free(base);
                goto nomem;
            }
            ft__free(base);
            continue;
        }
        if (n == capn) {
            int nc = capn ? capn * 2 : 1024;
            ft__face_rec *nf = ft__realloc(f, (size_t)nc * sizeof *f);
            if (!nf) {
                ft__free(base);
                ft__free(img);
                goto nomem;
            }
            f = nf;
            capn = nc;
        }
        memset(&f[n], 0, sizeof f[n]);
        f[n].name = base;
        f[n].img_path = img;
        for (i = 0; i < FT__SM_NPTS; i++) {
            f[n].pts[2 * i] = lm.pt[i].x;
            f[n].pts[2 * i + 1] = lm.pt[i].y;
        }
        n++;
    }
    closedir(d);
    if (n > 0 && sk.n) {   /* in name order (readdir's is the disk's) */
        int i;
        qsort(sk.v, (size_t)sk.n, sizeof *sk.v, ft__cmp_skip);
        for (i = 0; i < sk.n; i++)
            ft__train_skip(o, dir, sk.v[i].name, sk.v[i].why);
    }
    ft__skips_free(&sk);
    if (n == 0) {
        ft__free(f);
        if (nbad && nlone)
            ft__set_detail(detail, cap, "no usable NAME.pts with NAME.jpg/.png in %s "
                           "(%d .pts unreadable, first %s; %d .pts without an image)",
                           dir, nbad, bad, nlone);
        else if (nbad)
            ft__set_detail(detail, cap, "no usable NAME.pts with NAME.jpg/.png in %s "
                           "(%d .pts unreadable, first %s)", dir, nbad, bad);
        else if (nlone)
            ft__set_detail(detail, cap, "no NAME.pts with NAME.jpg/.png in %s "
                           "(%d .pts without an image)", dir, nlone);
        else
            ft__set_detail(detail, cap, "no NAME.pts with NAME.jpg/.png in %s", dir);
        return FT_ERR_EMPTY;
    }
    qsort(f, (size_t)n, sizeof *f, ft__cmp_name);
    if (max_faces > 0 && n > max_faces) {
        /* keep an evenly spread subset */
        int i, j = 0;
        for (i = 0; i < max_faces; i++) {
            int src = (int)((long)i * n / max_faces);
            ft__face_rec tmp = f[j];
            f[j] = f[src];
            f[src] = tmp;
            j++;
        }
        for (i = max_faces; i < n; i++) {
            ft__free(f[i].name);
            ft__free(f[i].img_path);
        }
        n = max_faces;
        qsort(f, (size_t)n, sizeof *f, ft__cmp_name);
    }
    ft__read_index(dir, f, n);
    *out = f;
    *nout = n;
    return FT_OK;
nomem:
    closedir(d);
    ft__skips_free(&sk);
    ft__free_faces(f, n);
    return FT_ERR_NOMEM;
}

static void ft__mirror_shape(const double *s, double *o)
{
    int i;
    for (i = 0; i < FT__SM_NPTS; i++) {
        int j = ft_shape_mirror_index(i);
        o[2 * i] = -s[2 * j];
        o[2 * i + 1] = s[2 * j + 1];
    }
}

/* Generalised Procrustes analysis on n normalised shapes (in place) and
 * PCA; fills m->mean, modes, evals, n_modes, variance_kept. */
static ft_status ft__gpa_pca(ft_shape_model *m, double *shapes, int n,
                             float keep, char *detail, size_t cap)
{
    double mean[FT__SM_DIM], ref[FT__SM_DIM], *cov = NULL, *ev = NULL;
    int it, i, j, k, s;
    double total = 0, acc = 0;
    ft_status st = FT_OK;
    /* reference: mean of the centred, scaled shapes */
    memset(ref, 0, sizeof ref);
    for (s = 0; s < n; s++)
        for (j = 0; j < FT__SM_DIM; j++)
            ref[j] += shapes[(size_t)s * FT__SM_DIM + j] / n;
    if (ft__shape_normalise(ref, NULL, NULL) == 0) {
        ft__set_detail(detail, cap, "degenerate training shapes");
        return FT_ERR_EMPTY;
    }
    memcpy(mean, ref, sizeof mean);
    for (it = 0; it < 20; it++) {
        double nm[FT__SM_DIM], change = 0;
        ft__sim t;
        memset(nm, 0, sizeof nm);
        for (s = 0; s < n; s++) {
            double *x = shapes + (size_t)s * FT__SM_DIM, tmp[FT__SM_DIM];
            t = ft__sim_fit(x, mean, NULL, FT__SM_NPTS);
            for (i = 0; i < FT__SM_NPTS; i++)
                ft__sim_apply(&t, x[2 * i], x[2 * i + 1], &tmp[2 * i],
                              &tmp[2 * i + 1]);
            memcpy(x, tmp, sizeof tmp);
            for (j = 0; j < FT__SM_DIM; j++)
                nm[j] += x[j] / n;
        }
        /* keep the mean upright (aligned to the reference) and unit size */
        t = ft__sim_fit(nm, ref, NULL, FT__SM_NPTS);
        for (i = 0; i < FT__SM_NPTS; i++) {
            double x = nm[2 * i], y = nm[2 * i + 1];
            ft__sim_apply(&t, x, y, &nm[2 * i], &nm[2 * i + 1]);
        }
        ft__shape_normalise(nm, NULL, NULL);
        for (j = 0; j < FT__SM_DIM; j++)
            change += (nm[j] - mean[j]) * (nm[j] - mean[j]);
        memcpy(mean, nm, sizeof mean);
        if (change < 1e-12)
            break;
    }
    /* final alignment to the mean, then PCA */
    for (s = 0; s < n; s++) {
        double *x = shapes + (size_t)s * FT__SM_DIM, tmp[FT__SM_DIM];
        ft__sim t = ft__sim_fit(x, mean, NULL, FT__SM_NPTS);
        for (i = 0; i < FT__SM_NPTS; i++)
            ft__sim_apply(&t, x[2 * i], x[2 * i + 1], &tmp[2 * i],
                          &tmp[2 * i + 1]);
        memcpy(x, tmp, sizeof tmp);
    }
    cov = ft__calloc((size_t)FT__SM_DIM * FT__SM_DIM, sizeof(double));
    ev = ft__calloc(FT__SM_DIM, sizeof(double));
    if (!cov || !ev) {
        st = FT_ERR_NOMEM;
        goto done;
    }
    for (s = 0; s < n; s++) {
        const double *x = shapes + (size_t)s * FT__SM_DIM;
        double e[FT__SM_DIM];
        for (j = 0; j < FT__SM_DIM; j++)
            e[j] = x[j] - mean[j];
        for (i = 0; i < FT__SM_DIM; i++)
            for (j = i; j < FT__SM_DIM; j++)
                cov[i * FT__SM_DIM + j] += e[i] * e[j] / n;
    }
    if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', FT__SM_DIM, cov, FT__SM_DIM,
                      ev) != 0) {
        ft__set_detail(detail, cap, "LAPACKE_dsyev failed on the shape covariance");
        st = FT_ERR_INTERNAL;
        goto done;
    }
    /* ascending eigenvalues; columns are eigenvectors */
    for (j = 0; j < FT__SM_DIM; j++)
        if (ev[j] > 0)
            total += ev[j];
    m->n_modes = 0;
    for (k = FT__SM_DIM - 1; k >= 0 && ev[k] > 1e-12; k--) {
        acc += ev[k];
        m->n_modes++;
        if (acc >= keep * total)
            break;
    }
    if (m->n_modes < 1) {
        ft__set_detail(detail, cap, "no shape variance in the training set");
        st = FT_ERR_EMPTY;
        goto done;
    }
    m->variance_kept = (float)(acc / total);
    ft__free(m->evals);
    ft__free(m->modes);
    m->evals = ft__calloc((size_t)m->n_modes, sizeof(float));
    m->modes = ft__calloc((size_t)m->n_modes * FT__SM_DIM, sizeof(float));
    if (!m->evals || !m->modes) {
        st = FT_ERR_NOMEM;
        goto done;
    }
    for (k = 0; k < m->n_modes; k++) {
        int col = FT__SM_DIM - 1 - k;
        m->evals[k] = (float)ev[col];
        for (j = 0; j < FT__SM_DIM; j++)
            m->modes[k * FT__SM_DIM + j] = (float)cov[j * FT__SM_DIM + col];
    }
    for (j = 0; j < FT__SM_DIM; j++)
        m->mean[j] = (float)mean[j];
done:
    ft__free(cov);
    ft__free(ev);
    return st;
}

/* Sums for one profile model: sum of g and of g g^T (upper triangle). */
typedef struct ft__acc {
    int dim;
    long n;
    double *s1, *s2;
} ft__acc;

static void ft__acc_add(ft__acc *a, const float *g)
{
    int i, j, d = a->dim;
    a->n++;
    for (i = 0; i < d; i++) {
        double gi = g[i];
        double *row = a->s2 + (size_t)i * d;
        a->s1[i] += gi;
        if (gi == 0)
            continue;
        for (j = i; j < d; j++)
            row[j] += gi * g[j];
    }
}

/* Turn accumulated sums into the profile model p. */
static ft_status ft__acc_finish(const ft__acc *a, ft__profile *p)
{
    int d = a->dim, i, j;
    double *cov, tr = 0, *ev;
    double n = a->n > 1 ? (double)a->n : 1;
    ft_status st = FT_OK;
    cov = ft__calloc((size_t)d * d, sizeof(double));
    ev = ft__calloc((size_t)d, sizeof(double));
    if (!cov || !ev) {
        ft__free(cov);
        ft__free(ev);
        return FT_ERR_NOMEM;
    }
    for (i = 0; i < d; i++)
        p->mean[i] = (float)(a->s1[i] / n);
    for (i = 0; i < d; i++)
        for (j = i; j < d; j++) {
            double c = a->s2[(size_t)i * d + j] / n - (a->s1[i] / n) * (a->s1[j] / n);
            cov[(size_t)i * d + j] = c;
            cov[(size_t)j * d + i] = c;
        }
    for (i = 0; i < d; i++)
        tr += cov[(size_t)i * d + i];
    if (!(tr > 0))
        tr = 1e-6 * d;
    if (p->kind == FT__PROF_1D) {
        /* ridge: 2% of the mean variance, then invert via Cholesky */
        for (i = 0; i < d; i++)
            cov[(size_t)i * d + i] += 0.02 * tr / d + 1e-9;
        if (LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', d, cov, d) != 0 ||
            LAPACKE_dpotri(LAPACK_ROW_MAJOR, 'U', d, cov, d) != 0) {
            st = FT_ERR_INTERNAL;
            goto done;
        }
        for (i = 0; i < d; i++)
            for (j = i; j < d; j++) {
                p->icov[(size_t)i * d + j] = (float)cov[(size_t)i * d + j];
                p->icov[(size_t)j * d + i] = (float)cov[(size_t)i * d + j];
            }
    } else {
        double rest = 0, floor_v;
        int r = p->rank, k;
        if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', d, cov, d, ev) != 0) {
            st = FT_ERR_INTERNAL;
            goto done;
        }
        floor_v = 0.01 * tr / d + 1e-9;
        for (k = 0; k < d - r; k++)
            rest += ev[k] > 0 ? ev[k] : 0;
        rest = d - r > 0 ? rest / (d - r) : floor_v;
        if (rest < floor_v)
            rest = floor_v;
        for (k = 0; k < r; k++) {
            int col = d - 1 - k;
            double lam = ev[col] > rest ? ev[col] : rest;
            p->ieval[k] = (float)(1.0 / (lam + floor_v));
            for (j = 0; j < d; j++)
                p->evec[(size_t)k * d + j] = (float)cov[(size_t)j * d + col];
        }
        p->iresid = (float)(1.0 / (rest + floor_v));
    }
done:
    ft__free(cov);
    ft__free(ev);
    return st;
}

/* Crop transform for a ground-truth shape: the similarity of the mean
 * shape onto it, scaled so the shape's RMS radius is crop_scale and
 * centred; the crop is upright (roll removed), as the fit's crops are
 * after the coarsest level (ft__crop_for_shape). */
static ft__sim ft__gt_crop(const ft_shape_model *m, const double *pts)
{
    return ft__crop_for_shape(m, pts);
}

static void ft__prior_add(double *acc, const double *pts, const ft_rect *box)
{
    double s[FT__SM_DIM], cx, cy, r;
    memcpy(s, pts, sizeof s);
    r = ft__shape_normalise(s, &cx, &cy);
    acc[0] += (cx - (box->x + box->w * 0.5)) / box->w;
    acc[1] += (cy - (box->y + box->h * 0.5)) / box->h;
    acc[2] += r / box->w;
    acc[3] += 1;
}

/* faces read and described at a time (ft__shape_train_d) */
#define FT__TR_CHUNK 32

/* one face of a chunk, as read on a thread */
typedef struct ft__load_rec {
    ft_status st;      /* FT_OK, or what failed (out of memory) */
    int loaded;        /* the image was read */
    char why[160];     /* else why not (a file to skip) */
    int has_box;       /* the detector found the face: its box */
    ft_rect box;
    float angle;
    ft_image *grey;    /* for the cascade, when wanted */
    ft_image *chroma;  /* ... and its chroma plane (NULL: a grey photo) */
} ft__load_rec;

typedef struct ft__load_ctx {
    const ft_shape_model *m;
    const ft__face_rec *faces;
    const ft_detector *det;
    int mirror, want_grey;
    int want_chroma;   /* ... and its chroma plane (a cascade reads it) */
    int f0, nf;        /* the chunk */
    int n_per;         /* descriptors per face: orientations x levels x points */
    ft__load_rec *rec; /* FT__TR_CHUNK */
    float *g;          /* FT__TR_CHUNK x n_per x FT__SM_MAX_DESC */
    ft__acc *acc;
} ft__load_ctx;

/* Face f0 + q of the chunk: read, detected (the box overlapping its points
 * best), and its profiles' descriptors at every level, both orientations
 * (the mirror: points swapped and the crop flipped). */
static void ft__task_load_face(void *ctx, int q)
{
    ft__load_ctx *c = ctx;
    const ft_shape_model *m = c->m;
    const ft__face_rec *fr = &c->faces[c->f0 + q];
    ft__load_rec *r = &c->rec[q];
    ft_image *img = NULL;
    int flip, l, i;
    ft_status lst;
    memset(r, 0, sizeof *r);
    lst = ft_image_load(fr->img_path, NULL, &img);
    if (lst == FT_ERR_NOMEM) {
        r->st = lst;
        return;
    }
    if (lst != FT_OK) {   /* ft_last_error is this thread's */
        snprintf(r->why, sizeof r->why, "%s", ft_last_error());
        return;
    }
    r->loaded = 1;
    if (c->det) {
        ft_detect_opts dop;
        ft_face *fc = NULL;
        int nf = 0, k, best = -1;
        double bi = 0.3;
        ft_landmarks gt;
        ft_rect gb;
        for (k = 0; k < FT__SM_NPTS; k++) {
            gt.pt[k].x = (float)fr->pts[2 * k];
            gt.pt[k].y = (float)fr->pts[2 * k + 1];
        }
        gb = ft_landmarks_bbox(&gt);
        ft_detect_opts_init(&dop);
        dop.find_eyes = 0;
        if (ft_detect(c->det, img, &dop, &fc, &nf) == FT_OK) {
            for (k = 0; k < nf; k++) {
                double v = ft__rect_iou(&fc[k].box, &gb);
                if (v > bi) {
                    bi = v;
                    best = k;
                }
            }
            if (best >= 0) {
                r->has_box = 1;
                r->box = fc[best].box;
                r->angle = fc[best].angle;
            }
            ft_faces_free(fc);
        }
    }
    for (flip = 0; flip <= (c->mirror ? 1 : 0); flip++) {
        ft__sim t = ft__gt_crop(m, fr->pts);
        ft__sim ti = ft__sim_inverse(&t);
        double cs[FT__SM_DIM];
        ft__pyr pyr;
        ft__src src;
        for (i = 0; i < FT__SM_NPTS; i++) {
            int j = flip ? ft_shape_mirror_index(i) : i;
            double x, y;
            ft__sim_apply(&ti, fr->pts[2 * j], fr->pts[2 * j + 1], &x, &y);
            cs[2 * i] = flip ? (m->crop_size - 1) - x : x;
            cs[2 * i + 1] = y;
        }
        if (ft__src_build(img, &t, m->crop_size, m->n_levels, &src) != FT_OK ||
            ft__pyr_build(m, &src, &t, flip, 0, m->n_levels - 1, NULL, &pyr) != FT_OK) {
            ft__src_free(&src);
            ft_image_destroy(img);
            r->st = FT_ERR_NOMEM;
            return;
        }
        for (l = 0; l < m->n_levels; l++) {
            const ft__level *L = &pyr.lv[l];
            double ls[FT__SM_DIM];
            float strip[64];
            for (i = 0; i < FT__SM_DIM; i++)
                ls[i] = ft__to_level(cs[i], l);
            for (i = 0; i < FT__SM_NPTS; i++) {
                float *g = c->g + ((size_t)q * c->n_per +
                                   ((size_t)flip * m->n_levels + l) * FT__SM_NPTS + i) *
                                      FT__SM_MAX_DESC;
                if (ft__is_1d(m, l, i)) {
                    double nx, ny;
                    int len = 2 * (m->prof_half + 1) + 1;
                    ft__contour_normal(ls, i, &nx, &ny);
                    ft__strip_sample(L, ls[2 * i], ls[2 * i + 1], nx, ny, len, strip);
                    ft__prof1d_at(strip, m->prof_half, len / 2, g);
                } else {
                    ft__desc2d(m, L, (int)lround(ls[2 * i]), (int)lround(ls[2 * i + 1]), g);
                }
            }
        }
        ft__pyr_free(&pyr);
        ft__src_free(&src);
    }
    if (c->want_grey && (ft_image_convert(img, 1, &r->grey) != FT_OK ||
                         (c->want_chroma && ft__ert_chroma_plane(img, &r->chroma) != FT_OK)))
        r->st = FT_ERR_NOMEM;
    ft_image_destroy(img);
}

/* profile model `task` (level x point): the chunk's descriptors added in
 * the faces' order, each face's orientations in order */
static void ft__task_acc_add(void *ctx, int task)
{
    ft__load_ctx *c = ctx;
    const int l = task / FT__SM_NPTS, i = task % FT__SM_NPTS;
    int q, flip;
    for (q = 0; q < c->nf; q++) {
        if (!c->rec[q].loaded || c->rec[q].st != FT_OK)
            continue;
        for (flip = 0; flip <= (c->mirror ? 1 : 0); flip++)
            ft__acc_add(&c->acc[task],
                        c->g + ((size_t)q * c->n_per +
                                ((size_t)flip * c->m->n_levels + l) * FT__SM_NPTS + i) *
                                   FT__SM_MAX_DESC);
    }
}

static ft_status ft__shape_train_d(const char *dir, const ft_shape_train_opts *opts,
                         ft_shape_model **out, char *detail, size_t cap)
{
    ft_shape_train_opts o;
    ft__face_rec *faces = NULL;
    ft_shape_model *m = NULL;
    ft_detector *det = NULL;
    double *shapes = NULL, prior_acc[2][4];
    ft__acc *acc = NULL;
    ft__ert_face *ef = NULL;
    ft__load_ctx lc;
    int n = 0, nsh, f, i;
    ft_status st;
    memset(&lc, 0, sizeof lc);
    if (detail && cap)
        detail[0] = '\0';
    if (!dir || !out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    st = ft__lapack_load(detail, cap);
    if (st != FT_OK)
        return st;
    if (opts)
        o = *opts;
    else
        ft_shape_train_opts_init(&o);
    if (!(o.variance > 0.5f && o.variance <= 1.0f) || o.n_levels < 1 ||
        o.n_levels > FT__SM_MAX_LEVELS) {
        ft__set_detail(detail, cap, "variance must be in (0.5, 1], levels in 1..%d",
                       FT__SM_MAX_LEVELS);
        return FT_ERR_INVALID_ARG;
    }
    if (!ft__train_opts_in_range(&o, detail, cap))
        return FT_ERR_INVALID_ARG;
    st = ft__list_faces(dir, &o, &faces, &n, detail, cap);
    if (st != FT_OK)
        return st;
    m = ft__calloc(1, sizeof *m);
    nsh = o.mirror ? 2 * n : n;
    shapes = ft__alloc_array((size_t)nsh, FT__SM_DIM * sizeof(double));
    if (!m || !shapes) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    m->n_levels = o.n_levels;
    m->crop_size = FT__TR_CROP;
    m->crop_scale = FT__TR_CROP_SCALE;
    m->prof_half = FT__TR_PROF_HALF;
    m->patch_cells = FT__TR_CELLS;
    m->patch_cell_px = FT__TR_CELL_PX;
    m->patch_bins = FT__TR_BINS;
    m->patch_rank = FT__TR_RANK;
    m->n_train = nsh;
    m->flags = o.contour_2d ? FT__SM_FLAG_CONTOUR_2D : 0;

    /* shapes */
    for (f = 0; f < n; f++) {
        double *s = shapes + (size_t)f * FT__SM_DIM;
        memcpy(s, faces[f].pts, sizeof faces[f].pts);
        ft__shape_normalise(s, NULL, NULL);
        if (o.mirror)
            ft__mirror_shape(s, shapes + (size_t)(n + f) * FT__SM_DIM);
    }
    st = ft__gpa_pca(m, shapes, nsh, o.variance, detail, cap);
    if (st != FT_OK)
        goto fail;
    {
        /* keep the trained modes, allocate the profile arrays */
        float *ev = m->evals, *md = m->modes;
        m->evals = NULL;
        m->modes = NULL;
        st = ft__model_alloc(m);
        if (st != FT_OK) {
            ft__free(ev);
            ft__free(md);
            goto fail;
        }
        ft__free(m->evals);
        ft__free(m->modes);
        m->evals = ev;
        m->modes = md;
    }

    acc = ft__calloc((size_t)m->n_levels * FT__SM_NPTS, sizeof *acc);
    if (o.cascade)
        ef = ft__calloc((size_t)n, sizeof *ef);
    if (!acc || (o.cascade && !ef)) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    for (i = 0; i < m->n_levels * FT__SM_NPTS; i++) {
        int d = m->prof[i].dim;
        acc[i].dim = d;
        acc[i].s1 = ft__calloc((size_t)d, sizeof(double));
        acc[i].s2 = ft__calloc((size_t)d * d, sizeof(double));
        if (!acc[i].s1 || !acc[i].s2) {
            st = FT_ERR_NOMEM;
            goto fail;
        }
    }
    memset(prior_acc, 0, sizeof prior_acc);
    if (o.use_detector) {
        st = ft_detector_load(o.detector_cascade, &det);
        /* a cascade asked for by name must be there; without one given, a
         * machine without opencv-data trains without the detector prior */
        if (st != FT_OK && o.detector_cascade) {
            ft__set_detail(detail, cap, "%s", ft_last_error()); /* names the file */
            goto fail;
        }
        if (st != FT_OK)
            det = NULL;
        st = FT_OK;
    }

    /* the faces FT__TR_CHUNK at a time: read, detected and described on
     * the threads, then summed in their order (ft__task_load_face,
     * ft__task_acc_add): the same sums as one face after the other */
    lc.m = m;
    lc.faces = faces;
    lc.det = det;
    lc.mirror = o.mirror;
    lc.want_grey = ef != NULL;
    lc.want_chroma = ef != NULL && (o.ert_chroma > 0 || (o.components && o.chroma));
    lc.acc = acc;
    lc.n_per = (o.mirror ? 2 : 1) * m->n_levels * FT__SM_NPTS;
    lc.rec = ft__calloc(FT__TR_CHUNK, sizeof *lc.rec);
    lc.g = ft__alloc_array((size_t)FT__TR_CHUNK * lc.n_per, FT__SM_MAX_DESC * sizeof(float));
    if (!lc.rec || !lc.g) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    for (f = 0; f < n; f += FT__TR_CHUNK) {
        int nf = n - f < FT__TR_CHUNK ? n - f : FT__TR_CHUNK, q;
        lc.f0 = f;
        lc.nf = nf;
        ft__parallel_for(nf, o.threads, ft__task_load_face, &lc);
        for (q = 0; q < nf; q++) {
            ft__load_rec *r = &lc.rec[q];
            if (o.progress)
                o.progress(o.user, f + q, n);
            if (r->st != FT_OK && st == FT_OK)
                st = r->st;
            if (st != FT_OK)
                continue;
            if (!r->loaded) {
                ft__train_skip(&o, NULL, faces[f + q].img_path, r->why);
                continue;
            }
            if (faces[f + q].has_det)
                ft__prior_add(prior_acc[1], faces[f + q].pts, &faces[f + q].det);
            if (r->has_box) {
                ft__prior_add(prior_acc[0], faces[f + q].pts, &r->box);
                if (ef) {
                    ef[f + q].has_box = 1;
                    ef[f + q].box = r->box;
                    ef[f + q].angle = r->angle;
                }
            }
            if (ef) {
                ef[f + q].grey = r->grey;
                ef[f + q].chroma = r->chroma;
                r->grey = NULL;
                r->chroma = NULL;
                memcpy(ef[f + q].gt, faces[f + q].pts, sizeof ef[f + q].gt);
            }
        }
        if (st != FT_OK) {
            for (q = 0; q < nf; q++) {
                ft_image_destroy(lc.rec[q].grey);
                ft_image_destroy(lc.rec[q].chroma);
            }
            goto fail;
        }
        ft__parallel_for(m->n_levels * FT__SM_NPTS, o.threads, ft__task_acc_add, &lc);
    }
    ft__free(lc.rec);
    ft__free(lc.g);
    lc.rec = NULL;
    lc.g = NULL;
    if (o.progress)
        o.progress(o.user, n, n);
    for (i = 0; i < m->n_levels * FT__SM_NPTS; i++) {
        if (acc[i].n < 2) {
            ft__set_detail(detail, cap, "too few readable training images");
            st = FT_ERR_EMPTY;
            goto fail;
        }
        st = ft__acc_finish(&acc[i], &m->prof[i]);
        if (st != FT_OK) {
            ft__set_detail(detail, cap, "profile model %d: LAPACK failure", i);
            goto fail;
        }
    }
    /* box priors: [1] 300-W boxes, [0] facetoon detector boxes */
    m->n_priors = 0;
    for (i = 1; i >= 0; i--) {
        if (prior_acc[i][3] < 10)
            continue;
        m->priors[m->n_priors].kind = i == 1 ? FT_BOX_300W : FT_BOX_DETECTOR;
        m->priors[m->n_priors].dx = (float)(prior_acc[i][0] / prior_acc[i][3]);
        m->priors[m->n_priors].dy = (float)(prior_acc[i][1] / prior_acc[i][3]);
        m->priors[m->n_priors].scale = (float)(prior_acc[i][2] / prior_acc[i][3]);
        m->n_priors++;
    }
    if (m->n_priors == 0) {
        /* no boxes at all: the landmark bounding box convention */
        double a[4] = {0, 0, 0, 0};
        for (f = 0; f < n; f++) {
            ft_landmarks gt;
            ft_rect gb;
            int k;
            for (k = 0; k < FT__SM_NPTS; k++) {
                gt.pt[k].x = (float)faces[f].pts[2 * k];
                gt.pt[k].y = (float)faces[f].pts[2 * k + 1];
            }
            gb = ft_landmarks_bbox(&gt);
            if (gb.w > 1 && gb.h > 1)
                ft__prior_add(a, faces[f].pts, &gb);
        }
        if (a[3] > 0) {
            m->priors[0].kind = FT_BOX_300W;
            m->priors[0].dx = (float)(a[0] / a[3]);
            m->priors[0].dy = (float)(a[1] / a[3]);
            m->priors[0].scale = (float)(a[2] / a[3]);
            m->n_priors = 1;
        }
    }
    ft__free(shapes);
    shapes = NULL;
    for (i = 0; i < m->n_levels * FT__SM_NPTS; i++) {
        ft__free(acc[i].s1);
        ft__free(acc[i].s2);
    }
    ft__free(acc);
    acc = NULL;
    if (ef) {
        /* the cascade, from the faces that loaded */
        ft__ert_train_opts eo;
        int k = 0;
        for (f = 0; f < n; f++)
            if (ef[f].grey)
                ef[k++] = ef[f];
        ft__ert_train_opts_init(&eo);
        eo.n_stages = o.ert_stages;
        eo.n_trees = o.ert_trees;
        eo.depth = o.ert_depth;
        eo.oversample = o.ert_oversample;
        eo.use_weights = o.ert_weights;
        eo.restart_mask = o.ert_restart;
        eo.local_frac = (float)o.ert_local / 100.0f;
        eo.shape_starts = o.ert_shape_starts ? 1.0f : 0.0f;
        eo.mirror = o.mirror;
        eo.pts_origin = o.pts_origin;
        eo.n_aug = o.ert_augment;
        eo.aug_oversample = o.ert_augment_starts;
        eo.aug_amount = o.ert_augment_amount;
        eo.leaf_reg = o.ert_leaf_reg;
        eo.n_feat += o.ert_chroma;
        eo.n_chroma = o.ert_chroma;
        /* the face's second run belongs to the component refinement */
        eo.n_again = ft__face_again(o.components, o.second_pass, eo.n_stages);
        eo.seed = o.seed;
        eo.threads = o.threads;
        eo.progress = o.progress;
        eo.user = o.user;
        st = ft__ert_train(m, ef, k, &eo, &m->ert, detail, cap);
        if (st == FT_OK && o.components)
            st = ft__train_comp(m, ef, k, &o, detail, cap);
        for (f = 0; f < k; f++)
            ft__ert_face_free_planes(&ef[f]);
        ft__free(ef);
        ef = NULL;
        if (st != FT_OK)
            goto fail;
    }
    ft__free_faces(faces, n);
    ft_detector_destroy(det);
    *out = m;
    return FT_OK;
fail:
    ft__free(lc.rec);
    ft__free(lc.g);
    if (ef) {
        for (f = 0; f < n; f++)
            ft__ert_face_free_planes(&ef[f]);
        ft__free(ef);
    }
    if (acc) {
        for (i = 0; i < m->n_levels * FT__SM_NPTS; i++) {
            ft__free(acc[i].s1);
            ft__free(acc[i].s2);
        }
        ft__free(acc);
    }
    ft__free(shapes);
    ft__free_faces(faces, n);
    ft_detector_destroy(det);
    ft_shape_model_destroy(m);
    if (st == FT_ERR_NOMEM && detail && cap && !detail[0])
        ft__set_detail(detail, cap, "out of memory");
    return st;
}

ft_status ft_shape_train(const char *dir, const ft_shape_train_opts *opts,
                         ft_shape_model **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__shape_train_d(dir, opts, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

static ft_status ft__train_components_d(const char *dir,
                                        const ft_shape_train_opts *opts,
                                        const ft_shape_model *base,
                                        ft_shape_model **out, char *detail,
                                        size_t cap)
{
    ft_shape_train_opts o;
    ft__face_rec *faces = NULL;
    ft__ert_face *ef = NULL;
    ft_shape_model *m = NULL;
    uint8_t *buf = NULL;
    size_t len = 0;
    int n = 0, k = 0, f;
    ft_status st;
    if (detail && cap)
        detail[0] = '\0';
    if (!dir || !base || !out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!base->ert) {
        ft__set_detail(detail, cap, "the model has no regression cascade");
        return FT_ERR_INVALID_ARG;
    }
    if (opts)
        o = *opts;
    else
        ft_shape_train_opts_init(&o);
    if (!ft__train_opts_in_range(&o, detail, cap))
        return FT_ERR_INVALID_ARG;
    st = ft__lapack_load(detail, cap);
    if (st != FT_OK)
        return st;
    /* a copy of base: its bytes as they are, its components replaced */
    st = ft_shape_model_encode(base, &buf, &len);
    if (st == FT_OK)
        st = ft_shape_model_load_mem(buf, len, &m);
    ft_free(buf);
    if (st != FT_OK)
        return st;
    ft__ertc_free(m->comp);
    m->comp = NULL;
    m->file_version = 0;
    m->ert->n_again = ft__face_again(1, o.second_pass, m->ert->n_stages);
    st = ft__list_faces(dir, &o, &faces, &n, detail, cap);
    if (st != FT_OK)
        goto fail;
    ef = ft__calloc((size_t)n, sizeof *ef);
    if (!ef) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    /* the faces ft_shape_train's cascade trains on: those whose image
     * loads, in its order */
    for (f = 0; f < n; f++) {
        ft_image *img = NULL;
        if (o.progress)
            o.progress(o.user, f, n);
        st = ft_image_load(faces[f].img_path, NULL, &img);
        if (st == FT_ERR_NOMEM)
            goto fail;
        if (st != FT_OK) {
            ft__train_skip(&o, NULL, faces[f].img_path, ft_last_error());
            st = FT_OK;
            continue;
        }
        st = ft_image_convert(img, 1, &ef[k].grey);
        if (st == FT_OK && o.chroma)
            st = ft__ert_chroma_plane(img, &ef[k].chroma);
        ft_image_destroy(img);
        if (st != FT_OK) {
            ft__ert_face_free_planes(&ef[k]);
            st = FT_ERR_NOMEM;
            goto fail;
        }
        memcpy(ef[k].gt, faces[f].pts, sizeof ef[k].gt);
        k++;
    }
    if (o.progress)
        o.progress(o.user, n, n);
    if (k < 2) {
        ft__set_detail(detail, cap, "too few readable training images");
        st = FT_ERR_EMPTY;
        goto fail;
    }
    st = ft__train_comp(m, ef, k, &o, detail, cap);
    if (st != FT_OK)
        goto fail;
    *out = m;
    m = NULL;
fail:
    if (ef)
        for (f = 0; f < k; f++)
            ft__ert_face_free_planes(&ef[f]);
    ft__free(ef);
    ft__free_faces(faces, n);
    ft_shape_model_destroy(m);
    if (st == FT_ERR_NOMEM && detail && cap && !detail[0])
        ft__set_detail(detail, cap, "out of memory");
    return st;
}

ft_status ft_shape_train_components(const char *dir, const ft_shape_train_opts *opts,
                                    const ft_shape_model *base, ft_shape_model **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__train_components_d(dir, opts, base, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}
