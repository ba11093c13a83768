/* The vertical shift of a band of rows between two patches: a search of
 * every whole-row shift by the mean squared difference of the mean-removed
 * bands, refined by a parabola. */
#include <math.h>

#include "drive/band_shift.h"

float ft__band_shift(const float *cur, const float *rest, int stride, int h, int i0, int i1,
                     int j0, int j1, int s0, int s1, int end_ok, double *best_e)
{
    double e[64], best = -1.0;
    int s, j, i, n = 0, bs = s0, k;
    for (s = s0; s <= s1 && n < 64; s++) {
        double m1 = 0.0, m2 = 0.0, sse = 0.0;
        int cnt = 0;
        for (j = j0; j <= j1; j++) {
            if (j + s < 0 || j + s >= h)
                continue;
            for (i = i0; i < i1; i++) {
                m1 += cur[(j + s) * stride + i];
                m2 += rest[j * stride + i];
                cnt++;
            }
        }
        if (cnt == 0) {
            e[n++] = 1e30;
            continue;
        }
        m1 /= cnt;
        m2 /= cnt;
        for (j = j0; j <= j1; j++) {
            if (j + s < 0 || j + s >= h)
                continue;
            for (i = i0; i < i1; i++) {
                double d = (cur[(j + s) * stride + i] - m1) - (rest[j * stride + i] - m2);
                sse += d * d;
            }
        }
        e[n] = sse / cnt;
        if (best < 0.0 || e[n] < best) {
            best = e[n];
            bs = s;
        }
        n++;
    }
    k = bs - s0;
    if (best_e)
        *best_e = best;
    if (k > 0 && k < n - 1) {
        double a = e[k - 1], b = e[k], c = e[k + 1], den = a - 2.0 * b + c;
        if (den > 0.0)
            return (float)bs + (float)(0.5 * (a - c) / den);
    }
    return end_ok ? (float)bs : NAN;
}
