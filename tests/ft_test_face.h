/* A synthetic 68-point face for caricature tests (iBUG layout), made in
 * code: jaw arc, brows, nose, eyes and lips from a few shape parameters. */
#ifndef FT_TEST_FACE_H
#define FT_TEST_FACE_H

#include <math.h>

#include "facetoon/core.h"

typedef struct ft_test_face_params {
    float cx, cy;      /* face centre (between the eyes and the mouth) */
    float jaw_w, jaw_h; /* jaw half-width, depth below the centre */
    float eye_dx, eye_y, eye_w, eye_h;
    float brow_y;
    float mouth_y, mouth_w, mouth_h;
    float nose_len;
} ft_test_face_params;

static inline void ft_test_face_default(ft_test_face_params *p, float cx,
                                        float cy, float s)
{
    p->cx = cx;
    p->cy = cy;
    p->jaw_w = 0.50f * s;
    p->jaw_h = 0.62f * s;
    p->eye_dx = 0.20f * s;
    p->eye_y = -0.12f * s;
    p->eye_w = 0.10f * s;
    p->eye_h = 0.035f * s;
    p->brow_y = -0.24f * s;
    p->mouth_y = 0.30f * s;
    p->mouth_w = 0.18f * s;
    p->mouth_h = 0.06f * s;
    p->nose_len = 0.28f * s;
}

static inline void ft_test_face(const ft_test_face_params *p, ft_landmarks *lm)
{
    const float PI = 3.14159265f;
    int i, e;
    /* jaw 0-16: from the left temple (at eye height) round the chin */
    for (i = 0; i <= 16; i++) {
        float t = PI - (float)i * PI / 16.0f;
        lm->pt[i].x = p->cx + p->jaw_w * cosf(t);
        lm->pt[i].y = p->cy + p->eye_y + (p->jaw_h - p->eye_y) * sinf(t);
    }
    /* brows 17-21 (image left), 22-26 */
    for (i = 0; i < 5; i++) {
        float f = (float)i / 4.0f, arch = 0.04f * p->jaw_w * sinf(f * PI);
        lm->pt[17 + i].x = p->cx - p->eye_dx - p->eye_w * 1.3f + f * p->eye_w * 2.4f;
        lm->pt[17 + i].y = p->cy + p->brow_y - arch;
        lm->pt[26 - i].x = p->cx + p->eye_dx + p->eye_w * 1.3f - f * p->eye_w * 2.4f;
        lm->pt[26 - i].y = p->cy + p->brow_y - arch;
    }
    /* nose bridge 27-30, nostrils 31-35 */
    for (i = 0; i < 4; i++) {
        lm->pt[27 + i].x = p->cx;
        lm->pt[27 + i].y = p->cy + p->eye_y + (float)i / 3.0f * p->nose_len * 0.8f;
    }
    for (i = 0; i < 5; i++) {
        lm->pt[31 + i].x = p->cx + ((float)i - 2.0f) * p->eye_w * 0.35f;
        lm->pt[31 + i].y = p->cy + p->eye_y + p->nose_len * (0.95f - 0.05f * (i == 2));
    }
    /* eyes 36-41 and 42-47: corner, two upper, corner, two lower */
    for (e = 0; e < 2; e++) {
        float ex = p->cx + (e ? p->eye_dx : -p->eye_dx), ey = p->cy + p->eye_y;
        for (i = 0; i < 6; i++) {
            float t = PI - (float)i * PI / 3.0f;
            lm->pt[36 + 6 * e + i].x = ex + p->eye_w * cosf(t);
            lm->pt[36 + 6 * e + i].y = ey - p->eye_h * sinf(t);
        }
    }
    /* outer lip 48-59, inner lip 60-67 */
    for (i = 0; i < 12; i++) {
        float t = PI - (float)i * PI / 6.0f;
        lm->pt[48 + i].x = p->cx + p->mouth_w * cosf(t);
        lm->pt[48 + i].y = p->cy + p->mouth_y - p->mouth_h * sinf(t);
    }
    for (i = 0; i < 8; i++) {
        float t = PI - (float)i * PI / 4.0f;
        lm->pt[60 + i].x = p->cx + 0.8f * p->mouth_w * cosf(t);
        lm->pt[60 + i].y = p->cy + p->mouth_y - 0.25f * p->mouth_h * sinf(t);
    }
}

#endif
