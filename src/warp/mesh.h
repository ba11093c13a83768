/* Triangle meshes (mesh.c): private to the library; the warp module's
 * interface for modules that build piecewise-affine maps. */
#ifndef FT_WARP_MESH_H
#define FT_WARP_MESH_H

#include "facetoon/warp.h"

/* most triangles ft__delaunay can hold (maxt) */
#define FT__DELAUNAY_MAXT 1024

typedef struct ft__tri {
    int v[3];
    double cx, cy, r2; /* circumcircle */
} ft__tri;

/* Delaunay triangulation of points 0..n-1 (px/py have room for n + 3: the
 * super triangle's corners are written there) into tris (room for maxt,
 * at most FT__DELAUNAY_MAXT). Returns the triangle count (their orientation
 * is not normalised), or -1 on a degenerate configuration or when more than
 * maxt triangles would be needed. */
int ft__delaunay(double *px, double *py, int n, ft__tri *tris, int maxt);

/* Twice the signed area of triangle v of (px, py). */
double ft__tri_orient(const double *px, const double *py, const int *v);

/* A mesh: vertices at (sx, sy) in the source and (dx, dy) in the
 * destination, nt triangles t over them. */

/* Forward position of source point (x, y): through the triangle holding
 * it, else the nearest by barycentric coordinates. */
void ft__mesh_forward(const double *sx, const double *sy, const double *dx,
                      const double *dy, const ft__tri *t, int nt, double x,
                      double y, double *ox, double *oy);

/* Rasterise the backward map of the triangles with a moving vertex
 * (moving[v] != 0) into map, growing its ROI. */
void ft__mesh_raster(const double *sx, const double *sy, const double *dx,
                     const double *dy, const int *moving, const ft__tri *t,
                     int nt, ft_map *map);

#endif
