/* The driver's check of a fit that jumps: the shape change of the points
 * that no expression moves. */
#include <math.h>
#include <string.h>

#include "drive/glitch.h"

/* the points no expression moves: the nose and the eye corners */
static const int ft__rigid_idx[] = {27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45};
#define FT__RIGID_N ((int)(sizeof ft__rigid_idx / sizeof ft__rigid_idx[0]))

int ft__drive_rigid_sim(const ft_landmarks *a, const ft_landmarks *b, ft__rigid_sim *s)
{
    const int *idx = ft__rigid_idx, n = FT__RIGID_N;
    double sxx = 0, sxy = 0, saa = 0;
    int k;
    memset(s, 0, sizeof *s);
    for (k = 0; k < n; k++) {
        s->ax += a->pt[idx[k]].x / n;
        s->ay += a->pt[idx[k]].y / n;
        s->bx += b->pt[idx[k]].x / n;
        s->by += b->pt[idx[k]].y / n;
    }
    for (k = 0; k < n; k++) {
        double u = a->pt[idx[k]].x - s->ax, v = a->pt[idx[k]].y - s->ay;
        double x = b->pt[idx[k]].x - s->bx, y = b->pt[idx[k]].y - s->by;
        sxx += u * x + v * y;
        sxy += u * y - v * x;
        saa += u * u + v * v;
    }
    if (!(saa > 0))
        return 0;
    s->p = sxx / saa;
    s->q = sxy / saa;
    return 1;
}

/* Head motion (shift, turn in the image plane, scale) and expression
 * (lids, mouth, brows) leave the residual near 0; a fit that jumps to a
 * wrong face shape does not. */
float ft__drive_rigid_change(const ft_landmarks *a, const ft_landmarks *b)
{
    const int *idx = ft__rigid_idx, n = FT__RIGID_N;
    ft__rigid_sim s;
    double r = 0, iod;
    int k;
    if (!ft__drive_rigid_sim(a, b, &s))
        return INFINITY;
    for (k = 0; k < n; k++) {
        double u = a->pt[idx[k]].x - s.ax, v = a->pt[idx[k]].y - s.ay;
        double ex = s.p * u - s.q * v - (b->pt[idx[k]].x - s.bx);
        double ey = s.q * u + s.p * v - (b->pt[idx[k]].y - s.by);
        r += ex * ex + ey * ey;
    }
    iod = hypot(b->pt[45].x - b->pt[36].x, b->pt[45].y - b->pt[36].y);
    return iod > 0 ? (float)(sqrt(r / n) / iod) : INFINITY;
}
