/* Contrast-limited adaptive histogram equalisation (CLAHE, Zuiderveld 1994)
 * of a gray image: a face in shadow next to a bright background (a
 * backlit face under the sky) keeps its contrast, which the global
 * equalisation of the detector's input flattens. */
#include <string.h>

#include "core/ft_internal.h"
#include "detect/detect_internal.h"

ft_status ft__clahe(const uint8_t *g, int w, int h, int tiles, float clip, uint8_t *out)
{
    int tw, th, tx, ty, x, y;
    float *lut;
    if (tiles < 1 || w < 1 || h < 1)
        return FT_ERR_INVALID_ARG;
    if (tiles > w)
        tiles = w;
    if (tiles > h)
        tiles = h;
    tw = (w + tiles - 1) / tiles;
    th = (h + tiles - 1) / tiles;
    lut = ft__alloc_array((size_t)tiles * (size_t)tiles * 256, sizeof *lut);
    if (!lut)
        return FT_ERR_NOMEM;
    for (ty = 0; ty < tiles; ty++)
        for (tx = 0; tx < tiles; tx++) {
            int hist[256] = {0}, n = 0, lim, excess = 0, i;
            float *l = lut + ((size_t)ty * (size_t)tiles + (size_t)tx) * 256, s = 0;
            for (y = ty * th; y < (ty + 1) * th && y < h; y++)
                for (x = tx * tw; x < (tx + 1) * tw && x < w; x++) {
                    hist[g[(size_t)y * (size_t)w + (size_t)x]]++;
                    n++;
                }
            lim = (int)(clip * (float)n / 256.f);
            if (lim < 1)
                lim = 1;
            for (i = 0; i < 256; i++)
                if (hist[i] > lim) {
                    excess += hist[i] - lim;
                    hist[i] = lim;
                }
            for (i = 0; i < 256; i++) {
                s += (float)hist[i] + (float)excess / 256.f;
                l[i] = n > 0 ? 255.f * s / (float)n : (float)i;
            }
        }
    for (y = 0; y < h; y++) {
        /* the two tile rows whose centres bracket y, and the weight */
        float fy = ((float)y + 0.5f) / (float)th - 0.5f;
        int y0 = fy < 0 ? 0 : (int)fy, y1 = y0 + 1 < tiles ? y0 + 1 : tiles - 1;
        float ay = fy < 0 ? 0 : fy - (float)y0;
        if (y0 > tiles - 1)
            y0 = tiles - 1;
        if (ay > 1)
            ay = 1;
        for (x = 0; x < w; x++) {
            float fx = ((float)x + 0.5f) / (float)tw - 0.5f;
            int x0 = fx < 0 ? 0 : (int)fx, x1 = x0 + 1 < tiles ? x0 + 1 : tiles - 1;
            float ax = fx < 0 ? 0 : fx - (float)x0, r;
            int v = g[(size_t)y * (size_t)w + (size_t)x];
            if (x0 > tiles - 1)
                x0 = tiles - 1;
            if (ax > 1)
                ax = 1;
            r = (1 - ay) * ((1 - ax) * lut[((size_t)y0 * tiles + x0) * 256 + v] +
                            ax * lut[((size_t)y0 * tiles + x1) * 256 + v]) +
                ay * ((1 - ax) * lut[((size_t)y1 * tiles + x0) * 256 + v] +
                      ax * lut[((size_t)y1 * tiles + x1) * 256 + v]);
            out[(size_t)y * (size_t)w + (size_t)x] = (uint8_t)(r >= 255.f ? 255 : (int)(r + 0.5f));
        }
    }
    ft__free(lut);
    return FT_OK;
}
