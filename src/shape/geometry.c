/* Shape geometry: the 68 points' components and mirror pairs, similarity
 * transforms (fit, compose, inverse), shape normalisation, the crop that
 * shows a shape upright at the model's scale and the contour normals.
 * Training and fitting both go through these functions. */
#include <math.h>

#include "shape_internal.h"

/* eyes W1 > brows W2 > contour W3 > mouth W4, nose W5 (DESIGN.md 1). */
const float ft__default_weights[5] = {1.0f, 0.6f, 0.3f, 0.25f, 0.2f};

int ft_shape_component(int i)
{
    if (i < 0 || i >= FT__SM_NPTS)
        return -1;
    if (i <= 16)
        return FT_COMP_CONTOUR;
    if (i <= 26)
        return FT_COMP_BROWS;
    if (i <= 35)
        return FT_COMP_NOSE;
    if (i <= 47)
        return FT_COMP_EYES;
    return FT_COMP_MOUTH;
}

int ft_shape_mirror_index(int i)
{
    static const signed char mirror[FT__SM_NPTS] = {
        16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0, /* jaw */
        26, 25, 24, 23, 22, 21, 20, 19, 18, 17,                   /* brows */
        27, 28, 29, 30, 35, 34, 33, 32, 31,                       /* nose */
        45, 44, 43, 42, 47, 46, 39, 38, 37, 36, 41, 40,           /* eyes */
        54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55,           /* outer lip */
        64, 63, 62, 61, 60, 67, 66, 65};                          /* inner lip */
    if (i < 0 || i >= FT__SM_NPTS)
        return -1;
    return mirror[i];
}

ft__sim ft__sim_inverse(const ft__sim *t)
{
    ft__sim r;
    double d = t->a * t->a + t->b * t->b;
    if (d <= 0) {
        r.a = 1; r.b = 0; r.tx = 0; r.ty = 0;
        return r;
    }
    r.a = t->a / d;
    r.b = -t->b / d;
    r.tx = -(r.a * t->tx - r.b * t->ty);
    r.ty = -(r.b * t->tx + r.a * t->ty);
    return r;
}

ft__sim ft__sim_compose(const ft__sim *o, const ft__sim *i)
{
    ft__sim r;
    r.a = o->a * i->a - o->b * i->b;
    r.b = o->b * i->a + o->a * i->b;
    ft__sim_apply(o, i->tx, i->ty, &r.tx, &r.ty);
    return r;
}

ft__sim ft__sim_fit(const double *src, const double *dst, const double *w,
                    int n)
{
    double sw = 0, sx = 0, sy = 0, dx = 0, dy = 0, num_a = 0, num_b = 0,
           den = 0;
    ft__sim t = {1, 0, 0, 0};
    int i;
    for (i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        sw += wi;
        sx += wi * src[2 * i];
        sy += wi * src[2 * i + 1];
        dx += wi * dst[2 * i];
        dy += wi * dst[2 * i + 1];
    }
    if (sw <= 0)
        return t;
    sx /= sw; sy /= sw; dx /= sw; dy /= sw;
    for (i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        double x = src[2 * i] - sx, y = src[2 * i + 1] - sy;
        double X = dst[2 * i] - dx, Y = dst[2 * i + 1] - dy;
        num_a += wi * (x * X + y * Y);
        num_b += wi * (x * Y - y * X);
        den += wi * (x * x + y * y);
    }
    if (den <= 0)
        return t;
    t.a = num_a / den;
    t.b = num_b / den;
    t.tx = dx - (t.a * sx - t.b * sy);
    t.ty = dy - (t.b * sx + t.a * sy);
    return t;
}

double ft__shape_normalise(double *s, double *cx, double *cy)
{
    double mx = 0, my = 0, r = 0;
    int i;
    for (i = 0; i < FT__SM_NPTS; i++) {
        mx += s[2 * i];
        my += s[2 * i + 1];
    }
    mx /= FT__SM_NPTS;
    my /= FT__SM_NPTS;
    for (i = 0; i < FT__SM_NPTS; i++) {
        s[2 * i] -= mx;
        s[2 * i + 1] -= my;
        r += s[2 * i] * s[2 * i] + s[2 * i + 1] * s[2 * i + 1];
    }
    r = sqrt(r / FT__SM_NPTS);
    if (cx) *cx = mx;
    if (cy) *cy = my;
    if (!(r > 1e-9))
        return 0;
    for (i = 0; i < FT__SM_DIM; i++)
        s[i] /= r;
    return r;
}

ft__sim ft__crop_for_shape(const ft_shape_model *m, const double *pts)
{
    double src[FT__SM_DIM], hx, hy;
    ft__sim s, t;
    int i;
    for (i = 0; i < FT__SM_DIM; i++)
        src[i] = m->mean[i];
    s = ft__sim_fit(src, pts, NULL, FT__SM_NPTS);
    /* the mean has unit RMS radius: scale |s| = shape radius in pixels */
    t.a = s.a / m->crop_scale;
    t.b = s.b / m->crop_scale;
    t.tx = 0;
    t.ty = 0;
    ft__sim_apply(&t, (m->crop_size - 1) * 0.5, (m->crop_size - 1) * 0.5, &hx, &hy);
    t.tx = s.tx - hx;
    t.ty = s.ty - hy;
    return t;
}

void ft__contour_normal(const double *s, int i, double *nx, double *ny)
{
    int a = i > 0 ? i - 1 : i, b = i < 16 ? i + 1 : i;
    double tx = s[2 * b] - s[2 * a], ty = s[2 * b + 1] - s[2 * a + 1];
    double n = sqrt(tx * tx + ty * ty);
    if (!(n > 1e-9)) {
        *nx = 1;
        *ny = 0;
        return;
    }
    /* tangent rotated by +90 degrees */
    *nx = -ty / n;
    *ny = tx / n;
}
