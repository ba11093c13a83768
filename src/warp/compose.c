/* A closed-form backward mapping composed with a stored map (compose.h):
 * the displacement of the map is sampled in double at the formula's
 * source point, so no position is rounded to float before the end. */
#include <math.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "warp/compose.h"

static double ft__clampd(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* Bilinear sample of the displacement of map b at (x, y) (clamped). */
static void ft__disp_at(const ft_map *b, double x, double y, double *ddx,
                        double *ddy)
{
    int W = b->width, H = b->height, x0, y0, x1, y1;
    double fx, fy, d[4][2];
    const float *p;
    int i;
    int xs[4], ys[4];
    x = ft__clampd(x, 0.0, W - 1.0);
    y = ft__clampd(y, 0.0, H - 1.0);
    x0 = (int)floor(x);
    y0 = (int)floor(y);
    x1 = x0 + 1 < W ? x0 + 1 : W - 1;
    y1 = y0 + 1 < H ? y0 + 1 : H - 1;
    fx = x - x0;
    fy = y - y0;
    xs[0] = x0; ys[0] = y0;
    xs[1] = x1; ys[1] = y0;
    xs[2] = x0; ys[2] = y1;
    xs[3] = x1; ys[3] = y1;
    for (i = 0; i < 4; i++) {
        p = b->xy + ((size_t)ys[i] * W + xs[i]) * 2;
        d[i][0] = p[0] - xs[i];
        d[i][1] = p[1] - ys[i];
    }
    *ddx = (d[0][0] * (1 - fx) + d[1][0] * fx) * (1 - fy) +
           (d[2][0] * (1 - fx) + d[3][0] * fx) * fy;
    *ddy = (d[0][1] * (1 - fx) + d[1][1] * fx) * (1 - fy) +
           (d[2][1] * (1 - fx) + d[3][1] * fx) * fy;
}

ft_status ft__map_compose_back(ft__back_fn back, const void *ctx,
                               const ft_map *second, int x0, int y0, int x1,
                               int y1, ft_map *out)
{
    int W, H, x, y;
    if (!back || !out || !out->xy || out == second ||
        (second && (!second->xy || second->width != out->width ||
                    second->height != out->height)))
        return FT_ERR_INVALID_ARG;
    W = out->width;
    H = out->height;
    x0 = ft__clampi(x0, 0, W);
    x1 = ft__clampi(x1, 0, W);
    y0 = ft__clampi(y0, 0, H);
    y1 = ft__clampi(y1, 0, H);
    if (second) {
        /* second's ROI joins the box */
        ft_map_roi_add(out, second->roi_x0, second->roi_y0, second->roi_x1,
                       second->roi_y1);
        for (y = second->roi_y0; y < second->roi_y1; y++)
            memcpy(out->xy + ((size_t)y * W + second->roi_x0) * 2,
                   second->xy + ((size_t)y * W + second->roi_x0) * 2,
                   (size_t)(second->roi_x1 - second->roi_x0) * 2 * sizeof(float));
    }
    for (y = y0; y < y1; y++)
        for (x = x0; x < x1; x++) {
            double zx, zy, ddx = 0, ddy = 0;
            float *p = out->xy + ((size_t)y * W + x) * 2;
            back(ctx, x, y, &zx, &zy);
            if (second)
                ft__disp_at(second, zx, zy, &ddx, &ddy);
            p[0] = (float)(zx + ddx);
            p[1] = (float)(zy + ddy);
        }
    ft_map_roi_add(out, x0, y0, x1, y1);
    return FT_OK;
}
