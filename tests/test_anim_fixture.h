/* The synthetic face of the anim tests: ellipses and hand-made 68 points,
 * made in code at any scale (shared by test_anim.c and test_anim_cli.c). */
#ifndef FT_TEST_ANIM_FIXTURE_H
#define FT_TEST_ANIM_FIXTURE_H

#include "ft_test.h"

/* ------------------------------------------------------------------ */
/* Fixture                                                             */
/* ------------------------------------------------------------------ */

/* 68 points of a frontal face centred in a size x size image; the face
 * spans about 0.6 * size. */
static inline void fx_points(int size, ft_landmarks *lm)
{
    const float s = (float)size / 128.0f, cx = 64.0f * s + 0.5f * (s - 1.0f),
                cy = 64.0f * s + 0.5f * (s - 1.0f);
    static const float brow[10][2] = {
        {-30, -22}, {-25, -26}, {-19, -27}, {-13, -26}, {-8, -24},
        {8, -24},   {13, -26},  {19, -27},  {25, -26},  {30, -22}};
    /* eye: corners at +-10 around (+-20, -14), lids at +-4.5 */
    static const float eye[6][2] = {{-10, 0}, {-4, -4.5f}, {4, -4.5f},
                                    {10, 0},  {4, 4.5f},   {-4, 4.5f}};
    int i;
    for (i = 0; i <= 16; i++) {             /* jaw: lower half ellipse */
        float t = 3.14159265f * (float)i / 16.0f;
        lm->pt[i].x = cx + s * (-38.0f * cosf(t));
        lm->pt[i].y = cy + s * (-12.0f + 58.0f * sinf(t));
    }
    for (i = 0; i < 10; i++) {
        lm->pt[17 + i].x = cx + s * brow[i][0];
        lm->pt[17 + i].y = cy + s * brow[i][1];
    }
    for (i = 0; i < 4; i++) {               /* nose bridge */
        lm->pt[27 + i].x = cx;
        lm->pt[27 + i].y = cy + s * (-14.0f + 5.0f * (float)i);
    }
    for (i = 0; i < 5; i++) {               /* nostrils */
        lm->pt[31 + i].x = cx + s * (-8.0f + 4.0f * (float)i);
        lm->pt[31 + i].y = cy + s * (i == 2 ? 10.0f : 9.0f);
    }
    for (i = 0; i < 6; i++) {
        lm->pt[36 + i].x = cx + s * (-20.0f + eye[i][0]);
        lm->pt[36 + i].y = cy + s * (-14.0f + eye[i][1]);
        lm->pt[42 + i].x = cx + s * (20.0f + eye[i][0]);
        lm->pt[42 + i].y = cy + s * (-14.0f + eye[i][1]);
    }
    for (i = 0; i < 12; i++) {              /* outer lip: ellipse 20 x 6 */
        float t = 3.14159265f * (float)i / 6.0f;
        lm->pt[48 + i].x = cx + s * (-20.0f * cosf(t));
        lm->pt[48 + i].y = cy + s * (24.0f - 6.0f * sinf(t));
    }
    for (i = 0; i < 8; i++) {               /* inner lip: 16 x 1.5 */
        float t = 3.14159265f * (float)i / 4.0f;
        lm->pt[60 + i].x = cx + s * (-16.0f * cosf(t));
        lm->pt[60 + i].y = cy + s * (24.0f - 1.5f * sinf(t));
    }
}

static inline int fx_in_ellipse(float x, float y, float cx, float cy, float a, float b)
{
    float u = (x - cx) / a, v = (y - cy) / b;
    return u * u + v * v <= 1.0f;
}

/* Image of the fixture: skin, white eyes with dark irises, dark brows,
 * red lips, a textured background (so any change shows). */
static inline ft_image *fx_image(int size, int channels)
{
    const float s = (float)size / 128.0f, cx = 64.0f * s + 0.5f * (s - 1.0f),
                cy = 64.0f * s + 0.5f * (s - 1.0f);
    ft_image *im = NULL;
    int x, y, c, k;
    if (ft_image_create(size, size, channels, &im) != FT_OK)
        return NULL;
    for (y = 0; y < size; y++)
        for (x = 0; x < size; x++) {
            float fx = (float)x, fy = (float)y;
            uint8_t px[4] = {(uint8_t)(40 + (x * 7 + y * 3) % 50),
                             (uint8_t)(90 + (x * 5) % 40), (uint8_t)(150 + (y * 3) % 60),
                             255};
            if (fx_in_ellipse(fx, fy, cx, cy - 2 * s, 40 * s, 56 * s)) {
                px[0] = (uint8_t)(205 + (x + y) % 7);
                px[1] = (uint8_t)(160 + (x * 3) % 5);
                px[2] = 140;
            }
            for (k = -1; k <= 1; k += 2) {
                float ex = cx + k * 20 * s, ey = cy - 14 * s;
                float t = (fx - ex) / (10 * s);
                if (fabsf(t) < 1.0f && fabsf(fy - ey) <= 4.5f * s * (1.0f - t * t)) {
                    px[0] = px[1] = px[2] = 245;
                    if (fx_in_ellipse(fx, fy, ex, ey, 4 * s, 4 * s)) {
                        px[0] = 40;
                        px[1] = 30;
                        px[2] = 20;
                    }
                }
                if (fx_in_ellipse(fx, fy, cx + k * 19 * s, cy - 25 * s, 12 * s, 2 * s)) {
                    px[0] = 70;
                    px[1] = 50;
                    px[2] = 40;
                }
            }
            if (fx_in_ellipse(fx, fy, cx, cy + 24 * s, 20 * s, 6 * s)) {
                px[0] = 190;
                px[1] = 70;
                px[2] = 80;
                if (fabsf(fy - (cy + 24 * s)) < 0.8f * s) {
                    px[0] = 90;
                    px[1] = 30;
                    px[2] = 35;
                }
            }
            if (channels == 1) {
                ft_image_px(im, x, y)[0] = (uint8_t)((px[0] + px[1] + px[2]) / 3);
            } else {
                for (c = 0; c < channels; c++)
                    ft_image_px(im, x, y)[c] = px[c];
            }
        }
    return im;
}

#endif
