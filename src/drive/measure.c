/* Measurements of a face from its 68 landmarks (eye, brow and mouth
 * openings, head roll) in units of the inter-ocular distance. */
#include <math.h>
#include <stdlib.h>

#include "core/ft_internal.h"
#include "facetoon/driver.h"

/* Signed height of p above the line through a with unit axis (ux, uy):
 * "up" is the axis turned by -90 degrees (towards the brows). */
static float ft__height(ft_point p, ft_point a, float ux, float uy)
{
    return (p.x - a.x) * uy - (p.y - a.y) * ux;
}

static ft_point ft__mid(ft_point a, ft_point b)
{
    ft_point m = {(a.x + b.x) * 0.5f, (a.y + b.y) * 0.5f};
    return m;
}

static ft_status ft__face_measure_landmarks_impl(const ft_landmarks *lm, ft_face_measure *out)
{
    /* eye corners (image-left, image-right), upper and lower lid points */
    static const int corner[2][2] = {{36, 39}, {42, 45}};
    static const int upper[2][2] = {{37, 38}, {43, 44}};
    static const int lower[2][2] = {{41, 40}, {47, 46}};
    static const int brow0[2] = {17, 22};
    ft_point ec[2];
    float fx, fy, iod, inv;
    int i, k;

    if (!lm || !out)
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < FT_NLANDMARKS; i++)
        if (!isfinite(lm->pt[i].x) || !isfinite(lm->pt[i].y))
            return FT_ERR_INVALID_ARG;
    for (k = 0; k < 2; k++) {
        float sx = 0.0f, sy = 0.0f;
        for (i = 0; i < 6; i++) {
            sx += lm->pt[36 + 6 * k + i].x;
            sy += lm->pt[36 + 6 * k + i].y;
        }
        ec[k].x = sx / 6.0f;
        ec[k].y = sy / 6.0f;
    }
    fx = ec[1].x - ec[0].x;
    fy = ec[1].y - ec[0].y;
    iod = hypotf(fx, fy);
    if (!(iod >= 2.0f))
        return FT_ERR_RANGE;
    fx /= iod;
    fy /= iod;
    inv = 1.0f / iod;
    out->iod = iod;
    out->eye_texture[0] = out->eye_texture[1] = 0.0f;
    out->mouth_dark = out->brow_dark[0] = out->brow_dark[1] = 0.0f;
    out->roll = atan2f(fy, fx) * (180.0f / 3.14159265f);

    for (k = 0; k < 2; k++) {
        ft_point a = lm->pt[corner[k][0]], b = lm->pt[corner[k][1]];
        float ux = b.x - a.x, uy = b.y - a.y, len = hypotf(ux, uy), s = 0.0f;
        if (len < 1e-3f) {
            ux = fx;
            uy = fy;
        } else {
            ux /= len;
            uy /= len;
        }
        out->eye_width[k] = len * inv;
        out->eye_upper[k] = 0.5f * (ft__height(lm->pt[upper[k][0]], a, ux, uy) +
                                    ft__height(lm->pt[upper[k][1]], a, ux, uy)) * inv;
        out->eye_lower[k] = -0.5f * (ft__height(lm->pt[lower[k][0]], a, ux, uy) +
                                     ft__height(lm->pt[lower[k][1]], a, ux, uy)) * inv;
        /* Brow height above the eye's corner line, along the face's up. */
        for (i = 0; i < 5; i++)
            s += ft__height(lm->pt[brow0[k] + i], ft__mid(a, b), fx, fy);
        out->brow[k] = s / 5.0f * inv;
    }
    {
        /* inner lip pairs: upper 61 62 63 over lower 67 66 65 */
        float s = 0.0f;
        for (i = 0; i < 3; i++)
            s += ft__height(lm->pt[61 + i], lm->pt[67 - i], fx, fy);
        out->mouth_open = s / 3.0f * inv;
        out->mouth_width = hypotf(lm->pt[54].x - lm->pt[48].x,
                                  lm->pt[54].y - lm->pt[48].y) * inv;
    }
    return FT_OK;
}

ft_status ft_face_measure_landmarks(const ft_landmarks *lm, ft_face_measure *out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__face_measure_landmarks_impl(lm, out), seq);
}

/* Luminance at (x, y), nearest pixel, clamped to the image. */
static float ft__lum(const ft_image *img, float x, float y)
{
    int ix = (int)lrintf(x), iy = (int)lrintf(y);
    const uint8_t *p;
    if (ix < 0)
        ix = 0;
    if (iy < 0)
        iy = 0;
    if (ix >= img->width)
        ix = img->width - 1;
    if (iy >= img->height)
        iy = img->height - 1;
    p = ft_image_px(img, ix, iy);
    if (img->channels < 3)
        return p[0];
    return 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2];
}

static int ft__cmp_f(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

#define FT__EG 16   /* samples per side of the eye box */

static ft_status ft__face_measure_eyes_impl(const ft_image *img, const ft_landmarks *lm,
                               ft_face_measure *m)
{
    static const int corner[2][2] = {{36, 39}, {42, 45}};
    float cheeks[2] = {0.0f, 0.0f};
    int k, i, j;
    if (!img || !lm || !m || !img->data || img->width < 1 || img->height < 1)
        return FT_ERR_INVALID_ARG;
    m->mouth_dark = 0.0f;
    m->brow_dark[0] = m->brow_dark[1] = 0.0f;
    for (k = 0; k < 2; k++) {
        ft_point a = lm->pt[corner[k][0]], b = lm->pt[corner[k][1]];
        float ux = b.x - a.x, uy = b.y - a.y, len = hypotf(ux, uy);
        float cx = 0.5f * (a.x + b.x), cy = 0.5f * (a.y + b.y);
        float cheek[FT__EG * 4], ref;
        int nc = 0;
        m->eye_texture[k] = 0.0f;
        if (!(len >= 2.0f) || !isfinite(cx + cy))
            continue;
        ux /= len;
        uy /= len;
        /* "down" = (-uy, ux): the cheek patch 0.55..0.95 x len below */
        for (j = 0; j < 4; j++)
            for (i = 0; i < FT__EG; i++) {
                float s = ((float)i / (FT__EG - 1) - 0.5f) * 0.7f * len;
                float d = (0.55f + 0.13f * (float)j) * len;
                cheek[nc++] = ft__lum(img, cx + s * ux - d * uy, cy + s * uy + d * ux);
            }
        qsort(cheek, (size_t)nc, sizeof *cheek, ft__cmp_f);
        ref = cheek[nc / 2];
        cheeks[k] = ref;
        {
            /* brow: darkness-weighted height over a strip above the eye */
            double wsum = 0.0, hsum = 0.0;
            for (j = 0; j < 24; j++)
                for (i = 0; i < FT__EG; i++) {
                    float s = ((float)i / (FT__EG - 1) - 0.5f) * 0.8f * len;
                    float h = (0.3f + (float)j / 23.0f) * len;
                    float dk = ref - ft__lum(img, cx + s * ux + h * uy, cy + s * uy - h * ux);
                    if (dk > 0.0f) {
                        wsum += dk;
                        hsum += dk * h;
                    }
                }
            m->brow_dark[k] = wsum > 0.0 && m->iod > 0.0f ? (float)(hsum / wsum) / m->iod : 0.0f;
        }
        {
            double sum = 0.0, sum2 = 0.0, var;
            for (j = 0; j < FT__EG; j++)
                for (i = 0; i < FT__EG; i++) {
                    float s = ((float)i / (FT__EG - 1) - 0.5f) * 0.6f * len;
                    float d = ((float)j / (FT__EG - 1) - 0.5f) * 0.4f * len;
                    double v = ft__lum(img, cx + s * ux - d * uy, cy + s * uy + d * ux);
                    sum += v;
                    sum2 += v * v;
                }
            sum /= FT__EG * FT__EG;
            var = sum2 / (FT__EG * FT__EG) - sum * sum;
            m->eye_texture[k] = (float)(sqrt(var > 0.0 ? var : 0.0) / fmax(ref, 8.0));
        }
    }
    {
        /* the mouth box: centred between the corners 48-54, 0.7 x their
         * distance wide, 1.0 x high */
        ft_point a = lm->pt[48], b = lm->pt[54];
        float ux = b.x - a.x, uy = b.y - a.y, len = hypotf(ux, uy);
        float cx = 0.5f * (a.x + b.x), cy = 0.5f * (a.y + b.y);
        float thr = 0.45f * 0.5f * (cheeks[0] + cheeks[1]);
        int dark = 0;
        if (len >= 2.0f && m->iod > 0.0f && thr > 0.0f) {
            ux /= len;
            uy /= len;
            for (j = 0; j < FT__EG; j++)
                for (i = 0; i < FT__EG; i++) {
                    float s = ((float)i / (FT__EG - 1) - 0.5f) * 0.7f * len;
                    float d = ((float)j / (FT__EG - 1) - 0.5f) * 1.0f * len;
                    if (ft__lum(img, cx + s * ux - d * uy, cy + s * uy + d * ux) < thr)
                        dark++;
                }
            m->mouth_dark = (float)dark / (FT__EG * FT__EG) * len / m->iod;
        }
    }
    return FT_OK;
}

ft_status ft_face_measure_eyes(const ft_image *img, const ft_landmarks *lm,
                               ft_face_measure *m)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__face_measure_eyes_impl(img, lm, m), seq);
}
