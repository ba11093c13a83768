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

static double ft__edge_fade(double e)
{
    if (e <= 0.0)
        return 0.0;
    if (e >= 1.0)
        return 1.0;
    return e * e * (3.0 - 2.0 * e);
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
    /* the frame's edges stay put: a smooth fade from each of the four
     * (their product: no crease along the diagonals, as a minimum of the
     * distances would make) */
    e = ft__edge_fade(x * r->iedge) * ft__edge_fade(y * r->iedge) *
        ft__edge_fade((r->w - 1 - x) * r->iedge) * ft__edge_fade((r->h - 1 - y) * r->iedge);
    t *= e;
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

/* Bilinear displacement (xy minus the pixel) of map m at (x, y), clamped
 * to the map. */
static void ft__disp(const ft_map *m, float x, float y, float *dx, float *dy)
{
    int W = m->width;
    ft__bl_cell q = ft__bl_cell_at(x, y, W, m->height);
    int x0 = q.x0, y0 = q.y0, x1 = q.x1, y1 = q.y1;
    float fx = q.fx, fy = q.fy;
    const float *a, *b, *c, *d;
    a = m->xy + ((size_t)y0 * W + x0) * 2;
    b = m->xy + ((size_t)y0 * W + x1) * 2;
    c = m->xy + ((size_t)y1 * W + x0) * 2;
    d = m->xy + ((size_t)y1 * W + x1) * 2;
    *dx = ((a[0] - (float)x0) * (1.0f - fx) + (b[0] - (float)x1) * fx) * (1.0f - fy) +
          ((c[0] - (float)x0) * (1.0f - fx) + (d[0] - (float)x1) * fx) * fy;
    *dy = ((a[1] - (float)y0) * (1.0f - fx) + (b[1] - (float)y0) * fx) * (1.0f - fy) +
          ((c[1] - (float)y1) * (1.0f - fx) + (d[1] - (float)y1) * fx) * fy;
}

#define FT__RG 4   /* px between the rotation's grid nodes */

ft_status ft__roll_compose(const ft__roll_res *r, const ft_map *second, ft_map *out)
{
    const int G = FT__RG, W = out->width;
    int gw = (r->x1 - r->x0 + G - 1) / G + 1, gh = (r->y1 - r->y0 + G - 1) / G + 1;
    int x, y, gx, gy, sx0, sy0, sx1, sy1;
    float *nd;
    if (second->width != out->width || second->height != out->height || second == out)
        return FT_ERR_INVALID_ARG;
    nd = ft__alloc_array((size_t)gw * (size_t)gh * 2, sizeof *nd);
    if (!nd)
        return FT_ERR_NOMEM;
    /* the rotation at the nodes; it is smooth (its weight changes over a
     * third of the face or more), bilinear between them */
    for (gy = 0; gy < gh; gy++)
        for (gx = 0; gx < gw; gx++) {
            double zx, zy;
            ft__roll_back(r, (double)(r->x0 + gx * G), (double)(r->y0 + gy * G), &zx, &zy);
            nd[(gy * gw + gx) * 2] = (float)zx;
            nd[(gy * gw + gx) * 2 + 1] = (float)zy;
        }
    /* out = second o rotation: second's ROI first (its values outside the
     * rotation's box), then the box */
    ft_map_roi_add(out, second->roi_x0, second->roi_y0, second->roi_x1, second->roi_y1);
    for (y = second->roi_y0; y < second->roi_y1; y++)
        memcpy(out->xy + ((size_t)y * W + second->roi_x0) * 2,
               second->xy + ((size_t)y * W + second->roi_x0) * 2,
               (size_t)(second->roi_x1 - second->roi_x0) * 2 * sizeof(float));
    /* where second is the identity its displacement is 0 */
    sx0 = second->roi_x0 - 1;
    sy0 = second->roi_y0 - 1;
    sx1 = second->roi_x1;
    sy1 = second->roi_y1;
    for (y = r->y0; y < r->y1; y++) {
        float *row = out->xy + ((size_t)y * W) * 2;
        float v = (float)((y - r->y0) % G) / G;
        const float *n0 = nd + (size_t)((y - r->y0) / G) * gw * 2, *n1 = n0 + (size_t)gw * 2;
        for (x = r->x0; x < r->x1; x++) {
            int k = ((x - r->x0) / G) * 2;
            float u = (float)((x - r->x0) % G) / G;
            float zx = (n0[k] * (1.0f - u) + n0[k + 2] * u) * (1.0f - v) +
                       (n1[k] * (1.0f - u) + n1[k + 2] * u) * v;
            float zy = (n0[k + 1] * (1.0f - u) + n0[k + 3] * u) * (1.0f - v) +
                       (n1[k + 1] * (1.0f - u) + n1[k + 3] * u) * v;
            float dx = 0.0f, dy = 0.0f;
            if (second->roi_x1 > second->roi_x0 && zx >= (float)sx0 && zx <= (float)sx1 &&
                zy >= (float)sy0 && zy <= (float)sy1)
                ft__disp(second, zx, zy, &dx, &dy);
            row[2 * x] = zx + dx;
            row[2 * x + 1] = zy + dy;
        }
    }
    ft_map_roi_add(out, r->x0, r->y0, r->x1, r->y1);
    ft__free(nd);
    return FT_OK;
}
