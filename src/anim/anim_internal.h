/* Private helpers of the anim module. */
#ifndef FT_ANIM_INTERNAL_H
#define FT_ANIM_INTERNAL_H

#include <math.h>

#include "facetoon/rig.h"
#include "facetoon/expr.h"
#include "facetoon/landmarks.h"
#include "../core/ft_internal.h"

/* Local frame of an organ: origin o, axis (ux, uy), up = (uy, -ux). */
static inline void ft__to_frame(float ox, float oy, float ux, float uy,
                                float px, float py, float *x, float *y)
{
    float dx = px - ox, dy = py - oy;
    *x = dx * ux + dy * uy;
    *y = dx * uy - dy * ux;
}

static inline void ft__from_frame(float ox, float oy, float ux, float uy,
                                  float x, float y, float *px, float *py)
{
    *px = ox + x * ux + y * uy;
    *py = oy + x * uy - y * ux;
}

/* max and min without fmaxf's NaN rules, which keep it a library call;
 * the fields never see a NaN (every input is checked finite) */
static inline float ft__maxf(float a, float b)
{
    return a > b ? a : b;
}

static inline float ft__minf(float a, float b)
{
    return a < b ? a : b;
}

static inline float ft__smooth01(float t)
{
    if (t <= 0.0f)
        return 0.0f;
    if (t >= 1.0f)
        return 1.0f;
    return t * t * (3.0f - 2.0f * t);
}

/* Describes NAME (as written, naming expression E) met a second time in
 * one mix: "happiness is given twice", "'happy' is happiness again". */
void ft__expr_twice_detail(char *detail, size_t cap, const char *name, int e);

#endif
