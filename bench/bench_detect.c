/* bench_detect: recall, false positives per image and ms per image of the
 * face detector on ../shared/faces300w/val, for each cascade given.
 *
 *   bench_detect [--dir DIR] [--min-size N] [--neighbors N] [--scale S]
 *                [--rel F] [--plain] [--no-fallback] [--reps R] [--eyes]
 *                [--limit N] [--every-pass] [--default] [CASCADE.xml ...]
 *
 * --plain: no fallback passes and no relative-support filter, i.e. exactly
 * OpenCV's detectMultiScale; --default: the library's default cascade;
 * --every-pass: ft_detect_opts.every_pass (every pass's boxes, the
 * candidates ft_shape_fit_face checks: recall = the face is among them).
 * "largest": the share of images whose largest box (the one `landmarks`
 * fits) is the face.
 *
 * A face counts as found when a box centre lies within 0.3 x face width of
 * the landmark-box centre and the box width is 0.5-2x the landmark-box width
 * (the criterion); every other box (including a second match) is a
 * false positive. Time is ft_detect alone (image decoding excluded), single
 * thread CPU time (CLOCK_THREAD_CPUTIME_ID: the cores are shared, wall time
 * is noisy), the minimum of R runs per image. With
 * --eyes, also the rate of faces with eyes and the mean eye error over the
 * inter-ocular distance (eye centres = mean of landmarks 36-41 / 42-47). */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "facetoon/facetoon.h"
#include "bench_common.h"

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

typedef struct sample {
    ft_image *img;
    ft_rect lb;        /* landmark box */
    ft_point eye[2];   /* landmark eye centres, image left then right */
} sample;

/* Index of the box that matches the landmark box, or -1. */
static int match_face(const ft_face *f, int n, ft_rect lb)
{
    double cx = lb.x + lb.w * 0.5, cy = lb.y + lb.h * 0.5;
    int i;
    for (i = 0; i < n; i++) {
        double bx = f[i].box.x + f[i].box.w * 0.5, by = f[i].box.y + f[i].box.h * 0.5;
        double dist = sqrt((bx - cx) * (bx - cx) + (by - cy) * (by - cy));
        if (dist <= 0.3 * lb.w && f[i].box.w >= 0.5 * lb.w && f[i].box.w <= 2.0 * lb.w)
            return i;
    }
    return -1;
}

int main(int argc, char **argv)
{
    static const char *def_cascades[] = {
        FT_DETECT_OPENCV_DATA "/lbpcascades/lbpcascade_frontalface_improved.xml",
        FT_DETECT_OPENCV_DATA "/lbpcascades/lbpcascade_frontalface.xml",
        FT_DETECT_OPENCV_DATA "/haarcascades/haarcascade_frontalface_alt2.xml",
        FT_DETECT_OPENCV_DATA "/haarcascades/haarcascade_frontalface_alt.xml",
        FT_DETECT_OPENCV_DATA "/haarcascades/haarcascade_frontalface_default.xml",
    };
    const char *dir = FT_SHARED_DIR "/faces300w/val";
    const char **cascades = NULL;
    int ncasc = 0, reps = 3, eyes = 0, limit = 0, i, k;
    ft_detect_opts o;
    char **names = NULL;
    size_t nn = 0, cap = 0;
    sample *s;
    DIR *dp;
    struct dirent *de;

    ft_detect_opts_init(&o);
    cascades = calloc((size_t)argc + 8, sizeof *cascades);
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--dir") && i + 1 < argc)
            dir = argv[++i];
        else if (!strcmp(argv[i], "--min-size") && i + 1 < argc)
            o.min_size = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--neighbors") && i + 1 < argc)
            o.min_neighbors = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--scale") && i + 1 < argc)
            o.scale_factor = (float)atof(argv[++i]);
        else if (!strcmp(argv[i], "--reps") && i + 1 < argc)
            reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--limit") && i + 1 < argc)
            limit = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--rel") && i + 1 < argc)
            o.rel_support = (float)atof(argv[++i]);
        else if (!strcmp(argv[i], "--plain")) /* OpenCV's detectMultiScale */
            o.fallback = 0, o.rel_support = 0;
        else if (!strcmp(argv[i], "--no-fallback"))
            o.fallback = 0;
        else if (!strcmp(argv[i], "--every-pass"))
            o.every_pass = 1;
        else if (!strcmp(argv[i], "--eyes"))
            eyes = 1;
        else if (!strcmp(argv[i], "--default"))
            cascades[ncasc++] = NULL; /* library default (NULL path) */
        else if (argv[i][0] == '-') {
            fprintf(stderr, "bench_detect: unknown option %s\n", argv[i]);
            return 2;
        } else
            cascades[ncasc++] = argv[i];
    }
    if (ncasc == 0)
        for (k = 0; k < (int)(sizeof def_cascades / sizeof *def_cascades); k++)
            cascades[ncasc++] = def_cascades[k];
    o.find_eyes = eyes;
    if (reps < 1)
        reps = 1;

    dp = opendir(dir);
    if (!dp) {
        printf("SKIP: %s is absent\n", dir);
        return 0;
    }
    while ((de = readdir(dp)) != NULL) {
        size_t L = strlen(de->d_name);
        if (L > 4 && !strcmp(de->d_name + L - 4, ".jpg")) {
            if (nn == cap) {
                cap = cap ? cap * 2 : 256;
                names = realloc(names, cap * sizeof *names);
            }
            names[nn++] = strdup(de->d_name);
        }
    }
    closedir(dp);
    qsort(names, nn, sizeof *names, cmp_str);
    if (limit > 0 && (size_t)limit < nn)
        nn = (size_t)limit;
    s = calloc(nn ? nn : 1, sizeof *s);
    for (i = 0; i < (int)nn; i++) {
        char path[4096];
        ft_landmarks lm;
        ft_rect box;
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        if (ft_image_load(path, NULL, &s[i].img) != FT_OK) {
            fprintf(stderr, "bench_detect: cannot load %s\n", path);
            return 1;
        }
        strcpy(path + strlen(path) - 4, ".pts");
        if (ft_landmarks_load(path, 0, &lm, &box) != FT_OK) {
            fprintf(stderr, "bench_detect: cannot load %s\n", path);
            return 1;
        }
        s[i].lb = ft_landmarks_bbox(&lm);
        ft_landmarks_eye_centres(&lm, s[i].eye);
    }
    printf("%s: %zu images; scale %.2f, minNeighbors %d, min size %d, "
           "rel_support %.2f, fallback %d, every pass %d, min of %d runs, 1 thread\n",
           dir, nn, (double)o.scale_factor, o.min_neighbors, o.min_size,
           (double)o.rel_support, o.fallback, o.every_pass, reps);
    printf("%-44s %7s %8s %9s %8s%s\n", "cascade", "recall", "FP/img", "ms/img",
           "largest", eyes ? "   eyes  eye-err" : "");
    for (k = 0; k < ncasc; k++) {
        ft_detector *d;
        int found = 0, fp = 0, with_eyes = 0, largest = 0;
        double total_ms = 0, eye_err = 0;
        const char *name;
        if (ft_detector_load(cascades[k], &d) != FT_OK) {
            printf("%s: %s\n", cascades[k] ? cascades[k] : "(default)", ft_last_error());
            continue;
        }
        for (i = 0; i < (int)nn; i++) {
            ft_face *f = NULL;
            int n = 0, r, m;
            double best = 1e30;
            for (r = 0; r < reps; r++) {
                double t0 = ft_bench_cpu_ms(), t1;
                ft_faces_free(f);
                f = NULL;
                if (ft_detect(d, s[i].img, &o, &f, &n) != FT_OK) {
                    fprintf(stderr, "bench_detect: ft_detect failed\n");
                    return 1;
                }
                t1 = ft_bench_cpu_ms();
                if (t1 - t0 < best)
                    best = t1 - t0;
            }
            total_ms += best;
            m = match_face(f, n, s[i].lb);
            largest += n > 0 && match_face(f, 1, s[i].lb) == 0;
            if (m >= 0) {
                found++;
                fp += n - 1;
                if (f[m].has_eyes) {
                    double iod = hypot(s[i].eye[1].x - s[i].eye[0].x,
                                       s[i].eye[1].y - s[i].eye[0].y);
                    with_eyes++;
                    eye_err += (hypot(f[m].eye[0].x - s[i].eye[0].x,
                                      f[m].eye[0].y - s[i].eye[0].y) +
                                hypot(f[m].eye[1].x - s[i].eye[1].x,
                                      f[m].eye[1].y - s[i].eye[1].y)) /
                               (2 * iod);
                }
            } else {
                fp += n;
            }
            ft_faces_free(f);
        }
        name = cascades[k] ? strrchr(cascades[k], '/') : "(default)";
        name = name ? (cascades[k] ? name + 1 : name) : cascades[k];
        printf("%-44s %7.3f %8.3f %9.2f %8.3f", name, nn ? (double)found / nn : 0.0,
               nn ? (double)fp / nn : 0.0, nn ? total_ms / nn : 0.0,
               nn ? (double)largest / nn : 0.0);
        if (eyes)
            printf("  %6.3f  %6.3f", found ? (double)with_eyes / found : 0.0,
                   with_eyes ? eye_err / with_eyes : 0.0);
        printf("\n");
        ft_detector_destroy(d);
    }
    for (i = 0; i < (int)nn; i++) {
        ft_image_destroy(s[i].img);
        free(names[i]);
    }
    free(s);
    free(names);
    free(cascades);
    return 0;
}
