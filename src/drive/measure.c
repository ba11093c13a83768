/* Measurements of a face from its 68 landmarks (eye, brow and mouth
 * openings, head roll) in units of the inter-ocular distance. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/ft_internal.h"
#include "facetoon/driver.h"
#include "facetoon/landmarks.h"
#include "drive/band_shift.h"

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
    ft_landmarks_eye_centres(lm, ec);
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
    memset(out->eye_patch, 0, sizeof out->eye_patch);
    memset(out->mouth_patch, 0, sizeof out->mouth_patch);
    memset(out->brow_patch, 0, sizeof out->brow_patch);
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

/* Bilinear luminance at (x, y), clamped to the image. */
static float ft__lum_bl(const ft_image *img, float x, float y)
{
    ft__bl_cell q = ft__bl_cell_at(x, y, img->width, img->height);
    float a = ft__lum(img, (float)q.x0, (float)q.y0);
    float b = ft__lum(img, (float)q.x1, (float)q.y0);
    float c = ft__lum(img, (float)q.x0, (float)q.y1);
    float d = ft__lum(img, (float)q.x1, (float)q.y1);
    return (a + (b - a) * q.fx) * (1.0f - q.fy) + (c + (d - c) * q.fx) * q.fy;
}

/* The eye's window: FT__EW x FT__EH cells of the patch, the patch having
 * FT__EM more on every side (the openness searches that misalignment). */
#define FT__EM 1
#define FT__EW (FT_EYE_PATCH_W - 2 * FT__EM)
#define FT__EH (FT_EYE_PATCH_H - 2 * FT__EM)

/* The eye's patch (ft_face_measure.eye_patch) from corners a -> b. */
static void ft__eye_patch(const ft_image *img, ft_point a, ft_point b, float *patch)
{
    float ux = b.x - a.x, uy = b.y - a.y, len = hypotf(ux, uy);
    float cx = 0.5f * (a.x + b.x), cy = 0.5f * (a.y + b.y), mean = 0.0f;
    int i, j, n = FT_EYE_PATCH_W * FT_EYE_PATCH_H;
    if (!(len >= 2.0f) || !isfinite(cx + cy)) {
        memset(patch, 0, (size_t)n * sizeof *patch);
        return;
    }
    ux /= len;
    uy /= len;
    for (j = 0; j < FT_EYE_PATCH_H; j++)
        for (i = 0; i < FT_EYE_PATCH_W; i++) {
            float s = ((float)(i - FT__EM) / (FT__EW - 1) - 0.5f) * 1.4f * len;
            float d = ((float)(j - FT__EM) / (FT__EH - 1) - 0.5f) * 1.2f * len;
            float v = ft__lum_bl(img, cx + s * ux - d * uy, cy + s * uy + d * ux);
            patch[j * FT_EYE_PATCH_W + i] = v;
            mean += v;
        }
    mean /= (float)n;
    for (i = 0; i < n; i++)
        patch[i] -= mean;
}

/* Window row of a height h (inter-ocular units, + up) above the corner
 * line of an eye of width w (inter-ocular units). */
static float ft__patch_row(float h, float w)
{
    return 0.5f * (FT__EH - 1) - h / (1.2f * w) * (FT__EH - 1);
}

float ft_face_eye_openness(const ft_face_measure *m, const ft_face_measure *rest, int eye)
{
    const int W = FT_EYE_PATCH_W;
    const float *r, *p;
    float skin[FT__EW], col[3];
    double den = 0.0, dmean = 0.0, best_e = -1.0, best_a = NAN;
    int ru, rl, j, i, dx, dy, f0;
    if (!m || !rest || eye < 0 || eye > 1 || !(rest->eye_width[eye] > 1e-3f))
        return NAN;
    r = rest->eye_patch[eye] + FT__EM * W + FT__EM;   /* the window's (0, 0) */
    /* the aperture: rest's lid rows, one more on each side */
    ru = (int)floorf(ft__patch_row(rest->eye_upper[eye], rest->eye_width[eye])) - 1;
    rl = (int)ceilf(ft__patch_row(-rest->eye_lower[eye], rest->eye_width[eye])) + 1;
    if (ru < 4)
        ru = 4;
    if (rl > FT__EH - 1)
        rl = FT__EH - 1;
    if (rl < ru)
        return NAN;
    /* the lid skin: per column, the median of the three rows above the
     * aperture (2..4 above the upper lid's row) */
    for (i = 0; i < FT__EW; i++) {
        float t;
        for (j = 0; j < 3; j++)
            col[j] = r[(ru - 1 - j) * W + i];
        if (col[0] > col[1]) { t = col[0]; col[0] = col[1]; col[1] = t; }
        if (col[1] > col[2]) { t = col[1]; col[1] = col[2]; col[2] = t; }
        if (col[0] > col[1]) { t = col[0]; col[0] = col[1]; col[1] = t; }
        skin[i] = col[1];
    }
    /* a over the aperture's middle columns (between the corners, which lie
     * at +-0.357 of the window's width), fitted with one level c of the
     * closed lid relative to the skin sample: p - skin = a (rest - skin) + c.
     * Without c a deep-set eye read nothing: the sample rows lie in the
     * crease's shadow and the rendered closed lid is brighter (val 0133:
     * r 0.16 against the timeline; with c 0.94) */
    for (j = ru; j <= rl; j++)
        for (i = 5; i < FT__EW - 5; i++)
            dmean += (double)r[j * W + i] - skin[i];
    dmean /= (double)(rl - ru + 1) * (FT__EW - 10);
    for (j = ru; j <= rl; j++)
        for (i = 5; i < FT__EW - 5; i++) {
            double d = (double)r[j * W + i] - skin[i] - dmean;
            den += d * d;
        }
    if (!(den > 1.0 * (rl - ru + 1) * (FT__EW - 10)))   /* rest vs lid: under 1 grey level rms */
        return NAN;
    /* The frame's patch shifted by up to FT__EM cells either way (the
     * landmarks' corners jitter, and the fits drag them along with the
     * brows): the shift whose model closed + a (rest - closed) fits best
     * over the aperture and below it (rows from 3 above the aperture,
     * columns 2..W-3; the brows above move on their own). */
    f0 = ru - 3 > 0 ? ru - 3 : 0;
    for (dy = -FT__EM; dy <= FT__EM; dy++)
        for (dx = -FT__EM; dx <= FT__EM; dx++) {
            double num = 0.0, e = 0.0, a, off = 0.0;
            p = m->eye_patch[eye] + (FT__EM + dy) * W + FT__EM + dx;
            for (j = ru; j <= rl; j++)
                for (i = 5; i < FT__EW - 5; i++)
                    off += (double)p[j * W + i] - skin[i];
            off /= (double)(rl - ru + 1) * (FT__EW - 10);
            for (j = ru; j <= rl; j++)
                for (i = 5; i < FT__EW - 5; i++)
                    num += ((double)p[j * W + i] - skin[i] - off) *
                           ((double)r[j * W + i] - skin[i] - dmean);
            a = num / den;
            /* the lid's level relative to the skin sample: p - skin = a d + c */
            off -= a * dmean;
            for (j = f0; j < FT__EH; j++)
                for (i = 2; i < FT__EW - 2; i++) {
                    int ap = j >= ru && j <= rl;
                    double c = ap ? skin[i] + off : r[j * W + i];
                    double d = ap ? (double)r[j * W + i] - skin[i] : 0.0;
                    double q = (double)p[j * W + i] - c - a * d;
                    e += q * q;
                }
            if (best_e < 0.0 || e < best_e) {
                best_e = e;
                best_a = a;
            }
        }
    return (float)best_a;
}

/* The mouth's patch (ft_face_measure.mouth_patch): centred on the corners'
 * midpoint (a, b = 48, 54), but turned with the eye line (the eye centres
 * el -> er) and scaled by the inter-ocular distance: FT__MUNIT iod stands
 * for the corner distance. The cascade's corners wander on a beard (val
 * 0050: their distance's sd over a clip 3x a clean face's, and their line
 * tilts), which stretched and turned a patch framed by them; a vertical
 * wander of the midpoint shifts both lip bands alike and cancels in the
 * opening (lower shift - upper shift). */
#define FT__MW FT_MOUTH_PATCH_W
#define FT__MH FT_MOUTH_PATCH_H
#define FT__MSTEP (2.1f / (FT__MH - 1))   /* patch units per row */
#define FT__MUNIT 0.85f   /* the patch's unit, iod: a typical corner distance */

/* A w x h luminance patch centred on c, turned with the eye line (the eye
 * centres el -> er) and scaled by the inter-ocular distance: `unit` iod is
 * one patch unit, columns span it, row j lies (top + step j) units below c.
 * An eye line under 2 pixels or a non-finite centre gives zeros. */
static void ft__eye_frame_patch(const ft_image *img, ft_point c, ft_point el, ft_point er,
                                float unit, int w, int h, float top, float step,
                                float *patch)
{
    float ux = er.x - el.x, uy = er.y - el.y, len = hypotf(ux, uy) * unit;
    int i, j;
    if (!(len >= 2.0f) || !isfinite(c.x + c.y)) {
        memset(patch, 0, (size_t)w * h * sizeof *patch);
        return;
    }
    ux /= len / unit;
    uy /= len / unit;
    for (j = 0; j < h; j++)
        for (i = 0; i < w; i++) {
            float s = ((float)i / (w - 1) - 0.5f) * len;
            float d = (top + step * (float)j) * len;
            patch[j * w + i] = ft__lum_bl(img, c.x + s * ux - d * uy, c.y + s * uy + d * ux);
        }
}

static void ft__mouth_patch(const ft_image *img, ft_point a, ft_point b, ft_point el, ft_point er,
                            float *patch)
{
    ft_point c;
    c.x = 0.5f * (a.x + b.x);
    c.y = 0.5f * (a.y + b.y);
    ft__eye_frame_patch(img, c, el, er, FT__MUNIT, FT__MW, FT__MH, -0.6f, FT__MSTEP, patch);
}

/* The mouth's cavity (val 0050: a bearded mouth the rig opens as a painted
 * cavity, teeth and lips, under the moustache while the beard below barely
 * moves, so the lower band has no texture left to match): on each of the
 * patch's central columns, the number of rows between the lips (0.2 U
 * above to 0.45 U below the corners' midpoint) whose luminance differs
 * from rest's by more than FT__CAV_T grey levels on every one of rest's
 * rows within FT__CAV_S (a lip edge that moved by a row or two is not a
 * cavity), after the patch's mean change (light) is removed; the median
 * over the columns, in rest's corner distances. */
#define FT__CAV_T 20.0f
#define FT__CAV_S 2
static int ft__cmp_f(const void *a, const void *b);
static float ft__mouth_cavity(const ft_face_measure *m, const ft_face_measure *rest)
{
    const int j0 = (int)(0.4f / FT__MSTEP), j1 = (int)(1.05f / FT__MSTEP);
    const float *cur = m->mouth_patch, *r = rest->mouth_patch;
    float h[FT__MW], off = 0.0f;
    int i, j, s, nc = 0;
    for (j = 0; j < FT__MH * FT__MW; j++)
        off += cur[j] - r[j];
    off /= FT__MH * FT__MW;
    for (i = FT__MW / 4; i < FT__MW - FT__MW / 4; i++) {
        int c = 0;
        for (j = j0; j <= j1; j++) {
            float best = 1e30f;
            for (s = -FT__CAV_S; s <= FT__CAV_S; s++)
                if (j + s >= 0 && j + s < FT__MH) {
                    float d = fabsf(cur[j * FT__MW + i] - r[(j + s) * FT__MW + i] - off);
                    if (d < best)
                        best = d;
                }
            c += best > FT__CAV_T;
        }
        h[nc++] = (float)c;
    }
    qsort(h, (size_t)nc, sizeof *h, ft__cmp_f);
    return h[nc / 2] * FT__MSTEP * FT__MUNIT / rest->mouth_width;
}

/* The lower band's match is poor when its best shift leaves a mean squared
 * residual over FT__MQ x the band's variance at rest (held-out TRAINING
 * drivers: <= 0.44 on five of six, open frames of
 * helen_trainset_2165528796_1 0.9-1.5; val 0050's open frames 0.5-0.66) */
#define FT__MQ 0.5

float ft_face_mouth_opening(const ft_face_measure *m, const ft_face_measure *rest)
{
    /* bands in rows (row j lies at (-0.6 + j FT__MSTEP) corner distances
     * below the corner line) */
    const int jl0 = (int)(0.68f / FT__MSTEP), jl1 = (int)(1.1f / FT__MSTEP);
    const int ju0 = (int)(0.15f / FT__MSTEP), ju1 = (int)(0.52f / FT__MSTEP);
    double mean = 0.0, var = 0.0;
    int k, n = FT__MW * FT__MH;
    if (!m || !rest)
        return NAN;
    for (k = 0; k < n; k++)
        mean += rest->mouth_patch[k];
    mean /= n;
    for (k = 0; k < n; k++)
        var += (rest->mouth_patch[k] - mean) * (rest->mouth_patch[k] - mean);
    if (!(var / n > 1.0))   /* flat or not measured: under 1 grey level rms */
        return NAN;
    if (!(rest->mouth_width > 1e-3f))
        return NAN;
    {
        double el = 0.0, ml = 0.0, vl = 0.0;
        int j, i, cnt = 0;
        /* the bands' shifts (band_shift.c): NAN at an end of the range (a
         * track that jumped, a mouth not where the corners say) */
        float lo = ft__band_shift(m->mouth_patch, rest->mouth_patch, FT__MW, FT__MH, 0, FT__MW,
                                  jl0, jl1, -4, 24, 0, &el);
        /* the upper band as far down as up (0.25 U): where the cascade's
         * mouth points jump up by 0.07 iod on a closed mouth (val 0123's
         * driver, lowered brows) the upper band's match lies 3.9-5.0 rows
         * down, at or past the former limit of 4 rows; the reading was
         * then NAN and the driver fell back to the jumped inner lips (0.2
         * open on a closed mouth). Chosen on the held-out TRAINING
         * drivers (doc/bench-drive.md, drive4): 5 of 6 equal, one 0.969
         * -> 0.993 (bench_drive trace, mouth r); widening the lower
         * band's upward range to 8 as well changed none. */
        float up = ft__band_shift(m->mouth_patch, rest->mouth_patch, FT__MW, FT__MH, 0, FT__MW,
                                  ju0, ju1, -8, 8, 0, NULL);
        /* patch units (FT__MUNIT iod) -> rest's corner distances */
        float open = (lo - up) * FT__MSTEP * FT__MUNIT / rest->mouth_width;
        for (j = jl0; j <= jl1; j++)
            for (i = 0; i < FT__MW; i++) {
                ml += rest->mouth_patch[j * FT__MW + i];
                cnt++;
            }
        ml /= cnt;
        for (j = jl0; j <= jl1; j++)
            for (i = 0; i < FT__MW; i++)
                vl += (rest->mouth_patch[j * FT__MW + i] - ml) *
                      (rest->mouth_patch[j * FT__MW + i] - ml);
        vl /= cnt;
        /* a poor lower-band match: its shift may be a false match (val
         * 0050: jumps to 0.45 with the truth at 0.1); the cavity bounds
         * it (fminf: the cavity alone where the shift is NAN). A poor
         * match that puts the lower band at or above the upper one (an
         * opening of 0 or less) is no located match either: a toon's
         * open mouth is drawn anew, and its lower band matched 2.6-3.5
         * rows UP on the widest frames (held-out lfpw_trainset_image_0318,
         * doc/bench-drive.md, drive6), which read -0.06 there; the cavity
         * alone then. */
        if (!(vl > 0.0) || el > FT__MQ * vl)
            return open > 0.0f ? fminf(open, ft__mouth_cavity(m, rest))
                               : ft__mouth_cavity(m, rest);
        return open;
    }
}

/* The brow's patch (ft_face_measure.brow_patch): centred on the eye's
 * corners' midpoint c, but turned with the eye line (the eye centres
 * el -> er) and scaled by the inter-ocular distance (unit FT__BUNIT iod, a
 * typical corner distance). The cascade pulls a closing eye's corners
 * together (by 10-20 % on toons), which scaled a patch framed by them and
 * read a closing eye as raised brows (doc/bench-drive.md, drive5). */
#define FT__BW FT_BROW_PATCH_W
#define FT__BH FT_BROW_PATCH_H
#define FT__BSTEP (1.8f / (FT__BH - 1))   /* patch units per row */
#define FT__BUNIT 0.4f   /* the patch's unit, iod: a typical corner distance */

static void ft__brow_patch(const ft_image *img, ft_point c, ft_point el, ft_point er, float *patch)
{
    ft__eye_frame_patch(img, c, el, er, FT__BUNIT, FT__BW, FT__BH, -1.8f, FT__BSTEP, patch);
}

float ft_face_brow_raise(const ft_face_measure *m, const ft_face_measure *rest, int eye)
{
    const float *r;
    double mean = 0.0, var = 0.0;
    float hb, sh;
    int k, n = FT__BW * FT__BH, jc, j0, j1;
    if (!m || !rest || eye < 0 || eye > 1 || !(rest->eye_width[eye] > 1e-3f))
        return NAN;
    r = rest->brow_patch[eye];
    for (k = 0; k < n; k++)
        mean += r[k];
    mean /= n;
    for (k = 0; k < n; k++)
        var += (r[k] - mean) * (r[k] - mean);
    if (!(var / n > 1.0))   /* flat or not measured */
        return NAN;
    /* the band about rest's brow height (patch units above the corners) */
    hb = rest->brow[eye] / FT__BUNIT;
    if (!isfinite(hb))
        return NAN;
    jc = (int)lrintf((1.8f - hb) / FT__BSTEP);
    j0 = jc - 9 < 0 ? 0 : jc - 9;
    j1 = jc + 9 > FT__BH - 1 ? FT__BH - 1 : jc + 9;
    if (j1 - j0 < 6)
        return NAN;
    sh = ft__band_shift(m->brow_patch[eye], r, FT__BW, FT__BH, 0, FT__BW, j0, j1, -14, 14, 0,
                        NULL);
    return -sh * FT__BSTEP * FT__BUNIT / rest->eye_width[eye];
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
    for (k = 0; k < 2; k++)
        ft__eye_patch(img, lm->pt[corner[k][0]], lm->pt[corner[k][1]], m->eye_patch[k]);
    {
        ft_point ec[2];
        ft_landmarks_eye_centres(lm, ec);
        ft__mouth_patch(img, lm->pt[48], lm->pt[54], ec[0], ec[1], m->mouth_patch);
        for (k = 0; k < 2; k++)
            ft__brow_patch(img, ft__mid(lm->pt[corner[k][0]], lm->pt[corner[k][1]]), ec[0], ec[1],
                           m->brow_patch[k]);
    }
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
    if (ft__image_check(img) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__fail_new(ft__face_measure_eyes_impl(img, lm, m), seq);
}
