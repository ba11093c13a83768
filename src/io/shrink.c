/* Area-average downscaling row by row, as a decoder produces the rows: the
 * full-size image never exists (a 100 MP photo decoded to a 2048 px
 * working size needs the output plus one row). Geometry as
 * ft_image_resize: s = size / longer side, output lround(w s) x lround(h s),
 * output pixel x covers input columns [floor(x / s), floor((x + 1) / s)). */
#include <math.h>
#include <string.h>

#include "../core/ft_internal.h"
#include "io_internal.h"

void ft__shrink_size(int w, int h, int max_side, int *nw, int *nh)
{
    int longer = w >= h ? w : h;
    double s;
    if (max_side <= 0 || longer <= max_side) {
        *nw = w;
        *nh = h;
        return;
    }
    s = (double)max_side / (double)longer;
    *nw = (int)lround(w * s);
    *nh = (int)lround(h * s);
    if (*nw < 1)
        *nw = 1;
    if (*nh < 1)
        *nh = 1;
}

ft_status ft__shrink_init(ft__shrink *k, int w, int h, int ch, int max_side)
{
    int x, longer = w >= h ? w : h;
    memset(k, 0, sizeof *k);
    k->w = w;
    k->h = h;
    k->ch = ch;
    ft__shrink_size(w, h, max_side, &k->nw, &k->nh);
    /* the same s for both axes, as in ft_image_resize */
    k->s = max_side > 0 && longer > max_side ? (double)max_side / (double)longer
                                             : 1.0;
    if (ft_image_create(k->nw, k->nh, ch, &k->out) != FT_OK)
        return FT_ERR_NOMEM;
    k->acc = ft__calloc((size_t)k->nw * (size_t)ch, sizeof *k->acc);
    k->x0 = ft__alloc_array((size_t)k->nw + 1, sizeof *k->x0);
    if (!k->acc || !k->x0) {
        ft__shrink_free(k);
        return FT_ERR_NOMEM;
    }
    for (x = 0; x <= k->nw; x++) {
        int v = (int)floor(x / k->s);
        k->x0[x] = v > w ? w : v;
    }
    for (x = 0; x < k->nw; x++) /* every output column covers >= 1 input */
        if (k->x0[x + 1] <= k->x0[x])
            k->x0[x + 1] = k->x0[x] + 1 > w ? w : k->x0[x] + 1;
    k->oy = 0;
    k->rows = 0;
    return FT_OK;
}

/* Row y1 (exclusive) of output row oy. */
static int ft__shrink_y1(const ft__shrink *k, int oy)
{
    int y0 = (int)floor(oy / k->s), y1 = (int)floor((oy + 1) / k->s);
    if (y1 <= y0)
        y1 = y0 + 1;
    if (oy == k->nh - 1 || y1 > k->h)
        y1 = k->h;
    return y1;
}

void ft__shrink_row(ft__shrink *k, int y, const uint8_t *row)
{
    int x, c, ch = k->ch;
    if (k->oy >= k->nh)
        return;
    for (x = 0; x < k->nw; x++) {
        const uint8_t *p = row + (size_t)k->x0[x] * ch;
        int n = k->x0[x + 1] - k->x0[x], i;
        uint64_t *a = k->acc + (size_t)x * ch;
        for (i = 0; i < n; i++, p += ch)
            for (c = 0; c < ch; c++)
                a[c] += p[c];
    }
    k->rows++;
    if (y + 1 >= ft__shrink_y1(k, k->oy)) {
        uint8_t *d = k->out->data + (ptrdiff_t)k->oy * k->out->stride;
        for (x = 0; x < k->nw; x++) {
            uint64_t n = (uint64_t)(k->x0[x + 1] - k->x0[x]) * (uint64_t)k->rows;
            uint64_t *a = k->acc + (size_t)x * ch;
            for (c = 0; c < ch; c++)
                d[x * ch + c] = (uint8_t)((a[c] + n / 2) / n);
        }
        memset(k->acc, 0, (size_t)k->nw * ch * sizeof *k->acc);
        k->rows = 0;
        k->oy++;
    }
}

ft_image *ft__shrink_take(ft__shrink *k)
{
    ft_image *o = k->out;
    k->out = NULL;
    ft__shrink_free(k);
    return o;
}

void ft__shrink_free(ft__shrink *k)
{
    ft_image_destroy(k->out);
    ft__free(k->acc);
    ft__free(k->x0);
    k->out = NULL;
    k->acc = NULL;
    k->x0 = NULL;
}
