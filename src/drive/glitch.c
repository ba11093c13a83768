/* The driver's check of a fit that jumps: the shape change of the points
 * that no expression moves. */
#include <math.h>

#include "drive/glitch.h"

/* The rigid points' shape change from a to b: the eye corners and the nose
 * (27-35, 36, 39, 42, 45), a's similarity-aligned onto b's, RMS residual
 * over b's inter-ocular distance. Head motion (shift, turn in the image
 * plane, scale) and expression (lids, mouth, brows) leave it near 0; a fit
 * that jumps to a wrong face shape does not. */
float ft__drive_rigid_change(const ft_landmarks *a, const ft_landmarks *b)
{
    static const int idx[] = {27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45};
    const int n = (int)(sizeof idx / sizeof idx[0]);
    double ax = 0, ay = 0, bx = 0, by = 0, sxx = 0, sxy = 0, saa = 0, r = 0, p, q, iod;
    int k;
    for (k = 0; k < n; k++) {
        ax += a->pt[idx[k]].x / n;
        ay += a->pt[idx[k]].y / n;
        bx += b->pt[idx[k]].x / n;
        by += b->pt[idx[k]].y / n;
    }
    for (k = 0; k < n; k++) {
        double u = a->pt[idx[k]].x - ax, v = a->pt[idx[k]].y - ay;
        double x = b->pt[idx[k]].x - bx, y = b->pt[idx[k]].y - by;
        sxx += u * x + v * y;
        sxy += u * y - v * x;
        saa += u * u + v * v;
    }
    if (!(saa > 0))
        return INFINITY;
    p = sxx / saa; /* b ~ [p -q; q p] a */
    q = sxy / saa;
    for (k = 0; k < n; k++) {
        double u = a->pt[idx[k]].x - ax, v = a->pt[idx[k]].y - ay;
        double ex = p * u - q * v - (b->pt[idx[k]].x - bx);
        double ey = q * u + p * v - (b->pt[idx[k]].y - by);
        r += ex * ex + ey * ey;
    }
    iod = hypot(b->pt[45].x - b->pt[36].x, b->pt[45].y - b->pt[36].y);
    return iod > 0 ? (float)(sqrt(r / n) / iod) : INFINITY;
}
