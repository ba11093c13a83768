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

/* The driver's `move` (driver.c, ft__eye_mix): the appearance's sum of
 * squared closings from which the eye is read as the mix, about 3 frames
 * of a 0.2 closing. It was 0.5 (about 12): an appearance that sees the
 * closing compressed (held-out driver helen_trainset_1124465440_1: 0.09-0.12
 * per unit of closing) reached it in one eye only at frame 195 of 200
 * (the fifth closure), and until then that eye of the portrait stayed
 * nearly open while the other closed (a wink; the driver's eyes r against
 * the timeline 0.891 -> 0.938 with 0.125, reached at frame 26, in the
 * first closure; doc/bench-drive.md, drive9). */
#define FT__MIX_MOVE 0.125

#endif
