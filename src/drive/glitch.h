/* The driver's check of a fit that jumps (glitch.c). */
#ifndef FT_DRIVE_GLITCH_H
#define FT_DRIVE_GLITCH_H

#include "facetoon/core.h"

/* RMS residual of the eye corners and the nose (27-35, 36, 39, 42, 45) of a,
 * similarity-aligned onto b's, over b's inter-ocular distance (36-45):
 * near 0 for any head motion in the image plane and any expression; INFINITY
 * for degenerate shapes. */
float ft__drive_rigid_change(const ft_landmarks *a, const ft_landmarks *b);

#endif
