/*
 * Expression fields and the frame map (DESIGN.md section 2).
 *
 * Frame map, for every output pixel Y:
 *   1. Mouth and brow fields are FORWARD displacement fields D (they say
 *      where a photo point goes). They are summed and inverted by fixed-point
 *      iteration Z_{k+1} = Y - D(Z_k). The mouth field is discontinuous
 *      across the lip line inside the corners (that is what opening is): the
 *      inversion is done once assuming the upper side and once the lower
 *      side; a pixel with no consistent pre-image lies in the opened gap and
 *      is painted as the synthesised mouth cavity.
 *   2. The eyelid fields (the paper's Ritz solution, in units of a) are
 *      applied to Z with the eyeball split: lid skin of the frame at opening
 *      c1 is P(X + D_c0(X)) with X = (Id + D_c1)^-1 (Z); between the two
 *      frame margins the eyeball is sampled unmoved (stretched from the
 *      photo's visible part where c1 > c0 uncovers more).
 *   3. One ft_remap pass, then the cavity is painted.
 */
#include <math.h>
#include <string.h>

#include "anim_internal.h"
#include "core/parallel.h"

typedef struct ft__eye_res {
    float c1, d1;
    int active;            /* differs from the photo */
} ft__eye_res;

typedef struct ft__brow_res {
    float phi_head, phi_tail;  /* signed rotation angles about p1 */
    float sx, sy;              /* whole-brow raise (pixels) */
    float ix, iy;              /* pull towards the nose (pixels) */
    float mx, my, ox, oy, hd;  /* midline point, outward unit, head distance */
    float dhx, dhy;            /* unit p1 -> p2 */
    float L, iL;               /* mean arm length, its reciprocal */
    float ihd, iout;           /* 1 / hd, 1 / the widening length */
    float lh, lt;              /* head and tail arm lengths */
    float x0, y0, x1, y1;      /* box of the influence region */
    int active;
} ft__brow_res;

typedef struct ft__mouth_res {
    float du, dl;              /* upper lip up, lower lip down (pixels) */
    float cu[2], cv[2];        /* corner displacement (frame: x out, y up) */
    float rc;                  /* corner bump radius */
    /* the field's constants, reciprocals taken once per frame: [0] upper,
     * [1] lower side */
    float rho0[2], irho[2], iN[2], in[2], ireach[2], ireach_x, irc2, im;
    float x0, y0, x1, y1;      /* box of the influence region */
    float gx0, gy0, gx1, gy1;  /* ... grown by every field's largest move:
                                  outside it no pre-image lies in the box */
    int active, opening;
} ft__mouth_res;

typedef struct ft__frame {
    ft__eye_res eye[2];
    ft__brow_res brow[2];
    ft__mouth_res mouth;
    float teeth;
} ft__frame;

struct ft_animator {
    ft_rig rig;
    int width, height;
    ft_map *map;
    ft_map *tmp;            /* composition target for render_with */
    uint8_t *cav;           /* cavity flags over the ROI */
    float *alpha;           /* cavity coverage over the ROI */
    size_t cav_cap;
    float *nodes;           /* coarse grid of the map */
    uint8_t *flags;         /* per cell: exact (two planes of gw x gh), then
                               per node: how it was resolved (FT__PX_*) */
    size_t nodes_cap;
    int cx0, cy0, cx1, cy1; /* box of cavity pixels (empty when none) */
    ft__frame fr;
};

void ft_render_opts_init(ft_render_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->threads = 1;
    o->fp_iters = 12;
}

/* ------------------------------------------------------------------ */
/* Resolving parameters into pixel amplitudes                          */
/* ------------------------------------------------------------------ */

static float ft__cross(float ax, float ay, float bx, float by)
{
    return ax * by - ay * bx;
}

static void ft__resolve_eye(const ft_eye_rig *e, float open, float lower,
                            ft__eye_res *r)
{
    float cmax, dmax, tot;
    if (!isfinite(open))
        open = 1.0f;
    if (!isfinite(lower))
        lower = 1.0f;
    r->c1 = ft__clampf(open, 0.0f, 4.0f) * e->c0;
    r->d1 = ft__clampf(lower, 0.0f, 4.0f) * e->d0;
    /* Eyeball bound: the lid slides on a sphere of radius about a; it never
     * opens wider than the eyeball shows, and never past the lid region. */
    cmax = ft__maxf(e->c0, ft__minf(0.8f * e->a, 0.55f * e->b));
    dmax = ft__maxf(e->d0, ft__minf(0.45f * e->a, 0.55f * e->e));
    r->c1 = ft__minf(r->c1, cmax);
    r->d1 = ft__minf(r->d1, dmax);
    tot = ft__maxf(e->c0 + e->d0, 1.05f * e->a);
    if (r->c1 + r->d1 > tot)
        r->c1 = ft__maxf(0.0f, tot - r->d1);
    r->active = fabsf(r->c1 - e->c0) > 1e-4f || fabsf(r->d1 - e->d0) > 1e-4f;
}

/* Monotone soft clamp of v to [-lo, hi]: identity up to 70 % of the bound,
 * then a tanh shoulder. */
static float ft__sat(float v, float lo, float hi)
{
    float lim = v >= 0.0f ? hi : lo, a = fabsf(v), k = 0.7f * lim;
    if (lim <= 0.0f)
        return 0.0f;
    if (a > k)
        a = k + 0.3f * lim * tanhf((a - k) / (0.3f * lim));
    return copysignf(a, v);
}

static void ft__resolve_brow(const ft_brow_rig *b, const ft_eye_rig *e,
                             ft_point up, const ft_rig_params *p, int i,
                             ft__brow_res *r)
{
    float lh = hypotf(b->p2.x - b->p1.x, b->p2.y - b->p1.y);
    float lt = hypotf(b->p4.x - b->p1.x, b->p4.y - b->p1.y);
    float raise = p->brow_raise[i] * e->a, head = p->brow_head[i] * e->a;
    float tail = p->brow_tail[i] * e->a, in = p->brow_in[i] * e->a;
    float reach;
    int j;
    memset(r, 0, sizeof *r);
    if (!isfinite(raise + head + tail + in) || lh < 0.5f || lt < 0.5f)
        return;
    r->dhx = (b->p2.x - b->p1.x) / lh;
    r->dhy = (b->p2.y - b->p1.y) / lh;
    /* Keep the compression below and above the brow invertible: the
     * displacement of each end must stay under the falloff length / 1.5 (the
     * steepest slope of the smoothstep). A soft, monotone saturation keeps
     * the response growing with the weight up to that bound. */
    {
        float ldown = 0.5f * (b->reach_down - b->thick);
        /* raising stretches the short skin under the brow: keep the stretch
         * bounded too (about 3x at most) */
        float lup = ft__minf(0.5f * (b->reach_up - b->thick), 1.2f * (b->reach_down - b->thick));
        float r0 = ft__sat(raise, ldown, lup);
        float h0 = ft__sat(raise + head, ldown, lup) - r0;
        float t0 = ft__sat(raise + tail, ldown, lup) - r0;
        raise = r0;
        head = h0;
        tail = t0;
    }
    /* The pull towards the nose shears the short skin under the brow:
     * bound it by that falloff length as well. */
    in = ft__sat(in, ft__minf(0.5f * b->thick + 0.15f * lh, 0.5f * (b->reach_down - b->thick)),
                 ft__minf(0.5f * b->thick + 0.15f * lh, 0.5f * (b->reach_down - b->thick)));
    /* Small rotations only: a steep arm would shear the skin under it. */
    head = ft__sat(head, 0.45f * lh, 0.45f * lh);
    tail = ft__sat(tail, 0.45f * lt, 0.45f * lt);
    r->phi_head = atanf(head / lh) *
                  (ft__cross(r->dhx, r->dhy, up.x, up.y) >= 0 ? 1.0f : -1.0f);
    r->phi_tail = atanf(tail / lt) *
                  (ft__cross((b->p4.x - b->p1.x) / lt, (b->p4.y - b->p1.y) / lt,
                             up.x, up.y) >= 0 ? 1.0f : -1.0f);
    r->sx = raise * up.x;
    r->sy = raise * up.y;
    /* the pull towards the nose is across the face (perpendicular to its
     * up), so it adds no vertical motion on top of the bounded raise */
    {
        float d = r->dhx * up.x + r->dhy * up.y, hx = r->dhx - d * up.x, hy = r->dhy - d * up.y;
        float hn = hypotf(hx, hy);
        if (hn > 1e-3f) {
            hx /= hn;
            hy /= hn;
        }
        r->ix = in * hx;
        r->iy = in * hy;
    }
    r->L = 0.5f * (lh + lt);
    r->iL = 1.0f / r->L;
    r->iout = 1.0f / ft__maxf(1.0f, 0.35f * b->len);
    r->lh = lh;
    r->lt = lt;
    r->active = fabsf(raise) + fabsf(head) + fabsf(tail) + fabsf(in) > 1e-4f;
    reach = ft__maxf(b->reach_up, b->reach_down);
    r->x0 = r->x1 = b->line[0].x;
    r->y0 = r->y1 = b->line[0].y;
    for (j = 1; j < 5; j++) {
        r->x0 = ft__minf(r->x0, b->line[j].x);
        r->x1 = ft__maxf(r->x1, b->line[j].x);
        r->y0 = ft__minf(r->y0, b->line[j].y);
        r->y1 = ft__maxf(r->y1, b->line[j].y);
    }
    r->x0 -= reach;
    r->y0 -= reach;
    r->x1 += reach;
    r->y1 += reach;
}

static void ft__resolve_mouth(const ft_mouth_rig *m, const ft_rig_params *p,
                              ft__mouth_res *r)
{
    float open = p->mouth_open, w = p->mouth_width, lift = p->corner_lift;
    float ul = p->upper_lip, ll = p->lower_lip, R;
    int k;
    memset(r, 0, sizeof *r);
    if (!isfinite(open + w + lift + ul + ll))
        return;
    r->du = 0.25f * open * 2.0f * m->M + ul * m->M;
    r->dl = 0.75f * open * 2.0f * m->M + ll * m->M;
    /* Closing can at most shut the photo's opening. */
    if (r->du < 0.0f)
        r->du = ft__maxf(r->du, -0.9f * m->n_up);
    if (r->dl < 0.0f)
        r->dl = ft__maxf(r->dl, -0.9f * m->n_low);
    /* Opening compresses the skin between lip and nose / chin: keep it
     * invertible (smoothstep slope 1.5 over the falloff, which starts at
     * rho0 of the reach). */
    r->rho0[0] = ft__clampf(m->N_up / m->reach_up, 0.2f, 0.7f);
    r->rho0[1] = ft__clampf(m->N_low / m->reach_down, 0.15f, 0.6f);
    r->du = ft__minf(r->du, 0.6f * (1.0f - r->rho0[0]) * m->reach_up);
    r->dl = ft__minf(r->dl, 0.6f * (1.0f - r->rho0[1]) * m->reach_down);
    r->rc = 1.1f * m->M;
    for (k = 0; k < 2; k++) {
        float su = k == 0 ? -1.0f : 1.0f, cu, cv, n;
        cu = su * ft__clampf(w, -0.5f, 0.8f) * m->M * 0.5f;
        cv = ft__clampf(lift, -1.0f, 1.0f) * m->M;
        n = hypotf(cu, cv);
        if (n > 0.45f * r->rc) {
            cu *= 0.45f * r->rc / n;
            cv *= 0.45f * r->rc / n;
        }
        r->cu[k] = cu;
        r->cv[k] = cv;
    }
    for (k = 0; k < 2; k++)
        r->irho[k] = 1.0f / (1.0f - r->rho0[k]);
    r->iN[0] = 1.0f / m->N_up;
    r->iN[1] = 1.0f / m->N_low;
    r->in[0] = 1.0f / ft__maxf(m->n_up, 0.5f);
    r->in[1] = 1.0f / ft__maxf(m->n_low, 0.5f);
    r->ireach[0] = 1.0f / m->reach_up;
    r->ireach[1] = 1.0f / m->reach_down;
    r->ireach_x = 1.0f / m->reach_x;
    r->irc2 = 1.0f / (r->rc * r->rc);
    r->im = 1.0f / m->m;
    r->opening = r->du > 1e-4f || r->dl > 1e-4f;
    r->active = fabsf(r->du) + fabsf(r->dl) + fabsf(r->cu[0]) + fabsf(r->cv[0]) +
                fabsf(r->cu[1]) + fabsf(r->cv[1]) > 1e-4f;
    R = ft__maxf(ft__maxf(m->reach_x, m->M + r->rc), ft__maxf(m->reach_up, m->reach_down));
    r->x0 = m->center.x - R;
    r->x1 = m->center.x + R;
    r->y0 = m->center.y - R;
    r->y1 = m->center.y + R;
}

static void ft__resolve(const ft_rig *rig, const ft_rig_params *p, ft__frame *f)
{
    int i;
    float o0, mx, my;
    memset(f, 0, sizeof *f);
    /* The pull towards the nose fades out at the midline between the two
     * brow heads, so that the two brows' fields never push into each other. */
    mx = 0.5f * (rig->brow[0].p2.x + rig->brow[1].p2.x);
    my = 0.5f * (rig->brow[0].p2.y + rig->brow[1].p2.y);
    for (i = 0; i < 2; i++) {
        ft__brow_res *b = &f->brow[i];
        ft__resolve_eye(&rig->eye[i], p->eye_open[i], p->lower_lid[i], &f->eye[i]);
        ft__resolve_brow(&rig->brow[i], &rig->eye[i], rig->up, p, i, b);
        b->mx = mx;
        b->my = my;
        b->ox = rig->brow[i].p2.x - mx;
        b->oy = rig->brow[i].p2.y - my;
        b->hd = hypotf(b->ox, b->oy);
        if (b->hd > 1e-3f) {
            b->ox /= b->hd;
            b->oy /= b->hd;
        } else {
            b->ix = b->iy = 0.0f;
            b->hd = 1.0f;
        }
        b->ihd = 1.0f / b->hd;
    }
    ft__resolve_mouth(&rig->mouth, p, &f->mouth);
    {
        /* bounds of the moves: the mouth's (lip, corners), the brows'
         * (rotation over the longer arm, raise, pull) */
        ft__mouth_res *r = &f->mouth;
        float g = ft__maxf(fabsf(r->du), fabsf(r->dl)) + fabsf(r->cu[0]) + fabsf(r->cv[0]) +
                  fabsf(r->cu[1]) + fabsf(r->cv[1]) + 1.0f;
        for (i = 0; i < 2; i++) {
            const ft__brow_res *b = &f->brow[i];
            if (b->active)
                g += ft__maxf(fabsf(b->phi_head), fabsf(b->phi_tail)) * ft__maxf(b->lh, b->lt) +
                     hypotf(b->sx, b->sy) + hypotf(b->ix, b->iy);
        }
        r->gx0 = r->x0 - g;
        r->gy0 = r->y0 - g;
        r->gx1 = r->x1 + g;
        r->gy1 = r->y1 + g;
    }
    /* A photo that already shows teeth keeps its own: no synthetic band. */
    o0 = (rig->mouth.n_up + rig->mouth.n_low) / rig->mouth.M;
    f->teeth = ft__clampf(isfinite(p->teeth) ? p->teeth : 0.0f, 0.0f, 1.0f) *
               ft__clampf(1.0f - (o0 - 0.05f) / 0.1f, 0.0f, 1.0f);
}

/* ------------------------------------------------------------------ */
/* Forward fields                                                      */
/* ------------------------------------------------------------------ */

/* Paper's upper-lid field in units of a; (x, y) frame coordinates, y >= 0. */
static void ft__lid_field(float a, float b, float c, float k, float x, float y,
                          float *u, float *v)
{
    float X = x / a, Y = y / a, B = b / a, C, ex, ey;
    /* c is the opening at the eye's middle; the margin of a real eye is
     * skewed (its highest point off-centre): the opening varies along x as
     * c (1 + k x / a), measured from the two lid landmarks. */
    C = c * (1.0f + k * ft__clampf(X, -1.0f, 1.0f)) / a;
    if (Y < 0.0f)
        Y = 0.0f;
    if (Y > B || X <= -1.0f || X >= 1.0f) {
        *u = *v = 0.0f;
        return;
    }
    ex = 1.0f - X * X;
    ey = 1.0f - Y / B;
    *u = a * (35.0f * C * X * Y / (42.0f * B + 20.0f) * ex * ey);
    *v = a * (C * ex * ey + 5.0f * C * B * Y / (16.0f + 2.0f * B * B) * ex * ey);
}

/* Lip line (frame "up" coordinate) and the slit profile E at x. */
static float ft__lip_line(const ft_mouth_rig *m, float x, float *E)
{
    float t = x / m->m, e = 1.0f - t * t;
    if (e < 0.0f)
        e = 0.0f;
    *E = e;
    return m->mid_corner + (m->mid_center - m->mid_corner) * e;
}

/* Mouth forward field at frame point (x, y); side 0 = upper, 1 = lower. */
static void ft__mouth_field(const ft_mouth_rig *m, const ft__mouth_res *r,
                            float x, float y, int side, float *u, float *v)
{
    float t = x * r->im, E = ft__maxf(0.0f, 1.0f - t * t);
    float yl = m->mid_corner + (m->mid_center - m->mid_corner) * E;
    float s, F, nrm, d = side == 0 ? r->du : r->dl;
    int k;
    *u = 0.0f;
    *v = 0.0f;
    s = ft__maxf(0.0f, side == 0 ? y - yl : yl - y);
    if (d >= 0.0f)
        F = E + (1.0f - E) * ft__smooth01(s * r->iN[side]);
    else
        F = E * ft__minf(1.0f, s * r->in[side]);
    nrm = side == 0 ? r->du : -r->dl;
    if (nrm != 0.0f) {
        float a = x * r->ireach_x, b = s * r->ireach[side];
        float rho = sqrtf(a * a + b * b);
        *v = nrm * F * (1.0f - ft__smooth01((rho - r->rho0[side]) * r->irho[side]));
    }
    for (k = 0; k < 2; k++) {
        float cx = k == 0 ? -m->M : m->M, dx = x - cx, dy = y - m->mid_corner;
        float q = (dx * dx + dy * dy) * r->irc2, bmp;
        if (q >= 1.0f)
            continue;
        bmp = (1.0f - q) * (1.0f - q);
        *u += bmp * r->cu[k];
        *v += bmp * r->cv[k];
    }
}

/* sin and cos; Taylor polynomials for the brows' small angles (error
 * below 3e-7 for |a| <= 0.5 rad), the library beyond. */
static inline void ft__sincos(float a, float *sn, float *cs)
{
    if (fabsf(a) <= 0.5f) {
        float q = a * a;
        *sn = a * (1.0f - q * (1.0f / 6.0f) * (1.0f - q * (1.0f / 20.0f) * (1.0f - q * (1.0f / 42.0f))));
        *cs = 1.0f - q * 0.5f * (1.0f - q * (1.0f / 12.0f) * (1.0f - q * (1.0f / 30.0f) * (1.0f - q * (1.0f / 56.0f))));
    } else {
        *sn = sinf(a);
        *cs = cosf(a);
    }
}

/* Brow forward field at image point (px, py). */
static float ft__brow_field(const ft_brow_rig *b, const ft__brow_res *r,
                            ft_point up, float px, float py, float *dx, float *dy)
{
    float best, qx, qy, dist, side, reach, w, s, blend, phi;
    float rx, ry, cs, sn;
    *dx = *dy = 0.0f;
    if (px < r->x0 || px > r->x1 || py < r->y0 || py > r->y1)
        return 0.0f;
    /* Distance to the brow's arch (a parabola in the brow frame): the
     * vertical offset from it, plus the overshoot beyond the two ends. It
     * is smooth (C1), unlike the distance to the polyline whose kinks would
     * crease the field. */
    {
        float vx = px - b->p4.x, vy = py - b->p4.y;
        float bx = vx * b->ex + vy * b->ey, by = vx * up.x + vy * up.y;
        float xc = ft__clampf(bx, 0.0f, b->len);
        float ya = b->arc[0] + b->arc[1] * xc + b->arc[2] * xc * xc;
        float ox = bx - xc, oy = by - ya;
        best = ox * ox + oy * oy;
        qx = 0.0f;
        qy = oy;   /* sign of the offset: above (> 0) or below the arch */
    }
    dist = sqrtf(best);
    side = dist > 1e-6f ? qy / dist : 1.0f;
    (void)qx;
    {
        /* below the eye the falloff is short (it ends above the lid margin);
         * beyond the eye's ends it widens smoothly to reach_far */
        float vx = px - b->p4.x, vy = py - b->p4.y, bx = vx * b->ex + vy * b->ey;
        float out = ft__maxf(0.0f, ft__maxf(b->eye_x0 - bx, bx - b->eye_x1));
        float rd = b->reach_down + (b->reach_far - b->reach_down) *
                                       ft__smooth01(out * r->iout);
        reach = rd + (b->reach_up - rd) * 0.5f * (side + 1.0f);
    }
    if (dist <= b->thick)
        w = 1.0f;
    else
        w = 1.0f - ft__smooth01((dist - b->thick) / (reach - b->thick));
    if (w <= 0.0f)
        return 0.0f;
    /* Polar motion about p1: the angle is interpolated from the tail's to the
     * head's across the shared edge p1-p3 (the two triangles). */
    rx = px - b->p1.x;
    ry = py - b->p1.y;
    s = rx * r->dhx + ry * r->dhy;
    blend = ft__smooth01((s * r->iL + 0.35f) * (1.0f / 0.7f));
    phi = r->phi_tail + (r->phi_head - r->phi_tail) * blend;
    ft__sincos(phi, &sn, &cs);
    {
        float g = ft__smooth01(((px - r->mx) * r->ox + (py - r->my) * r->oy) * r->ihd);
        float arm = r->lt + (r->lh - r->lt) * blend, rr = sqrtf(rx * rx + ry * ry);
        float k = rr > arm ? arm / rr : 1.0f;   /* beyond the arm: the end's motion */
        *dx = w * (k * (cs * rx - sn * ry - rx) + r->sx + g * r->ix);
        *dy = w * (k * (sn * rx + cs * ry - ry) + r->sy + g * r->iy);
    }
    return w;
}

/* Sum of the mouth and brow forward fields at image point (px, py). */
static void ft__fwd(const ft_rig *rig, const ft__frame *f, float px, float py,
                    int side, float *dx, float *dy)
{
    int i;
    float wsum = 0.0f, bx = 0.0f, by = 0.0f;
    *dx = *dy = 0.0f;
    for (i = 0; i < 2; i++)
        if (f->brow[i].active) {
            float ex, ey;
            wsum += ft__brow_field(&rig->brow[i], &f->brow[i], rig->up, px, py, &ex, &ey);
            bx += ex;
            by += ey;
        }
    /* Where the two brows' falloffs overlap (the glabella) their weights are
     * normalised, so the skin there never moves more steeply than under one
     * brow. */
    if (wsum > 1.0f) {
        bx /= wsum;
        by /= wsum;
    }
    *dx = bx;
    *dy = by;
    if (f->mouth.active && px >= f->mouth.x0 && px <= f->mouth.x1 &&
        py >= f->mouth.y0 && py <= f->mouth.y1) {
        const ft_mouth_rig *m = &rig->mouth;
        float x, y, u, v, ix, iy;
        ft__to_frame(m->center.x, m->center.y, m->ux, m->uy, px, py, &x, &y);
        if (side < 0) {
            float E;
            side = y >= ft__lip_line(m, x, &E) ? 0 : 1;
        }
        ft__mouth_field(m, &f->mouth, x, y, side, &u, &v);
        ix = u * m->ux + v * m->uy;
        iy = u * m->uy - v * m->ux;
        *dx += ix;
        *dy += iy;
    }
}

/* Side of the lip line of an image point (0 upper, 1 lower). */
static int ft__mouth_side(const ft_mouth_rig *m, float px, float py)
{
    float x, y, E;
    ft__to_frame(m->center.x, m->center.y, m->ux, m->uy, px, py, &x, &y);
    return y >= ft__lip_line(m, x, &E) ? 0 : 1;
}

/* Invert Y = Z + D(Z) with the mouth side fixed. Fixed-point iteration
 * Z <- Y - D(Z) converges only where |grad D| < 1; where a field stretches
 * the skin more than that (a raised brow, a dropped jaw) the iteration is
 * the Newton one, Z <- Z - (I + grad D)^-1 (Z + D(Z) - Y), with the
 * Jacobian by central differences. The iteration starts from Y + guess
 * (a displacement interpolated from the grid nodes, so a couple of steps
 * suffice) or from Y when guess is NULL. Returns the final residual. */
#define FT__INV_TOL 1e-2f /* residual (pixels, L1) that ends an inversion */
static float ft__invert(const ft_rig *rig, const ft__frame *f, float yx,
                        float yy, int side, int iters, const float *guess,
                        float *zx, float *zy)
{
    const float h = 0.25f;
    float x = guess ? yx + guess[0] : yx, y = guess ? yy + guess[1] : yy;
    float dx, dy, rx, ry, res = 0.0f, prev = -1.0f;
    int it, newton = 0;
    for (it = 0; it < iters; it++) {
        float ax, ay, bx, by, j00, j01, j10, j11, det, sx, sy, n;
        ft__fwd(rig, f, x, y, side, &dx, &dy);
        rx = x + dx - yx;
        ry = y + dy - yy;
        res = fabsf(rx) + fabsf(ry);
        if (res < FT__INV_TOL)
            break;
        if (it == 0 && dx == 0.0f && dy == 0.0f && x == yx && y == yy)
            break;   /* outside every field */
        /* Plain fixed-point steps while they contract fast enough (one
         * field evaluation each); Newton from the first slow one on. */
        if (!newton && prev >= 0.0f && res > 0.5f * prev)
            newton = 1;
        prev = res;
        if (!newton) {
            x -= rx;
            y -= ry;
            continue;
        }
        ft__fwd(rig, f, x + h, y, side, &ax, &ay);
        ft__fwd(rig, f, x - h, y, side, &bx, &by);
        j00 = 1.0f + (ax - bx) / (2.0f * h);
        j10 = (ay - by) / (2.0f * h);
        ft__fwd(rig, f, x, y + h, side, &ax, &ay);
        ft__fwd(rig, f, x, y - h, side, &bx, &by);
        j01 = (ax - bx) / (2.0f * h);
        j11 = 1.0f + (ay - by) / (2.0f * h);
        det = j00 * j11 - j01 * j10;
        if (det > 0.05f) {
            sx = (j11 * rx - j01 * ry) / det;
            sy = (-j10 * rx + j00 * ry) / det;
        } else {
            sx = 0.5f * rx;
            sy = 0.5f * ry;
        }
        n = fabsf(sx) + fabsf(sy);
        if (n > 4.0f) {
            sx *= 4.0f / n;
            sy *= 4.0f / n;
        }
        /* Backtracking: where the distance to the brow polyline has a kink
         * a full step can overshoot; halve it until the residual drops. */
        {
            int bt;
            for (bt = 0; bt < 4; bt++) {
                float tx = x - sx, ty = y - sy, ex, ey;
                ft__fwd(rig, f, tx, ty, side, &ex, &ey);
                if (fabsf(tx + ex - yx) + fabsf(ty + ey - yy) < res || bt == 3) {
                    x = tx;
                    y = ty;
                    break;
                }
                sx *= 0.5f;
                sy *= 0.5f;
            }
        }
    }
    if (it == iters) {
        ft__fwd(rig, f, x, y, side, &dx, &dy);
        res = fabsf(x + dx - yx) + fabsf(y + dy - yy);
    }
    *zx = x;
    *zy = y;
    return res;
}

/* One lid, in its half frame (y >= 0 towards the lid, extent ext): the
 * skin at (x, y) of the frame with opening c1 comes from (X, Y) = D_c0 of
 * the closed state's pre-image (Id + D_c1)^-1 (x, y), by fixed-point
 * iteration. */
static void ft__lid_back(float a, float ext, float c1, float k, float c0, float x,
                         float y, int iters, float *oX, float *oY)
{
    float X = x, Y = y, u, v;
    int it;
    if (c1 > 0.0f)
        for (it = 0; it < iters; it++) {
            float nx, ny;
            ft__lid_field(a, ext, c1, k, X, Y, &u, &v);
            nx = x - u;
            ny = ft__clampf(y - v, 0.0f, ext);
            if (fabsf(nx - X) + fabsf(ny - Y) < 1e-3f) {
                X = nx;
                Y = ny;
                break;
            }
            X = nx;
            Y = ny;
        }
    ft__lid_field(a, ext, c0, k, X, Y, &u, &v);
    *oX = X + u;
    *oY = Y + v;
}

/* Eye stage: the lid fields with the eyeball split. (px, py) in, source
 * position out. Returns 1 if the point lies in this eye's region. */
static int ft__eye_back(const ft_eye_rig *e, const ft__eye_res *r, float px,
                        float py, int iters, float *sx, float *sy)
{
    float x, y, E, top1, bot1, X, Y;
    ft__to_frame(e->center.x, e->center.y, e->ux, e->uy, px, py, &x, &y);
    if (x <= -e->a || x >= e->a || y >= e->b || y <= -e->e)
        return 0;
    E = 1.0f - (x * x) / (e->a * e->a);
    top1 = r->c1 * E * (1.0f + e->ku * x / e->a);
    bot1 = -r->d1 * E * (1.0f + e->kd * x / e->a);
    if (y >= top1) {
        /* Upper lid skin */
        ft__lid_back(e->a, e->b, r->c1, e->ku, e->c0, x, y, iters, &X, &Y);
    } else if (y <= bot1) {
        /* Lower lid: the mirrored field (b->e, c->d, y->-y). */
        ft__lid_back(e->a, e->e, r->d1, e->kd, e->d0, x, -y, iters, &X, &Y);
        Y = -Y;
    } else {
        /* Eyeball, unmoved; where the lids open past the photo's margins,
         * the photo's visible eyeball is stretched over the uncovered part. */
        X = x;
        Y = y;
        if (y > 0.0f && r->c1 > e->c0)
            Y = y * e->c0 / r->c1;
        else if (y < 0.0f && r->d1 > e->d0)
            Y = y * e->d0 / r->d1;
    }
    ft__from_frame(e->center.x, e->center.y, e->ux, e->uy, X, Y, sx, sy);
    return 1;
}

/* ------------------------------------------------------------------ */
/* Animator                                                            */
/* ------------------------------------------------------------------ */

ft_status ft_animator_create(const ft_rig *rig, int width, int height,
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

void ft_animator_destroy(ft_animator *an)
{
    if (!an)
        return;
    ft_map_destroy(an->map);
    ft_map_destroy(an->tmp);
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

static void ft__box_add(int *x0, int *y0, int *x1, int *y1, float fx0, float fy0,
                        float fx1, float fy1, int w, int h)
{
    int a0 = ft__clampi((int)floorf(fx0) - 1, 0, w);
    int b0 = ft__clampi((int)floorf(fy0) - 1, 0, h);
    int a1 = ft__clampi((int)ceilf(fx1) + 2, 0, w);
    int b1 = ft__clampi((int)ceilf(fy1) + 2, 0, h);
    if (a1 <= a0 || b1 <= b0)
        return;
    if (*x1 <= *x0 || *y1 <= *y0) {
        *x0 = a0;
        *y0 = b0;
        *x1 = a1;
        *y1 = b1;
        return;
    }
    if (a0 < *x0) *x0 = a0;
    if (b0 < *y0) *y0 = b0;
    if (a1 > *x1) *x1 = a1;
    if (b1 > *y1) *y1 = b1;
}

static void ft__cavity_alpha(ft_animator *an);

/* How ft__pixel resolved a point: one inversion (away from an opening
 * mouth), the upper or the lower mouth side accepted, or neither (the
 * gap, or the best of two failed inversions). */
enum { FT__PX_ONE, FT__PX_UPPER, FT__PX_LOWER, FT__PX_OTHER };

/* The frame map at one pixel: source position, and whether the pixel lies
 * in the opened mouth gap. gu, gl (may be NULL) start the inversions of the
 * upper and the lower mouth side (gu the only one away from an opening
 * mouth) from displacements interpolated from the grid nodes; zu, zl (may
 * be NULL, both or neither) receive the two inversions' displacements, for
 * the nodes (both are then computed where the mouth opens), and code (may
 * be NULL) how the point was resolved (FT__PX_*). */
static int ft__pixel(const ft_rig *rig, const ft__frame *f, int iters, float fx,
                     float fy, const float *gu, const float *gl, float *sx,
                     float *sy, float *zu, float *zl, uint8_t *code)
{
    float zx = fx, zy = fy;
    int i, cavity = 0, how = FT__PX_ONE;
    /* far enough from the mouth, its side does not matter */
    if (!f->mouth.opening || fx < f->mouth.gx0 || fx > f->mouth.gx1 ||
        fy < f->mouth.gy0 || fy > f->mouth.gy1) {
        if (f->mouth.active || f->brow[0].active || f->brow[1].active)
            ft__invert(rig, f, fx, fy, -1, iters, gu, &zx, &zy);
        if (zu) {
            zu[0] = zl[0] = zx - fx;
            zu[1] = zl[1] = zy - fy;
        }
    } else {
        /* Solve assuming the upper side, then the lower side; a pixel whose
         * two one-sided pre-images both fall on the wrong side lies in the
         * opened gap. */
        const ft_mouth_rig *m = &rig->mouth;
        float ux = fx, uy = fy, lx = fx, ly = fy, ru = -1.0f, rl = -1.0f;
        int su = -1, sl = -1, both = zu != NULL;
        if (ft__mouth_side(m, fx, fy) == 1) {
            /* below the lip line: most likely the lower side's pre-image */
            rl = ft__invert(rig, f, fx, fy, 1, iters, gl, &lx, &ly);
            sl = ft__mouth_side(m, lx, ly);
        }
        if (sl == 1 && rl < 0.05f) {
            zx = lx;
            zy = ly;
            how = FT__PX_LOWER;
            if (both)
                ru = ft__invert(rig, f, fx, fy, 0, iters, gu, &ux, &uy);
        } else {
            ru = ft__invert(rig, f, fx, fy, 0, iters, gu, &ux, &uy);
            su = ft__mouth_side(m, ux, uy);
            if ((su != 0 || ru >= 0.05f || both) && rl < 0.0f) {
                rl = ft__invert(rig, f, fx, fy, 1, iters, gl, &lx, &ly);
                sl = ft__mouth_side(m, lx, ly);
            }
            how = FT__PX_OTHER;
            if (su == 0 && ru < 0.05f) {
                zx = ux;
                zy = uy;
                how = FT__PX_UPPER;
            } else if (sl == 1 && rl < 0.05f) {
                zx = lx;
                zy = ly;
                how = FT__PX_LOWER;
            } else if (su == 1 && sl == 0) {
                cavity = 1;
                zx = 0.5f * (ux + lx);
                zy = 0.5f * (uy + ly);
            } else {
                zx = ru <= rl ? ux : lx;
                zy = ru <= rl ? uy : ly;
            }
        }
        if (both) {
            zu[0] = ux - fx;
            zu[1] = uy - fy;
            zl[0] = lx - fx;
            zl[1] = ly - fy;
        }
    }
    if (code)
        *code = (uint8_t)how;
    for (i = 0; i < 2; i++)
        if (f->eye[i].active && ft__eye_back(&rig->eye[i], &f->eye[i], zx, zy, iters, sx, sy))
            return cavity;
    *sx = zx;
    *sy = zy;
    return cavity;
}

/* Boxes (image coordinates, half-open) where the map is not smooth: the
 * eyes (lid margins slide over the eyeball) and the lip slit (the opening
 * gap). Everywhere else the fields are smooth and the map is interpolated
 * from a coarse grid. */
typedef struct ft__sharp {
    int n;
    int box[3][4];
    int mouth[3];       /* 1: the lip slit's box, 0: an eye's */
} ft__sharp;

#define FT__GRID 4
#define FT__STAGE1_SPREAD 1.0f /* px across a cell: interpolate the first stage */

typedef struct ft__build_job {
    const ft_rig *rig;
    const ft__frame *f;
    ft_map *m;
    uint8_t *cav;       /* NULL when the mouth does not open */
    const ft__sharp *sharp;
    float *nodes;       /* (gw + 1) x (gh + 1) displacements */
    float *nodesu;      /* ... of the brow and mouth stage (before the eyes), */
    float *nodesl;      /* the upper and the lower mouth side's */
    uint8_t *codes;     /* per node: how it was resolved (FT__PX_*) */
    const uint8_t *flags; /* gw x gh: 1 = evaluate the cell exactly */
    int iters;
    int x0, x1, y0, y1; /* ROI */
    int gy0, gy1;       /* grid rows [gy0, gy1) of this job */
    int ny0, ny1;       /* node rows [ny0, ny1] of this job */
} ft__build_job;

/* Which sharp boxes a cell meets: 1 an eye's, 2 the mouth's (bits). */
static int ft__cell_sharp(const ft__sharp *sh, int x0, int y0, int x1, int y1)
{
    int k, r = 0;
    for (k = 0; k < sh->n; k++)
        if (x0 < sh->box[k][2] && x1 > sh->box[k][0] && y0 < sh->box[k][3] &&
            y1 > sh->box[k][1])
            r |= sh->mouth[k] ? 2 : 1;
    return r;
}

/* Grid nodes (x0 + i G, y0 + j G), clamped to the ROI's last pixel, for
 * node rows [gy0, gy1]: displacement from the exact map. */
static void ft__build_nodes(ft__build_job *j)
{
    const int G = FT__GRID, gw = (j->x1 - j->x0 + G - 1) / G;
    int gx, gy;
    for (gy = j->ny0; gy <= j->ny1; gy++) {
        int y = j->y0 + gy * G;
        if (y > j->y1)
            y = j->y1;
        for (gx = 0; gx <= gw; gx++) {
            int x = j->x0 + gx * G;
            float *nd = j->nodes + ((size_t)gy * (gw + 1) + gx) * 2;
            if (x > j->x1)
                x = j->x1;
            size_t k = ((size_t)gy * (gw + 1) + gx) * 2;
            /* start from the left neighbour's displacements (the upper
             * one's at the start of a row): they are a few pixels away */
            size_t kg = gx > 0 ? k - 2 : (gy > j->ny0 ? k - (size_t)(gw + 1) * 2 : k);
            int g = kg != k;
            ft__pixel(j->rig, j->f, j->iters, (float)x, (float)y,
                      g ? j->nodesu + kg : NULL, g ? j->nodesl + kg : NULL, &nd[0],
                      &nd[1], j->nodesu + k, j->nodesl + k, j->codes + k / 2);
            nd[0] -= (float)x;
            nd[1] -= (float)y;
        }
    }
}

/* A cell's four corner displacements (2 floats each): top-left,
 * top-right, bottom-left, bottom-right. */
typedef const float *ft__corners[4];

/* Bilinear interpolation of the corner displacements at (u, v) in [0, 1]. */
static void ft__lerp_node(const ft__corners c, float u, float v, float *out)
{
    int k;
    for (k = 0; k < 2; k++) {
        float t = c[0][k] + (c[1][k] - c[0][k]) * u, b = c[2][k] + (c[3][k] - c[2][k]) * u;
        out[k] = t + (b - t) * v;
    }
}

/* The brow and mouth stage over a cell is smooth (interpolated to within
 * a fraction of a pixel) when its corner displacements differ little. */
static int ft__stage1_smooth(const ft__corners c)
{
    float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
    int i, k;
    for (i = 0; i < 4; i++)
        for (k = 0; k < 2; k++) {
            lo[k] = ft__minf(lo[k], c[i][k]);
            hi[k] = ft__maxf(hi[k], c[i][k]);
        }
    return hi[0] - lo[0] < FT__STAGE1_SPREAD && hi[1] - lo[1] < FT__STAGE1_SPREAD;
}

/* The two mouth sides' displacements agree at every corner. */
static int ft__sides_agree(const ft__corners u, const ft__corners l)
{
    int i;
    for (i = 0; i < 4; i++)
        if (u[i][0] != l[i][0] || u[i][1] != l[i][1])
            return 0;
    return 1;
}

/* The mouth side all four corners of a cell were resolved to (0 upper or
 * one inversion, 1 lower), or -1. k00, k01: node indices of the top-left
 * and bottom-left corners. */
static int ft__code_side(int c)
{
    return c == FT__PX_LOWER ? 1 : (c == FT__PX_UPPER || c == FT__PX_ONE ? 0 : -1);
}

static int ft__cell_one_side(const uint8_t *codes, size_t k00, size_t k01)
{
    int side = ft__code_side(codes[k00]);
    if (ft__code_side(codes[k00 + 1]) != side || ft__code_side(codes[k01]) != side ||
        ft__code_side(codes[k01 + 1]) != side)
        return -1;
    return side;
}

/* A full cell whose brow and mouth stage is interpolated from the corner
 * displacements p; the eyes' lid fields per pixel; no cavity. */
static void ft__cell_stage1(ft__build_job *j, int xa, int ya, const ft__corners p)
{
    const int G = FT__GRID, rw = j->x1 - j->x0;
    ft_map *m = j->m;
    int x, y;
    for (y = ya; y < ya + G; y++) {
        float *row = m->xy + ((size_t)y * m->width) * 2;
        float v = (float)(y - ya) / G;
        for (x = xa; x < xa + G; x++) {
            float z[2];
            int e;
            ft__lerp_node(p, (float)(x - xa) / G, v, z);
            z[0] += (float)x;
            z[1] += (float)y;
            row[2 * x] = z[0];
            row[2 * x + 1] = z[1];
            for (e = 0; e < 2; e++)
                if (j->f->eye[e].active &&
                    ft__eye_back(&j->rig->eye[e], &j->f->eye[e], z[0], z[1], j->iters,
                                 &row[2 * x], &row[2 * x + 1]))
                    break;
        }
        if (j->cav)
            memset(j->cav + (size_t)(y - j->y0) * rw + (xa - j->x0), 0, (size_t)G);
    }
}

static void ft__build_rows(ft__build_job *j)
{
    ft_map *m = j->m;
    const int rw = j->x1 - j->x0, G = FT__GRID, gw = (j->x1 - j->x0 + G - 1) / G;
    int gy, x, y;
    for (gy = j->gy0; gy < j->gy1; gy++) {
        int ya = j->y0 + gy * G, yb = ya + G < j->y1 ? ya + G : j->y1;
        int gx;
        /* grid nodes on the top and bottom edges of this band */
        float top[2], bot[2];
        for (gx = 0; j->x0 + gx * G < j->x1; gx++) {
            int xa = j->x0 + gx * G, xb = xa + G < j->x1 ? xa + G : j->x1;
            int fl = j->flags[(size_t)gy * gw + gx], side;
            const float *const *pc; /* corners to interpolate the first stage from */
            /* first-stage displacements at the cell's corners, one set per
             * mouth side: the starts of the inversions inside it */
            const size_t k00 = ((size_t)gy * (gw + 1) + gx) * 2, k01 = k00 + (size_t)(gw + 1) * 2;
            const ft__corners uc = {j->nodesu + k00, j->nodesu + k00 + 2, j->nodesu + k01,
                                    j->nodesu + k01 + 2};
            const ft__corners lc = {j->nodesl + k00, j->nodesl + k00 + 2, j->nodesl + k01,
                                    j->nodesl + k01 + 2};
            const int full = xb - xa == G && yb - ya == G;
            /* an eye's band: the brow and mouth stage is smooth there, the
             * lids per pixel; by the lips, cells whose four corners resolved
             * to one mouth side: the gap does not reach into them (it
             * narrows to the mouth corners between nodes of different
             * sides), so that side is interpolated */
            pc = NULL;
            if (full && fl == 3 && ft__sides_agree(uc, lc) && ft__stage1_smooth(uc))
                pc = uc;
            else if (full && fl == 2 && (side = ft__cell_one_side(j->codes, k00 / 2, k01 / 2)) >= 0 &&
                     ft__stage1_smooth(side ? lc : uc))
                pc = side ? lc : uc;
            if (fl == 1 && full) {
                /* steep: a 2-px sub-grid (3 x 3 nodes, the corners shared) */
                const float *c00 = j->nodes + ((size_t)gy * (gw + 1) + gx) * 2;
                const float *c10 = c00 + 2, *c01 = c00 + (size_t)(gw + 1) * 2, *c11 = c01 + 2;
                float sub[3][3][2];
                int a, b;
                sub[0][0][0] = c00[0]; sub[0][0][1] = c00[1];
                sub[0][2][0] = c10[0]; sub[0][2][1] = c10[1];
                sub[2][0][0] = c01[0]; sub[2][0][1] = c01[1];
                sub[2][2][0] = c11[0]; sub[2][2][1] = c11[1];
                for (a = 0; a < 3; a++)
                    for (b = 0; b < 3; b++) {
                        float qx = (float)(xa + b * (G / 2)), qy = (float)(ya + a * (G / 2));
                        float gu[2], gl[2];
                        if ((a == 0 || a == 2) && (b == 0 || b == 2))
                            continue;
                        ft__lerp_node(uc, 0.5f * b, 0.5f * a, gu);
                        ft__lerp_node(lc, 0.5f * b, 0.5f * a, gl);
                        ft__pixel(j->rig, j->f, j->iters, qx, qy, gu, gl, &sub[a][b][0],
                                  &sub[a][b][1], NULL, NULL, NULL);
                        sub[a][b][0] -= qx;
                        sub[a][b][1] -= qy;
                    }
                for (y = ya; y < yb; y++) {
                    float *row = m->xy + ((size_t)y * m->width) * 2;
                    int sa = (y - ya) / (G / 2);
                    float v = (float)(y - ya - sa * (G / 2)) / (float)(G / 2);
                    for (x = xa; x < xb; x++) {
                        int sb = (x - xa) / (G / 2);
                        float u = (float)(x - xa - sb * (G / 2)) / (float)(G / 2);
                        const float *p00 = sub[sa][sb], *p10 = sub[sa][sb + 1];
                        const float *p01 = sub[sa + 1][sb], *p11 = sub[sa + 1][sb + 1];
                        row[2 * x] = (float)x + (p00[0] * (1 - u) + p10[0] * u) * (1 - v) +
                                     (p01[0] * (1 - u) + p11[0] * u) * v;
                        row[2 * x + 1] = (float)y + (p00[1] * (1 - u) + p10[1] * u) * (1 - v) +
                                         (p01[1] * (1 - u) + p11[1] * u) * v;
                    }
                    if (j->cav)
                        memset(j->cav + (size_t)(y - j->y0) * rw + (xa - j->x0), 0,
                               (size_t)(xb - xa));
                }
            } else if (pc) {
                ft__cell_stage1(j, xa, ya, pc);
            } else if (fl || xb - xa < 2 || yb - ya < 2) {
                for (y = ya; y < yb; y++) {
                    float *row = m->xy + ((size_t)y * m->width) * 2;
                    for (x = xa; x < xb; x++) {
                        float gu[2], gl[2], u = (float)(x - xa) / G, v = (float)(y - ya) / G;
                        int c;
                        if (full) {
                            ft__lerp_node(uc, u, v, gu);
                            ft__lerp_node(lc, u, v, gl);
                        }
                        c = ft__pixel(j->rig, j->f, j->iters, (float)x, (float)y,
                                      full ? gu : NULL, full ? gl : NULL, &row[2 * x],
                                      &row[2 * x + 1], NULL, NULL, NULL);
                        if (j->cav)
                            j->cav[(size_t)(y - j->y0) * rw + (x - j->x0)] = (uint8_t)c;
                    }
                }
            } else {
                /* Smooth cell: exact corners (the far ones just outside the
                 * cell), bilinear inside. */
                const float *c00 = j->nodes + ((size_t)gy * (gw + 1) + gx) * 2;
                const float *c10 = c00 + 2, *c01 = c00 + (size_t)(gw + 1) * 2, *c11 = c01 + 2;
                float X0 = (float)xa, Y0 = (float)ya;
                float X1 = (float)(xa + G < j->x1 ? xa + G : j->x1);
                float Y1 = (float)(ya + G < j->y1 ? ya + G : j->y1);
                float iw = 1.0f / (X1 - X0), ih = 1.0f / (Y1 - Y0);
                for (y = ya; y < yb; y++) {
                    float *row = m->xy + ((size_t)y * m->width) * 2;
                    float v = ((float)y - Y0) * ih;
                    float l0 = c00[0] + (c01[0] - c00[0]) * v, l1 = c00[1] + (c01[1] - c00[1]) * v;
                    float r0 = c10[0] + (c11[0] - c10[0]) * v, r1 = c10[1] + (c11[1] - c10[1]) * v;
                    for (x = xa; x < xb; x++) {
                        float u = ((float)x - X0) * iw;
                        row[2 * x] = (float)x + l0 + (r0 - l0) * u;
                        row[2 * x + 1] = (float)y + l1 + (r1 - l1) * u;
                    }
                    if (j->cav)
                        memset(j->cav + (size_t)(y - j->y0) * rw + (xa - j->x0), 0,
                               (size_t)(xb - xa));
                }
            }
        }
        (void)top;
        (void)bot;
    }
}

/* Which cells are evaluated exactly: sharp ones (lid margins, lip slit)
 * and steep ones (the displacement changes by more than 2.5 px across the
 * cell), grown by one cell so that the seam between exact and interpolated
 * cells lies where the map is gentle. */
static void ft__build_flags(const ft__build_job *j, uint8_t *flags, uint8_t *tmp, int gw, int gh)
{
    const int G = FT__GRID;
    int gx, gy, dx, dy;
    for (gy = 0; gy < gh; gy++)
        for (gx = 0; gx < gw; gx++) {
            const float *n00 = j->nodes + ((size_t)gy * (gw + 1) + gx) * 2;
            const float *n10 = n00 + 2, *n01 = n00 + (size_t)(gw + 1) * 2, *n11 = n01 + 2;
            int xa = j->x0 + gx * G, ya = j->y0 + gy * G;
            int xb = xa + G < j->x1 ? xa + G : j->x1, yb = ya + G < j->y1 ? ya + G : j->y1;
            float spread = ft__maxf(ft__maxf(fabsf(n00[0] - n11[0]), fabsf(n10[0] - n01[0])),
                                 ft__maxf(fabsf(n00[1] - n11[1]), fabsf(n10[1] - n01[1])));
            spread = ft__maxf(spread, ft__maxf(fabsf(n00[0] - n10[0]) + fabsf(n00[1] - n01[1]),
                                         fabsf(n11[0] - n01[0]) + fabsf(n11[1] - n10[1])));
            int sh = ft__cell_sharp(j->sharp, xa, ya, xb, yb);
            tmp[(size_t)gy * gw + gx] =
                (uint8_t)((sh & 2) ? 2 : (sh ? 3 : (spread > 2.5f ? 1 : 0)));
        }
    for (gy = 0; gy < gh; gy++)
        for (gx = 0; gx < gw; gx++) {
            uint8_t f = tmp[(size_t)gy * gw + gx];
            for (dy = -1; dy <= 1 && !f; dy++)
                for (dx = -1; dx <= 1 && !f; dx++) {
                    int xx = gx + dx, yy = gy + dy;
                    if (xx >= 0 && yy >= 0 && xx < gw && yy < gh && tmp[(size_t)yy * gw + xx])
                        f = 1;
                }
            flags[(size_t)gy * gw + gx] = f;
        }
}

/* parallel-for tasks: job i of the array ctx */
static void ft__build_task(void *ctx, int i)
{
    ft__build_rows((ft__build_job *)ctx + i);
}

static void ft__nodes_task(void *ctx, int i)
{
    ft__build_nodes((ft__build_job *)ctx + i);
}

static void ft__sharp_add(ft__sharp *sh, float cx, float cy, float rx, float ry, int w, int h,
                          int mouth)
{
    int *b = sh->box[sh->n];
    sh->mouth[sh->n] = mouth;
    b[0] = ft__clampi((int)floorf(cx - rx) - 1, 0, w);
    b[1] = ft__clampi((int)floorf(cy - ry) - 1, 0, h);
    b[2] = ft__clampi((int)ceilf(cx + rx) + 2, 0, w);
    b[3] = ft__clampi((int)ceilf(cy + ry) + 2, 0, h);
    if (b[2] > b[0] && b[3] > b[1])
        sh->n++;
}

/* Two arrays of na x sa and nb x sb bytes (sizes checked), both or
 * neither: 0 when either allocation fails. */
static int ft__alloc_pair(size_t na, size_t sa, void **pa, size_t nb, size_t sb,
                          void **pb)
{
    *pa = ft__alloc_array(na, sa);
    *pb = ft__alloc_array(nb, sb);
    if (*pa && *pb)
        return 1;
    ft__free(*pa);
    ft__free(*pb);
    *pa = *pb = NULL;
    return 0;
}

#define FT__MAX_BUILD_JOBS 64

ft_status ft_animator_build_map(ft_animator *an, const ft_rig_params *p,
                                const ft_render_opts *opts)
{
    ft_rig_params neutral;
    ft_render_opts def;
    const ft_rig *rig;
    ft__frame *f;
    ft__sharp sharp;
    ft__build_job job[FT__MAX_BUILD_JOBS];
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0, i, x, y, iters, rw, nt, gh, threads;
    size_t n;
    ft_map *m;

    if (!an)
        return FT_ERR_INVALID_ARG;
    if (!p) {
        ft_rig_params_neutral(&neutral);
        p = &neutral;
    }
    if (!opts) {
        ft_render_opts_init(&def);
        opts = &def;
    }
    iters = opts->fp_iters > 0 ? ft__clampi(opts->fp_iters, 1, 100) : 12;
    rig = &an->rig;
    f = &an->fr;
    m = an->map;
    ft__resolve(rig, p, f);
    ft_map_reset_roi(m);
    an->cx0 = an->cy0 = an->cx1 = an->cy1 = 0;
    memset(&sharp, 0, sizeof sharp);

    for (i = 0; i < 2; i++) {
        const ft_eye_rig *e = &rig->eye[i];
        float R = ft__maxf(e->a, ft__maxf(e->b, e->e)) + 1.0f;
        if (f->eye[i].active) {
            ft__box_add(&x0, &y0, &x1, &y1, e->center.x - R, e->center.y - R,
                        e->center.x + R, e->center.y + R, an->width, an->height);
            /* only the band of the lid margins is sharp (the eyeball seam) */
            float hy = ft__maxf(ft__maxf(e->c0, f->eye[i].c1), ft__maxf(e->d0, f->eye[i].d1)) + 2.0f;
            ft__sharp_add(&sharp, e->center.x, e->center.y,
                          e->a + 1.0f + hy * fabsf(e->uy), hy + (e->a + 1.0f) * fabsf(e->uy),
                          an->width, an->height, 0);
        }
        if (f->brow[i].active)
            ft__box_add(&x0, &y0, &x1, &y1, f->brow[i].x0, f->brow[i].y0,
                        f->brow[i].x1, f->brow[i].y1, an->width, an->height);
    }
    if (f->mouth.active)
        ft__box_add(&x0, &y0, &x1, &y1, f->mouth.x0, f->mouth.y0, f->mouth.x1,
                    f->mouth.y1, an->width, an->height);
    if (f->mouth.opening) {
        const ft_mouth_rig *mr = &rig->mouth;
        /* the slit between the inner lips opens: sharp there only */
        float lift = ft__maxf(fabsf(f->mouth.cv[0]), fabsf(f->mouth.cv[1]));
        float hx = mr->m + 3.0f + ft__maxf(fabsf(f->mouth.cu[0]), fabsf(f->mouth.cu[1]));
        float hy = ft__maxf(mr->n_up + f->mouth.du, mr->n_low + f->mouth.dl) +
                   fabsf(mr->mid_center - mr->mid_corner) + lift + 3.0f;
        ft__sharp_add(&sharp, mr->center.x, mr->center.y, hx + hy * fabsf(mr->uy),
                      hy + hx * fabsf(mr->uy), an->width, an->height, 1);
    }
    if (x1 <= x0 || y1 <= y0)
        return FT_OK;   /* neutral: the identity map */

    rw = x1 - x0;
    if (!ft__mul_size((size_t)rw, (size_t)(y1 - y0), &n))
        return FT_ERR_TOO_LARGE;
    if (f->mouth.opening && n > an->cav_cap) {
        void *c, *al;
        if (!ft__alloc_pair(n, 1, &c, n, sizeof(float), &al))
            return FT_ERR_NOMEM;
        ft__free(an->cav);
        ft__free(an->alpha);
        an->cav = c;
        an->alpha = al;
        an->cav_cap = n;
    }

    gh = (y1 - y0 + FT__GRID - 1) / FT__GRID;
    {
        size_t nn, gw = (size_t)((rw + FT__GRID - 1) / FT__GRID) + 1;
        if (!ft__mul_size(gw * 2, (size_t)gh + 1, &nn))
            return FT_ERR_TOO_LARGE;
        /* nodes, nodesu, nodesl; flags: 2 cell planes (nn >= 2 cells), then
         * nn / 2 node codes */
        if (nn > an->nodes_cap) {
            void *nd, *fl;
            if (!ft__alloc_pair(3 * nn, sizeof(float), &nd, nn + nn / 2, 1, &fl))
                return FT_ERR_NOMEM;
            ft__free(an->nodes);
            ft__free(an->flags);
            an->nodes = nd;
            an->flags = fl;
            an->nodes_cap = nn;
        }
    }
    /* threads, and bands of grid rows: 4 per thread (taken as threads free
     * up; the face's rows cost more than the rest), at most
     * FT__MAX_BUILD_JOBS; the map is the same for any banding */
    threads = ft__clampi(opts->threads, 1, FT__MAX_BUILD_JOBS);
    nt = threads == 1 ? 1 : ft__clampi(4 * threads, 1, FT__MAX_BUILD_JOBS);
    if (nt > gh)
        nt = gh;
    for (i = 0; i < nt; i++) {
        job[i].rig = rig;
        job[i].f = f;
        job[i].m = m;
        job[i].cav = f->mouth.opening ? an->cav : NULL;
        job[i].sharp = &sharp;
        job[i].nodes = an->nodes;
        job[i].nodesu = an->nodes + an->nodes_cap;
        job[i].nodesl = an->nodes + 2 * an->nodes_cap;
        job[i].codes = an->flags + an->nodes_cap;
        job[i].flags = an->flags;
        job[i].iters = iters;
        job[i].x0 = x0;
        job[i].x1 = x1;
        job[i].y0 = y0;
        job[i].y1 = y1;
        job[i].gy0 = gh * i / nt;
        job[i].gy1 = gh * (i + 1) / nt;
    }
    /* phase 1: grid nodes (job i: node rows [gy0, gy1), the last job also
     * the closing row gh) */
    for (i = 0; i < nt; i++) {
        job[i].ny0 = job[i].gy0;
        job[i].ny1 = i == nt - 1 ? job[i].gy1 : job[i].gy1 - 1;
    }
    ft__parallel_for(nt, threads, ft__nodes_task, job);
    /* phase 2: which cells are exact; phase 3: cells */
    {
        int gw = (rw + FT__GRID - 1) / FT__GRID;
        ft__build_flags(&job[0], an->flags, an->flags + (size_t)gw * gh, gw, gh);
    }
    ft__parallel_for(nt, threads, ft__build_task, job);

    if (f->mouth.opening)
        for (y = y0; y < y1; y++)
            for (x = x0; x < x1; x++)
                if (an->cav[(size_t)(y - y0) * rw + (x - x0)]) {
                    if (an->cx1 <= an->cx0) {
                        an->cx0 = x;
                        an->cx1 = x + 1;
                        an->cy0 = y;
                        an->cy1 = y + 1;
                    } else {
                        if (x < an->cx0) an->cx0 = x;
                        if (x + 1 > an->cx1) an->cx1 = x + 1;
                        if (y + 1 > an->cy1) an->cy1 = y + 1;
                    }
                }
    m->roi_x0 = x0;
    m->roi_y0 = y0;
    m->roi_x1 = x1;
    m->roi_y1 = y1;
    ft__cavity_alpha(an);
    return FT_OK;
}

/* ------------------------------------------------------------------ */
/* Mouth cavity                                                        */
/* ------------------------------------------------------------------ */

/* Coverage: 3x3 box of the cavity flags (soft, anti-aliased edges). */
static void ft__cavity_alpha(ft_animator *an)
{
    const ft_map *m = an->map;
    int rw = m->roi_x1 - m->roi_x0, x, y;
    int bx0, by0, bx1, by1;
    if (an->cx1 <= an->cx0 || !an->cav)
        return;
    bx0 = ft__clampi(an->cx0 - 1, m->roi_x0, m->roi_x1);
    by0 = ft__clampi(an->cy0 - 1, m->roi_y0, m->roi_y1);
    bx1 = ft__clampi(an->cx1 + 1, m->roi_x0, m->roi_x1);
    by1 = ft__clampi(an->cy1 + 1, m->roi_y0, m->roi_y1);
    for (y = by0; y < by1; y++)
        for (x = bx0; x < bx1; x++) {
            int s = 0, k = 0, dx, dy;
            for (dy = -1; dy <= 1; dy++)
                for (dx = -1; dx <= 1; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < m->roi_x0 || yy < m->roi_y0 || xx >= m->roi_x1 ||
                        yy >= m->roi_y1)
                        continue;
                    s += an->cav[(size_t)(yy - m->roi_y0) * rw + (xx - m->roi_x0)];
                    k++;
                }
            an->alpha[(size_t)(y - m->roi_y0) * rw + (x - m->roi_x0)] =
                k ? (float)s / (float)k : 0.0f;
        }
}

static void ft__paint_cavity(ft_animator *an, ft_image *dst)
{
    const ft_map *m = an->map;
    const ft_mouth_rig *mr = &an->rig.mouth;
    int rw = m->roi_x1 - m->roi_x0, x, y, c, ch = dst->channels;
    int bx0, by0, bx1, by1;
    float teeth = an->fr.teeth, half;
    if (an->cx1 <= an->cx0 || !an->cav)
        return;
    bx0 = ft__clampi(an->cx0 - 1, m->roi_x0, m->roi_x1);
    by0 = ft__clampi(an->cy0 - 1, m->roi_y0, m->roi_y1);
    bx1 = ft__clampi(an->cx1 + 1, m->roi_x0, m->roi_x1);
    by1 = ft__clampi(an->cy1 + 1, m->roi_y0, m->roi_y1);
    half = ft__maxf(1.0f, mr->m);
    for (x = bx0; x < bx1; x++) {
        int top = -1, bot = -1;
        float xn, fy, fx, hgt;
        for (y = an->cy0; y < an->cy1; y++)
            if (an->cav[(size_t)(y - m->roi_y0) * rw + (x - m->roi_x0)]) {
                if (top < 0)
                    top = y;
                bot = y;
            }
        if (top < 0) {
            /* Edge column: take the neighbour's extent. */
            int xx = x < an->cx0 ? an->cx0 : an->cx1 - 1;
            for (y = an->cy0; y < an->cy1; y++)
                if (an->cav[(size_t)(y - m->roi_y0) * rw + (xx - m->roi_x0)]) {
                    if (top < 0)
                        top = y;
                    bot = y;
                }
            if (top < 0)
                continue;
        }
        fx = (float)x;
        {
            float lx, ly;
            ft__to_frame(mr->center.x, mr->center.y, mr->ux, mr->uy, fx,
                         0.5f * (float)(top + bot), &lx, &ly);
            xn = lx / (half * (1.0f + 0.5f * ft__maxf(0.0f, 0.0f)));
        }
        hgt = (float)(bot - top + 1);
        for (y = by0; y < by1; y++) {
            float al = an->alpha[(size_t)(y - m->roi_y0) * rw + (x - m->roi_x0)];
            float col[3], t, r2, dark, tw;
            uint8_t *d;
            if (al <= 0.0f)
                continue;
            fy = ((float)y - (float)top + 0.5f) / hgt;   /* 0 top .. 1 bottom */
            r2 = xn * xn + (2.0f * fy - 1.0f) * (2.0f * fy - 1.0f);
            dark = ft__clampf(1.0f - r2, 0.0f, 1.0f);
            /* Dark red throat, darker at the centre. */
            col[0] = 105.0f - 70.0f * dark;
            col[1] = 30.0f - 22.0f * dark;
            col[2] = 38.0f - 26.0f * dark;
            /* Tongue: a soft rounded shape in the lower part. */
            t = ft__smooth01((fy - 0.55f) / 0.25f) *
                ft__clampf(1.0f - xn * xn / 0.5f, 0.0f, 1.0f) * 0.75f;
            col[0] += (180.0f - col[0]) * t;
            col[1] += (80.0f - col[1]) * t;
            col[2] += (88.0f - col[2]) * t;
            /* Teeth band under the upper lip, with faint gaps. */
            if (teeth > 0.0f && hgt >= 3.0f) {
                float band = 0.32f, edge = 1.0f / hgt;
                tw = teeth * (1.0f - ft__smooth01((fy - band) / ft__maxf(edge, 0.06f))) *
                     ft__clampf((0.85f - fabsf(xn)) / 0.12f, 0.0f, 1.0f);
                if (tw > 0.0f) {
                    float gap = fabsf(fmodf(fabsf(xn) * 3.2f + 0.5f, 1.0f) - 0.5f);
                    float shade = 1.0f - 0.18f * ft__smooth01((fy / band - 0.55f) / 0.45f);
                    if (gap < 0.06f && half >= 8.0f)
                        shade *= 0.82f;
                    col[0] += (240.0f * shade - col[0]) * tw;
                    col[1] += (236.0f * shade - col[1]) * tw;
                    col[2] += (226.0f * shade - col[2]) * tw;
                }
            }
            d = ft_image_px(dst, x, y);
            for (c = 0; c < 3 && c < ch; c++)
                d[c] = (uint8_t)ft__clampf((float)d[c] + (col[c] - (float)d[c]) * al + 0.5f,
                                           0.0f, 255.0f);
            if (ch == 1)
                d[0] = (uint8_t)ft__clampf((float)d[0] +
                           ((col[0] * 0.299f + col[1] * 0.587f + col[2] * 0.114f) -
                            (float)d[0]) * al + 0.5f, 0.0f, 255.0f);
        }
    }
}

ft_status ft_animator_render(ft_animator *an, const ft_image *src,
                             const ft_rig_params *p, const ft_render_opts *opts,
                             ft_image *dst)
{
    return ft_animator_render_with(an, src, p, NULL, opts, dst);
}

ft_status ft_animator_render_with(ft_animator *an, const ft_image *src,
                                  const ft_rig_params *p, const ft_map *post,
                                  const ft_render_opts *opts, ft_image *dst)
{
    ft_render_opts def;
    ft_remap_opts ro;
    ft_status st;
    const ft_map *use;
    if (!an || !src || !dst || src->width != an->width || src->height != an->height ||
        dst->width != an->width || dst->height != an->height ||
        dst->channels != src->channels)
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
    st = ft_remap(src, use, &ro, dst);
    if (st != FT_OK)
        return st;
    if (!opts->no_cavity)
        ft__paint_cavity(an, dst);
    return FT_OK;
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
