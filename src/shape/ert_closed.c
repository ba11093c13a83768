/* Closed-eye training variants for the component cascades (ert_comp.h).
 * The 300-W training faces have open eyes nearly all (held-out: 26 of 302
 * faces with an eye opening below 0.2), so the eye model learnt that lids
 * sit apart: a photo of a shut eye, or the rig's own blink, was fitted
 * with the eye half open. A variant here is a training face with its eyes
 * closed part way by the rig's lid fields (the public rig API: the same
 * warp that `animate` and `drive` render a blink with), its points moved
 * by the same fields (ft_animator_landmarks), so its truth is exact. Its
 * `open` shape is the face's points before the closing: the component's
 * training starts are pulled toward it, since at fit time the component
 * starts from the face cascade's points, which keep the eye open. */
#include <string.h>

#include "core/parallel.h"
#include "ert_comp.h"
#include "facetoon/rig.h"

/* the closing of variant `index` (of the given seed): each eye's
 * opening (1 as photographed, 0 shut) */
static void ft__closed_levels(unsigned seed, int index, float open[2])
{
    ft__rng r = ft__rng_at(0xC105Eu, seed, index);
    open[0] = (float)ft__rng_uniform(&r);
    /* half the variants close both eyes alike (a blink), half apart */
    open[1] = ft__rng_uniform(&r) < 0.5 ? open[0] : (float)ft__rng_uniform(&r);
}

ft_status ft__ert_closed_face(const ft__ert_face *src, unsigned seed, int index,
                              ft__ert_face *dst, double *open)
{
    ft_landmarks lm, out;
    ft_rig *rig = NULL;
    ft_animator *an = NULL;
    ft_rig_params p;
    ft_render_opts ro;
    ft_image *g = NULL, *c = NULL;
    ft_status st;
    int w = src->grey->width, h = src->grey->height, i;
    memset(dst, 0, sizeof *dst);
    memcpy(open, src->gt, sizeof(double) * FT__SM_DIM);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        lm.pt[i].x = (float)src->gt[2 * i];
        lm.pt[i].y = (float)src->gt[2 * i + 1];
    }
    rig = ft__calloc(1, sizeof *rig);
    if (!rig)
        return FT_ERR_NOMEM;
    st = ft_rig_from_landmarks(&lm, w, h, rig);
    if (st != FT_OK) {
        /* a face the rig refuses (too small, degenerate): no variant */
        ft__free(rig);
        return st == FT_ERR_NOMEM ? st : FT_OK;
    }
    st = ft_animator_create(rig, w, h, &an);
    if (st == FT_OK)
        st = ft_image_create(w, h, 1, &g);
    if (st == FT_OK) {
        ft_rig_params_neutral(&p);
        ft__closed_levels(seed, index, p.eye_open);
        /* a closing brings both lids to the corner line (as `render
         * --eyes` and the timeline's blinks: ft_rig_params_apply_controls) */
        p.lower_lid[0] = p.eye_open[0];
        p.lower_lid[1] = p.eye_open[1];
        ft_render_opts_init(&ro);
        ro.threads = 1;
        st = ft_animator_render(an, src->grey, &p, &ro, g);
    }
    /* the chroma plane closed by the same fields */
    if (st == FT_OK && src->chroma) {
        st = ft_image_create(w, h, 1, &c);
        if (st == FT_OK)
            st = ft_animator_render(an, src->chroma, &p, &ro, c);
    }
    if (st == FT_OK) {
        ft_animator_landmarks(an, &p, &out);
        for (i = 0; i < FT_NLANDMARKS; i++) {
            dst->gt[2 * i] = out.pt[i].x;
            dst->gt[2 * i + 1] = out.pt[i].y;
        }
        dst->grey = g;
        dst->chroma = c;
        dst->has_box = src->has_box;
        dst->box = src->box;
        dst->angle = src->angle;
        g = NULL;
        c = NULL;
    }
    ft_image_destroy(g);
    ft_image_destroy(c);
    ft_animator_destroy(an);
    ft__free(rig);
    return st;
}

typedef struct ft__closed_ctx {
    const ft__ert_face *faces;
    ft__ert_face *out;
    double (*open)[FT__SM_DIM];
    ft_status *st;
    int n_closed;
    unsigned seed;
} ft__closed_ctx;

static void ft__closed_task(void *ctx, int task)
{
    ft__closed_ctx *c = ctx;
    c->st[task] = ft__ert_closed_face(&c->faces[task / c->n_closed], c->seed, task,
                                      &c->out[task], c->open[task]);
}

ft_status ft__ert_closed_make(const ft__ert_face *faces, int n, int n_closed,
                              unsigned seed, int threads, ft__ert_closed *out)
{
    ft__closed_ctx c;
    int nt = n * n_closed, i, k = 0;
    ft_status st = FT_OK;
    memset(out, 0, sizeof *out);
    if (nt == 0)
        return FT_OK;
    c.faces = faces;
    c.n_closed = n_closed;
    c.seed = seed;
    c.out = ft__alloc_array((size_t)nt, sizeof *c.out);
    c.open = ft__alloc_array((size_t)nt, sizeof *c.open);
    c.st = ft__alloc_array((size_t)nt, sizeof *c.st);
    if (!c.out || !c.open || !c.st) {
        st = FT_ERR_NOMEM;
        goto done;
    }
    ft__parallel_for(nt, threads, ft__closed_task, &c);
    for (i = 0; i < nt; i++)
        if (c.st[i] != FT_OK)
            st = c.st[i];
    /* the variants made, in order (faces the rig refused have none) */
    for (i = 0; i < nt; i++)
        if (c.out[i].grey) {
            if (k != i) {
                c.out[k] = c.out[i];
                memcpy(c.open[k], c.open[i], sizeof c.open[k]);
            }
            c.out[k].open = c.open[k];
            k++;
        }
    out->face = c.out;
    out->open = c.open;
    out->n = k;
    c.out = NULL;
    c.open = NULL;
    if (st != FT_OK)
        ft__ert_closed_free(out);
done:
    ft__free(c.out);
    ft__free(c.open);
    ft__free(c.st);
    return st;
}

void ft__ert_closed_free(ft__ert_closed *c)
{
    int i;
    for (i = 0; i < c->n; i++)
        ft__ert_face_free_planes(&c->face[i]);
    ft__free(c->face);
    ft__free(c->open);
    memset(c, 0, sizeof *c);
}
