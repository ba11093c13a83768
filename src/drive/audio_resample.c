/* Sample-rate conversion of a loaded sound (audio_rate.h): band-limited
 * interpolation with a Kaiser-windowed sinc, read from a table, one set of
 * weights per output phase when the two rates' ratio has few of them. */
#include <math.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "drive/audio_rate.h"

#define FT__RS_ZC 16        /* zero crossings each side */
#define FT__RS_RES 512      /* table entries per zero crossing */
#define FT__RS_BETA 8.0     /* Kaiser window: about -80 dB side lobes */
#define FT__RS_PI 3.14159265358979323846
#define FT__RS_PHASE_MAX ((uint64_t)1 << 20)  /* floats of per-phase weights */

static double ft__bessel_i0(double x)
{
    double s = 1.0, t = 1.0;
    int k;
    for (k = 1; k < 200; k++) {
        double q = x / (2.0 * k);
        t *= q * q;
        s += t;
        if (t < 1e-14 * s)
            break;
    }
    return s;
}

static uint64_t ft__gcd(uint64_t a, uint64_t b)
{
    while (b) {
        uint64_t t = a % b;
        a = b;
        b = t;
    }
    return a;
}

typedef struct {
    float tab[FT__RS_ZC * FT__RS_RES + 2];
    double two_f;           /* 2 x the cut-off, cycles per input sample */
} ft__rs_kernel;

/* The weight of an input sample u input samples from the output's time. */
static inline float ft__rs_weight(const ft__rs_kernel *kr, double u)
{
    double v = fabs(u) * kr->two_f * FT__RS_RES, fr;
    int i;
    if (v >= (double)(FT__RS_ZC * FT__RS_RES))
        return 0.0f;
    i = (int)v;
    fr = v - i;
    return (float)((kr->tab[i] + (kr->tab[i + 1] - kr->tab[i]) * fr) * kr->two_f);
}

ft_status ft__audio_resample(const float *in, size_t frames, int channels, int in_rate,
                             int out_rate, float **out, size_t *out_frames)
{
    ft__rs_kernel *kr;
    uint64_t g, M, L, nout, j;
    double f, half, i0b;
    int K, ntaps, k, c;
    size_t total;
    float *o, *phases = NULL, *w1 = NULL;
    if (out)
        *out = NULL;
    if (out_frames)
        *out_frames = 0;
    if (!in || !out || !out_frames || frames == 0 || channels < 1 || in_rate < 1 ||
        out_rate < 1)
        return FT_ERR_INVALID_ARG;
    g = ft__gcd((uint64_t)in_rate, (uint64_t)out_rate);
    M = (uint64_t)in_rate / g;
    L = (uint64_t)out_rate / g;
    /* frames x L fits: frames < 2^63 / 2^31 is far above any sound held in
     * memory, and the caller holds frames x channels floats */
    if ((uint64_t)frames > UINT64_MAX / 2 / L)
        return FT_ERR_INVALID_ARG;
    nout = ((uint64_t)frames * L + M / 2) / M;
    if (nout == 0)
        nout = 1;
    if (nout > SIZE_MAX || !ft__mul_size((size_t)nout, (size_t)channels, &total))
        return FT_ERR_NOMEM;
    f = 0.45 * (in_rate < out_rate ? in_rate : out_rate) / (double)in_rate;
    half = FT__RS_ZC / (2.0 * f);
    K = (int)ceil(half) + 1;
    ntaps = 2 * K;
    kr = ft__malloc(sizeof *kr);
    o = ft__alloc_array(total, sizeof *o);
    if (L * (uint64_t)ntaps <= FT__RS_PHASE_MAX)
        phases = ft__alloc_array((size_t)L * (size_t)ntaps, sizeof *phases);
    else
        w1 = ft__alloc_array((size_t)ntaps, sizeof *w1);
    if (!kr || !o || (!phases && !w1)) {
        ft__free(kr);
        ft__free(o);
        ft__free(phases);
        ft__free(w1);
        return FT_ERR_NOMEM;
    }
    kr->two_f = 2.0 * f;
    i0b = ft__bessel_i0(FT__RS_BETA);
    for (k = 0; k <= FT__RS_ZC * FT__RS_RES; k++) {
        double v = (double)k / FT__RS_RES, r = v / FT__RS_ZC;
        double sinc = k == 0 ? 1.0 : sin(FT__RS_PI * v) / (FT__RS_PI * v);
        double win = ft__bessel_i0(FT__RS_BETA * sqrt(fmax(0.0, 1.0 - r * r))) / i0b;
        kr->tab[k] = (float)(sinc * win);
    }
    kr->tab[FT__RS_ZC * FT__RS_RES + 1] = 0.0f;
    if (phases) {
        uint64_t p;
        for (p = 0; p < L; p++)
            for (k = 0; k < ntaps; k++)
                phases[p * (uint64_t)ntaps + (uint64_t)k] =
                    ft__rs_weight(kr, (double)(k - K + 1) - (double)p / (double)L);
    }
    /* output j sits at input position j M / L = n + p / L; its taps are
     * the inputs n - K + 1 .. n + K */
    for (j = 0; j < nout; j++) {
        uint64_t pos = j * M, n = pos / L, p = pos % L;
        const float *w;
        int k0 = 0, k1 = ntaps;
        float *dst = o + (size_t)j * (size_t)channels;
        if (phases) {
            w = phases + p * (uint64_t)ntaps;
        } else {
            double fr = (double)p / (double)L;
            for (k = 0; k < ntaps; k++)
                w1[k] = ft__rs_weight(kr, (double)(k - K + 1) - fr);
            w = w1;
        }
        /* the taps inside the sound (outside it is silence) */
        if (n + 1 < (uint64_t)K)
            k0 = (int)((uint64_t)K - 1 - n);
        if (n + (uint64_t)K >= (uint64_t)frames)
            k1 = (int)((uint64_t)frames + (uint64_t)K - 1 - n);
        if (k1 < k0)
            k1 = k0;
        for (c = 0; c < channels; c++) {
            const float *src = in + (size_t)(n + (uint64_t)k0 - (uint64_t)(K - 1)) *
                                        (size_t)channels + (size_t)c;
            float s = 0.0f;
            for (k = k0; k < k1; k++, src += channels)
                s += w[k] * *src;
            dst[c] = s;
        }
    }
    ft__free(kr);
    ft__free(phases);
    ft__free(w1);
    *out = o;
    *out_frames = (size_t)nout;
    return FT_OK;
}
