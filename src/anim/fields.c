/* The animator's expression fields (DESIGN.md section 2): rig parameters
 * resolved into pixel amplitudes, the forward displacement fields of the
 * mouth, brows and lids, their inversion, and the eyelid back-mapping.
 * Used by map_grid.c (the frame map) and animator.c (moved landmarks). */
#include <math.h>
#include <string.h>

#include "anim_internal.h"
#include "render_internal.h"

/* ------------------------------------------------------------------ */
/* Resolving parameters into pixel amplitudes                          */
/* ------------------------------------------------------------------ */

static float ft__cross(float ax, float ay, float bx, float by)
{
    return ax * by - ay * bx;
}

void ft__resolve_eye(const ft_eye_rig *e, float open, float lower,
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

void ft__resolve(const ft_rig *rig, const ft_rig_params *p, ft__frame *f)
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
void ft__lid_field(float a, float b, float c, float k, float x, float y,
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
void ft__fwd(const ft_rig *rig, const ft__frame *f, float px, float py,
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
int ft__mouth_side(const ft_mouth_rig *m, float px, float py)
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
float ft__invert(const ft_rig *rig, const ft__frame *f, float yx,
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
int ft__eye_back(const ft_eye_rig *e, const ft__eye_res *r, float px,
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

