/* The cartoon look on real faces, and the per-frame cost of the strokes.
 *
 *   bench_toon_look [OUTDIR] [N] [FRAMES]
 *
 * 1. The first N (12) faces of ../shared/faces300w/val (index.csv order) at
 *    their own size with their .pts: every style (photo, then the toon
 *    presets: flat layer + face strokes from the .pts) measured inside the
 *    face hull with the definitions of ../shared/tools/toon_stats.py
 *    (toon_look_stats.h): speckle per 512x512, flat share, distinct
 *    colours; per face and the median per style. With OUTDIR, every
 *    rendering is written as OUTDIR/<face>_<style>.png (check the figures
 *    with toon_stats.py on them).
 * 2. A 512x512 animation of the first face (scaled, nearest): FRAMES (48)
 *    frames of a blink, a smile and an open mouth through the rig; the
 *    thread CPU time of ft_toon_render_face per frame (flat layer through
 *    the frame cache + strokes) and of a full frame (cache reset), median
 *    and minimum. Single-threaded; run it pinned (taskset -c 1). It asserts
 *    nothing. Without ../shared it says so and exits 0. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "facetoon/facetoon.h"
#include "bench_common.h"
#include "facetoon/rig.h"
#include "facetoon/toon.h"
#include "toon_look_stats.h"

#define FT_MAXF 64

static int ft_cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double ft_median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, ft_cmp_d);
    return n ? (n & 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2])) : 0.0;
}

static int ft_measure(const ft_image *im, const ft_landmarks *lm, ft_look_stats *s)
{
    float px[FT_NLANDMARKS], py[FT_NLANDMARKS];
    uint8_t *buf = malloc((size_t)im->width * im->height * 3);
    int i, y, r;
    if (!buf)
        return -1;
    for (y = 0; y < im->height; y++)
        memcpy(buf + (size_t)y * im->width * 3, im->data + (ptrdiff_t)y * im->stride,
               (size_t)im->width * 3);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        px[i] = lm->pt[i].x;
        py[i] = lm->pt[i].y;
    }
    r = ft_look_measure(buf, im->width, im->height, px, py, s);
    free(buf);
    return r;
}

/* "photo" or a toon preset with strokes: *out new. */
static ft_status ft_style(const ft_image *src, const ft_landmarks *lm, const char *style,
                          ft_image **out)
{
    ft_toon_opts o;
    ft_status st = ft_image_create(src->width, src->height, 3, out);
    if (st != FT_OK)
        return st;
    if (strcmp(style, "photo") == 0)
        return ft_image_copy_pixels(src, *out);
    /* "toon-flat": the default's flat layer and lines without the strokes */
    if ((st = ft_toon_preset(strcmp(style, "toon-flat") == 0 ? "toon" : style, &o)) != FT_OK)
        return st;
    if (strcmp(style, "toon-flat") == 0)
        return ft_toon_apply(src, &o, *out);
    {
        ft_toon *t = NULL;
        if ((st = ft_toon_create(&o, &t)) == FT_OK)
            st = ft_toon_render_face(t, src, lm, NULL, *out);
        ft_toon_destroy(t);
    }
    return st;
}

static int ft_read_names(const char *dir, char names[][96], int nmax)
{
    char path[2048], line[512];
    FILE *f;
    int n = 0;
    if (snprintf(path, sizeof path, "%s/index.csv", dir) >= (int)sizeof path)
        return -1;
    f = fopen(path, "r");
    if (!f)
        return -1;
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        return 0;
    }
    while (n < nmax && fgets(line, sizeof line, f)) {
        char *c = strchr(line, ',');
        if (!c || c - line >= 96)
            continue;
        memcpy(names[n], line, (size_t)(c - line));
        names[n][c - line] = 0;
        n++;
    }
    fclose(f);
    return n;
}

int main(int argc, char **argv)
{
    static const char *const styles[] = {"photo", "toon", "comic", "soft", "poster", "sketch",
                                         "toon-flat"};
    enum { NS = 7 };
    const char *outdir = argc > 1 && strcmp(argv[1], "-") != 0 ? argv[1] : NULL;
    int nf = argc > 2 ? atoi(argv[2]) : 12, frames = argc > 3 ? atoi(argv[3]) : 48;
    char dir[1024], names[FT_MAXF][96], path[4096];
    double sp[NS][FT_MAXF], fl[NS][FT_MAXF], co[NS][FT_MAXF];
    ft_image *first = NULL;
    ft_landmarks first_lm;
    int i, k, n;

    snprintf(dir, sizeof dir, "%s/faces300w/val", FT_SHARED_DIR);
    nf = nf < 1 ? 1 : (nf > FT_MAXF ? FT_MAXF : nf);
    n = ft_read_names(dir, names, nf);
    if (n <= 0) {
        printf("bench_toon_look: %s/index.csv not found: skipped\n", dir);
        return 0;
    }
    printf("%d faces of %s at their own size; speckle per 512x512 / flat / colours in the face hull\n",
           n, dir);
    printf("%-26s", "face");
    for (k = 0; k < NS; k++)
        printf(" %18s", styles[k]);
    printf("\n");
    for (i = 0; i < n; i++) {
        ft_image *im = NULL, *rgb = NULL;
        ft_landmarks lm;
        if (snprintf(path, sizeof path, "%s/%s.jpg", dir, names[i]) >= (int)sizeof path)
            return 1;
        if (ft_image_load(path, NULL, &im) != FT_OK || ft_image_convert(im, 3, &rgb) != FT_OK) {
            fprintf(stderr, "bench_toon_look: cannot read %s\n", path);
            return 1;
        }
        ft_image_destroy(im);
        if (snprintf(path, sizeof path, "%s/%s.pts", dir, names[i]) >= (int)sizeof path)
            return 1;
        if (ft_landmarks_load(path, 0, &lm, NULL) != FT_OK) {
            fprintf(stderr, "bench_toon_look: cannot read %s\n", path);
            return 1;
        }
        printf("%-26s", names[i]);
        for (k = 0; k < NS; k++) {
            ft_image *out = NULL;
            ft_look_stats s;
            if (ft_style(rgb, &lm, styles[k], &out) != FT_OK || ft_measure(out, &lm, &s) != 0) {
                fprintf(stderr, "bench_toon_look: %s %s failed\n", names[i], styles[k]);
                return 1;
            }
            sp[k][i] = s.speckle;
            fl[k][i] = s.flat;
            co[k][i] = (double)s.colours;
            printf(" %5.0f %4.2f %6ld ", s.speckle, s.flat, s.colours);
            if (outdir) {
                if (snprintf(path, sizeof path, "%s/%s_%s.png", outdir, names[i], styles[k]) >= (int)sizeof path)
            return 1;
                if (ft_image_save_png(out, path) != FT_OK)
                    fprintf(stderr, "bench_toon_look: cannot write %s\n", path);
            }
            ft_image_destroy(out);
        }
        printf("\n");
        if (i == 0) {
            first = rgb;
            first_lm = lm;
        } else {
            ft_image_destroy(rgb);
        }
    }
    printf("%-26s", "median");
    for (k = 0; k < NS; k++) {
        double a = ft_median(sp[k], n), b = ft_median(fl[k], n), c = ft_median(co[k], n);
        printf(" %5.0f %4.2f %6.0f ", a, b, c);
    }
    printf("\n\n");

    /* 2. animation at 512x512 */
    {
        ft_image *f512 = NULL, *frame = NULL, *out = NULL;
        ft_landmarks lm;
        ft_rig rig;
        ft_animator *an = NULL;
        ft_toon *t = NULL;
        double *cached = calloc((size_t)frames + 1, sizeof(double));
        double *full = calloc((size_t)frames + 1, sizeof(double));
        double sx = 512.0 / first->width, sy = 512.0 / first->height;
        long px_sum = 0;
        int x, y, j;
        if (!cached || !full || ft_image_create(512, 512, 3, &f512) != FT_OK ||
            ft_image_create(512, 512, 3, &frame) != FT_OK ||
            ft_image_create(512, 512, 3, &out) != FT_OK)
            return 1;
        for (y = 0; y < 512; y++)
            for (x = 0; x < 512; x++)
                memcpy(ft_image_px(f512, x, y),
                       ft_image_px(first, x * first->width / 512, y * first->height / 512), 3);
        for (j = 0; j < FT_NLANDMARKS; j++) {
            lm.pt[j].x = (float)((first_lm.pt[j].x + 0.5) * sx - 0.5);
            lm.pt[j].y = (float)((first_lm.pt[j].y + 0.5) * sy - 0.5);
        }
        if (ft_rig_from_landmarks(&lm, 512, 512, &rig) != FT_OK ||
            ft_animator_create(&rig, 512, 512, &an) != FT_OK || ft_toon_create(NULL, &t) != FT_OK) {
            fprintf(stderr, "bench_toon_look: rig failed\n");
            return 1;
        }
        for (j = 0; j <= frames; j++) {
            ft_rig_params p;
            ft_landmarks moved;
            double ph = (double)(j % 24) / 24.0, c0, c1;
            ft_rig_params_neutral(&p);
            /* 0-7 blink, 8-15 smile, 16-23 open mouth */
            if (ph < 1.0 / 3)
                p.eye_open[0] = p.eye_open[1] = (float)fabs(1.0 - 6.0 * ph);
            else if (ph < 2.0 / 3)
                p.corner_lift = (float)(0.6 * sin((ph - 1.0 / 3) * 3 * 3.14159265));
            else
                p.mouth_open = (float)(0.25 * sin((ph - 2.0 / 3) * 3 * 3.14159265));
            if (ft_animator_render(an, f512, &p, NULL, frame) != FT_OK)
                return 1;
            ft_animator_landmarks(an, &p, &moved);
            c0 = ft_bench_cpu_ms();
            if (ft_toon_render_face(t, frame, &moved, p.eye_open, out) != FT_OK)
                return 1;
            c1 = ft_bench_cpu_ms();
            cached[j] = c1 - c0;
            px_sum += ft_toon_last_rendered_pixels(t);
            ft_toon_reset(t);
            c0 = ft_bench_cpu_ms();
            if (ft_toon_render_face(t, frame, &moved, p.eye_open, out) != FT_OK)
                return 1;
            full[j] = ft_bench_cpu_ms() - c0;
            if (outdir && (j == 0 || j == 4 || j == 12 || j == 20)) {
                if (snprintf(path, sizeof path, "%s/anim512_%02d.png", outdir, j) >= (int)sizeof path)
            return 1;
                if (ft_image_save_png(out, path) != FT_OK)
                    fprintf(stderr, "bench_toon_look: cannot write %s\n", path);
            }
        }
        /* frame 0 of the cached run is a full render: leave it out */
        {
            double mc, mf, lo_c, lo_f;
            mc = ft_median(cached + 1, frames);
            lo_c = cached[1];
            mf = ft_median(full, frames + 1);
            lo_f = full[0];
            printf("512x512 animation (%s scaled), %d frames of blink / smile / open mouth, "
                   "toon preset, thread CPU ms per frame:\n", names[0], frames);
            printf("  ft_toon_render_face, frame cache + strokes: median %.2f  min %.2f  "
                   "(%.0f%% of the pixels re-rendered on average)\n",
                   mc, lo_c, 100.0 * px_sum / ((double)(frames + 1) * 512 * 512));
            printf("  full frame (cache reset) + strokes:         median %.2f  min %.2f\n", mf, lo_f);
        }
        ft_toon_destroy(t);
        ft_animator_destroy(an);
        ft_image_destroy(f512);
        ft_image_destroy(frame);
        ft_image_destroy(out);
        free(cached);
        free(full);
    }
    ft_image_destroy(first);
    return 0;
}
