/* Two readings of one motion, weighed by their agreement.
 *
 * ft__agree: where one reading (the texture's) measures the motion directly
 * and another (a shape fit's points) may not follow it, the second's weight
 * is its correlation with the first.
 *
 * ft__mix: two readings p = f + e_p and l = s f + e_l of one factor f, with
 * an instrument z = t f + e_z whose error is neither's. Their second
 * moments about rest give s = E[l z] / E[p z], the factor's power in p's
 * units E[f f] = E[p l] E[p z] / E[l z], and so each reading's noise power
 * (E[p p] - E[f f], E[l l] - s^2 E[f f]); the best linear mix of p and
 * l / s weighs each by the inverse of its noise (the one-factor model of
 * the "three-cornered hat" of clock comparisons). */
#include <math.h>

#include "drive/mix.h"

void ft__agree_add(ft__agree *a, float x, float y)
{
    if (!isfinite(x) || !isfinite(y))
        return;
    a->xy += (double)x * y;
    a->xx += (double)x * x;
    a->yy += (double)y * y;
}

float ft__agree_weight(const ft__agree *a, double move)
{
    double r, f;
    if (!(a->xx > 0.0 && a->yy > 0.0 && move > 0.0))
        return 1.0f;
    r = a->xy / sqrt(a->xx * a->yy);
    r = r < 0.0 ? 0.0 : (r > 1.0 ? 1.0 : r);
    f = fmin(a->yy / move, 1.0);
    return (float)(1.0 + f * (r - 1.0));
}

void ft__mix_add(ft__mix *a, float p, float l, float z)
{
    if (!isfinite(p) || !isfinite(l) || !isfinite(z))
        return;
    a->pp += (double)p * p;
    a->ll += (double)l * l;
    a->pl += (double)p * l;
    a->pz += (double)p * z;
    a->lz += (double)l * z;
}

float ft__mix_read(const ft__mix *a, float p, float l, double move, double floor)
{
    double s, sig, np, nl, wp, wl;
    if (!isfinite(p) || !isfinite(l) || !(move > 0.0))
        return NAN;
    if (!(a->pp >= move && a->pl > 0.0 && a->pz > 0.0 && a->lz > 0.0))
        return NAN;
    s = a->lz / a->pz;
    sig = a->pl * a->pz / a->lz;
    np = fmax(a->pp - sig, floor * a->pp);
    nl = fmax(a->ll - s * s * sig, floor * a->ll);
    wp = 1.0 / np;
    wl = s * s / nl * fmin(a->pp / move - 1.0, 1.0);
    return (float)((wp * p + wl * l / s) / (wp + wl));
}
