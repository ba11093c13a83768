/* Reading a 300-W style folder (DIR/index.csv + NAME.pts + NAME.jpg, see
 * ../shared/faces300w/README), shared by bench_shape and bench_shape_fit. */
#ifndef FT_BENCH_FACES_H
#define FT_BENCH_FACES_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "facetoon/facetoon.h"

/* Splits an index.csv line in place at its commas into at most max
 * fields; returns how many. */
static inline int ft_bench_csv_fields(char *line, char **f, int max)
{
    char *p = line;
    int nf = 0;
    while (nf < max) {
        f[nf++] = p;
        p = strchr(p, ',');
        if (!p)
            break;
        *p++ = 0;
    }
    return nf;
}

/* The annotation DIR/NAME.pts into gt and the photo DIR/NAME.jpg into
 * *img; 0 when either cannot be read (nothing to free then). */
static inline int ft_bench_load_face(const char *dir, const char *name,
                                     ft_landmarks *gt, ft_image **img)
{
    char path[1200];
    *img = NULL;
    snprintf(path, sizeof path, "%s/%s.pts", dir, name);
    if (ft_landmarks_load(path, 0, gt, NULL) != FT_OK)
        return 0;
    snprintf(path, sizeof path, "%s/%s.jpg", dir, name);
    return ft_image_load(path, NULL, img) == FT_OK;
}

/* The detection whose centre is nearest the annotated face (gt's box),
 * accepted only when that centre lies inside the box; -1 when none does. */
static inline int ft_bench_pick_face(const ft_face *faces, int n, const ft_landmarks *gt)
{
    ft_rect gb = ft_landmarks_bbox(gt);
    double bd = 1e30;
    int k, pick = -1;
    for (k = 0; k < n; k++) {
        double cx = faces[k].box.x + faces[k].box.w / 2,
               cy = faces[k].box.y + faces[k].box.h / 2;
        double d = hypot(cx - (gb.x + gb.w / 2), cy - (gb.y + gb.h / 2));
        if (cx > gb.x && cx < gb.x + gb.w && cy > gb.y && cy < gb.y + gb.h && d < bd) {
            bd = d;
            pick = k;
        }
    }
    return pick;
}

#endif
