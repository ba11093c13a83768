/*
 * The frame map on a coarse grid (DESIGN.md section 2): nodes inverted
 * exactly, cells interpolated where the map is smooth, exact elsewhere.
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
#include "render_internal.h"
#include "core/parallel.h"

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
    int cx0, cy0, cx1, cy1; /* out: the cavity's box in these rows (cx1 <= cx0: none) */
    int ox0, ox1, oy0, oy1; /* the previous frame's ROI rows this job resets */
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

/* The box of the cavity pixels in the job's rows (found by the task that
 * wrote them: the scan of the ROI is not left to the calling thread). */
static void ft__cavity_box(ft__build_job *j)
{
    const int x0 = j->x0, x1 = j->x1, rw = x1 - x0;
    int ya = j->y0 + j->gy0 * FT__GRID, yb = j->y0 + j->gy1 * FT__GRID, x, y;
    int cx0 = 0, cy0 = 0, cx1 = 0, cy1 = 0;
    if (yb > j->y1)
        yb = j->y1;
    if (j->cav)
        for (y = ya; y < yb; y++) {
            const uint8_t *c = j->cav + (size_t)(y - j->y0) * rw;
            for (x = x0; x < x1; x++) {
                /* most of the ROI is not cavity: 8 flags at a time */
                uint64_t w8;
                if (x + 8 <= x1 && (memcpy(&w8, c + (x - x0), 8), w8 == 0)) {
                    x += 7;
                    continue;
                }
                if (c[x - x0]) {
                    if (cx1 <= cx0) {
                        cx0 = x;
                        cx1 = x + 1;
                        cy0 = y;
                        cy1 = y + 1;
                    } else {
                        if (x < cx0) cx0 = x;
                        if (x + 1 > cx1) cx1 = x + 1;
                        if (y + 1 > cy1) cy1 = y + 1;
                    }
                }
            }
        }
    j->cx0 = cx0;
    j->cy0 = cy0;
    j->cx1 = cx1;
    j->cy1 = cy1;
}

/* parallel-for tasks: job i of the array ctx */
static void ft__build_task(void *ctx, int i)
{
    ft__build_rows((ft__build_job *)ctx + i);
    ft__cavity_box((ft__build_job *)ctx + i);
}

/* The nodes phase also resets its share of the previous frame's ROI to
 * the identity (the nodes do not read the map; the cells phase, after it,
 * writes the new ROI). */
static void ft__nodes_task(void *ctx, int i)
{
    ft__build_job *j = (ft__build_job *)ctx + i;
    int x, y;
    for (y = j->oy0; y < j->oy1; y++) {
        float *p = j->m->xy + ((size_t)y * j->m->width) * 2;
        for (x = j->ox0; x < j->ox1; x++) {
            p[2 * x] = (float)x;
            p[2 * x + 1] = (float)y;
        }
    }
    ft__build_nodes(j);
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

static ft_status ft__animator_build_map_impl(ft_animator *an, const ft_rig_params *p,
                                const ft_render_opts *opts)
{
    ft_rig_params neutral;
    ft_render_opts def;
    const ft_rig *rig;
    ft__frame *f;
    ft__sharp sharp;
    ft__build_job job[FT__MAX_BUILD_JOBS];
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0, i, iters, rw, nt, gh, threads;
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
    /* the previous ROI is reset by the nodes phase (below), or here when
     * this frame returns before it */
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
    if (x1 <= x0 || y1 <= y0) {
        ft_map_reset_roi(m);
        return FT_OK;   /* neutral: the identity map */
    }

    rw = x1 - x0;
    if (!ft__mul_size((size_t)rw, (size_t)(y1 - y0), &n)) {
        ft_map_reset_roi(m);
        return FT_ERR_TOO_LARGE;
    }
    if (f->mouth.opening && n > an->cav_cap) {
        void *c, *al;
        if (!ft__alloc_pair(n, 1, &c, n, sizeof(float), &al)) {
            ft_map_reset_roi(m);
            return FT_ERR_NOMEM;
        }
        ft__free(an->cav);
        ft__free(an->alpha);
        an->cav = c;
        an->alpha = al;
        an->cav_cap = n;
    }

    gh = (y1 - y0 + FT__GRID - 1) / FT__GRID;
    {
        size_t nn, gw = (size_t)((rw + FT__GRID - 1) / FT__GRID) + 1;
        if (!ft__mul_size(gw * 2, (size_t)gh + 1, &nn)) {
            ft_map_reset_roi(m);
            return FT_ERR_TOO_LARGE;
        }
        /* nodes, nodesu, nodesl; flags: 2 cell planes (nn >= 2 cells), then
         * nn / 2 node codes */
        if (nn > an->nodes_cap) {
            void *nd, *fl;
            if (!ft__alloc_pair(3 * nn, sizeof(float), &nd, nn + nn / 2, 1, &fl)) {
                ft_map_reset_roi(m);
                return FT_ERR_NOMEM;
            }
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
        job[i].ox0 = m->roi_x0;
        job[i].ox1 = m->roi_x1;
        job[i].oy0 = m->roi_y0 + (int)((long)(m->roi_y1 - m->roi_y0) * i / nt);
        job[i].oy1 = m->roi_y0 + (int)((long)(m->roi_y1 - m->roi_y0) * (i + 1) / nt);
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

    /* the cavity's box: the bands' boxes (top to bottom) joined */
    for (i = 0; i < nt; i++) {
        const ft__build_job *b = &job[i];
        if (b->cx1 <= b->cx0)
            continue;
        if (an->cx1 <= an->cx0) {
            an->cx0 = b->cx0;
            an->cx1 = b->cx1;
            an->cy0 = b->cy0;
            an->cy1 = b->cy1;
        } else {
            if (b->cx0 < an->cx0) an->cx0 = b->cx0;
            if (b->cx1 > an->cx1) an->cx1 = b->cx1;
            if (b->cy1 > an->cy1) an->cy1 = b->cy1;
        }
    }
    m->roi_x0 = x0;
    m->roi_y0 = y0;
    m->roi_x1 = x1;
    m->roi_y1 = y1;
    ft__cavity_alpha(an);
    return FT_OK;
}

ft_status ft_animator_build_map(ft_animator *an, const ft_rig_params *p,
                                const ft_render_opts *opts)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__animator_build_map_impl(an, p, opts), seq);
}

