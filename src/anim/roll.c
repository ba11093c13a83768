/* Head roll: an in-plane rotation of the head about the neck, as a
 * displacement field that fades into the background and the shoulders
 * (ft_rig_params.roll). Applied after the expression fields: the frame is
 * src(post(expr(roll(y)))), one composed backward map, one resampling.
 *
 * Geometry from the rig's landmarks, in units of s (the distance between
 * the eye centres) and the face's up:
 *  - the pivot P: on the neck, 0.3 s below the chin (point 8);
 *  - the weight w(y) of the rotation at a frame pixel y: 1 inside an
 *    ellipse about the head's centre C (0.3 s above the eyes' midpoint),
 *    half-axes 1.6 s across and 2.0 s along up (face, hair, ears), falling
 *    smoothly to 0 at twice those (3.2 s, 4.0 s);
 *    and, so that no pixel is pulled in from beyond the frame, to 0 at the
 *    frame's edges over 1 s from them;
 *  - backward: y -> P + Rot(-theta w(y)) (y - P). The weight's gradient
 *    (1 / 1.6 s) times the lever (about 3 s) times theta stays below 1 up
 *    to the bound of 30 degrees, so the map does not fold.
 * Positive roll turns the head clockwise on screen (the top to the image's
 * right), the convention of ft_drive_result.roll. */
#include <math.h>
#include <string.h>

#include "anim_internal.h"
#include "render_internal.h"

#define FT__ROLL_IN_X 1.6f
#define FT__ROLL_IN_Y 2.0f
#define FT__ROLL_OUT 2.0f   /* the outer ellipse: the inner one scaled by this */

void ft__roll_resolve(const ft_rig *rig, float deg, ft__roll_res *r)
{
    float s = rig->scale, ex, ey, ux, uy;
    memset(r, 0, sizeof *r);
    if (!isfinite(deg) || fabsf(deg) < 1e-4f || !(s > 0.0f))
        return;
    deg = ft__clampf(deg, -FT_ROLL_MAX_DEG, FT_ROLL_MAX_DEG);
    r->theta = deg * (3.14159265358979f / 180.0f);
    ux = -rig->up.x;   /* "down" of the face */
    uy = -rig->up.y;
    ex = 0.5f * (rig->eye[0].center.x + rig->eye[1].center.x);
    ey = 0.5f * (rig->eye[0].center.y + rig->eye[1].center.y);
    r->cx = ex - 0.3f * s * ux;
    r->cy = ey - 0.3f * s * uy;
    r->px = rig->lm.pt[8].x + 0.3f * s * ux;
    r->py = rig->lm.pt[8].y + 0.3f * s * uy;
    r->dx = ux;
    r->dy = uy;
    r->iax = 1.0f / (FT__ROLL_IN_X * s);
    r->iay = 1.0f / (FT__ROLL_IN_Y * s);
    r->iedge = 1.0f / s;
    r->w = rig->width;
    r->h = rig->height;
    {
        /* the box of the outer ellipse (any orientation: its circumscribed
         * circle's box) */
        float R = FT__ROLL_OUT * FT__ROLL_IN_Y * s + 2.0f;
        r->x0 = ft__clampi((int)floorf(r->cx - R), 0, rig->width);
        r->y0 = ft__clampi((int)floorf(r->cy - R), 0, rig->height);
        r->x1 = ft__clampi((int)ceilf(r->cx + R) + 1, 0, rig->width);
        r->y1 = ft__clampi((int)ceilf(r->cy + R) + 1, 0, rig->height);
    }
    r->active = r->x1 > r->x0 && r->y1 > r->y0;
}

/* The rotation's weight at frame point (x, y). */
static double ft__roll_w(const ft__roll_res *r, double x, double y)
{
    double vx = x - r->cx, vy = y - r->cy;
    /* across (perpendicular to down) and along down */
    double a = (vx * r->dy - vy * r->dx) * r->iax, b = (vx * r->dx + vy * r->dy) * r->iay;
    double d = sqrt(a * a + b * b), t, e;
    if (d >= FT__ROLL_OUT)
        return 0.0;
    t = d <= 1.0 ? 1.0 : (FT__ROLL_OUT - d) / (FT__ROLL_OUT - 1.0);
    /* the frame's edges stay put */
    e = x < y ? x : y;
    if (r->w - 1 - x < e)
        e = r->w - 1 - x;
    if (r->h - 1 - y < e)
        e = r->h - 1 - y;
    e *= r->iedge;
    if (e <= 0.0)
        return 0.0;
    if (e < 1.0)
        t *= e * e * (3.0 - 2.0 * e);
    return t * t * (3.0 - 2.0 * t);
}

void ft__roll_back(const void *ctx, double x, double y, double *sx, double *sy)
{
    const ft__roll_res *r = ctx;
    double w = ft__roll_w(r, x, y), a, c, s, vx, vy;
    if (w <= 0.0) {
        *sx = x;
        *sy = y;
        return;
    }
    a = -(double)r->theta * w;
    c = cos(a);
    s = sin(a);
    vx = x - r->px;
    vy = y - r->py;
    *sx = r->px + c * vx - s * vy;
    *sy = r->py + s * vx + c * vy;
}

void ft__roll_fwd(const ft__roll_res *r, float x, float y, float *ox, float *oy)
{
    /* solve z = back(y) for y: y = P + Rot(theta w(y)) (z - P) */
    double vx = x - r->px, vy = y - r->py, yx = x, yy = y;
    int it;
    for (it = 0; it < 20; it++) {
        double a = (double)r->theta * ft__roll_w(r, yx, yy), c = cos(a), s = sin(a);
        yx = r->px + c * vx - s * vy;
        yy = r->py + s * vx + c * vy;
    }
    *ox = (float)yx;
    *oy = (float)yy;
}
