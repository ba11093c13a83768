/* The animator object: create, destroy, render a frame (map + remap +
 * cavity), eye openings and the moved landmarks. */
#include <math.h>
#include <string.h>

#include "anim_internal.h"
#include "render_internal.h"

void ft_render_opts_init(ft_render_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->threads = 1;
    o->fp_iters = 12;
}


/* ------------------------------------------------------------------ */
/* Animator                                                            */
/* ------------------------------------------------------------------ */

static ft_status ft__animator_create_impl(const ft_rig *rig, int width, int height,
                             ft_animator **out)
{
    ft_animator *an;
    ft_status st;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!rig || width < 1 || height < 1 || width > FT_MAX_DIM || height > FT_MAX_DIM)
        return FT_ERR_INVALID_ARG;
    an = ft__calloc(1, sizeof *an);
    if (!an)
        return FT_ERR_NOMEM;
    an->rig = *rig;
    an->width = width;
    an->height = height;
    st = ft_map_create(width, height, &an->map);
    if (st != FT_OK) {
        ft__free(an);
        return st;
    }
    *out = an;
    return FT_OK;
}

ft_status ft_animator_create(const ft_rig *rig, int width, int height,
                             ft_animator **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__animator_create_impl(rig, width, height, out), seq);
}

void ft_animator_destroy(ft_animator *an)
{
    if (!an)
        return;
    ft_map_destroy(an->map);
    ft_map_destroy(an->tmp);
    ft_map_destroy(an->rmap);
    ft_image_destroy(an->unrot);
    ft__free(an->cav);
    ft__free(an->alpha);
    ft__free(an->nodes);
    ft__free(an->flags);
    ft__free(an);
}

const ft_map *ft_animator_map(const ft_animator *an)
{
    return an ? an->map : NULL;
}



static ft_status ft__animator_render_impl(ft_animator *an, const ft_image *src,
                             const ft_rig_params *p, const ft_render_opts *opts,
                             ft_image *dst)
{
    return ft_animator_render_with(an, src, p, NULL, opts, dst);
}

ft_status ft_animator_render(ft_animator *an, const ft_image *src,
                             const ft_rig_params *p, const ft_render_opts *opts,
                             ft_image *dst)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__animator_render_impl(an, src, p, opts, dst), seq);
}

/* Bilinear sample of img at (x, y) (clamped) into px (channels bytes). */
static void ft__sample(const ft_image *img, float x, float y, uint8_t *px)
{
    ft__bl_cell q = ft__bl_cell_at(x, y, img->width, img->height);
    const uint8_t *a = ft_image_px(img, q.x0, q.y0), *b = ft_image_px(img, q.x1, q.y0);
    const uint8_t *cc = ft_image_px(img, q.x0, q.y1), *d = ft_image_px(img, q.x1, q.y1);
    int c;
    for (c = 0; c < img->channels; c++) {
        float t = a[c] + (b[c] - a[c]) * q.fx, u = cc[c] + (d[c] - cc[c]) * q.fx;
        px[c] = (uint8_t)ft__clampf(t + (u - t) * q.fy + 0.5f, 0.0f, 255.0f);
    }
}

/* A frame with a head roll: the expression map `use` composed after the
 * rotation (one map, src resampled once). The mouth cavity is synthesised
 * in the unrotated frame: it is painted into a copy rendered without the
 * rotation, whose pixels under the cavity are carried to where the
 * rotation puts them. */
static ft_status ft__render_rolled(ft_animator *an, const ft_image *src, const ft_map *use,
                                   const ft_remap_opts *ro, const ft_render_opts *opts,
                                   ft_image *dst)
{
    const ft__roll_res *r = &an->roll;
    ft_status st;
    int x, y;
    if (!an->rmap) {
        st = ft_map_create(an->width, an->height, &an->rmap);
        if (st != FT_OK)
            return st;
    }
    ft_map_reset_roi(an->rmap);
    st = ft__roll_compose(r, use, an->rmap);
    if (st != FT_OK)
        return st;
    st = ft_remap(src, an->rmap, ro, dst);
    if (st != FT_OK || opts->no_cavity || an->cx1 <= an->cx0 || !an->cav)
        return st;
    if (!an->unrot || an->unrot->channels != src->channels) {
        ft_image_destroy(an->unrot);
        an->unrot = NULL;
        st = ft_image_create(an->width, an->height, src->channels, &an->unrot);
        if (st != FT_OK)
            return st;
    }
    st = ft_remap(src, use, ro, an->unrot);
    if (st != FT_OK)
        return st;
    ft__paint_cavity(an, an->unrot);
    for (y = r->y0; y < r->y1; y++)
        for (x = r->x0; x < r->x1; x++) {
            double qx, qy;
            int ix, iy;
            ft__roll_back(r, x, y, &qx, &qy);
            ix = (int)floor(qx);
            iy = (int)floor(qy);
            if (ix < an->cx0 - 2 || iy < an->cy0 - 2 || ix > an->cx1 + 1 || iy > an->cy1 + 1)
                continue;
            if (ft_animator_cavity(an, ix, iy) > 0.0f || ft_animator_cavity(an, ix + 1, iy) > 0.0f ||
                ft_animator_cavity(an, ix, iy + 1) > 0.0f ||
                ft_animator_cavity(an, ix + 1, iy + 1) > 0.0f)
                ft__sample(an->unrot, (float)qx, (float)qy, ft_image_px(dst, x, y));
        }
    return FT_OK;
}

static ft_status ft__animator_render_with_impl(ft_animator *an, const ft_image *src,
                                  const ft_rig_params *p, const ft_map *post,
                                  const ft_render_opts *opts, ft_image *dst)
{
    ft_render_opts def;
    ft_remap_opts ro;
    ft_status st;
    const ft_map *use;
    if (!an || !src || !dst || ft__image_check(src) != FT_OK ||
        ft__image_check(dst) != FT_OK || src->width != an->width ||
        src->height != an->height || dst->width != an->width ||
        dst->height != an->height || dst->channels != src->channels)
        return FT_ERR_INVALID_ARG;
    if (post && (post->width != an->width || post->height != an->height))
        return FT_ERR_INVALID_ARG;
    if (!opts) {
        ft_render_opts_init(&def);
        opts = &def;
    }
    st = ft_animator_build_map(an, p, opts);
    if (st != FT_OK)
        return st;
    use = an->map;
    if (post) {
        if (!an->tmp) {
            st = ft_map_create(an->width, an->height, &an->tmp);
            if (st != FT_OK)
                return st;
        }
        st = ft_map_compose(an->map, post, an->tmp);
        if (st != FT_OK)
            return st;
        use = an->tmp;
    }
    ft_remap_opts_init(&ro);
    ro.threads = opts->threads;
    ft__roll_resolve(&an->rig, p ? p->roll : 0.0f, &an->roll);
    if (an->roll.active)
        return ft__render_rolled(an, src, use, &ro, opts, dst);
    st = ft_remap(src, use, &ro, dst);
    if (st != FT_OK)
        return st;
    if (!opts->no_cavity)
        ft__paint_cavity(an, dst);
    return FT_OK;
}

ft_status ft_animator_render_with(ft_animator *an, const ft_image *src,
                                  const ft_rig_params *p, const ft_map *post,
                                  const ft_render_opts *opts, ft_image *dst)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__animator_render_with_impl(an, src, p, post, opts, dst), seq);
}

void ft_animator_eye_openings(const ft_animator *an, const ft_rig_params *p,
                              int eye, float *c1, float *d1)
{
    ft__eye_res r;
    ft_rig_params n;
    if (!an || eye < 0 || eye > 1)
        return;
    if (!p) {
        ft_rig_params_neutral(&n);
        p = &n;
    }
    ft__resolve_eye(&an->rig.eye[eye], p->eye_open[eye], p->lower_lid[eye], &r);
    if (c1)
        *c1 = r.c1;
    if (d1)
        *d1 = r.d1;
}

/* Forward-map one photo point through the eye stage. */
static void ft__eye_fwd(const ft_eye_rig *e, const ft__eye_res *r, float px,
                        float py, int upper_hint, float *ox, float *oy)
{
    float x, y, E, X, Y, u, v;
    int it;
    *ox = px;
    *oy = py;
    ft__to_frame(e->center.x, e->center.y, e->ux, e->uy, px, py, &x, &y);
    if (x <= -e->a || x >= e->a || y >= e->b || y <= -e->e)
        return;
    E = 1.0f - (x * x) / (e->a * e->a);
    if ((upper_hint == 1) || (upper_hint < 0 && y >= e->c0 * E * (1.0f + e->ku * x / e->a))) {
        X = x;
        Y = 0.0f;
        for (it = 0; it < 30; it++) {   /* X + D_c0(X) = P */
            ft__lid_field(e->a, e->b, e->c0, e->ku, X, Y, &u, &v);
            X = x - u;
            Y = ft__clampf(y - v, 0.0f, e->b);
        }
        ft__lid_field(e->a, e->b, r->c1, e->ku, X, Y, &u, &v);
        X += u;
        Y += v;
    } else if ((upper_hint == 0) || (upper_hint < 0 && y <= -e->d0 * E * (1.0f + e->kd * x / e->a))) {
        float my = -y;
        X = x;
        Y = 0.0f;
        for (it = 0; it < 30; it++) {
            ft__lid_field(e->a, e->e, e->d0, e->kd, X, Y, &u, &v);
            X = x - u;
            Y = ft__clampf(my - v, 0.0f, e->e);
        }
        ft__lid_field(e->a, e->e, r->d1, e->kd, X, Y, &u, &v);
        X += u;
        Y = -(Y + v);
    } else {
        X = x;
        Y = y;
    }
    ft__from_frame(e->center.x, e->center.y, e->ux, e->uy, X, Y, ox, oy);
}

void ft_animator_landmarks(const ft_animator *an, const ft_rig_params *p,
                           ft_landmarks *out)
{
    ft__frame f;
    ft_rig_params n;
    int i, k;
    if (!an || !out)
        return;
    if (!p) {
        ft_rig_params_neutral(&n);
        p = &n;
    }
    ft__resolve(&an->rig, p, &f);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        ft_point q = an->rig.lm.pt[i];
        float dx, dy, ex = q.x, ey = q.y;
        int side = -1, hint = -1;
        if (i >= 61 && i <= 63)
            side = 0;
        else if (i >= 65 && i <= 67)
            side = 1;
        if (i == 37 || i == 38 || i == 43 || i == 44)
            hint = 1;
        else if (i == 40 || i == 41 || i == 46 || i == 47)
            hint = 0;
        /* The eye stage is the last backward stage, so it is the first
         * forward one. */
        for (k = 0; k < 2; k++)
            if ((i >= 36 + 6 * k && i < 42 + 6 * k) || hint < 0) {
                float ox, oy;
                ft__eye_fwd(&an->rig.eye[k], &f.eye[k], q.x, q.y,
                            (i >= 36 + 6 * k && i < 42 + 6 * k) ? hint : -1, &ox, &oy);
                if (ox != q.x || oy != q.y) {
                    ex = ox;
                    ey = oy;
                    break;
                }
            }
        ft__fwd(&an->rig, &f, ex, ey, side, &dx, &dy);
        out->pt[i].x = ex + dx;
        out->pt[i].y = ey + dy;
    }
    {
        /* the head's roll last (the first backward stage) */
        ft__roll_res r;
        ft__roll_resolve(&an->rig, p->roll, &r);
        if (r.active)
            for (i = 0; i < FT_NLANDMARKS; i++)
                ft__roll_fwd(&r, out->pt[i].x, out->pt[i].y, &out->pt[i].x, &out->pt[i].y);
    }
}

float ft_animator_cavity(const ft_animator *an, int x, int y)
{
    const ft_map *m;
    if (!an || !an->alpha || an->cx1 <= an->cx0)
        return 0.0f;
    m = an->map;
    if (x < an->cx0 - 1 || x >= an->cx1 + 1 || y < an->cy0 - 1 || y >= an->cy1 + 1 ||
        x < m->roi_x0 || y < m->roi_y0 || x >= m->roi_x1 || y >= m->roi_y1)
        return 0.0f;
    return an->alpha[(size_t)(y - m->roi_y0) * (m->roi_x1 - m->roi_x0) +
                     (x - m->roi_x0)];
}
