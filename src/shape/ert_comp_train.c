/* Training of the component cascades (ert_comp.h). For each component the
 * training starts are the true shapes (each face and its mirror image, so
 * that one eye model serves both eyes) with the component's points moved
 * as the whole-face fit leaves them: a random similarity about the
 * component's centre and a shape residual (the difference of two other
 * faces' aligned component shapes, scaled), with the spreads measured on
 * held-out faces (doc/bench-shape-fit.md). The boosting itself is the face
 * cascade's (ft__ert_train_samples) on the component's points. Its random
 * stream is its own (seeded apart from the face cascade's, one stream per
 * component), so the components can be trained onto an existing model and
 * give the same bytes as a whole training run. */
#include <math.h>
#include <string.h>

#include "ert_comp.h"

/* the components: points (lo..hi ranges), flags */
typedef struct ft__ertc_def {
    unsigned bit, flags;
    int r[2][2]; /* up to two point ranges (second: lo > hi when unused) */
} ft__ertc_def;

static const ft__ertc_def ft__ertc_defs[6] = {
    {FT__ERTC_EYE, FT__ERTC_TWIN, {{36, 41}, {1, 0}}},
    {FT__ERTC_EYE_BROW, FT__ERTC_TWIN, {{17, 21}, {36, 41}}},
    {FT__ERTC_MOUTH, FT__ERTC_AVG, {{48, 67}, {1, 0}}},
    {FT__ERTC_BROW, FT__ERTC_TWIN, {{17, 21}, {1, 0}}},
    {FT__ERTC_NOSE, FT__ERTC_AVG, {{27, 35}, {1, 0}}},
    {FT__ERTC_JAW, FT__ERTC_TWIN, {{0, 7}, {1, 0}}},
};

void ft__ertc_second_runs(ft__ertc_train_opts *o)
{
    /* held-out, each part alone, its second run from stage 0..4 of 6 (the
     * mouth's of 10): the eye's last 5 stages -0.00030 (se 0.00011), the
     * mouth's last 9 -0.00112 (0.00018), the brow's last 3 -0.00037
     * (0.00012; all 6: +0.00093), the nose's last 5 -0.00071 (0.00012),
     * the jaw half's last 4 -0.00058 (0.00024); a third run helped the
     * mouth and nose a little more (-0.00011 NME for +12% of the fit's
     * instructions), the others less (doc/bench-shape.md, fourteenth
     * session) */
    static const int again[6] = {5, 0, 9, 3, 5, 4};
    int k;
    for (k = 0; k < 6; k++)
        o->size[k].n_again = again[k];
}

void ft__ertc_train_opts_init(ft__ertc_train_opts *o)
{
    /* held-out residuals of the default fit (302 training faces, the model
     * trained on the other 1710): x, y shift sd (x the component's RMS
     * radius), log scale sd, angle sd (radians), shape k */
    static const float pt[6][5] = {
        {0.19f, 0.15f, 0.087f, 0.054f, 0.52f}, /* eye */
        {0.11f, 0.09f, 0.077f, 0.078f, 0.48f}, /* eye and brow */
        {0.08f, 0.10f, 0.093f, 0.030f, 0.38f}, /* mouth */
        {0.16f, 0.16f, 0.106f, 0.104f, 0.59f}, /* brow */
        {0.055f, 0.077f, 0.050f, 0.031f, 0.38f}, /* nose */
        {0.082f, 0.113f, 0.058f, 0.053f, 0.54f}, /* jaw half */
    };
    /* the eye, eye and brow, mouth, brow, nose, jaw half: held-out,
     * doc/bench-shape-fit.md "fifth session". The brow and the nose at
     * 6 x 500 bought -0.0001 and -0.00005 of the NME for 7% of the fit's
     * instructions, which the 0.7x-of-dlib budget did not leave (the jaw
     * halves at 6 x 200 basis 8 would save 3% for +0.0002: kept at 6 x 500;
     * doc/bench-shape.md, fifth session, lead). The mouth at 10 x 500 with
     * the variants (aug_which): mouth -0.0007 for 4.9% of the fit's
     * instructions (doc/bench-shape.md, sixth session). The mouth and the
     * jaw half also read the chroma at 100 feature points of their own
     * (held-out, each retrained alone: mouth -0.0010, jaw -0.0017; the eye,
     * brow and nose gained nothing: doc/bench-shape.md, thirteenth
     * session). No second runs (n_again 0): ft__ertc_second_runs */
    static const ft__ertc_size sz[6] = {
        {6, 500, 12, 0, 0}, {6, 200, 8, 0, 0}, {10, 500, 16, 100, 0}, {6, 200, 8, 0, 0},
        {6, 200, 8, 0, 0}, {6, 500, 16, 100, 0},
    };
    int k;
    memset(o, 0, sizeof *o);
    o->which = FT__ERTC_EYE | FT__ERTC_MOUTH | FT__ERTC_BROW | FT__ERTC_NOSE |
               FT__ERTC_JAW;
    for (k = 0; k < 6; k++)
        o->size[k] = sz[k];
    o->depth = 4;
    o->n_feat = 200;
    o->oversample = 10;
    o->radius_px = 100.0f;
    o->spread = 1.0f;
    o->local_r0 = 1.5;
    o->local_r1 = 0.4;
    o->lambda = 1.0;
    o->local_frac = 0.5f;
    o->shrink = 0.1f;
    o->box_pad = 0.3f;
    o->n_cand = 20;
    o->n_aug = 2;
    o->aug_which = FT__ERTC_AUG_DEFAULT;
    o->aug_oversample = 5;
    o->aug_amount = 1.0f;
    /* two closed-eye variants of each face with two starts each: the
     * held-out fit follows a rendered closing 0.68-0.79 of the way (0.38
     * without), the eye NME +0.00001 / +0.00003 (se 0.00013) on two seeds;
     * five starts each followed 0.73-0.79 for +0.00026 (doc/bench-shape.md,
     * twelfth session) */
    o->n_closed = 2;
    o->closed_oversample = 2;
    o->closed_which = FT__ERTC_EYE;
    o->closed_pull = 1.0f;
    for (k = 0; k < 6; k++) {
        o->perturb[k].shift_x = pt[k][0];
        o->perturb[k].shift_y = pt[k][1];
        o->perturb[k].log_scale = pt[k][2];
        o->perturb[k].angle = pt[k][3];
        o->perturb[k].shape_k = pt[k][4];
    }
    /* the mouth's starts pulled toward the mean mouth by U[0, 0.3): mouth
     * -0.00026 (se 0.00011) and -0.00030 (0.00010), NME -0.00008 (0.00003)
     * and -0.00009 (0.00003) on two seeds, held-out; 0.6 -0.00033 /
     * -0.00026 (0.00015 / 0.00016), 1.0 -0.00006 (0.00019): doc/bench-shape.md,
     * eleventh session */
    o->perturb[2].pull = 0.3f;
    o->mirror = 1;
    o->use_weights = 1;
    o->threads = 2;
    o->seed = 1;
}

/* the centre and RMS radius of the mean's points of part */
static void ft__ertc_part_stats(const double *mean, const unsigned char *part,
                                double *cx, double *cy, double *rr)
{
    double x = 0, y = 0, r = 0;
    int i, np = 0;
    for (i = 0; i < FT__SM_NPTS; i++)
        if (part[i]) {
            x += mean[2 * i];
            y += mean[2 * i + 1];
            np++;
        }
    x /= np;
    y /= np;
    for (i = 0; i < FT__SM_NPTS; i++)
        if (part[i])
            r += ((mean[2 * i] - x) * (mean[2 * i] - x) +
                  (mean[2 * i + 1] - y) * (mean[2 * i + 1] - y)) / np;
    *cx = x;
    *cy = y;
    *rr = sqrt(r);
}

/* sh (a whole shape) mapped into the mean frame by the similarity of the
 * mean's part onto sh's part */
static void ft__ertc_normalise(const ft__ert *e, const double *mean,
                               const double *sh, double *out, ft__sim *G)
{
    ft__sim g = ft__ert_frame(e, mean, sh), gi = ft__sim_inverse(&g);
    int i;
    for (i = 0; i < FT__SM_NPTS; i++)
        ft__sim_apply(&gi, sh[2 * i], sh[2 * i + 1], &out[2 * i], &out[2 * i + 1]);
    if (G)
        *G = g;
}

/* a share in [0, 1) for sample s of the given seed's training, from a
 * stream of its own (ft__rng_at), apart from the starts' random stream */
static double ft__ertc_share(unsigned seed, unsigned tag, int s)
{
    ft__rng r = ft__rng_at(tag, seed, s);
    return ft__rng_uniform(&r);
}

/* the samples of one component: o->oversample per face and orientation
 * of faces[0..n), then o->aug_oversample per variant faces[n..n_all)
 * (the shape residuals from the n faces' shapes) */
static int ft__ertc_starts(const ft_shape_model *m, const ft__ert_face *faces,
                           int n, int n_all, int c0, int c1,
                           const ft__ertc_train_opts *o, const ft__ert *e,
                           const ft__ertc_perturb *pb, ft__rng *rng,
                           ft__ert_start *smp)
{
    double mean[FT__SM_DIM], cx, cy, rr;
    int i, f, flip, j, s = 0, n_orient = o->mirror ? 2 : 1;
    for (i = 0; i < FT__SM_DIM; i++)
        mean[i] = m->mean[i];
    ft__ertc_part_stats(mean, e->part, &cx, &cy, &rr);
    for (f = 0; f < c1; f = f + 1 == n_all ? c0 : f + 1) {
        int w = faces[f].grey->width;
        int count = f < n ? o->oversample : f >= c0 ? o->closed_oversample : o->aug_oversample;
        for (flip = 0; flip < n_orient; flip++) {
            double gt[FT__SM_DIM], gn[FT__SM_DIM], op[FT__SM_DIM], on[FT__SM_DIM];
            ft__sim G;
            if (flip)
                ft__ert_flip(faces[f].gt, w, o->pts_origin, gt);
            else
                memcpy(gt, faces[f].gt, sizeof gt);
            if (faces[f].open) {
                if (flip)
                    ft__ert_flip(faces[f].open, w, o->pts_origin, op);
                else
                    memcpy(op, faces[f].open, sizeof op);
            }
            ft__ertc_normalise(e, mean, gt, gn, &G);
            if (faces[f].open) {
                /* the open shape in the closed one's frame */
                ft__sim gi = ft__sim_inverse(&G);
                for (i = 0; i < FT__SM_NPTS; i++)
                    ft__sim_apply(&gi, op[2 * i], op[2 * i + 1], &on[2 * i], &on[2 * i + 1]);
            } else {
                memcpy(on, gn, sizeof on);
            }
            for (j = 0; j < count; j++, s++) {
                ft__ert_start *S = &smp[s];
                double an[FT__SM_DIM], bn[FT__SM_DIM], sh[FT__SM_DIM];
                double sc, ang, ca, sa, tx, ty, pull = 0, shut = 0;
                int q[2], k;
                S->face = f;
                S->flip = flip;
                memcpy(S->gt, gt, sizeof gt);
                /* the shape residual: two other faces' aligned shapes */
                for (k = 0; k < 2; k++) {
                    int qf;
                    q[k] = ft__rng_int(rng, n);
                    qf = ft__rng_int(rng, 2);
                    if (qf)
                        ft__ert_flip(faces[q[k]].gt, faces[q[k]].grey->width, o->pts_origin, sh);
                    else
                        memcpy(sh, faces[q[k]].gt, sizeof sh);
                    ft__ertc_normalise(e, mean, sh, k ? bn : an, NULL);
                }
                sc = exp(o->spread * pb->log_scale * ft__rng_gauss(rng));
                ang = o->spread * pb->angle * ft__rng_gauss(rng);
                tx = o->spread * pb->shift_x * rr * ft__rng_gauss(rng);
                ty = o->spread * pb->shift_y * rr * ft__rng_gauss(rng);
                ca = sc * cos(ang);
                sa = sc * sin(ang);
                memcpy(S->cur, gt, sizeof gt);
                if (pb->pull > 0)
                    pull = pb->pull * ft__ertc_share(o->seed, 0x9B11u, s);
                /* a closed eye's start opened part way again */
                if (faces[f].open)
                    shut = o->closed_pull * ft__ertc_share(o->seed, 0xC105Eu, s);
                for (i = 0; i < FT__SM_NPTS; i++) {
                    double x, y;
                    if (!e->part[i])
                        continue;
                    x = gn[2 * i] + o->spread * pb->shape_k * (an[2 * i] - bn[2 * i]) +
                        pull * (mean[2 * i] - gn[2 * i]) + shut * (on[2 * i] - gn[2 * i]) - cx;
                    y = gn[2 * i + 1] + o->spread * pb->shape_k * (an[2 * i + 1] - bn[2 * i + 1]) +
                        pull * (mean[2 * i + 1] - gn[2 * i + 1]) +
                        shut * (on[2 * i + 1] - gn[2 * i + 1]) - cy;
                    ft__sim_apply(&G, cx + ca * x - sa * y + tx, cy + sa * x + ca * y + ty,
                                  &S->cur[2 * i], &S->cur[2 * i + 1]);
                }
                S->f = ft__ert_filter_for(e, m, S->cur);
            }
        }
    }
    return s;
}

ft_status ft__ertc_train(const ft_shape_model *m, const ft__ert_face *faces,
                         int n, const ft__ertc_train_opts *o, ft__ertc **out,
                         char *detail, size_t cap)
{
    ft__ertc *c = NULL;
    ft__ert_start *smp = NULL;
    ft__ert_face *all = NULL, *use = NULL;
    ft__ert_closed cl;
    ft__ert proto;
    ft_status st = FT_OK;
    int k, i, ns, n_all, n_orient = o->mirror ? 2 : 1;
    /* the variants, made once when a component trained here takes them */
    int n_aug = o->which & o->aug_which ? o->n_aug : 0;
    int n_closed = o->which & o->closed_which ? o->n_closed : 0;
    *out = NULL;
    memset(&cl, 0, sizeof cl);
    if (n < 2) {
        ft__set_detail(detail, cap, "%d usable face%s: the component cascades need at "
                       "least 2 (or --no-components)", n, n == 1 ? "" : "s");
        return FT_ERR_INVALID_ARG;
    }
    if (!o->which || (o->which >> 6) || o->oversample < 1 ||
        o->oversample > 100 || !(o->spread >= 0 && o->spread <= 4) ||
        (o->pts_origin != 0 && o->pts_origin != 1) || o->n_aug < 0 ||
        o->n_aug > FT__AUG_MAX || o->aug_oversample < 1 || o->aug_oversample > 100 ||
        !(o->aug_amount >= 0 && o->aug_amount <= 3) || (o->aug_which >> 6) ||
        o->n_closed < 0 || o->n_closed > FT__AUG_MAX || o->closed_oversample < 1 ||
        o->closed_oversample > 100 || (o->closed_which >> 6) ||
        !(o->closed_pull >= 0 && o->closed_pull <= 1)) {
        ft__set_detail(detail, cap, "bad component training options");
        return FT_ERR_INVALID_ARG;
    }
    for (k = 0; k < 6; k++)
        if (!(o->perturb[k].pull >= 0 && o->perturb[k].pull <= 1)) {
            ft__set_detail(detail, cap, "bad component training options");
            return FT_ERR_INVALID_ARG;
        }
    /* (the most samples of a component: with the variants) */
    n_all = n + n * n_aug;
    ns = n * n_orient * o->oversample + n * n_aug * n_orient * o->aug_oversample +
         n * n_closed * n_orient * o->closed_oversample;
    c = ft__calloc(1, sizeof *c);
    smp = ft__alloc_array((size_t)ns, sizeof *smp);
    if (!c || !smp) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    {
        /* the face cascade's variants of the same seed (ert_train.c) */
        double mean[FT__SM_DIM];
        for (i = 0; i < FT__SM_DIM; i++)
            mean[i] = m->mean[i];
        st = ft__ert_aug_make(faces, n, n_aug, o->aug_amount, o->pts_origin,
                              o->seed, o->threads, mean, &all);
        if (st != FT_OK)
            goto fail;
    }
    /* the faces, their variants, then the closed-eye variants */
    st = ft__ert_closed_make(faces, n, n_closed, o->seed, o->threads, &cl);
    if (st != FT_OK)
        goto fail;
    use = all;
    if (cl.n) {
        use = ft__alloc_array((size_t)(n_all + cl.n), sizeof *use);
        if (!use) {
            st = FT_ERR_NOMEM;
            goto fail;
        }
        memcpy(use, all, sizeof *use * (size_t)n_all);
        memcpy(use + n_all, cl.face, sizeof *use * (size_t)cl.n);
    }
    for (k = 0; k < 6; k++) {
        const ft__ertc_def *d = &ft__ertc_defs[k];
        ft__ert_train_opts eo;
        ft__rng rng;
        double mean[FT__SM_DIM], cx, cy, rr;
        int np = 0, r, nsk, nf = o->aug_which & d->bit ? n_all : n;
        int nc = o->closed_which & d->bit ? cl.n : 0;
        if (!(o->which & d->bit))
            continue;
        memset(&proto, 0, sizeof proto);
        proto.has_part = 1;
        proto.radius_px = o->radius_px;
        for (r = 0; r < 2; r++)
            for (i = d->r[r][0]; i <= d->r[r][1]; i++)
                proto.part[i] = 1;
        for (i = 0; i < FT__SM_DIM; i++)
            mean[i] = m->mean[i];
        for (i = 0; i < FT__SM_NPTS; i++)
            np += proto.part[i];
        ft__ertc_part_stats(mean, proto.part, &cx, &cy, &rr);
        (void)cx;
        (void)cy;
        /* a stream per component, apart from the face cascade's */
        rng.s = (0xC0C0ull + (uint64_t)k) * 1000003ull + o->seed;
        nsk = ft__ertc_starts(m, use, n, nf, nc ? n_all : nf, nc ? n_all + nc : nf, o,
                              &proto, &o->perturb[k], &rng, smp);
        ft__ert_train_opts_init(&eo);
        eo.part = proto.part;
        eo.radius_px = o->radius_px;
        eo.box_pad = o->box_pad;
        eo.n_stages = o->size[k].n_stages;
        eo.n_trees = o->size[k].n_trees;
        eo.depth = o->depth;
        eo.n_feat = o->n_feat + o->size[k].n_chroma;
        eo.n_chroma = o->size[k].n_chroma;
        eo.n_again = o->size[k].n_again;
        eo.n_basis = o->size[k].n_basis < 2 * np ? o->size[k].n_basis : 2 * np;
        eo.lambda = (float)(o->lambda * rr);
        eo.local_r0 = o->local_r0 * rr;
        eo.local_r1 = o->local_r1 * rr;
        eo.local_frac = o->local_frac;
        eo.shrink = o->shrink;
        eo.n_cand = o->n_cand;
        eo.use_weights = o->use_weights;
        eo.threads = o->threads;
        eo.progress = o->progress;
        eo.user = o->user;
        st = ft__ert_train_samples(m, use, &eo, smp, nsk, &rng.s, &c->p[c->n].e,
                                   detail, cap);
        if (st != FT_OK)
            goto fail;
        c->p[c->n].flags = d->flags | (o->pts_origin ? FT__ERTC_PTS1 : 0u);
        c->n++;
    }
    *out = c;
    c = NULL;
fail:
    if (st == FT_ERR_NOMEM && detail && cap && !detail[0])
        ft__set_detail(detail, cap, "out of memory");
    if (use != all)
        ft__free(use);
    ft__ert_closed_free(&cl);
    ft__ert_aug_free(all, n, n_aug);
    ft__free(smp);
    ft__ertc_free(c);
    return st;
}
