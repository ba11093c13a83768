/* Benchmark of the toon pass on a 512x512 frame.
 *
 *   bench_toon [IMAGE] [REPEATS]     (default data/astronaut.png, 50)
 *
 * Prints the median and the minimum time per frame of
 *   - ft_toon_apply (full frame, one-shot, includes the scratch allocation),
 *   - a full frame through a reused renderer (ft_toon_reset + render),
 *   - ft_toon_render with the frame cache when a 64x64 patch changes,
 * as wall time and as thread CPU time; then the time to build a 512x512
 * caricature map (Brennan k = 2 and/or an inverted trapezoid) on a
 * synthetic face, and to remap a frame through it.
 * for every preset. Single-threaded. The machine is shared: run it pinned
 * (taskset -c 1) and repeat. It asserts nothing. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "facetoon/facetoon.h"
#include "facetoon/toon.h"
#include "facetoon/caricature.h"
#include "../tests/ft_test_face.h"

static double ft_clock_ms(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* Wall time, and CPU time of this thread (less sensitive to the other
 * processes sharing the cores). */
static double ft_now_ms(void)
{
    return ft_clock_ms(CLOCK_MONOTONIC);
}

static double ft_cpu_ms(void)
{
    return ft_clock_ms(CLOCK_THREAD_CPUTIME_ID);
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
    t = malloc(sizeof *t * (size_t)reps * 2);
    if (!t)
        return 1;
    printf("toon pass, 512x512 RGB, %d repeats, single thread; ms per frame\n", reps);
    printf("%-8s %10s %10s %10s %10s %10s %10s\n", "preset", "apply wall", "apply cpu",
           "full wall", "full cpu", "cache cpu", "cache px");
    for (p = 0; (name = ft_toon_preset_name(p)) != NULL; p++) {
        ft_toon_opts o;
        ft_toon *tn;
        double aw, ac, fw, fc, cc;
        double *c = t + reps;
        if (ft_toon_preset(name, &o) != FT_OK)
            return 1;
        for (i = 0; i < reps; i++) {
            double t0 = ft_now_ms(), c0 = ft_cpu_ms();
            if (ft_toon_apply(src, &o, dst) != FT_OK)
                return 1;
            t[i] = ft_now_ms() - t0;
            c[i] = ft_cpu_ms() - c0;
        }
        qsort(t, (size_t)reps, sizeof *t, ft_cmp_d);
        qsort(c, (size_t)reps, sizeof *c, ft_cmp_d);
        aw = t[reps / 2];
        ac = c[reps / 2];
        if (ft_toon_create(&o, &tn) != FT_OK)
            return 1;
        for (i = 0; i < reps; i++) {
            double t0 = ft_now_ms(), c0 = ft_cpu_ms();
            ft_toon_reset(tn);
            if (ft_toon_render(tn, src, dst) != FT_OK)
                return 1;
            t[i] = ft_now_ms() - t0;
            c[i] = ft_cpu_ms() - c0;
        }
        qsort(t, (size_t)reps, sizeof *t, ft_cmp_d);
        qsort(c, (size_t)reps, sizeof *c, ft_cmp_d);
        fw = t[reps / 2];
        fc = c[reps / 2];
        for (i = 0; i < reps; i++) {
            /* a 64x64 patch (an eye's worth) changes every frame */
            int x, y;
            double c0;
            for (y = 200; y < 264; y++)
                for (x = 200; x < 264; x++)
                    ft_image_px(src, x, y)[1] ^= (uint8_t)(1 + (i & 3));
            c0 = ft_cpu_ms();
            if (ft_toon_render(tn, src, dst) != FT_OK)
                return 1;
            c[i] = ft_cpu_ms() - c0;
        }
        qsort(c, (size_t)reps, sizeof *c, ft_cmp_d);
        cc = c[reps / 2];
        printf("%-8s %10.2f %10.2f %10.2f %10.2f %10.2f %10ld\n", name, aw, ac, fw, fc,
               cc, ft_toon_last_rendered_pixels(tn));
        ft_toon_destroy(tn);
    }
    {
        /* caricature maps */
        ft_test_face_params fp;
        ft_landmarks face, mean;
        ft_map *map;
        static const char *const what[] = {"brennan k=2", "trapezoid 0.4", "both"};
        int w;
        ft_test_face_default(&fp, 256.0f, 240.0f, 230.0f);
        ft_test_face(&fp, &mean);
        fp.jaw_w *= 1.08f;
        fp.eye_dx *= 0.92f;
        fp.mouth_w *= 1.12f;
        ft_test_face(&fp, &face);
        if (ft_map_create(512, 512, &map) != FT_OK)
            return 1;
        printf("\ncaricature map 512x512 (synthetic face 230 px), %d repeats\n", reps);
        printf("%-14s %12s %12s %12s\n", "map", "build cpu", "remap cpu", "roi px");
        for (w = 0; w < 3; w++) {
            ft_caricature_opts co;
            double *c = t + reps, bm, rm;
            ft_caricature_opts_init(&co);
            if (w != 1)
                co.exaggerate = 2.0f;
            if (w != 0) {
                co.trapezoid = FT_TRAPEZOID_INVERTED;
                co.trapezoid_amount = 0.4f;
            }
            for (i = 0; i < reps; i++) {
                double c0 = ft_cpu_ms();
                if (ft_caricature_build(&face, &mean, &co, map, NULL) != FT_OK)
                    return 1;
                t[i] = ft_cpu_ms() - c0;
                c0 = ft_cpu_ms();
                if (ft_remap(src, map, NULL, dst) != FT_OK)
                    return 1;
                c[i] = ft_cpu_ms() - c0;
            }
            qsort(t, (size_t)reps, sizeof *t, ft_cmp_d);
            qsort(c, (size_t)reps, sizeof *c, ft_cmp_d);
            bm = t[reps / 2];
            rm = c[reps / 2];
            printf("%-14s %12.2f %12.2f %12ld\n", what[w], bm, rm,
                   (long)(map->roi_x1 - map->roi_x0) * (map->roi_y1 - map->roi_y0));
        }
        ft_map_destroy(map);
    }
    free(t);
    ft_image_destroy(src);
    ft_image_destroy(dst);
    return 0;
}
