/* Two readings of one motion weighed by how well they agree (mix.c). */
#ifndef FT_DRIVE_MIX_H
#define FT_DRIVE_MIX_H

/* Second moments about rest of a pair of readings x, y. */
typedef struct ft__agree {
    double xy, xx, yy;
} ft__agree;

/* Adds one frame's readings (skipped where either is not finite). */
void ft__agree_add(ft__agree *a, float x, float y);
/* x's weight against y's 1: their correlation about rest clamped to 0..1,
 * reached once y's sum of squares is `move`; 1 before any motion, the
 * plain mean. */
float ft__agree_weight(const ft__agree *a, double move);

/* Second moments about rest of two closing readings p, l and an
 * instrument z whose errors are their own. */
typedef struct ft__mix {
    double pp, ll, pl, pz, lz;
} ft__mix;

/* Adds one frame's readings (skipped where any is not finite). */
void ft__mix_add(ft__mix *a, float p, float l, float z);
/* The noise-weighted mean of p and l / s (s = l's scale against p), in p's
 * units: NAN where the moments do not allow it (p's sum of squares under
 * `move`, or p, l and z not all covarying positively); the weight of l
 * grows from 0 at `move` to its own at twice it. Each reading's noise is
 * at least `floor` of its power. */
float ft__mix_read(const ft__mix *a, float p, float l, double move, double floor);

#endif
