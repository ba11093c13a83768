/* Caricature maps: Brennan exaggeration (piecewise affine over a Delaunay
 * mesh with a fixed border ring) followed by the trapezoid mapping (closed
 * form, row-wise monotone). See include/facetoon/caricature.h for the maths. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "facetoon/caricature.h"
#include "facetoon/landmarks.h"
#include "../core/ft_internal.h"
#include "warp/compose.h"
#include "warp/mesh.h"

#define FT__RING 20                 /* fixed points on the border ellipse */
#define FT__NFACE 60                /* mesh vertices from the landmarks (0-59) */
#define FT__MAXV (FT__NFACE + FT__RING + 4 + 3)
#define FT__MAXT (4 * FT__MAXV)

void ft_caricature_opts_init(ft_caricature_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->exaggerate = 1.0f;
    o->trapezoid = FT_TRAPEZOID_NONE;
    o->trapezoid_amount = 0.3f;
    o->trapezoid_shrink = 0;
    o->falloff = 1.0f;
}

void ft_caricature_points(const ft_landmarks *face,
                          const ft_landmarks *mean_aligned, float k,
                          ft_landmarks *out)
{
    int i;
    if (!face || !out)
        return;
    if (!mean_aligned) {
        *out = *face;
        return;
    }
    for (i = 0; i < FT_NLANDMARKS; i++) {
        ft_point m = mean_aligned->pt[i], p = face->pt[i];
        out->pt[i].x = m.x + k * (p.x - m.x);
        out->pt[i].y = m.y + k * (p.y - m.y);
    }
}

static ft_status ft__trapezoid_parse_impl(const char *spec, ft_caricature_opts *o)
{
    char name[32];
    const char *colon;
    size_t n;
    ft_caricature_opts t;
    if (!spec || !o)
        return FT_ERR_INVALID_ARG;
    t = *o;
    colon = strchr(spec, ':');
    n = colon ? (size_t)(colon - spec) : strlen(spec);
    if (n == 0 || n >= sizeof name)
        return FT_ERR_INVALID_ARG;
    memcpy(name, spec, n);
    name[n] = '\0';
    if (strcmp(name, "none") == 0) {
        t.trapezoid = FT_TRAPEZOID_NONE;
    } else {
        const char *dash = strchr(name, '-');
        size_t base = dash ? (size_t)(dash - name) : n;
        if (base == 7 && strncmp(name, "upright", 7) == 0)
            t.trapezoid = FT_TRAPEZOID_UPRIGHT;
        else if (base == 8 && strncmp(name, "inverted", 8) == 0)
            t.trapezoid = FT_TRAPEZOID_INVERTED;
        else
            return FT_ERR_INVALID_ARG;
        if (dash) {
            if (strcmp(dash + 1, "shrink") == 0)
                t.trapezoid_shrink = 1;
            else if (strcmp(dash + 1, "stretch") == 0)
                t.trapezoid_shrink = 0;
            else
                return FT_ERR_INVALID_ARG;
        }
    }
    if (colon) {
        char *end;
        double a = strtod(colon + 1, &end);
        if (end == colon + 1 || *end || !isfinite(a))
            return FT_ERR_INVALID_ARG;
        if (a < 0.0 || a > 1.0)
            return FT_ERR_RANGE;
        t.trapezoid_amount = (float)a;
    }
    *o = t;
    return FT_OK;
}

ft_status ft_trapezoid_parse(const char *spec, ft_caricature_opts *o)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__trapezoid_parse_impl(spec, o), seq);
}

/* ------------------------------------------------------------------------ */
/* Face frame                                                               */
/* ------------------------------------------------------------------------ */

typedef struct ft__frame {
    double cx, cy, hw, hh;          /* face rectangle: centre, half sizes */
    double ca, sa;                  /* its x axis (along the eyes): cos, sin */
} ft__frame;

/* The face rectangle in the face's own frame: x along the line through the
 * eye centres (roll up to +-45 degrees), y towards the chin. */
static int ft__face_frame(const ft_landmarks *f, ft__frame *fr)
{
    double minx = 1e30, maxx = -1e30, miny = 1e30, maxy = -1e30, top;
    double ang, ox = 0, oy = 0, qx, qy;
    ft_point eye[2];
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double x = f->pt[i].x, y = f->pt[i].y;
        if (!isfinite(x) || !isfinite(y))
            return 0;
        ox += x / FT_NLANDMARKS;
        oy += y / FT_NLANDMARKS;
    }
    ft_landmarks_eye_centres(f, eye);
    ang = atan2((double)eye[1].y - eye[0].y, (double)eye[1].x - eye[0].x);
    if (!(fabs(ang) <= 0.7853981633974483))
        ang = 0.0; /* eyes swapped or degenerate: use the image axes */
    fr->ca = cos(ang);
    fr->sa = sin(ang);
    if (ang == 0.0) {
        fr->ca = 1.0;
        fr->sa = 0.0;
    }
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double dx = f->pt[i].x - ox, dy = f->pt[i].y - oy;
        double u = dx * fr->ca + dy * fr->sa, v = -dx * fr->sa + dy * fr->ca;
        minx = u < minx ? u : minx;
        maxx = u > maxx ? u : maxx;
        miny = v < miny ? v : miny;
        maxy = v > maxy ? v : maxy;
    }
    if (maxx - minx < 4.0 || maxy - miny < 4.0)
        return 0;
    /* the landmarks stop at the brows: the forehead adds about half the
     * brow-to-chin height */
    top = miny - 0.45 * (maxy - miny);
    qx = 0.5 * (minx + maxx);
    qy = 0.5 * (top + maxy);
    fr->cx = ox + qx * fr->ca - qy * fr->sa;
    fr->cy = oy + qx * fr->sa + qy * fr->ca;
    fr->hw = 0.5 * (maxx - minx);
    fr->hh = 0.5 * (maxy - top);
    return 1;
}

/* ------------------------------------------------------------------------ */
/* Brennan mesh                                                             */
/* ------------------------------------------------------------------------ */

typedef struct ft__mesh {
    int nv, nt;
    double sx[FT__MAXV], sy[FT__MAXV];   /* source positions */
    double dx[FT__MAXV], dy[FT__MAXV];   /* destination (caricatured) */
    int lm[FT__MAXV];                    /* landmark index, -1 = fixed */
    int moving[FT__MAXV];
    ft__tri t[FT__MAXT];
} ft__mesh;

/* Build the mesh for displacement scale lam (effective k = 1 + lam (k-1)).
 * Returns 1 when no triangle flips, 0 when one does, -1 on failure. */
static int ft__mesh_build(const ft_landmarks *face, const ft_landmarks *mean,
                          float k, double lam, const double *vscale,
                          const ft__frame *fr, double fall, int W, int H,
                          ft__mesh *m, int *flipped)
{
    int i, j, nv = 0, nflip = 0;
    double rx, ry, bx0, by0, bx1, by1, pad;
    double tx[FT__MAXV + 3] = {0}, ty[FT__MAXV + 3] = {0};

    for (i = 0; i < FT__NFACE; i++) {
        double x = face->pt[i].x, y = face->pt[i].y, dup = 0;
        for (j = 0; j < nv; j++)
            if (fabs(m->sx[j] - x) < 0.5 && fabs(m->sy[j] - y) < 0.5)
                dup = 1;
        if (dup)
            continue; /* coincident landmark: follows the mesh */
        double ke = 1.0 + lam * vscale[i] * (k - 1.0);
        m->sx[nv] = x;
        m->sy[nv] = y;
        m->dx[nv] = mean->pt[i].x + ke * (x - mean->pt[i].x);
        m->dy[nv] = mean->pt[i].y + ke * (y - mean->pt[i].y);
        m->lm[nv] = i;
        m->moving[nv] = fabs(m->dx[nv] - x) > 1e-9 || fabs(m->dy[nv] - y) > 1e-9;
        nv++;
    }
    /* fixed ring around the face, and an enclosing rectangle */
    rx = fr->hw * (1.0 + fall);
    ry = fr->hh * (1.0 + fall);
    for (i = 0; i < FT__RING; i++) {
        double a = 2.0 * 3.14159265358979323846 * i / FT__RING;
        m->sx[nv] = m->dx[nv] = fr->cx + rx * cos(a);
        m->sy[nv] = m->dy[nv] = fr->cy + ry * sin(a);
        m->lm[nv] = -1;
        m->moving[nv] = 0;
        nv++;
    }
    /* far enough from the ring that the hull triangles are well shaped */
    pad = 0.5 * (rx > ry ? rx : ry) + 8.0;
    bx0 = fmin(fr->cx - rx, 0.0) - pad;
    bx1 = fmax(fr->cx + rx, (double)W) + pad;
    by0 = fmin(fr->cy - ry, 0.0) - pad;
    by1 = fmax(fr->cy + ry, (double)H) + pad;
    {
        double cxs[4] = {bx0, bx1, bx1, bx0}, cys[4] = {by0, by0, by1, by1};
        for (i = 0; i < 4; i++) {
            m->sx[nv] = m->dx[nv] = cxs[i];
            m->sy[nv] = m->dy[nv] = cys[i];
            m->lm[nv] = -1;
            m->moving[nv] = 0;
            nv++;
        }
    }
    m->nv = nv;
    for (i = 0; i < nv; i++) {
        tx[i] = m->dx[i];
        ty[i] = m->dy[i];
    }
    m->nt = ft__delaunay(tx, ty, nv, m->t, FT__MAXT);
    if (m->nt <= 0)
        return -1;
    /* orientation in the destination and in the source must agree */
    if (flipped)
        memset(flipped, 0, FT_NLANDMARKS * sizeof *flipped);
    for (i = 0; i < m->nt; i++) {
        double od = ft__tri_orient(m->dx, m->dy, m->t[i].v);
        double os = ft__tri_orient(m->sx, m->sy, m->t[i].v);
        /* a flip, or a triangle squeezed to under 15 % of its area (nearly
         * a fold: the map would be singular there) */
        if (od * os <= 0.0 || fabs(os) < 1e-6 || od / os < 0.15) {
            nflip++;
            if (flipped)
                for (j = 0; j < 3; j++)
                    if (m->lm[m->t[i].v[j]] >= 0)
                        flipped[m->lm[m->t[i].v[j]]] = 1;
        }
    }
    return nflip == 0;
}

/* ------------------------------------------------------------------------ */
/* Trapezoid                                                                */
/* ------------------------------------------------------------------------ */

typedef struct ft__trap {
    ft__frame fr;
    double q_top, q_bot;           /* backward scale at v = -1 and v = +1 */
    double scale;                  /* injectivity limiter on (q - 1) */
    double m_left, m_right;        /* horizontal falloff margins (units of hw) */
    double m_top, m_bot;           /* vertical margins (units of hh) */
} ft__trap;

/* h(u) and h'(u): u inside |u| <= 1, C1 cubic down to 0 at 1 + m. */
static double ft__h(double u, double ml, double mr, double *dh)
{
    double a = fabs(u), m = u < 0 ? ml : mr, t, h, d;
    if (a <= 1.0) {
        if (dh)
            *dh = 1.0;
        return u;
    }
    if (a >= 1.0 + m) {
        if (dh)
            *dh = 0.0;
        return 0.0;
    }
    t = (a - 1.0) / m;
    h = (2 * t * t * t - 3 * t * t + 1) + m * (t * t * t - 2 * t * t + t);
    d = ((6 * t * t - 6 * t) + m * (3 * t * t - 4 * t + 1)) / m;
    if (dh)
        *dh = d; /* d/d|u|; h is odd so h'(u) = d for both signs */
    return u < 0 ? -h : h;
}

static double ft__wy(double v, double mt, double mb)
{
    double a, m, t;
    if (v >= -1.0 && v <= 1.0)
        return 1.0;
    a = fabs(v) - 1.0;
    m = v < 0 ? mt : mb;
    if (a >= m)
        return 0.0;
    t = a / m;
    return 1.0 - t * t * (3.0 - 2.0 * t);
}

/* Backward q at v (before the limiter). */
static double ft__q(const ft__trap *T, double v)
{
    double ql = T->q_top + (T->q_bot - T->q_top) * (v + 1.0) * 0.5;
    return 1.0 + (ql - 1.0) * ft__wy(v, T->m_top, T->m_bot) * T->scale;
}

static double ft__clampd(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

/* Corner c (0..3) of the falloff rectangle in image coordinates. */
static void ft__trap_corner(const ft__trap *T, int c, double *x, double *y)
{
    const ft__frame *f = &T->fr;
    double u = (c & 1) ? f->hw * (1.0 + T->m_right) : -f->hw * (1.0 + T->m_left);
    double v = (c & 2) ? f->hh * (1.0 + T->m_bot) : -f->hh * (1.0 + T->m_top);
    *x = f->cx + u * f->ca - v * f->sa;
    *y = f->cy + u * f->sa + v * f->ca;
}

static void ft__trap_setup(const ft_caricature_opts *o, const ft__frame *fr,
                           int W, int H, ft__trap *T)
{
    double a = o->trapezoid_amount, s_small, s_big, qmax = 1.0, qmin = 1.0;
    double hmin = 0.0, fall = o->falloff;
    int i, it;
    T->fr = *fr;
    /* forward horizontal scale at the top and bottom of the face */
    if (o->trapezoid_shrink) {
        s_small = 1.0 / (1.0 + a);
        s_big = 1.0;
    } else {
        s_small = 1.0;
        s_big = 1.0 + a;
    }
    if (o->trapezoid == FT_TRAPEZOID_UPRIGHT) {
        T->q_top = 1.0 / s_small;
        T->q_bot = 1.0 / s_big;
    } else {
        T->q_top = 1.0 / s_big;
        T->q_bot = 1.0 / s_small;
    }
    /* margins: the falloff must end inside the frame's left and right
     * edges, so that no sample leaves the frame there (the displacement is
     * along the face's x axis; at the top and bottom edges of an upright
     * face it runs along the edge) */
    T->m_left = T->m_right = T->m_top = T->m_bot = fall;
    if (fr->sa == 0.0) { /* upright face: exact */
        T->m_left = ft__clampd((fr->cx - fr->hw) / fr->hw, 0.2, fall);
        T->m_right = ft__clampd((W - 1 - fr->cx - fr->hw) / fr->hw, 0.2, fall);
        T->m_top = ft__clampd((fr->cy - fr->hh) / fr->hh, 0.2, fall);
        T->m_bot = ft__clampd((H - 1 - fr->cy - fr->hh) / fr->hh, 0.2, fall);
    } else {
        for (it = 0; it < 400; it++) {
            int out = 0, c;
            for (c = 0; c < 4; c++) {
                double x, y;
                ft__trap_corner(T, c, &x, &y);
                if (x >= 0.0 && x <= W - 1.0)
                    continue;
                if (c & 1)
                    T->m_right = fmax(0.2, T->m_right * 0.98);
                else
                    T->m_left = fmax(0.2, T->m_left * 0.98);
                if (c & 2)
                    T->m_bot = fmax(0.2, T->m_bot * 0.98);
                else
                    T->m_top = fmax(0.2, T->m_top * 0.98);
                out = 1;
            }
            if (!out)
                break;
        }
    }
    T->scale = 1.0;
    /* injectivity: F'(u) = 1 + (q - 1) h'(u) > 0 with h' in [hmin, 1] */
    for (i = 0; i <= 400; i++) {
        double d, u = 1.0 + (i / 400.0) * T->m_left;
        ft__h(-u, T->m_left, T->m_right, &d);
        hmin = d < hmin ? d : hmin;
        u = 1.0 + (i / 400.0) * T->m_right;
        ft__h(u, T->m_left, T->m_right, &d);
        hmin = d < hmin ? d : hmin;
    }
    for (i = 0; i <= 2000; i++) {
        double v = -1.0 - T->m_top + (2.0 + T->m_top + T->m_bot) * i / 2000.0;
        double q = ft__q(T, v);
        qmax = q > qmax ? q : qmax;
        qmin = q < qmin ? q : qmin;
    }
    /* keep F' >= 0.1 everywhere */
    if (qmax > 1.0 && (qmax - 1.0) * -hmin > 0.9)
        T->scale = 0.9 / ((qmax - 1.0) * -hmin);
    if (qmin < 1.0 && (1.0 - qmin) > 0.9)
        T->scale = fmin(T->scale, 0.9 / (1.0 - qmin));
}

/* Image point -> face frame (u, v), in face half-sizes. */
static void ft__trap_uv(const ft__trap *T, double x, double y, double *u, double *v)
{
    double dx = x - T->fr.cx, dy = y - T->fr.cy;
    *u = (dx * T->fr.ca + dy * T->fr.sa) / T->fr.hw;
    *v = (-dx * T->fr.sa + dy * T->fr.ca) / T->fr.hh;
}

static void ft__trap_xy(const ft__trap *T, double u, double v, double *x, double *y)
{
    double a = u * T->fr.hw, b = v * T->fr.hh;
    *x = T->fr.cx + a * T->fr.ca - b * T->fr.sa;
    *y = T->fr.cy + a * T->fr.sa + b * T->fr.ca;
}

static double ft__trap_F(const ft__trap *T, double u, double v)
{
    return u + (ft__q(T, v) - 1.0) * ft__h(u, T->m_left, T->m_right, NULL);
}

/* Backward: output (x, y) -> source (sx, sy). Upright faces keep y
 * exactly. */
static void ft__trap_back(const ft__trap *T, double x, double y, double *sx,
                          double *sy)
{
    double u, v;
    if (T->fr.sa == 0.0) {
        u = (x - T->fr.cx) / T->fr.hw;
        v = (y - T->fr.cy) / T->fr.hh;
        *sx = T->fr.cx + T->fr.hw * ft__trap_F(T, u, v);
        *sy = y;
        return;
    }
    ft__trap_uv(T, x, y, &u, &v);
    ft__trap_xy(T, ft__trap_F(T, u, v), v, sx, sy);
}

/* Forward: source point -> output point, by bisection on the monotone F
 * along the face's x axis. */
static void ft__trap_fwd(const ft__trap *T, double x, double y, double *ox,
                         double *oy)
{
    double u, v, lo, hi, span = 4.0 * (2.0 + T->m_left + T->m_right);
    int i;
    ft__trap_uv(T, x, y, &u, &v);
    lo = u - span;
    hi = u + span;
    for (i = 0; i < 80; i++) {
        double mid = 0.5 * (lo + hi);
        if (ft__trap_F(T, mid, v) < u)
            lo = mid;
        else
            hi = mid;
    }
    if (T->fr.sa == 0.0) {
        *ox = T->fr.cx + T->fr.hw * 0.5 * (lo + hi);
        *oy = y;
        return;
    }
    ft__trap_xy(T, 0.5 * (lo + hi), v, ox, oy);
}

/* ft__trap_back as a backward mapping for ft__map_compose_back */
static void ft__trap_back_cb(const void *ctx, double x, double y, double *sx,
                             double *sy)
{
    ft__trap_back((const ft__trap *)ctx, x, y, sx, sy);
}

/* ------------------------------------------------------------------------ */
/* Public entry                                                             */
/* ------------------------------------------------------------------------ */

static ft_status ft__caricature_build_impl(const ft_landmarks *face,
                              const ft_landmarks *mean_aligned,
                              const ft_caricature_opts *opts, ft_map *map,
                              ft_landmarks *out_points)
{
    ft_caricature_opts def;
    ft__frame fr;
    ft__mesh *mesh = NULL;
    ft_map *bmap = NULL;
    ft_landmarks pts;
    int W, H, i, use_b, use_t;
    ft_status st;

    if (!face || !map || !map->xy || map->width < 1 || map->height < 1)
        return FT_ERR_INVALID_ARG;
    ft_map_set_identity(map);
    if (!opts) {
        ft_caricature_opts_init(&def);
        opts = &def;
    }
    if (!isfinite(opts->exaggerate) || opts->exaggerate < FT_EXAGGERATE_MIN ||
        opts->exaggerate > FT_EXAGGERATE_MAX ||
        !isfinite(opts->trapezoid_amount) || opts->trapezoid_amount < 0.0f ||
        opts->trapezoid_amount > 1.0f || !isfinite(opts->falloff) ||
        opts->falloff < 0.2f || opts->falloff > 3.0f ||
        (opts->trapezoid != FT_TRAPEZOID_NONE &&
         opts->trapezoid != FT_TRAPEZOID_UPRIGHT &&
         opts->trapezoid != FT_TRAPEZOID_INVERTED))
        return FT_ERR_RANGE;
    if (!ft__face_frame(face, &fr))
        return FT_ERR_INVALID_ARG;
    use_b = opts->exaggerate != 1.0f;
    use_t = opts->trapezoid != FT_TRAPEZOID_NONE && opts->trapezoid_amount > 0.0f;
    if (use_b) {
        if (!mean_aligned)
            return FT_ERR_INVALID_ARG;
        for (i = 0; i < FT_NLANDMARKS; i++)
            if (!isfinite(mean_aligned->pt[i].x) || !isfinite(mean_aligned->pt[i].y))
                return FT_ERR_INVALID_ARG;
    }
    W = map->width;
    H = map->height;
    pts = *face;

    if (use_b) {
        double lo = 0.0, hi = 1.0, lam, vscale[FT_NLANDMARKS];
        int ok = 0, it, flipped[FT_NLANDMARKS];
        mesh = ft__malloc(sizeof *mesh);
        if (!mesh)
            return FT_ERR_NOMEM;
        for (i = 0; i < FT_NLANDMARKS; i++)
            vscale[i] = 1.0;
        /* a fold: reduce the displacement of the folding triangles' own
         * vertices, a little at a time, until none remains */
        for (it = 0; it < 40; it++) {
            ok = ft__mesh_build(face, mean_aligned, opts->exaggerate, 1.0, vscale,
                                &fr, opts->falloff, W, H, mesh, flipped);
            if (ok != 0)
                break;
            for (i = 0; i < FT_NLANDMARKS; i++)
                if (flipped[i])
                    vscale[i] *= 0.85;
        }
        if (ok < 0) {
            ft__free(mesh);
            return FT_ERR_INVALID_ARG;
        }
        if (ok == 0) {
            /* still folding: scale everything down */
            for (i = 0; i < 20; i++) {
                lam = 0.5 * (lo + hi);
                if (ft__mesh_build(face, mean_aligned, opts->exaggerate, lam, vscale,
                                   &fr, opts->falloff, W, H, mesh, NULL) == 1)
                    lo = lam;
                else
                    hi = lam;
            }
            if (ft__mesh_build(face, mean_aligned, opts->exaggerate, lo, vscale, &fr,
                               opts->falloff, W, H, mesh, NULL) != 1) {
                ft__free(mesh);
                return FT_ERR_INVALID_ARG;
            }
        }
        for (i = 0; i < FT_NLANDMARKS; i++) {
            double ox, oy;
            ft__mesh_forward(mesh->sx, mesh->sy, mesh->dx, mesh->dy, mesh->t, mesh->nt,
                             face->pt[i].x, face->pt[i].y, &ox, &oy);
            pts.pt[i].x = (float)ox;
            pts.pt[i].y = (float)oy;
        }
        for (i = 0; i < mesh->nv; i++)
            if (mesh->lm[i] >= 0) { /* vertices land exactly */
                pts.pt[mesh->lm[i]].x = (float)mesh->dx[i];
                pts.pt[mesh->lm[i]].y = (float)mesh->dy[i];
            }
        if (use_t) {
            st = ft_map_create(W, H, &bmap);
            if (st != FT_OK) {
                ft__free(mesh);
                return st;
            }
            ft__mesh_raster(mesh->sx, mesh->sy, mesh->dx, mesh->dy, mesh->moving, mesh->t,
                            mesh->nt, bmap);
        } else {
            ft__mesh_raster(mesh->sx, mesh->sy, mesh->dx, mesh->dy, mesh->moving, mesh->t,
                            mesh->nt, map);
        }
        ft__free(mesh);
    }

    if (use_t) {
        ft__trap T;
        int x0, x1, y0, y1;
        ft__trap_setup(opts, &fr, W, H, &T);
        {
            double bx0 = 1e30, by0 = 1e30, bx1 = -1e30, by1 = -1e30, cx, cy;
            int c;
            for (c = 0; c < 4; c++) {
                ft__trap_corner(&T, c, &cx, &cy);
                bx0 = fmin(bx0, cx);
                by0 = fmin(by0, cy);
                bx1 = fmax(bx1, cx);
                by1 = fmax(by1, cy);
            }
            x0 = ft__clampi((int)fmax(-1.0, floor(bx0) - 1), 0, W);
            x1 = ft__clampi((int)fmin(W + 1.0, ceil(bx1) + 2), 0, W);
            y0 = ft__clampi((int)fmax(-1.0, floor(by0) - 1), 0, H);
            y1 = ft__clampi((int)fmin(H + 1.0, ceil(by1) + 2), 0, H);
        }
        /* frame = src o Brennan o T: the Brennan map's displacement
         * sampled at T's source points (warp/compose.h) */
        st = ft__map_compose_back(ft__trap_back_cb, &T, bmap, x0, y0, x1, y1, map);
        if (st != FT_OK) {
            ft_map_destroy(bmap);
            return st;
        }
        for (i = 0; i < FT_NLANDMARKS; i++) {
            double ox, oy;
            ft__trap_fwd(&T, pts.pt[i].x, pts.pt[i].y, &ox, &oy);
            pts.pt[i].x = (float)ox;
            pts.pt[i].y = (float)oy;
        }
        ft_map_destroy(bmap);
    }
    if (out_points)
        *out_points = pts;
    return FT_OK;
}

ft_status ft_caricature_build(const ft_landmarks *face,
                              const ft_landmarks *mean_aligned,
                              const ft_caricature_opts *opts, ft_map *map,
                              ft_landmarks *out_points)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__caricature_build_impl(face, mean_aligned, opts, map, out_points), seq);
}
