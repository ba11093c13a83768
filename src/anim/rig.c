/* The face rig: eye, brow and mouth geometry measured from 68 landmarks. */
#include <math.h>
#include <string.h>

#include "anim_internal.h"

static float ft__dist(ft_point a, ft_point b)
{
    return hypotf(a.x - b.x, a.y - b.y);
}

static ft_point ft__mid(ft_point a, ft_point b)
{
    ft_point m = {(a.x + b.x) * 0.5f, (a.y + b.y) * 0.5f};
    return m;
}

/* Opening of a lid margin through two points: y = c (1 - x^2/a^2)(1 + k x/a),
 * solved exactly for (c, k) (k limited to |k| <= 0.9). */
static float ft__opening(const ft_eye_rig *e, ft_point p, ft_point q, float sign,
                         float *k)
{
    ft_point pts[2] = {p, q};
    float t[2], r[2], c, m;
    int i;
    for (i = 0; i < 2; i++) {
        float x, y, f;
        ft__to_frame(e->center.x, e->center.y, e->ux, e->uy, pts[i].x,
                     pts[i].y, &x, &y);
        f = 1.0f - (x * x) / (e->a * e->a);
        if (f < 0.3f)
            f = 0.3f;
        t[i] = x / e->a;
        r[i] = sign * y / f;
    }
    *k = 0.0f;
    c = 0.5f * (r[0] + r[1]);
    if (fabsf(t[0] - t[1]) > 0.2f) {
        m = (r[0] - r[1]) / (t[0] - t[1]);
        c = r[0] - m * t[0];
        if (c > 1e-3f)
            *k = ft__clampf(m / c, -0.9f, 0.9f);
        else
            c = 0.5f * (r[0] + r[1]);
    }
    return c;
}

static void ft__eye(const ft_landmarks *lm, int left, int right, int up0,
                    int up1, int lo0, int lo1, const int *brow, ft_eye_rig *e)
{
    ft_point L = lm->pt[left], R = lm->pt[right];
    float len = ft__dist(L, R), bsum = 0.0f;
    int i;
    e->center = ft__mid(L, R);
    e->ux = (R.x - L.x) / len;
    e->uy = (R.y - L.y) / len;
    /* a: half the corner distance, widened a little so that the lid fields
     * also cover the corners when the landmarks sit slightly inside them. */
    e->a = len * 0.5f * 1.12f;
    e->c0 = ft__opening(e, lm->pt[up0], lm->pt[up1], 1.0f, &e->ku);
    e->d0 = ft__opening(e, lm->pt[lo0], lm->pt[lo1], -1.0f, &e->kd);
    e->c0 = ft__clampf(e->c0, 0.05f * e->a, 0.9f * e->a);
    e->d0 = ft__clampf(e->d0, 0.03f * e->a, 0.6f * e->a);
    /* b: the upper-lid region reaches up to (just under) the brow. */
    for (i = 0; i < 3; i++) {
        float x, y;
        ft__to_frame(e->center.x, e->center.y, e->ux, e->uy,
                     lm->pt[brow[i]].x, lm->pt[brow[i]].y, &x, &y);
        bsum += y;
    }
    e->b = 0.85f * bsum / 3.0f;
    if (e->b < 1.8f * e->c0)
        e->b = 1.8f * e->c0;
    if (e->b < 0.6f * e->a)
        e->b = 0.6f * e->a;
    e->e = 2.5f * e->d0;
    if (e->e < 0.7f * e->a)
        e->e = 0.7f * e->a;
}

static void ft__brow(const ft_landmarks *lm, const int *idx, const ft_eye_rig *eye,
                     float scale, ft_point up, ft_brow_rig *b)
{
    int i;
    float dmin = 1e30f;
    for (i = 0; i < 5; i++)
        b->line[i] = lm->pt[idx[i]];
    b->p4 = b->line[0];
    b->p1 = b->line[2];
    b->p2 = b->line[4];
    b->thick = 0.05f * scale;
    b->p3.x = b->p1.x + up.x * 2.0f * b->thick;
    b->p3.y = b->p1.y + up.y * 2.0f * b->thick;
    b->reach_up = 0.45f * scale;
    /* The arch: least-squares parabola through the five points in the
     * brow's frame (x along tail -> head, y towards the face's up). */
    {
        double S[5] = {0, 0, 0, 0, 0}, T[3] = {0, 0, 0}, A[3][4], f;
        int r, c, k;
        float l = hypotf(b->p2.x - b->p4.x, b->p2.y - b->p4.y);
        b->len = l > 1e-3f ? l : 1e-3f;
        b->ex = (b->p2.x - b->p4.x) / b->len;
        b->ey = (b->p2.y - b->p4.y) / b->len;
        for (i = 0; i < 5; i++) {
            float dx = b->line[i].x - b->p4.x, dy = b->line[i].y - b->p4.y;
            double x = dx * b->ex + dy * b->ey, y = dx * up.x + dy * up.y, xp = 1.0;
            for (k = 0; k < 5; k++) {
                S[k] += xp;
                if (k < 3)
                    T[k] += xp * y;
                xp *= x;
            }
        }
        for (r = 0; r < 3; r++) {
            for (c = 0; c < 3; c++)
                A[r][c] = S[r + c];
            A[r][3] = T[r];
        }
        for (r = 0; r < 3; r++) {        /* Gauss-Jordan, 3x3 */
            int piv = r;
            for (k = r + 1; k < 3; k++)
                if (fabs(A[k][r]) > fabs(A[piv][r]))
                    piv = k;
            for (c = 0; c < 4; c++) {
                double t = A[r][c];
                A[r][c] = A[piv][c];
                A[piv][c] = t;
            }
            if (fabs(A[r][r]) < 1e-9)
                A[r][r] = 1e-9;
            for (k = 0; k < 3; k++) {
                if (k == r)
                    continue;
                f = A[k][r] / A[r][r];
                for (c = 0; c < 4; c++)
                    A[k][c] -= f * A[r][c];
            }
        }
        for (r = 0; r < 3; r++)
            b->arc[r] = (float)(A[r][3] / A[r][r]);
    }
    /* Below, the falloff must end before the photo's upper lid margin so the
     * eyeball is never dragged by the brow: measure from the arch to points
     * of that margin. */
    for (i = -8; i <= 8; i++) {
        float x = eye->a * (float)i / 8.0f, y = eye->c0 * (1.0f - x * x / (eye->a * eye->a)) * (1.0f + eye->ku * x / eye->a);
        float px, py, bx, by, d;
        ft__from_frame(eye->center.x, eye->center.y, eye->ux, eye->uy, x, y, &px, &py);
        bx = (px - b->p4.x) * b->ex + (py - b->p4.y) * b->ey;
        by = (px - b->p4.x) * up.x + (py - b->p4.y) * up.y;
        d = b->arc[0] + b->arc[1] * bx + b->arc[2] * bx * bx - by;
        if (d < dmin)
            dmin = d;
    }
    {
        float cx0, cx1, hx;
        ft_point cl, cr;
        ft__from_frame(eye->center.x, eye->center.y, eye->ux, eye->uy, -eye->a, 0.0f, &cl.x, &cl.y);
        ft__from_frame(eye->center.x, eye->center.y, eye->ux, eye->uy, eye->a, 0.0f, &cr.x, &cr.y);
        cx0 = (cl.x - b->p4.x) * b->ex + (cl.y - b->p4.y) * b->ey;
        cx1 = (cr.x - b->p4.x) * b->ex + (cr.y - b->p4.y) * b->ey;
        if (cx0 > cx1) {
            hx = cx0;
            cx0 = cx1;
            cx1 = hx;
        }
        b->eye_x0 = cx0;
        b->eye_x1 = cx1;
    }
    b->reach_down = ft__clampf(0.8f * dmin, fminf(2.0f * b->thick, 0.9f * dmin),
                               0.4f * scale);
    b->reach_far = fmaxf(b->reach_down, 0.6f * b->reach_up);
}

static float ft__up_coord(const ft_mouth_rig *m, ft_point p)
{
    float x, y;
    ft__to_frame(m->center.x, m->center.y, m->ux, m->uy, p.x, p.y, &x, &y);
    return y;
}

static void ft__mouth(const ft_landmarks *lm, ft_mouth_rig *m)
{
    ft_point L = lm->pt[48], R = lm->pt[54];
    float len = ft__dist(L, R), nose, chin;
    m->ux = (R.x - L.x) / len;
    m->uy = (R.y - L.y) / len;
    m->center = ft__mid(lm->pt[60], lm->pt[64]);
    m->M = len * 0.5f;
    m->m = ft__dist(lm->pt[60], lm->pt[64]) * 0.5f;
    m->m = ft__clampf(m->m, 0.6f * m->M, m->M);
    m->mid_corner = 0.5f * (ft__up_coord(m, lm->pt[60]) + ft__up_coord(m, lm->pt[64]));
    m->mid_center = 0.5f * (ft__up_coord(m, lm->pt[62]) + ft__up_coord(m, lm->pt[66]));
    m->n_up = fmaxf(0.0f, ft__up_coord(m, lm->pt[62]) - m->mid_center);
    m->n_low = fmaxf(0.0f, m->mid_center - ft__up_coord(m, lm->pt[66]));
    m->N_up = fmaxf(m->n_up + 0.1f * m->M, ft__up_coord(m, lm->pt[51]) - m->mid_center);
    m->N_low = fmaxf(m->n_low + 0.1f * m->M, m->mid_center - ft__up_coord(m, lm->pt[57]));
    nose = ft__up_coord(m, lm->pt[33]) - m->mid_center;
    chin = m->mid_center - ft__up_coord(m, lm->pt[8]);
    m->reach_x = 1.7f * m->M;
    m->reach_up = ft__clampf(0.95f * nose, m->N_up * 1.3f, 2.0f * m->M);
    m->reach_down = ft__clampf(1.35f * chin, m->N_low * 2.0f, 4.0f * m->M);
}

static ft_status ft__rig_from_landmarks_impl(const ft_landmarks *lm, int width, int height,
                                ft_rig *out)
{
    static const int brow0[5] = {17, 18, 19, 20, 21};
    static const int brow1[5] = {26, 25, 24, 23, 22};
    static const int above0[3] = {18, 19, 20};
    static const int above1[3] = {23, 24, 25};
    ft_point c0, c1;
    float s, ux, uy;
    int i;

    if (!lm || !out || width < 1 || height < 1 || width > FT_MAX_DIM || height > FT_MAX_DIM)
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < FT_NLANDMARKS; i++)
        if (!isfinite(lm->pt[i].x) || !isfinite(lm->pt[i].y))
            return FT_ERR_INVALID_ARG;
    if (ft_landmarks_check(lm, width, height, 0.5f * (float)(width + height)) != FT_OK)
        return ft__fail(FT_ERR_RANGE, "the points lie far outside the %dx%d image", width,
                        height);
    memset(out, 0, sizeof *out);
    out->lm = *lm;
    out->width = width;
    out->height = height;
    c0 = ft__mid(lm->pt[36], lm->pt[39]);
    c1 = ft__mid(lm->pt[42], lm->pt[45]);
    s = ft__dist(c0, c1);
    if (!(s >= 4.0f))
        return ft__fail(FT_ERR_RANGE, "the face is too small: its eyes are %.1f px apart, "
                        "at least 4 are needed", (double)s);
    if (ft__dist(lm->pt[36], lm->pt[39]) < 1.0f || ft__dist(lm->pt[42], lm->pt[45]) < 1.0f ||
        ft__dist(lm->pt[48], lm->pt[54]) < 1.0f)
        return ft__fail(FT_ERR_RANGE, "an eye or the mouth is less than 1 px wide");
    /* The face's "up": perpendicular to the line between the eyes. */
    ux = (c1.x - c0.x) / s;
    uy = (c1.y - c0.y) / s;
    out->up.x = uy;
    out->up.y = -ux;
    out->scale = s;
    ft__eye(lm, 36, 39, 37, 38, 41, 40, above0, &out->eye[0]);
    ft__eye(lm, 42, 45, 43, 44, 47, 46, above1, &out->eye[1]);
    ft__brow(lm, brow0, &out->eye[0], s, out->up, &out->brow[0]);
    ft__brow(lm, brow1, &out->eye[1], s, out->up, &out->brow[1]);
    ft__mouth(lm, &out->mouth);
    /* The mouth must sit below the eyes. */
    if (((out->mouth.center.x - c0.x) * out->up.x +
         (out->mouth.center.y - c0.y) * out->up.y) > -0.2f * s)
        return ft__fail(FT_ERR_RANGE, "the mouth is not below the eyes");
    return FT_OK;
}

ft_status ft_rig_from_landmarks(const ft_landmarks *lm, int width, int height,
                                ft_rig *out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__rig_from_landmarks_impl(lm, width, height, out), seq);
}

void ft_rig_params_neutral(ft_rig_params *p)
{
    if (!p)
        return;
    memset(p, 0, sizeof *p);
    p->eye_open[0] = p->eye_open[1] = 1.0f;
    p->lower_lid[0] = p->lower_lid[1] = 1.0f;
}

void ft_rig_params_add(ft_rig_params *acc, const ft_rig_params *d, float w)
{
    ft_rig_params n;
    const float *pd, *pn;
    float *pa;
    size_t i, count = sizeof(ft_rig_params) / sizeof(float);
    if (!acc || !d)
        return;
    ft_rig_params_neutral(&n);
    pa = (float *)acc;
    pd = (const float *)d;
    pn = (const float *)&n;
    for (i = 0; i < count; i++)
        pa[i] += w * (pd[i] - pn[i]);
}
