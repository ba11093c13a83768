/* Benchmark of the toon pass on a 512x512 frame.
 *
 *   bench_toon [IMAGE] [REPEATS]     (default data/astronaut.png, 50)
 *
 * Prints the median and the minimum time per frame of
 *   - ft_toon_apply (full frame, one-shot, includes the scratch allocation),
 *   - ft_toon_render with the frame cache when a 64x64 patch changes,
 * for every preset. Single-threaded. The machine is shared: run it pinned
 * (taskset -c 1) and repeat. It asserts nothing. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "facetoon/facetoon.h"
#include "facetoon/toon.h"

static double ft_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int ft_cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* 512x512 RGB frame: the image scaled (nearest) or a synthetic one. */
static ft_image *ft_frame(const char *path)
{
    ft_image *im = NULL, *f = NULL, *rgb = NULL;
    int x, y;
    if (ft_image_create(512, 512, 3, &f) != FT_OK)
        return NULL;
    if (ft_image_load(path, NULL, &im) == FT_OK &&
        ft_image_convert(im, 3, &rgb) == FT_OK) {
        for (y = 0; y < 512; y++)
            for (x = 0; x < 512; x++)
                memcpy(ft_image_px(f, x, y),
                       ft_image_px(rgb, x * rgb->width / 512, y * rgb->height / 512), 3);
    } else {
        fprintf(stderr, "bench_toon: %s unreadable, using a synthetic frame\n", path);
        for (y = 0; y < 512; y++)
            for (x = 0; x < 512; x++) {
                uint8_t *p = ft_image_px(f, x, y);
                int dx = x - 256, dy = y - 230;
                int in = dx * dx * 4 + dy * dy * 3 < 160 * 160 * 4;
                p[0] = (uint8_t)(in ? 200 : x / 2);
                p[1] = (uint8_t)(in ? 150 : y / 2);
                p[2] = (uint8_t)(in ? 120 : ((x ^ y) & 64 ? 180 : 40));
            }
    }
    ft_image_destroy(im);
    ft_image_destroy(rgb);
    return f;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : FT_DATA_DIR "/astronaut.png";
    int reps = argc > 2 ? atoi(argv[2]) : 50, i, p;
    ft_image *src = ft_frame(path), *dst = NULL;
    double *t;
    const char *name;
    if (!src || reps < 1 || ft_image_create(512, 512, 3, &dst) != FT_OK)
        return 1;
    t = malloc(sizeof *t * (size_t)reps);
    if (!t)
        return 1;
    printf("toon pass, 512x512 RGB, %d repeats, single thread\n", reps);
    printf("%-8s %12s %12s %14s %12s\n", "preset", "full med ms", "full min ms",
           "cached med ms", "cached px");
    for (p = 0; (name = ft_toon_preset_name(p)) != NULL; p++) {
        ft_toon_opts o;
        ft_toon *tn;
        double full_med, full_min, cache_med;
        if (ft_toon_preset(name, &o) != FT_OK)
            return 1;
        for (i = 0; i < reps; i++) {
            double t0 = ft_now_ms();
            if (ft_toon_apply(src, &o, dst) != FT_OK)
                return 1;
            t[i] = ft_now_ms() - t0;
        }
        qsort(t, (size_t)reps, sizeof *t, ft_cmp_d);
        full_med = t[reps / 2];
        full_min = t[0];
        if (ft_toon_create(&o, &tn) != FT_OK || ft_toon_render(tn, src, dst) != FT_OK)
            return 1;
        for (i = 0; i < reps; i++) {
            /* a 64x64 patch (an eye's worth) changes every frame */
            int x, y;
            double t0;
            for (y = 200; y < 264; y++)
                for (x = 200; x < 264; x++)
                    ft_image_px(src, x, y)[1] ^= (uint8_t)(1 + (i & 3));
            t0 = ft_now_ms();
            if (ft_toon_render(tn, src, dst) != FT_OK)
                return 1;
            t[i] = ft_now_ms() - t0;
        }
        qsort(t, (size_t)reps, sizeof *t, ft_cmp_d);
        cache_med = t[reps / 2];
        printf("%-8s %12.2f %12.2f %14.2f %12ld\n", name, full_med, full_min,
               cache_med, ft_toon_last_rendered_pixels(tn));
        ft_toon_destroy(tn);
    }
    free(t);
    ft_image_destroy(src);
    ft_image_destroy(dst);
    return 0;
}
