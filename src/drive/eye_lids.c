/* The eye's opening from where its lids are: the upper lid's band (its
 * lash line and the skin just above) and the lower lid's band found again
 * in the frame's eye patch. The appearance reading (ft_face_eye_openness)
 * follows the lids smoothly but by an amount that differs by performer
 * (0.07-0.99 per unit of true opening on the held-out training drivers);
 * the lids' shifts read 0.46-0.98 (doc/bench-drive.md, drive7), and the
 * driver scales the appearance by them (driver.c, ft__eye_gain). */
#include <math.h>

#include "drive/band_shift.h"
#include "drive/eye_lids.h"

/* the eye patch's window (as ft_face_eye_openness): FT__EW x FT__EH cells
 * from (1, 1) of the patch; row j lies at (j / (FT__EH - 1) - 0.5) 1.2
 * corner distances below the corner line */
#define FT__EM 1
#define FT__EW (FT_EYE_PATCH_W - 2 * FT__EM)
#define FT__EH (FT_EYE_PATCH_H - 2 * FT__EM)

/* the bands: the upper lid's row and FT__UP rows above to FT__UDN below;
 * the lower lid's row and FT__LUP above to FT__LDN below; the aperture's
 * middle columns (the corners lie at +-0.357 of the window's width) */
#define FT__UP 3
#define FT__UDN 1
#define FT__LUP 1
#define FT__LDN 3
#define FT__C0 5
#define FT__C1 (FT__EW - 5)

static float ft__row(float h, float w)
{
    return 0.5f * (FT__EH - 1) - h / (1.2f * w) * (FT__EH - 1);
}

float ft__eye_lids_open(const ft_face_measure *m, const ft_face_measure *rest, int eye)
{
    const int W = FT_EYE_PATCH_W;
    const float *r, *p;
    float lu, ll, su, sl;
    double v = 0.0;
    int ju, jl, span, i;
    if (!m || !rest || eye < 0 || eye > 1 || !(rest->eye_width[eye] > 1e-3f))
        return NAN;
    r = rest->eye_patch[eye] + FT__EM * W + FT__EM;
    p = m->eye_patch[eye] + FT__EM * W + FT__EM;
    for (i = 0; i < FT_EYE_PATCH_W * FT_EYE_PATCH_H; i++)
        v += (double)rest->eye_patch[eye][i] * rest->eye_patch[eye][i];
    if (!(v > 1.0 * FT_EYE_PATCH_W * FT_EYE_PATCH_H))   /* flat or not measured */
        return NAN;
    lu = ft__row(rest->eye_upper[eye], rest->eye_width[eye]);
    ll = ft__row(-rest->eye_lower[eye], rest->eye_width[eye]);
    ju = (int)floorf(lu);
    jl = (int)ceilf(ll);
    if (!(ll - lu >= 1.0f) || ju - FT__UP < 0 || jl + FT__LDN > FT__EH - 1)
        return NAN;
    span = (int)ceilf(ll - lu) + 2;
    su = ft__band_shift(p, r, W, FT__EH, FT__C0, FT__C1, ju - FT__UP, ju + FT__UDN, -3, span, 1,
                        NULL);
    sl = ft__band_shift(p, r, W, FT__EH, FT__C0, FT__C1, jl - FT__LUP, jl + FT__LDN, -span, 3, 1,
                        NULL);
    return 1.0f - (su - sl) / (ll - lu);
}
