/* The One-Euro filter (Casiez, Roussel & Vogel, "1 Euro Filter: A Simple
 * Speed-based Low-pass Filter for Noisy Input in Interactive Systems",
 * CHI 2012): an exponential smoother whose cutoff is
 * min_cutoff + beta |dx/dt|, dx/dt itself low-passed at d_cutoff. */
#include <math.h>

#include "facetoon/driver.h"

void ft_one_euro_init(ft_one_euro *f, float min_cutoff, float beta,
                      float d_cutoff)
{
    if (!f)
        return;
    f->min_cutoff = min_cutoff;
    f->beta = beta;
    f->d_cutoff = d_cutoff;
    ft_one_euro_reset(f);
}

void ft_one_euro_reset(ft_one_euro *f)
{
    if (!f)
        return;
    f->x = 0.0f;
    f->dx = 0.0f;
    f->started = 0;
}

/* Smoothing factor of an exponential filter at cutoff fc for step dt. */
static float ft__alpha(float fc, float dt)
{
    float tau = 1.0f / (2.0f * 3.14159265f * fc);
    return 1.0f / (1.0f + tau / dt);
}

float ft_one_euro_filter(ft_one_euro *f, float x, float dt)
{
    float dx, fc;
    if (!f)
        return x;
    if (!isfinite(x))
        return f->started ? f->x : x;
    if (!f->started || !(dt > 0.0f) || !(f->min_cutoff > 0.0f)) {
        if (f->started && dt > 0.0f)
            f->dx = (x - f->x) / dt;
        f->x = x;
        f->started = 1;
        return x;
    }
    dx = (x - f->x) / dt;
    f->dx += ft__alpha(f->d_cutoff, dt) * (dx - f->dx);
    fc = f->min_cutoff + f->beta * fabsf(f->dx);
    f->x += ft__alpha(fc, dt) * (x - f->x);
    return f->x;
}
