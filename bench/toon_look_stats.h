/* The cartoon-look figures of ../shared/tools/toon_stats.py, in C (and
 * C++-compatible, for bench_toon_opencv): inside the face hull of the 68
 * points (0-16, then 26 back to 17, filled as Pillow's ImageDraw.polygon
 * fills it: checked pixel for pixel on 40 val faces),
 *   speckle = 8-connected groups of line pixels under 20 px, per 512x512
 *             (line pixel: Y < 60 and Y < 7x7 median of Y - 40, the median
 *             with scipy's "reflect" border),
 *   flat    = share of hull pixels whose np.gradient magnitude of Y is < 2,
 *   colours = distinct RGB values in the hull,
 * with Y = 0.299 R + 0.587 G + 0.114 B in single precision as numpy does.
 * Header-only: static functions. */
#ifndef FT_TOON_LOOK_STATS_H
#define FT_TOON_LOOK_STATS_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct ft_look_stats {
    double speckle, flat;
    long colours;
} ft_look_stats;

static int ft_look_cmp_f(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

static int ft_look_cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

static int ft_look_round_up(float f)
{
    return (int)(f >= 0.0 ? floor(f + 0.5f) : -floor(fabs(f) + 0.5f));
}

static int ft_look_round_down(float f)
{
    return (int)(f >= 0.0 ? ceil(f - 0.5f) : -ceil(fabs(f) - 0.5f));
}

static void ft_look_hline(uint8_t *m, int w, int h, int x0, int y, int x1)
{
    if (y < 0 || y >= h || x0 > x1)
        return;
    if (x0 < 0)
        x0 = 0;
    if (x1 >= w)
        x1 = w - 1;
    for (; x0 <= x1; x0++)
        m[(size_t)y * w + x0] = 1;
}

/* Pillow's polygon fill (ImageDraw.polygon -> Draw.c polygon_generic, as
 * in Pillow 9.4): vertices cast to int (truncated), consecutive horizontal
 * edges merged, scan lines in single precision with the "consistent
 * polygons" and "discontiguous corners" rules (the latter writes xx[k]
 * with k an edge index, as Pillow does). */
static void ft_look_polygon(const float *px, const float *py, int n, uint8_t *m, int w, int h)
{
    int ix[32], iy[32], e_x0[33], e_y0[33], e_ymin[33], e_ymax[33], e_xmin[33], e_xmax[33];
    float e_dx[33], xx[66];
    int i, ne = 0, ymin = h - 1, ymax = 0, y;
    int tab[33], nt = 0;
    for (i = 0; i < n; i++) {
        ix[i] = (int)px[i];
        iy[i] = (int)py[i];
    }
    for (i = 0; i <= n - 1; i++) {
        int x0, y0, x1, y1;
        if (i < n - 1) {
            x0 = ix[i];
            y0 = iy[i];
            x1 = ix[i + 1];
            y1 = iy[i + 1];
            if (y0 == y1 && i != 0 && y0 == iy[i - 1] && ne > 0) {
                if (x1 > x0 && x0 > ix[i - 1]) {
                    e_xmax[ne - 1] = x1;
                    continue;
                } else if (x1 < x0 && x0 < ix[i - 1]) {
                    e_xmin[ne - 1] = x1;
                    continue;
                }
            }
        } else {
            if (ix[n - 1] == ix[0] && iy[n - 1] == iy[0])
                break;
            x0 = ix[n - 1];
            y0 = iy[n - 1];
            x1 = ix[0];
            y1 = iy[0];
        }
        e_xmin[ne] = x0 <= x1 ? x0 : x1;
        e_xmax[ne] = x0 <= x1 ? x1 : x0;
        e_ymin[ne] = y0 <= y1 ? y0 : y1;
        e_ymax[ne] = y0 <= y1 ? y1 : y0;
        e_dx[ne] = y0 == y1 ? 0.0f : (float)(x1 - x0) / (float)(y1 - y0);
        e_x0[ne] = x0;
        e_y0[ne] = y0;
        ne++;
    }
    for (i = 0; i < ne; i++) {
        if (ymin > e_ymin[i])
            ymin = e_ymin[i];
        if (ymax < e_ymax[i])
            ymax = e_ymax[i];
        if (e_ymin[i] == e_ymax[i]) {
            ft_look_hline(m, w, h, e_xmin[i], e_ymin[i], e_xmax[i]);
            continue;
        }
        tab[nt++] = i;
    }
    if (ymin < 0)
        ymin = 0;
    if (ymax > h)
        ymax = h;
    memset(xx, 0, sizeof xx);
    for (y = ymin; y <= ymax; y++) {
        int j = 0, k, q;
        for (k = 0; k < nt; k++) {
            int e = tab[k];
            if (!(y >= e_ymin[e] && y <= e_ymax[e]))
                continue;
            xx[j++] = (float)(y - e_y0[e]) * e_dx[e] + (float)e_x0[e];
            if (y == e_ymax[e] && y < ymax) {
                xx[j] = xx[j - 1];
                j++;
            } else if (e_dx[e] != 0.0f && roundf(xx[j - 1]) == xx[j - 1]) {
                for (q = 0; q < k; q++) {
                    int o = tab[q];
                    if ((e_dx[e] > 0.0f && e_dx[o] <= 0.0f) || (e_dx[e] < 0.0f && e_dx[o] >= 0.0f))
                        continue;
                    if (((y == e_ymin[e] && y == e_ymin[o]) || (y == e_ymax[e] && y == e_ymax[o])) &&
                        xx[j - 1] == (float)(y - e_y0[o]) * e_dx[o] + (float)e_x0[o]) {
                        int off = y == ymax ? -1 : 1;
                        double a = (float)(y + off - e_y0[e]) * e_dx[e] + (float)e_x0[e];
                        double b = (float)(y + off - e_y0[o]) * e_dx[o] + (float)e_x0[o];
                        if (y == e_ymax[e])
                            xx[q] = (float)(e_dx[e] > 0.0f ? (a > b ? a : b) + 1.0 : (a < b ? a : b) - 1.0);
                        else
                            xx[q] = (float)(e_dx[e] > 0.0f ? (a < b ? a : b) : (a > b ? a : b) + 1.0);
                        break;
                    }
                }
            }
        }
        qsort(xx, (size_t)j, sizeof(float), ft_look_cmp_f);
        for (k = 1; k < j; k += 2)
            ft_look_hline(m, w, h, ft_look_round_up(xx[k - 1]), y, ft_look_round_down(xx[k]));
    }
}

static int ft_look_reflect(int i, int n)
{
    /* scipy "reflect": (d c b a | a b c d | d c b a) */
    while (i < 0 || i >= n) {
        if (i < 0)
            i = -i - 1;
        if (i >= n)
            i = 2 * n - i - 1;
    }
    return i;
}

/* rgb: packed w*h*3 (stride w*3); pts: 68 x/y pairs. Returns 0 on success. */
static int ft_look_measure(const uint8_t *rgb, int w, int h, const float *ptx, const float *pty,
                           ft_look_stats *out)
{
    size_t n = (size_t)w * h, i;
    float *lum = (float *)malloc(n * sizeof(float));
    uint8_t *line = (uint8_t *)calloc(n, 1), *mask = (uint8_t *)calloc(n, 1);
    int *stack = (int *)malloc(n * sizeof(int));
    uint32_t *cols = (uint32_t *)malloc(n * sizeof(uint32_t));
    float hx[17 + 10], hy[17 + 10], win[49];
    long small = 0, nm = 0, nflat = 0, nc = 0;
    int x, y, k;
    if (!lum || !line || !mask || !stack || !cols) {
        free(lum);
        free(line);
        free(mask);
        free(stack);
        free(cols);
        return -1;
    }
    for (i = 0; i < n; i++) {
        const uint8_t *p = rgb + 3 * i;
        lum[i] = (0.299f * (float)p[0] + 0.587f * (float)p[1]) + 0.114f * (float)p[2];
    }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            float v = lum[(size_t)y * w + x];
            int dx, dy, m = 0;
            if (!(v < 60.0f))
                continue;
            for (dy = -3; dy <= 3; dy++)
                for (dx = -3; dx <= 3; dx++)
                    win[m++] = lum[(size_t)ft_look_reflect(y + dy, h) * w + ft_look_reflect(x + dx, w)];
            qsort(win, 49, sizeof(float), ft_look_cmp_f);
            if (v < win[24] - 40.0f)
                line[(size_t)y * w + x] = 1;
        }
    /* 8-connected groups */
    for (i = 0; i < n; i++) {
        int sp = 0;
        long size = 0;
        if (line[i] != 1)
            continue;
        line[i] = 2;
        stack[sp++] = (int)i;
        while (sp) {
            int q = stack[--sp], qx = q % w, qy = q / w, dx, dy;
            size++;
            for (dy = -1; dy <= 1; dy++)
                for (dx = -1; dx <= 1; dx++) {
                    int nx = qx + dx, ny = qy + dy;
                    if (nx < 0 || ny < 0 || nx >= w || ny >= h)
                        continue;
                    if (line[(size_t)ny * w + nx] == 1) {
                        line[(size_t)ny * w + nx] = 2;
                        stack[sp++] = ny * w + nx;
                    }
                }
        }
        small += size < 20;
    }
    out->speckle = (double)small * (512.0 * 512.0) / (double)n;
    for (k = 0; k < 17; k++) {
        hx[k] = ptx[k];
        hy[k] = pty[k];
    }
    for (k = 0; k < 10; k++) {
        hx[17 + k] = ptx[26 - k];
        hy[17 + k] = pty[26 - k];
    }
    ft_look_polygon(hx, hy, 27, mask, w, h);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t o = (size_t)y * w + x;
            float gx, gy;
            if (!mask[o])
                continue;
            if (w < 2)
                gx = 0.0f;
            else if (x == 0)
                gx = lum[o + 1] - lum[o];
            else if (x == w - 1)
                gx = lum[o] - lum[o - 1];
            else
                gx = (lum[o + 1] - lum[o - 1]) / 2.0f;
            if (h < 2)
                gy = 0.0f;
            else if (y == 0)
                gy = lum[o + w] - lum[o];
            else if (y == h - 1)
                gy = lum[o] - lum[o - w];
            else
                gy = (lum[o + w] - lum[o - w]) / 2.0f;
            nm++;
            nflat += hypotf(gx, gy) < 2.0f;
            cols[nc++] = (uint32_t)rgb[3 * o] << 16 | (uint32_t)rgb[3 * o + 1] << 8 | rgb[3 * o + 2];
        }
    out->flat = nm ? (double)nflat / (double)nm : NAN;
    qsort(cols, (size_t)nc, sizeof(uint32_t), ft_look_cmp_u32);
    out->colours = 0;
    for (i = 0; i < (size_t)nc; i++)
        out->colours += i == 0 || cols[i] != cols[i - 1];
    free(lum);
    free(line);
    free(mask);
    free(stack);
    free(cols);
    return 0;
}

#endif
