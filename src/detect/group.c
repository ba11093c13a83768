/* groupRectangles as in OpenCV (modules/objdetect/src/cascadedetect.cpp):
 * windows are partitioned into classes by the transitive closure of
 * "similar" (every edge within eps * mean(min width, min height) / 2), each
 * class is averaged, classes with <= min_neighbors members are dropped, and
 * so is a class lying inside a larger one that is more strongly supported.
 * Union-find replaces cv::partition; the classes are the same. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/ft_internal.h"
#include "detect/detect_internal.h"

static int ft__uf_find(int *parent, int i)
{
    int r = i;
    while (parent[r] != r)
        r = parent[r];
    while (parent[i] != r) { /* path compression, iterative */
        int n = parent[i];
        parent[i] = r;
        i = n;
    }
    return r;
}

static int ft__similar(const ft__irect *a, const ft__irect *b, double eps)
{
    double delta = eps * ((a->w < b->w ? a->w : b->w) +
                          (a->h < b->h ? a->h : b->h)) * 0.5;
    return abs(a->x - b->x) <= delta && abs(a->y - b->y) <= delta &&
           abs(a->x + a->w - b->x - b->w) <= delta &&
           abs(a->y + a->h - b->y - b->h) <= delta;
}

ft_status ft__group_rects(ft__rectvec *r, int min_neighbors, double eps,
                          int **weights)
{
    size_t n = r->n, i, j, ncls = 0, nout = 0;
    int *parent = NULL, *label = NULL, *cnt = NULL, *w = NULL;
    double *acc = NULL;
    ft__irect *avg = NULL;
    ft_status st = FT_OK;

    *weights = NULL;
    if (n == 0)
        return FT_OK;
    if (n > (size_t)INT32_MAX / 2)
        return FT_ERR_TOO_LARGE;
    if (min_neighbors <= 0) {
        /* OpenCV returns the raw windows unchanged */
        w = ft__alloc_array(n, sizeof *w);
        if (!w)
            return FT_ERR_NOMEM;
        for (i = 0; i < n; i++)
            w[i] = 1;
        *weights = w;
        return FT_OK;
    }
    parent = ft__alloc_array(n, sizeof *parent);
    label = ft__alloc_array(n, sizeof *label);
    if (!parent || !label) {
        st = FT_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i < n; i++)
        parent[i] = (int)i;
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++)
            if (ft__similar(&r->v[i], &r->v[j], eps)) {
                int a = ft__uf_find(parent, (int)i), b = ft__uf_find(parent, (int)j);
                if (a != b)
                    parent[a > b ? a : b] = a < b ? a : b;
            }
    for (i = 0; i < n; i++)
        label[i] = -1;
    for (i = 0; i < n; i++) {
        int root = ft__uf_find(parent, (int)i);
        if (label[root] < 0)
            label[root] = (int)ncls++;
        label[i] = label[root];
    }
    cnt = ft__calloc(ncls, sizeof *cnt);
    acc = ft__calloc(ncls, 4 * sizeof *acc);
    avg = ft__alloc_array(ncls, sizeof *avg);
    w = ft__alloc_array(ncls, sizeof *w);
    if (!cnt || !acc || !avg || !w) {
        st = FT_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i < n; i++) {
        int l = label[i];
        cnt[l]++;
        acc[4 * l] += r->v[i].x;
        acc[4 * l + 1] += r->v[i].y;
        acc[4 * l + 2] += r->v[i].w;
        acc[4 * l + 3] += r->v[i].h;
    }
    for (i = 0; i < ncls; i++) {
        float s = 1.f / (float)cnt[i];
        avg[i].x = (int)lrintf((float)acc[4 * i] * s);
        avg[i].y = (int)lrintf((float)acc[4 * i + 1] * s);
        avg[i].w = (int)lrintf((float)acc[4 * i + 2] * s);
        avg[i].h = (int)lrintf((float)acc[4 * i + 3] * s);
    }
    for (i = 0; i < ncls; i++) {
        const ft__irect *r1 = &avg[i];
        int n1 = cnt[i];
        if (n1 <= min_neighbors)
            continue;
        for (j = 0; j < ncls; j++) {
            const ft__irect *r2 = &avg[j];
            int n2 = cnt[j], dx, dy;
            if (j == i || n2 <= min_neighbors)
                continue;
            dx = (int)lrint(r2->w * eps);
            dy = (int)lrint(r2->h * eps);
            if (r1->x >= r2->x - dx && r1->y >= r2->y - dy &&
                r1->x + r1->w <= r2->x + r2->w + dx &&
                r1->y + r1->h <= r2->y + r2->h + dy &&
                (n2 > (n1 > 3 ? n1 : 3) || n1 < 3))
                break;
        }
        if (j == ncls) {
            r->v[nout] = *r1;
            w[nout] = n1;
            nout++;
        }
    }
    r->n = nout;
    *weights = w;
    w = NULL;
done:
    ft__free(parent);
    ft__free(label);
    ft__free(cnt);
    ft__free(acc);
    ft__free(avg);
    ft__free(w);
    return st;
}
