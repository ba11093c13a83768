/* The synthesised mouth cavity painted into the opened gap. */
#include <math.h>
#include <string.h>

#include "anim_internal.h"
#include "render_internal.h"

/* ------------------------------------------------------------------ */
/* Mouth cavity                                                        */
/* ------------------------------------------------------------------ */

/* Coverage: 3x3 box of the cavity flags (soft, anti-aliased edges). */
void ft__cavity_alpha(ft_animator *an)
{
    const ft_map *m = an->map;
    int rw = m->roi_x1 - m->roi_x0, x, y;
    int bx0, by0, bx1, by1;
    if (an->cx1 <= an->cx0 || !an->cav)
        return;
    bx0 = ft__clampi(an->cx0 - 1, m->roi_x0, m->roi_x1);
    by0 = ft__clampi(an->cy0 - 1, m->roi_y0, m->roi_y1);
    bx1 = ft__clampi(an->cx1 + 1, m->roi_x0, m->roi_x1);
    by1 = ft__clampi(an->cy1 + 1, m->roi_y0, m->roi_y1);
    for (y = by0; y < by1; y++)
        for (x = bx0; x < bx1; x++) {
            int s = 0, k = 0, dx, dy;
            for (dy = -1; dy <= 1; dy++)
                for (dx = -1; dx <= 1; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < m->roi_x0 || yy < m->roi_y0 || xx >= m->roi_x1 ||
                        yy >= m->roi_y1)
                        continue;
                    s += an->cav[(size_t)(yy - m->roi_y0) * rw + (xx - m->roi_x0)];
                    k++;
                }
            an->alpha[(size_t)(y - m->roi_y0) * rw + (x - m->roi_x0)] =
                k ? (float)s / (float)k : 0.0f;
        }
}

void ft__paint_cavity(ft_animator *an, ft_image *dst)
{
    const ft_map *m = an->map;
    const ft_mouth_rig *mr = &an->rig.mouth;
    int rw = m->roi_x1 - m->roi_x0, x, y, c, ch = dst->channels;
    int bx0, by0, bx1, by1;
    float teeth = an->fr.teeth, half;
    if (an->cx1 <= an->cx0 || !an->cav)
        return;
    bx0 = ft__clampi(an->cx0 - 1, m->roi_x0, m->roi_x1);
    by0 = ft__clampi(an->cy0 - 1, m->roi_y0, m->roi_y1);
    bx1 = ft__clampi(an->cx1 + 1, m->roi_x0, m->roi_x1);
    by1 = ft__clampi(an->cy1 + 1, m->roi_y0, m->roi_y1);
    half = ft__maxf(1.0f, mr->m);
    for (x = bx0; x < bx1; x++) {
        int top = -1, bot = -1;
        float xn, fy, fx, hgt;
        for (y = an->cy0; y < an->cy1; y++)
            if (an->cav[(size_t)(y - m->roi_y0) * rw + (x - m->roi_x0)]) {
                if (top < 0)
                    top = y;
                bot = y;
            }
        if (top < 0) {
            /* Edge column: take the neighbour's extent. */
            int xx = x < an->cx0 ? an->cx0 : an->cx1 - 1;
            for (y = an->cy0; y < an->cy1; y++)
                if (an->cav[(size_t)(y - m->roi_y0) * rw + (xx - m->roi_x0)]) {
                    if (top < 0)
                        top = y;
                    bot = y;
                }
            if (top < 0)
                continue;
        }
        fx = (float)x;
        {
            float lx, ly;
            ft__to_frame(mr->center.x, mr->center.y, mr->ux, mr->uy, fx,
                         0.5f * (float)(top + bot), &lx, &ly);
            xn = lx / (half * (1.0f + 0.5f * ft__maxf(0.0f, 0.0f)));
        }
        hgt = (float)(bot - top + 1);
        for (y = by0; y < by1; y++) {
            float al = an->alpha[(size_t)(y - m->roi_y0) * rw + (x - m->roi_x0)];
            float col[3], t, r2, dark, tw;
            uint8_t *d;
            if (al <= 0.0f)
                continue;
            fy = ((float)y - (float)top + 0.5f) / hgt;   /* 0 top .. 1 bottom */
            r2 = xn * xn + (2.0f * fy - 1.0f) * (2.0f * fy - 1.0f);
            dark = ft__clampf(1.0f - r2, 0.0f, 1.0f);
            /* Dark red throat, darker at the centre. */
            col[0] = 105.0f - 70.0f * dark;
            col[1] = 30.0f - 22.0f * dark;
            col[2] = 38.0f - 26.0f * dark;
            /* Tongue: a soft rounded shape in the lower part. */
            t = ft__smooth01((fy - 0.55f) / 0.25f) *
                ft__clampf(1.0f - xn * xn / 0.5f, 0.0f, 1.0f) * 0.75f;
            col[0] += (180.0f - col[0]) * t;
            col[1] += (80.0f - col[1]) * t;
            col[2] += (88.0f - col[2]) * t;
            /* Teeth band under the upper lip, with faint gaps. */
            if (teeth > 0.0f && hgt >= 3.0f) {
                float band = 0.32f, edge = 1.0f / hgt;
                tw = teeth * (1.0f - ft__smooth01((fy - band) / ft__maxf(edge, 0.06f))) *
                     ft__clampf((0.85f - fabsf(xn)) / 0.12f, 0.0f, 1.0f);
                if (tw > 0.0f) {
                    float gap = fabsf(fmodf(fabsf(xn) * 3.2f + 0.5f, 1.0f) - 0.5f);
                    float shade = 1.0f - 0.18f * ft__smooth01((fy / band - 0.55f) / 0.45f);
                    if (gap < 0.06f && half >= 8.0f)
                        shade *= 0.82f;
                    col[0] += (240.0f * shade - col[0]) * tw;
                    col[1] += (236.0f * shade - col[1]) * tw;
                    col[2] += (226.0f * shade - col[2]) * tw;
                }
            }
            d = ft_image_px(dst, x, y);
            for (c = 0; c < 3 && c < ch; c++)
                d[c] = (uint8_t)ft__clampf((float)d[c] + (col[c] - (float)d[c]) * al + 0.5f,
                                           0.0f, 255.0f);
            if (ch == 1)
                d[0] = (uint8_t)ft__clampf((float)d[0] +
                           ((col[0] * 0.299f + col[1] * 0.587f + col[2] * 0.114f) -
                            (float)d[0]) * al + 0.5f, 0.0f, 255.0f);
        }
    }
}
