/* Where a band of rows of a patch has moved to (band_shift.c): the
 * measures of the lids (eye_lids.c), the lips and the brows (measure.c). */
#ifndef FT_DRIVE_BAND_SHIFT_H
#define FT_DRIVE_BAND_SHIFT_H

/* The vertical shift s in [s0, s1] (rows; at most 64 tried) whose rows
 * j + s of cur best match rows j0..j1 of rest over columns i0..i1 - 1, each
 * band's mean removed (rows of both patches `stride` floats apart, rows
 * outside 0..h - 1 left out), refined to a fraction by the parabola through
 * its neighbours' residuals. A best shift at an end of the range is that
 * end when end_ok, else NAN (no located match). *best_e (may be NULL): the
 * best shift's mean squared residual. */
float ft__band_shift(const float *cur, const float *rest, int stride, int h, int i0, int i1,
                     int j0, int j1, int s0, int s1, int end_ok, double *best_e);

#endif
