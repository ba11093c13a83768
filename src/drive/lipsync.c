/* Lip-sync from a voice: speech-band loudness envelope -> jaw opening,
 * formant-band balance -> mouth shape. Band filters are RBJ biquads
 * (Bristow-Johnson, "Cookbook formulae for audio EQ biquad filter
 * coefficients"). */
#include <math.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "facetoon/driver.h"

typedef struct {
    float b0, b1, b2, a1, a2;
    float z1, z2;
} ft__biquad;

static void ft__bq_design(ft__biquad *q, int highpass, int bandpass, float f0,
                          float Q, float fs)
{
    float w = 2.0f * 3.14159265f * f0 / fs, cw = cosf(w), sw = sinf(w);
    float alpha = sw / (2.0f * Q), a0 = 1.0f + alpha;
    if (bandpass) {         /* constant 0 dB peak gain */
        q->b0 = alpha / a0;
        q->b1 = 0.0f;
        q->b2 = -alpha / a0;
    } else if (highpass) {
        q->b0 = (1.0f + cw) * 0.5f / a0;
        q->b1 = -(1.0f + cw) / a0;
        q->b2 = q->b0;
    } else {
        q->b0 = (1.0f - cw) * 0.5f / a0;
        q->b1 = (1.0f - cw) / a0;
        q->b2 = q->b0;
    }
    q->a1 = -2.0f * cw / a0;
    q->a2 = (1.0f - alpha) / a0;
    q->z1 = q->z2 = 0.0f;
}

static inline float ft__bq(ft__biquad *q, float x)
{
    /* transposed direct form II */
    float y = q->b0 * x + q->z1;
    q->z1 = q->b1 * x - q->a1 * y + q->z2;
    q->z2 = q->b2 * x - q->a2 * y;
    return y;
}

enum { FT__B_LOW, FT__B_F1, FT__B_F2, FT__NB };

struct ft_lipsync {
    ft_lipsync_opts o;
    int rate;
    double fps;
    ft__biquad speech[4];       /* HP 300 x2, LP 3400 x2 */
    ft__biquad band[FT__NB][2]; /* two cascaded band-passes per band */
    float env;                  /* speech-band power of the last sample */
    double acc_env, acc_b[FT__NB], acc_s;
    long in_frame;              /* samples in the current frame */
    long long done;             /* samples consumed */
    long long frame_end;        /* sample index ending the current frame */
    long frame_no;
    float peak_db;
    float open_prev;
    /* finished frames not yet read */
    ft_rig_params *q;
    float *qenv;
    size_t qn, qcap, qhead;
};

void ft_lipsync_opts_init(ft_lipsync_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->gain = 1.0f;
    o->max_open = 0.22f;
    o->floor_db = 32.0f;
}

static ft_status ft__lipsync_create_impl(int sample_rate, float fps, const ft_lipsync_opts *opts,
                            ft_lipsync **out)
{
    ft_lipsync_opts def;
    ft_lipsync *ls;
    float fs = (float)sample_rate, lp;
    int i;
    static const float fc[FT__NB] = {300.0f, 800.0f, 2100.0f};
    static const float Q[FT__NB] = {1.2f, 1.1f, 1.3f};
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!opts) {
        ft_lipsync_opts_init(&def);
        opts = &def;
    }
    if (sample_rate < 4000 || sample_rate > 192000 || !(fps >= 1.0f && fps <= 120.0f) ||
        !(opts->gain >= 0.0f && opts->gain <= 4.0f) ||
        !(opts->max_open > 0.0f && opts->max_open <= 1.0f) ||
        !(opts->floor_db >= 6.0f && opts->floor_db <= 90.0f))
        return FT_ERR_INVALID_ARG;
    ls = ft__calloc(1, sizeof *ls);
    if (!ls)
        return FT_ERR_NOMEM;
    ls->o = *opts;
    ls->rate = sample_rate;
    ls->fps = fps;
    lp = fminf(3400.0f, 0.45f * fs);
    ft__bq_design(&ls->speech[0], 1, 0, 300.0f, 0.707f, fs);
    ft__bq_design(&ls->speech[1], 1, 0, 300.0f, 0.707f, fs);
    ft__bq_design(&ls->speech[2], 0, 0, lp, 0.707f, fs);
    ft__bq_design(&ls->speech[3], 0, 0, lp, 0.707f, fs);
    for (i = 0; i < FT__NB; i++) {
        float f = fminf(fc[i], 0.4f * fs);
        ft__bq_design(&ls->band[i][0], 0, 1, f, Q[i], fs);
        ft__bq_design(&ls->band[i][1], 0, 1, f, Q[i], fs);
    }
    ls->peak_db = -30.0f;
    ls->frame_end = (long long)llround((double)sample_rate / ls->fps);
    *out = ls;
    return FT_OK;
}

ft_status ft_lipsync_create(int sample_rate, float fps, const ft_lipsync_opts *opts,
                            ft_lipsync **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__lipsync_create_impl(sample_rate, fps, opts, out), seq);
}

void ft_lipsync_destroy(ft_lipsync *ls)
{
    if (!ls)
        return;
    ft__free(ls->q);
    ft__free(ls->qenv);
    ft__free(ls);
}

static ft_status ft__emit(ft_lipsync *ls)
{
    ft_rig_params p;
    double n = ls->in_frame > 0 ? (double)ls->in_frame : 1.0;
    float e = (float)(ls->acc_env / n), bl = (float)(ls->acc_b[FT__B_LOW] / n);
    float b1 = (float)(ls->acc_b[FT__B_F1] / n), b2 = (float)(ls->acc_b[FT__B_F2] / n);
    float db = 10.0f * log10f(e + 1e-12f), lvl, open, spread, f1share, bsum;
    float dt = (float)(1.0 / ls->fps);

    /* Amplitude against a peak that decays by 2 dB a second (never below
     * -40 dBFS: a quiet room is not speech); silence below peak - floor. */
    ls->peak_db = fmaxf(fmaxf(db, ls->peak_db - 2.0f * dt), -40.0f);
    {
        float a = powf(10.0f, (db - ls->peak_db) / 20.0f);
        float a0 = powf(10.0f, -ls->o.floor_db / 20.0f);
        lvl = ft__clampf((a - a0) / (1.0f - a0), 0.0f, 1.0f);
    }
    bsum = bl + b1 + b2 + 1e-12f;
    f1share = b1 / bsum;
    spread = (b2 + 0.3f * b1 - bl) / bsum;      /* -1 rounded .. +1 spread */
    open = ls->o.max_open * ls->o.gain * lvl * (0.75f + 0.6f * f1share);
    ft_rig_params_neutral(&p);
    p.mouth_open = open;
    p.mouth_width = ft__clampf(0.35f * spread * lvl * ls->o.gain, -0.35f, 0.3f);
    p.upper_lip = 0.05f * lvl * f1share;
    p.teeth = open > 0.03f ? 0.6f : 0.0f;
    ls->open_prev = open;
    if (ls->qn == ls->qcap) {
        size_t nc = ls->qcap ? ls->qcap * 2 : 64;
        ft_rig_params *nq = ft__realloc(ls->q, nc * sizeof *nq);
        float *ne;
        if (!nq)
            return FT_ERR_NOMEM;
        ls->q = nq;
        ne = ft__realloc(ls->qenv, nc * sizeof *ne);
        if (!ne)
            return FT_ERR_NOMEM;
        ls->qenv = ne;
        ls->qcap = nc;
    }
    ls->q[ls->qn] = p;
    ls->qenv[ls->qn] = lvl;
    ls->qn++;
    ls->acc_env = ls->acc_s = 0.0;
    memset(ls->acc_b, 0, sizeof ls->acc_b);
    ls->in_frame = 0;
    ls->frame_no++;
    ls->frame_end = (long long)llround((double)(ls->frame_no + 1) * ls->rate / ls->fps);
    return FT_OK;
}

static ft_status ft__lipsync_feed_impl(ft_lipsync *ls, const float *samples, size_t n)
{
    size_t i;
    int k;
    if (!ls || (!samples && n))
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < n; i++) {
        float x = samples[i], s = x, p;
        if (!isfinite(x))
            x = s = 0.0f;
        for (k = 0; k < 4; k++)
            s = ft__bq(&ls->speech[k], s);
        p = s * s;
        /* the frame's mean power is the envelope at the frame rate (a
         * sample-rate follower would smear closures over several frames) */
        ls->env = p;
        ls->acc_env += p;
        for (k = 0; k < FT__NB; k++) {
            float b = ft__bq(&ls->band[k][1], ft__bq(&ls->band[k][0], x));
            ls->acc_b[k] += b * b;
        }
        ls->in_frame++;
        ls->done++;
        if (ls->done >= ls->frame_end) {
            ft_status st = ft__emit(ls);
            if (st != FT_OK)
                return st;
        }
    }
    return FT_OK;
}

ft_status ft_lipsync_feed(ft_lipsync *ls, const float *samples, size_t n)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__lipsync_feed_impl(ls, samples, n), seq);
}

void ft_lipsync_flush(ft_lipsync *ls)
{
    if (ls && ls->in_frame > 0)
        (void)ft__emit(ls);
}

int ft_lipsync_next(ft_lipsync *ls, ft_rig_params *out, float *envelope)
{
    if (!ls || ls->qhead >= ls->qn)
        return 0;
    if (out)
        *out = ls->q[ls->qhead];
    if (envelope)
        *envelope = ls->qenv[ls->qhead];
    ls->qhead++;
    if (ls->qhead == ls->qn)
        ls->qhead = ls->qn = 0;
    return 1;
}
