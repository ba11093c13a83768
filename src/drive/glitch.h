/* The driver's check of a fit that jumps (glitch.c). */
#ifndef FT_DRIVE_GLITCH_H
#define FT_DRIVE_GLITCH_H

#include "facetoon/core.h"

/* The similarity x -> (bx, by) + [p -q; q p] (x - (ax, ay)) that best
 * takes (least squares) the eye corners and the nose (27-35, 36, 39, 42,
 * 45) of one shape onto another's: (ax, ay), (bx, by) their centroids. */
typedef struct ft__rigid_sim {
    double ax, ay, bx, by, p, q;
} ft__rigid_sim;

/* s := the similarity of a's eye corners and nose onto b's; 0 (s's p, q
 * zero) when a's points coincide, else 1. */
int ft__drive_rigid_sim(const ft_landmarks *a, const ft_landmarks *b, ft__rigid_sim *s);

/* RMS residual of the eye corners and the nose of a, similarity-aligned
 * onto b's (ft__drive_rigid_sim), over b's inter-ocular distance (36-45):
 * near 0 for any head motion in the image plane and any expression;
 * INFINITY for degenerate shapes. */
float ft__drive_rigid_change(const ft_landmarks *a, const ft_landmarks *b);

#endif
