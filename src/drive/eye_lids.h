/* The eye's opening from its lids' positions (eye_lids.c). */
#ifndef FT_DRIVE_EYE_LIDS_H
#define FT_DRIVE_EYE_LIDS_H

#include "facetoon/driver.h"

/* Eye `eye` (0 image-left, 1) of m against rest: 1 - (the upper lid's
 * shift down + the lower lid's shift up) / rest's lid distance, each shift
 * the one that best matches a band of rest's eye patch across that lid
 * (ft_face_measure.eye_patch, rows of the corner frame) with m's; 1 at
 * rest, 0 where the lids meet, below 0 where they pass each other. NAN when
 * rest has no lids to match (no patch, lids under a row apart). */
float ft__eye_lids_open(const ft_face_measure *m, const ft_face_measure *rest, int eye);

#endif
