/* Face strokes: the features drawn as a cartoonist would, from the 68
 * landmarks after the rig moved them, with Cairo (antialiased fills of
 * variable-width ribbons, circles, clipping).
 *
 * Geometry: every stroke is a Catmull-Rom curve through its landmarks,
 * drawn as a filled ribbon whose half width follows a profile along the
 * curve (thick in the middle or at one end, thin at the tips), so the
 * widths vary like a brush's. Sizes are fractions of the eye distance s or
 * of the eye width W, so the drawing scales with the face.
 *
 * Compositing: the strokes are drawn into a Cairo ARGB32 surface covering
 * the face's box (integer origin, so a stroke whose landmarks did not move
 * rasterises identically), then laid over the image with the coverage
 * rounded to eighths (a stroke adds few distinct colours). */
#include <math.h>
#include <string.h>

#include "facetoon/toon.h"
#include "../core/ft_internal.h"
#include "toon_internal.h"
#include "toon/cairo_api.h"

#define FT__PI 3.14159265358979323846
#define FT__CR_SEG 8           /* curve samples per landmark segment */
#define FT__CR_MAXP 20         /* landmarks per curve */
#define FT__CR_MAXS (FT__CR_MAXP * FT__CR_SEG + 1)
#define FT__CAIRO_ROOM ((size_t)1 << 20) /* Cairo's pools for one stroke, besides its mask */

typedef struct ft__rgb {
    double r, g, b;
} ft__rgb;

typedef struct ft__face {
    ft_point p[FT_NLANDMARKS];  /* surface coordinates */
    double s;                   /* eye distance */
    double ux, uy, dx, dy;      /* face axis (eye to eye) and "down" */
    double width;               /* stroke width factor */
    ft__rgb ink;
    const ft_image *img;        /* for colour samples */
    int ox, oy;                 /* surface origin in the image */
} ft__face;

static ft_point ft__mid(ft_point a, ft_point b)
{
    ft_point m;
    m.x = 0.5f * (a.x + b.x);
    m.y = 0.5f * (a.y + b.y);
    return m;
}

static double ft__dist(ft_point a, ft_point b)
{
    return hypot((double)a.x - b.x, (double)a.y - b.y);
}

/* Catmull-Rom samples through pts[0..n-1] (open, end tangents from the
 * end segments): FT__CR_SEG per segment, (n - 1) * SEG + 1 in all. */
static int ft__curve(const ft_point *pts, int n, double *sx, double *sy)
{
    int i, k, m = 0;
    for (i = 0; i + 1 < n; i++) {
        ft_point p0 = pts[i > 0 ? i - 1 : 0], p1 = pts[i], p2 = pts[i + 1];
        ft_point p3 = pts[i + 2 < n ? i + 2 : n - 1];
        for (k = 0; k < FT__CR_SEG; k++) {
            double t = (double)k / FT__CR_SEG, t2 = t * t, t3 = t2 * t;
            sx[m] = 0.5 * (2 * p1.x + (-p0.x + p2.x) * t + (2 * p0.x - 5 * p1.x + 4 * p2.x - p3.x) * t2 +
                           (-p0.x + 3 * p1.x - 3 * p2.x + p3.x) * t3);
            sy[m] = 0.5 * (2 * p1.y + (-p0.y + p2.y) * t + (2 * p0.y - 5 * p1.y + 4 * p2.y - p3.y) * t2 +
                           (-p0.y + 3 * p1.y - 3 * p2.y + p3.y) * t3);
            m++;
        }
    }
    sx[m] = pts[n - 1].x;
    sy[m] = pts[n - 1].y;
    return m + 1;
}

/* A closed smooth path through pts[0..n-1] (Catmull-Rom, wrapping). */
static void ft__closed_path(cairo_t *cr, const ft_point *pts, int n)
{
    ft_point q[FT__CR_MAXP + 3];
    double sx[(FT__CR_MAXP + 3) * FT__CR_SEG + 1], sy[(FT__CR_MAXP + 3) * FT__CR_SEG + 1];
    int i, m;
    for (i = 0; i < n + 3; i++)
        q[i] = pts[(i + n - 1) % n];
    m = ft__curve(q, n + 3, sx, sy);
    /* keep the part between q[1] and q[n + 1] (= pts[0] .. pts[0]) */
    cairo_new_sub_path(cr);
    for (i = FT__CR_SEG; i <= (n + 1) * FT__CR_SEG && i < m; i++)
        if (i == FT__CR_SEG)
            cairo_move_to(cr, sx[i], sy[i]);
        else
            cairo_line_to(cr, sx[i], sy[i]);
    cairo_close_path(cr);
}

/* Half-width profile: w_end at both tips rising to w_peak at parameter
 * t_peak (0..1 along the curve), sine-shaped. */
static double ft__profile(double t, double w_end0, double w_end1, double w_peak, double t_peak)
{
    if (t <= t_peak) {
        double u = t_peak > 0 ? t / t_peak : 1.0;
        return w_end0 + (w_peak - w_end0) * sin(0.5 * FT__PI * u);
    } else {
        double u = t_peak < 1 ? (1.0 - t) / (1.0 - t_peak) : 1.0;
        return w_end1 + (w_peak - w_end1) * sin(0.5 * FT__PI * u);
    }
}

/* A filled ribbon of full widths (w0 at the start, w1 at the end, wp at
 * t_peak) along the curve through pts, in the current source colour. */
static void ft__ribbon(cairo_t *cr, const ft_point *pts, int n, double w0, double w1,
                       double wp, double t_peak)
{
    double sx[FT__CR_MAXS], sy[FT__CR_MAXS], nx[FT__CR_MAXS], ny[FT__CR_MAXS], hw[FT__CR_MAXS];
    int m, i;
    if (n < 2 || n > FT__CR_MAXP)
        return;
    m = ft__curve(pts, n, sx, sy);
    if (m < 2)
        return;
    for (i = 0; i < m; i++) {
        int a = i > 0 ? i - 1 : 0, b = i + 1 < m ? i + 1 : m - 1;
        double tx = sx[b] - sx[a], ty = sy[b] - sy[a], l = hypot(tx, ty);
        if (l < 1e-9) {
            tx = 1.0;
            ty = 0.0;
            l = 1.0;
        }
        nx[i] = -ty / l;
        ny[i] = tx / l;
        hw[i] = 0.5 * ft__profile((double)i / (m - 1), w0, w1, wp, t_peak);
        /* tips no thinner than 2 px: a hairline tip would fade into a
         * separate faint speck */
        hw[i] = hw[i] < 1.0 ? 1.0 : hw[i];
    }
    cairo_new_path(cr);
    for (i = 0; i < m; i++)
        if (i == 0)
            cairo_move_to(cr, sx[i] + nx[i] * hw[i], sy[i] + ny[i] * hw[i]);
        else
            cairo_line_to(cr, sx[i] + nx[i] * hw[i], sy[i] + ny[i] * hw[i]);
    /* round tip at the end */
    cairo_arc(cr, sx[m - 1], sy[m - 1], hw[m - 1], atan2(ny[m - 1], nx[m - 1]),
              atan2(ny[m - 1], nx[m - 1]) + FT__PI);
    for (i = m - 1; i >= 0; i--)
        cairo_line_to(cr, sx[i] - nx[i] * hw[i], sy[i] - ny[i] * hw[i]);
    cairo_arc(cr, sx[0], sy[0], hw[0], atan2(-ny[0], -nx[0]), atan2(-ny[0], -nx[0]) + FT__PI);
    cairo_close_path(cr);
    cairo_fill(cr);
}

static void ft__src(cairo_t *cr, ft__rgb c, double a)
{
    cairo_set_source_rgba(cr, c.r, c.g, c.b, a);
}

/* Mean colour of the image in a disk (surface coordinates), or `def`. */
static ft__rgb ft__sample(const ft__face *f, double cx, double cy, double r, ft__rgb def)
{
    const ft_image *im = f->img;
    double acc[3] = {0, 0, 0};
    int x, y, n = 0, R = (int)ceil(r);
    int icx = (int)floor(cx + 0.5) + f->ox, icy = (int)floor(cy + 0.5) + f->oy;
    for (y = icy - R; y <= icy + R; y++)
        for (x = icx - R; x <= icx + R; x++) {
            const uint8_t *q;
            if (x < 0 || y < 0 || x >= im->width || y >= im->height ||
                (double)(x - icx) * (x - icx) + (double)(y - icy) * (y - icy) > r * r)
                continue;
            q = im->data + (ptrdiff_t)y * im->stride + (ptrdiff_t)x * im->channels;
            acc[0] += q[0];
            acc[1] += q[1];
            acc[2] += q[2];
            n++;
        }
    if (!n)
        return def;
    def.r = acc[0] / (255.0 * n);
    def.g = acc[1] / (255.0 * n);
    def.b = acc[2] / (255.0 * n);
    return def;
}

static ft__rgb ft__mix(ft__rgb a, ft__rgb b, double t)
{
    ft__rgb c;
    c.r = a.r + (b.r - a.r) * t;
    c.g = a.g + (b.g - a.g) * t;
    c.b = a.b + (b.b - a.b) * t;
    return c;
}

/* A fill colour from a sample: darkened by `k`, but kept at luma >= 0.26
 * (like the flat layer's fills, never as dark as the ink). */
static ft__rgb ft__fill_colour(ft__rgb c, double k)
{
    double y;
    c.r *= k;
    c.g *= k;
    c.b *= k;
    y = 0.299 * c.r + 0.587 * c.g + 0.114 * c.b;
    if (y < 0.26) {
        double add = 0.26 - y;
        c.r += add;
        c.g += add;
        c.b += add;
    }
    return c;
}

/* One eye: i0 = 36 (image-left) or 42. */
static void ft__eye(cairo_t *cr, const ft__face *f, int i0, int closed)
{
    const ft_point *p = f->p + i0;
    ft_point up[4], lo[4], ring[6];
    double W = ft__dist(p[0], p[3]), k = f->width;
    /* the outer corner is p[0] for the image-left eye, p[3] for the other */
    double t_out = i0 == 36 ? 0.4 : 0.6;
    int i;
    static const ft__rgb white = {0.98, 0.97, 0.95};
    if (W < 1.0)
        return;
    for (i = 0; i < 4; i++)
        up[i] = p[i];
    lo[0] = p[3];
    lo[1] = p[4];
    lo[2] = p[5];
    lo[3] = p[0];
    if (closed) {
        /* the lash curve: corners and the lid middle, sagging downwards */
        ft_point c[4];
        double sag = 0.12 * W;
        c[0] = p[0];
        c[3] = p[3];
        c[1] = ft__mid(p[1], p[5]);
        c[2] = ft__mid(p[2], p[4]);
        for (i = 1; i <= 2; i++) {
            c[i].x += (float)(f->dx * sag);
            c[i].y += (float)(f->dy * sag);
        }
        ft__src(cr, f->ink, 1.0);
        ft__ribbon(cr, c, 4, 0.025 * W * k, 0.025 * W * k, 0.09 * W * k, t_out);
        /* three lashes on the outer half, down and outwards */
        for (i = 0; i < 3; i++) {
            double t = i0 == 36 ? 0.08 + 0.14 * i : 0.92 - 0.14 * i;
            double sx[FT__CR_MAXS], sy[FT__CR_MAXS];
            int m = ft__curve(c, 4, sx, sy), j = (int)floor(t * (m - 1) + 0.5);
            double out = i0 == 36 ? -1.0 : 1.0, len = (0.20 - 0.03 * i) * W;
            ft_point l[2];
            l[0].x = (float)sx[j];
            l[0].y = (float)sy[j];
            l[1].x = (float)(sx[j] + (f->dx * 0.8 + f->ux * out * 0.6) * len);
            l[1].y = (float)(sy[j] + (f->dy * 0.8 + f->uy * out * 0.6) * len);
            ft__ribbon(cr, l, 2, 0.045 * W * k, 0.01 * W * k, 0.045 * W * k, 0.0);
        }
        return;
    }
    for (i = 0; i < 6; i++)
        ring[i] = p[i];
    /* the white of the eye, then iris, pupil and catchlight inside it */
    cairo_save(cr);
    cairo_new_path(cr);
    ft__closed_path(cr, ring, 6);
    ft__src(cr, white, 1.0);
    cairo_fill_preserve(cr);
    cairo_clip(cr);
    {
        /* the iris tucked under the upper lid: its centre below the lid's
         * middle by 45% of the opening, at most so far that the pupil still
         * meets the lid line (the pupil hangs from the lid, never floats as
         * a dot of its own) */
        double ri = 0.24 * W, pr = 0.48 * ri;
        ft_point um = ft__mid(p[1], p[2]), lm = ft__mid(p[4], p[5]);
        double open = hypot((double)lm.x - um.x, (double)lm.y - um.y);
        double dd = 0.45 * open < pr + 0.03 * W ? 0.45 * open : pr + 0.03 * W;
        double cx = 0.5 * (p[0].x + p[3].x), cy;
        ft__rgb iris = {0.35, 0.24, 0.16};
        cx = 0.5 * cx + 0.5 * um.x;
        cy = um.y + f->dy * dd;
        cx += f->dx * dd;
        /* the photo's iris colour, darkened and pulled towards brown */
        iris = ft__fill_colour(ft__mix(ft__sample(f, cx, cy, 0.08 * W, iris), iris, 0.35), 0.8);
        cairo_new_path(cr);
        cairo_arc(cr, cx, cy, ri, 0, 2 * FT__PI);
        ft__src(cr, iris, 1.0);
        cairo_fill(cr);
        cairo_arc(cr, cx, cy, 0.48 * ri, 0, 2 * FT__PI);
        ft__src(cr, f->ink, 1.0);
        cairo_fill(cr);
        cairo_arc(cr, cx - 0.35 * ri, cy - 0.38 * ri, 0.24 * ri, 0, 2 * FT__PI);
        ft__src(cr, white, 1.0);
        cairo_fill(cr);
    }
    cairo_restore(cr);
    /* lids: the upper heavy, peaking towards the outer corner; the lower
     * thin and lighter */
    ft__src(cr, f->ink, 1.0);
    ft__ribbon(cr, up, 4, 0.03 * W * k, 0.03 * W * k, 0.10 * W * k, t_out);
    ft__src(cr, f->ink, 0.6);
    ft__ribbon(cr, lo, 4, 0.01 * W * k, 0.01 * W * k, 0.045 * W * k, 0.5);
}

/* One brow: i0 = 17 (tail 17 .. head 21) or 22 (head 22 .. tail 26). */
static void ft__brow(cairo_t *cr, const ft__face *f, int i0)
{
    const ft_point *p = f->p + i0;
    double s = f->s, k = f->width, cx = 0, cy = 0;
    ft__rgb c;
    int i;
    for (i = 0; i < 5; i++) {
        cx += p[i].x / 5.0;
        cy += p[i].y / 5.0;
    }
    /* a darkened version of the brow's own colour, towards the ink */
    c = ft__fill_colour(ft__sample(f, cx, cy, 0.04 * s, f->ink), 0.55);
    ft__src(cr, c, 1.0);
    if (i0 == 17)
        ft__ribbon(cr, p, 5, 0.02 * s * k, 0.085 * s * k, 0.075 * s * k, 0.6);
    else
        ft__ribbon(cr, p, 5, 0.085 * s * k, 0.02 * s * k, 0.075 * s * k, 0.4);
}

static void ft__mouth(cairo_t *cr, const ft__face *f)
{
    const ft_point *p = f->p;
    double s = f->s, k = f->width, mw = ft__dist(p[48], p[54]);
    double gap = (ft__dist(p[61], p[67]) + ft__dist(p[62], p[66]) + ft__dist(p[63], p[65])) / 3.0;
    ft_point line[5];
    /* lip outline */
    cairo_new_path(cr);
    ft__closed_path(cr, p + 48, 12);
    cairo_set_line_width(cr, 0.014 * s * k);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    ft__src(cr, f->ink, 0.5);
    cairo_stroke(cr);
    if (gap > 0.06 * mw) {
        /* open: the inner outline, heavier on the upper lip */
        cairo_new_path(cr);
        ft__closed_path(cr, p + 60, 8);
        cairo_set_line_width(cr, 0.02 * s * k);
        ft__src(cr, f->ink, 0.95);
        cairo_stroke(cr);
        ft__ribbon(cr, p + 60, 5, 0.012 * s * k, 0.012 * s * k, 0.035 * s * k, 0.5);
        return;
    }
    /* closed: one mouth line from corner to corner through the lip parting
     * (it bends with the moved corners) */
    line[0] = p[48];
    line[1] = ft__mid(p[61], p[67]);
    line[2] = ft__mid(p[62], p[66]);
    line[3] = ft__mid(p[63], p[65]);
    line[4] = p[54];
    ft__src(cr, f->ink, 1.0);
    ft__ribbon(cr, line, 5, 0.01 * s * k, 0.01 * s * k, 0.028 * s * k, 0.5);
}

static void ft__nose(cairo_t *cr, const ft__face *f)
{
    double s = f->s, k = f->width;
    ft__src(cr, f->ink, 0.8);
    ft__ribbon(cr, f->p + 31, 5, 0.008 * s * k, 0.008 * s * k, 0.03 * s * k, 0.5);
}

static void ft__jaw(cairo_t *cr, const ft__face *f)
{
    double s = f->s, k = f->width;
    ft__src(cr, f->ink, 0.85);
    ft__ribbon(cr, f->p + 5, 7, 0.004 * s * k, 0.004 * s * k, 0.02 * s * k, 0.5);
}

/* Lay the premultiplied ARGB32 surface over img at (ox, oy), coverage in
 * eighths. */
static void ft__composite(cairo_surface_t *sf, ft_image *img, int ox, int oy)
{
    const unsigned char *data = cairo_image_surface_get_data(sf);
    int sw = cairo_image_surface_get_width(sf), sh = cairo_image_surface_get_height(sf);
    int stride = cairo_image_surface_get_stride(sf), x, y, c;
    for (y = 0; y < sh; y++) {
        const uint32_t *row = (const uint32_t *)(const void *)(data + (ptrdiff_t)y * stride);
        uint8_t *d = img->data + (ptrdiff_t)(oy + y) * img->stride + (ptrdiff_t)ox * img->channels;
        for (x = 0; x < sw; x++, d += img->channels) {
            uint32_t v = row[x];
            int a = (int)(v >> 24), q, col[3];
            if (!a)
                continue;
            q = (a * 8 + 127) / 255;
            if (!q)
                continue;
            col[0] = (int)(((v >> 16) & 255) * 255 + a / 2) / a;
            col[1] = (int)(((v >> 8) & 255) * 255 + a / 2) / a;
            col[2] = (int)((v & 255) * 255 + a / 2) / a;
            for (c = 0; c < 3; c++) {
                int t = col[c] > 255 ? 255 : col[c];
                d[c] = (uint8_t)((d[c] * (8 - q) + t * q + 4) >> 3);
            }
        }
    }
}

/* Take the flat layer's ink out inside the inner face: a polygon of the
 * jaw points pulled 0.12 s towards the face centre and the brow points
 * raised 0.15 s, rasterised by Cairo into an A8 mask (covered >= half:
 * inside). There the pixel becomes its palette colour again. */
static ft_status ft__clear_inner(const ft__face *f, ft_image *img, const uint8_t *fill,
                                 const uint8_t *inkm, int w, int h)
{
    cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_A8, w, h);
    cairo_t *cr;
    ft_point poly[27];
    double cx = 0, cy = 0;
    int i, x, y, ch = img->channels;
    ft_status st = FT_OK;
    if (cairo_surface_status(sf) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(sf);
        return FT_ERR_NOMEM;
    }
    for (i = 0; i < FT_NLANDMARKS; i++) {
        cx += f->p[i].x / (double)FT_NLANDMARKS;
        cy += f->p[i].y / (double)FT_NLANDMARKS;
    }
    for (i = 0; i < 17; i++) {
        double dx = cx - f->p[i].x, dy = cy - f->p[i].y, l = hypot(dx, dy);
        double m = l > 1e-6 ? 0.12 * f->s / l : 0.0;
        poly[i].x = (float)(f->p[i].x + dx * m);
        poly[i].y = (float)(f->p[i].y + dy * m);
    }
    for (i = 0; i < 10; i++) {
        poly[17 + i].x = (float)(f->p[26 - i].x - f->dx * 0.15 * f->s);
        poly[17 + i].y = (float)(f->p[26 - i].y - f->dy * 0.15 * f->s);
    }
    cr = cairo_create(sf);
    if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
        st = FT_ERR_NOMEM;
    } else {
        cairo_new_path(cr);
        cairo_move_to(cr, poly[0].x, poly[0].y);
        for (i = 1; i < 27; i++)
            cairo_line_to(cr, poly[i].x, poly[i].y);
        cairo_close_path(cr);
        cairo_set_source_rgba(cr, 0, 0, 0, 1);
        cairo_fill(cr);
        cairo_surface_flush(sf);
        if (cairo_status(cr) != CAIRO_STATUS_SUCCESS)
            st = FT_ERR_NOMEM;
    }
    if (st == FT_OK) {
        const unsigned char *m = cairo_image_surface_get_data(sf);
        int stride = cairo_image_surface_get_stride(sf);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                size_t o = (size_t)(f->oy + y) * img->width + (size_t)(f->ox + x);
                uint8_t *d;
                if (m[(ptrdiff_t)y * stride + x] < 128 || !inkm[o])
                    continue;
                d = img->data + (ptrdiff_t)(f->oy + y) * img->stride + (ptrdiff_t)(f->ox + x) * ch;
                memcpy(d, fill + 3 * o, 3);
            }
    }
    cairo_destroy(cr);
    cairo_surface_destroy(sf);
    return st;
}

static ft_status ft__toon_draw_face_impl(const ft_toon_opts *opts, const ft_landmarks *moved,
                            const float *eye_open, ft_image *img)
{
    return ft__toon_draw_face(opts, moved, eye_open, img, NULL, NULL);
}

ft_status ft_toon_draw_face(const ft_toon_opts *opts, const ft_landmarks *moved,
                            const float *eye_open, ft_image *img)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__toon_draw_face_impl(opts, moved, eye_open, img), seq);
}

ft_status ft__toon_draw_face(const ft_toon_opts *opts, const ft_landmarks *moved,
                             const float *eye_open, ft_image *img, const uint8_t *fill,
                             const uint8_t *inkm)
{
    ft__face f;
    double minx = 1e30, miny = 1e30, maxx = -1e30, maxy = -1e30, ex[2], ey[2], l, m;
    int i, x0, y0, x1, y1, closed[2];
    cairo_surface_t *sf;
    cairo_t *cr;
    ft_status st = FT_OK;

    if (!opts || !moved || !img || !img->data || (img->channels != 3 && img->channels != 4))
        return FT_ERR_INVALID_ARG;
    if (ft_toon_opts_check(opts) != FT_OK)
        return FT_ERR_RANGE;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        if (!isfinite(moved->pt[i].x) || !isfinite(moved->pt[i].y))
            return FT_ERR_INVALID_ARG;
        minx = moved->pt[i].x < minx ? moved->pt[i].x : minx;
        miny = moved->pt[i].y < miny ? moved->pt[i].y : miny;
        maxx = moved->pt[i].x > maxx ? moved->pt[i].x : maxx;
        maxy = moved->pt[i].y > maxy ? moved->pt[i].y : maxy;
    }
    if (eye_open && (!isfinite(eye_open[0]) || !isfinite(eye_open[1])))
        return FT_ERR_INVALID_ARG;
    if (opts->stroke_width <= 0.0f)
        return FT_OK;
    for (i = 0; i < 2; i++) {
        int j, b = 36 + 6 * i;
        ex[i] = ey[i] = 0;
        for (j = 0; j < 6; j++) {
            ex[i] += moved->pt[b + j].x / 6.0;
            ey[i] += moved->pt[b + j].y / 6.0;
        }
    }
    f.s = hypot(ex[1] - ex[0], ey[1] - ey[0]);
    if (f.s < 4.0)
        return FT_OK; /* too small a face to draw on */
    f.ux = (ex[1] - ex[0]) / f.s;
    f.uy = (ey[1] - ey[0]) / f.s;
    f.dx = -f.uy;
    f.dy = f.ux;
    f.width = opts->stroke_width;
    f.ink.r = ((opts->ink_color >> 16) & 255) / 255.0;
    f.ink.g = ((opts->ink_color >> 8) & 255) / 255.0;
    f.ink.b = (opts->ink_color & 255) / 255.0;
    f.img = img;
    m = 0.25 * f.s + 4.0;
    x0 = (int)floor(minx - m);
    y0 = (int)floor(miny - m);
    x1 = (int)ceil(maxx + m);
    y1 = (int)ceil(maxy + m);
    x0 = x0 < 0 ? 0 : x0;
    y0 = y0 < 0 ? 0 : y0;
    x1 = x1 > img->width ? img->width : x1;
    y1 = y1 > img->height ? img->height : y1;
    if (x1 <= x0 || y1 <= y0)
        return FT_OK;
    f.ox = x0;
    f.oy = y0;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        f.p[i].x = moved->pt[i].x - (float)x0;
        f.p[i].y = moved->pt[i].y - (float)y0;
    }
    for (i = 0; i < 2; i++) {
        const ft_point *p = f.p + 36 + 6 * i;
        double W = ft__dist(p[0], p[3]);
        l = 0.5 * (ft__dist(p[1], p[5]) + ft__dist(p[2], p[4]));
        closed[i] = eye_open ? eye_open[i] < 0.2f : l < 0.08 * W;
    }

    { /* Cairo: its module is loaded on the first stroke drawn */
        char why[1024];
        st = ft__cairo_load(why, sizeof why);
        if (st != FT_OK)
            return ft__fail_detail(st, why);
    }
    if (fill && inkm) {
        st = ft__clear_inner(&f, img, fill, inkm, x1 - x0, y1 - y0);
        if (st != FT_OK)
            return st;
    }
    sf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, x1 - x0, y1 - y0);
    if (cairo_surface_status(sf) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(sf);
        return FT_ERR_NOMEM;
    }
    {   /* Cairo 1.16's rasterisers longjmp on a failed allocation, some to
         * a jump buffer no longer (or not yet) set (a crash, not a
         * CAIRO_STATUS_NO_MEMORY: demo under ulimit -v 60 MB): the memory
         * its stroke needs at most, a mask of the region and its pools, is
         * asked for first and given back, so that an exhausted memory is
         * an error here instead */
        void *room = ft__malloc((size_t)(x1 - x0) * (size_t)(y1 - y0) + FT__CAIRO_ROOM);
        if (!room) {
            cairo_surface_destroy(sf);
            return ft__fail(FT_ERR_NOMEM, "out of memory drawing the face's strokes");
        }
        ft__free(room);
    }
    cr = cairo_create(sf);
    if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
        st = FT_ERR_NOMEM;
    } else {
        cairo_set_antialias(cr, CAIRO_ANTIALIAS_GRAY);
        cairo_set_fill_rule(cr, CAIRO_FILL_RULE_WINDING);
        ft__jaw(cr, &f);
        ft__nose(cr, &f);
        ft__mouth(cr, &f);
        ft__brow(cr, &f, 17);
        ft__brow(cr, &f, 22);
        ft__eye(cr, &f, 36, closed[0]);
        ft__eye(cr, &f, 42, closed[1]);
        cairo_surface_flush(sf);
        if (cairo_status(cr) != CAIRO_STATUS_SUCCESS)
            st = FT_ERR_NOMEM;
        else
            ft__composite(sf, img, x0, y0);
    }
    cairo_destroy(cr);
    cairo_surface_destroy(sf);
    return st;
}
