/* Triangle meshes for piecewise-affine warps: the Delaunay triangulation
 * (Bowyer-Watson, for up to a few hundred points) and the rasteriser that
 * writes a mesh's backward map (destination -> source) into an ft_map, with
 * the forward mapping of single points. Used by the caricature's Brennan
 * mesh (src/caricature), composed with the trapezoid by
 * ft__map_compose_back (compose.h) and with the expression maps by
 * ft_map_compose. */
#include <math.h>

#include "warp/mesh.h"


static int ft__circum(const double *px, const double *py, ft__tri *t)
{
    double ax = px[t->v[0]], ay = py[t->v[0]];
    double bx = px[t->v[1]], by = py[t->v[1]];
    double cx = px[t->v[2]], cy = py[t->v[2]];
    double d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by));
    double a2 = ax * ax + ay * ay, b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
    if (fabs(d) < 1e-12)
        return 0;
    t->cx = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d;
    t->cy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d;
    t->r2 = (ax - t->cx) * (ax - t->cx) + (ay - t->cy) * (ay - t->cy);
    return 1;
}

int ft__delaunay(double *px, double *py, int n, ft__tri *tris, int maxt)
{
    double minx = px[0], maxx = px[0], miny = py[0], maxy = py[0], d, mx, my;
    int i, j, k, nt, s0 = n, s1 = n + 1, s2 = n + 2;
    static const int eidx[3][2] = {{0, 1}, {1, 2}, {2, 0}};

    if (n < 1 || maxt < 1 || maxt > FT__DELAUNAY_MAXT)
        return -1;
    for (i = 1; i < n; i++) {
        minx = px[i] < minx ? px[i] : minx;
        maxx = px[i] > maxx ? px[i] : maxx;
        miny = py[i] < miny ? py[i] : miny;
        maxy = py[i] > maxy ? py[i] : maxy;
    }
    d = (maxx - minx > maxy - miny ? maxx - minx : maxy - miny) + 1.0;
    mx = 0.5 * (minx + maxx);
    my = 0.5 * (miny + maxy);
    px[s0] = mx - 20 * d;
    py[s0] = my - d;
    px[s1] = mx + 20 * d;
    py[s1] = my - d;
    px[s2] = mx;
    py[s2] = my + 20 * d;
    tris[0].v[0] = s0;
    tris[0].v[1] = s1;
    tris[0].v[2] = s2;
    if (!ft__circum(px, py, &tris[0]))
        return -1;
    nt = 1;

    for (i = 0; i < n; i++) {
        int edges[FT__DELAUNAY_MAXT * 3][2], ne = 0, bad[FT__DELAUNAY_MAXT], nb = 0;
        for (j = 0; j < nt; j++) {
            double dx = px[i] - tris[j].cx, dy = py[i] - tris[j].cy;
            if (dx * dx + dy * dy < tris[j].r2 * (1.0 + 1e-12))
                bad[nb++] = j;
        }
        /* boundary of the cavity: edges of bad triangles not shared */
        for (j = 0; j < nb; j++) {
            for (k = 0; k < 3; k++) {
                int a = tris[bad[j]].v[eidx[k][0]], b = tris[bad[j]].v[eidx[k][1]];
                int m, shared = 0;
                for (m = 0; m < nb && !shared; m++) {
                    int q;
                    if (m == j)
                        continue;
                    for (q = 0; q < 3; q++) {
                        int c = tris[bad[m]].v[eidx[q][0]], e = tris[bad[m]].v[eidx[q][1]];
                        if ((c == a && e == b) || (c == b && e == a)) {
                            shared = 1;
                            break;
                        }
                    }
                }
                if (!shared) {
                    edges[ne][0] = a;
                    edges[ne][1] = b;
                    ne++;
                }
            }
        }
        /* remove bad triangles (descending order keeps indices valid) */
        for (j = nb - 1; j >= 0; j--)
            tris[bad[j]] = tris[--nt];
        for (j = 0; j < ne; j++) {
            if (nt >= maxt)
                return -1;
            tris[nt].v[0] = edges[j][0];
            tris[nt].v[1] = edges[j][1];
            tris[nt].v[2] = i;
            if (!ft__circum(px, py, &tris[nt]))
                continue; /* collinear sliver: the point lay on the edge */
            nt++;
        }
    }
    /* drop triangles touching the super triangle */
    for (j = nt - 1; j >= 0; j--)
        if (tris[j].v[0] >= n || tris[j].v[1] >= n || tris[j].v[2] >= n)
            tris[j] = tris[--nt];
    return nt;
}

double ft__tri_orient(const double *px, const double *py, const int *v)
{
    return (px[v[1]] - px[v[0]]) * (py[v[2]] - py[v[0]]) -
           (py[v[1]] - py[v[0]]) * (px[v[2]] - px[v[0]]);
}

/* Barycentric coordinates of (x, y) in triangle v of (px, py). */
static void ft__bary(const double *px, const double *py, const int *v, double x,
                     double y, double *l)
{
    double x0 = px[v[0]], y0 = py[v[0]];
    double d = (px[v[1]] - x0) * (py[v[2]] - y0) - (py[v[1]] - y0) * (px[v[2]] - x0);
    l[1] = ((x - x0) * (py[v[2]] - y0) - (y - y0) * (px[v[2]] - x0)) / d;
    l[2] = ((px[v[1]] - x0) * (y - y0) - (py[v[1]] - y0) * (x - x0)) / d;
    l[0] = 1.0 - l[1] - l[2];
}

/* Forward position of a source point through the mesh. */
void ft__mesh_forward(const double *sx, const double *sy, const double *dx,
                      const double *dy, const ft__tri *t, int nt, double x,
                      double y, double *ox, double *oy)
{
    int i, best = -1;
    double bestmin = -1e30, l[3];
    for (i = 0; i < nt; i++) {
        double mn;
        ft__bary(sx, sy, t[i].v, x, y, l);
        mn = l[0] < l[1] ? l[0] : l[1];
        mn = mn < l[2] ? mn : l[2];
        if (mn > bestmin) {
            bestmin = mn;
            best = i;
        }
        if (mn >= 0.0)
            break;
    }
    ft__bary(sx, sy, t[best].v, x, y, l);
    *ox = l[0] * dx[t[best].v[0]] + l[1] * dx[t[best].v[1]] +
          l[2] * dx[t[best].v[2]];
    *oy = l[0] * dy[t[best].v[0]] + l[1] * dy[t[best].v[1]] +
          l[2] * dy[t[best].v[2]];
}

/* Rasterise the backward map of the moving triangles into map. */
void ft__mesh_raster(const double *sx, const double *sy, const double *dx,
                     const double *dy, const int *moving, const ft__tri *t,
                     int nt, ft_map *map)
{
    int i, x, y, W = map->width, H = map->height;
    for (i = 0; i < nt; i++) {
        const int *v = t[i].v;
        double minx, maxx, miny, maxy, l[3];
        int x0, x1, y0, y1;
        if (!moving[v[0]] && !moving[v[1]] && !moving[v[2]])
            continue;
        minx = fmin(dx[v[0]], fmin(dx[v[1]], dx[v[2]]));
        maxx = fmax(dx[v[0]], fmax(dx[v[1]], dx[v[2]]));
        miny = fmin(dy[v[0]], fmin(dy[v[1]], dy[v[2]]));
        maxy = fmax(dy[v[0]], fmax(dy[v[1]], dy[v[2]]));
        {   /* clipped in double: a vertex far outside (1e30) or NaN must
             * not reach an int conversion (it overflowed to INT_MIN, and
             * the loop below ran 2^31 times a row) */
            double fx0 = fmax(0.0, ceil(minx - 1e-6)), fx1 = fmin((double)W - 1, floor(maxx + 1e-6));
            double fy0 = fmax(0.0, ceil(miny - 1e-6)), fy1 = fmin((double)H - 1, floor(maxy + 1e-6));
            if (!(fx1 >= fx0 && fy1 >= fy0))
                continue;
            x0 = (int)fx0;
            x1 = (int)fx1;
            y0 = (int)fy0;
            y1 = (int)fy1;
        }
        for (y = y0; y <= y1; y++)
            for (x = x0; x <= x1; x++) {
                float *p;
                ft__bary(dx, dy, v, x, y, l);
                if (l[0] < -1e-7 || l[1] < -1e-7 || l[2] < -1e-7)
                    continue;
                p = map->xy + ((size_t)y * W + x) * 2;
                p[0] = (float)(l[0] * sx[v[0]] + l[1] * sx[v[1]] + l[2] * sx[v[2]]);
                p[1] = (float)(l[0] * sy[v[0]] + l[1] * sy[v[1]] + l[2] * sy[v[2]]);
            }
        ft_map_roi_add(map, x0, y0, x1 + 1, y1 + 1);
    }
}

