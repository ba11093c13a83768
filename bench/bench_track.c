/* bench_track: landmark jitter of ft_shape_track on a still photo.
 *
 *   bench_track [--image FILE] [--model FILE] [--frames N] [--seed S]
 *               [--method ert|asm]
 *
 * The photo (default data/astronaut.png) is fed as N frames (default 100),
 * each translated by a random sub-pixel shift of 1 to 2 px (bilinear
 * resampling) and given Gaussian sensor noise (sigma 3 grey levels). Frame
 * 0 starts from detect + fit; each later frame is tracked from the last.
 * After undoing each frame's shift, the standard deviation of every
 * landmark over the frames (x and y, RMS over the points) is printed over
 * the outer-eye-corner distance, with the worst point; then the same for
 * detect + fit on every frame. Also the mean confidence, its minimum and
 * the CPU time per track call (thread CPU clock). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "facetoon/facetoon.h"
#include "bench_common.h"

static uint64_t g_rng = 88172645463325252ull;
static double urand(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return (double)(g_rng >> 11) / 9007199254740992.0;
}

static double grand(void)
{
    double u = urand(), v = urand();
    return sqrt(-2 * log(u > 1e-300 ? u : 1e-300)) * cos(6.283185307179586 * v);
}

/* frame = src translated by (dx, dy) (content moves by +dx, +dy) + noise */
static void make_frame(const ft_image *src, double dx, double dy, ft_image *dst)
{
    int x, y, c, ch = src->channels;
    for (y = 0; y < src->height; y++)
        for (x = 0; x < src->width; x++) {
            double sx = x - dx, sy = y - dy;
            int x0 = (int)floor(sx), y0 = (int)floor(sy);
            double fx = sx - x0, fy = sy - y0;
            int xa = x0 < 0 ? 0 : x0 >= src->width ? src->width - 1 : x0;
            int ya = y0 < 0 ? 0 : y0 >= src->height ? src->height - 1 : y0;
            int xb = x0 + 1 < 0 ? 0 : x0 + 1 >= src->width ? src->width - 1 : x0 + 1;
            int yb = y0 + 1 < 0 ? 0 : y0 + 1 >= src->height ? src->height - 1 : y0 + 1;
            double n = 3.0 * grand();
            for (c = 0; c < ch; c++) {
                double v = (1 - fy) * ((1 - fx) * ft_image_px(src, xa, ya)[c] +
                                       fx * ft_image_px(src, xb, ya)[c]) +
                           fy * ((1 - fx) * ft_image_px(src, xa, yb)[c] +
                                 fx * ft_image_px(src, xb, yb)[c]) + n;
                ft_image_px(dst, x, y)[c] =
                    (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : lround(v));
            }
        }
}

static void jitter(const ft_landmarks *pts, int n, const ft_landmarks *ref,
                   double *rms, double *worst)
{
    double io = hypot(ref->pt[36].x - ref->pt[45].x, ref->pt[36].y - ref->pt[45].y);
    double s2 = 0;
    int i, k;
    *worst = 0;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double mx = 0, my = 0, v = 0;
        for (k = 0; k < n; k++) {
            mx += pts[k].pt[i].x / n;
            my += pts[k].pt[i].y / n;
        }
        for (k = 0; k < n; k++)
            v += ((pts[k].pt[i].x - mx) * (pts[k].pt[i].x - mx) +
                  (pts[k].pt[i].y - my) * (pts[k].pt[i].y - my)) / n;
        /* per-axis std of the point */
        v = sqrt(v / 2);
        s2 += v * v / FT_NLANDMARKS;
        if (v / io > *worst)
            *worst = v / io;
    }
    *rms = sqrt(s2) / io;
}

int main(int argc, char **argv)
{
    const char *path = FT_DATA_DIR "/astronaut.png", *model = NULL;
    int frames = 100, i, k, method = FT_FIT_AUTO;
    ft_image *img = NULL, *fr = NULL;
    ft_shape_model *m = NULL;
    ft_detector *det = NULL;
    ft_landmarks *trk, *fit, prev, ref;
    double *sx, *sy, ms = 0, conf_sum = 0, conf_min = 1, rms, worst;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--image") && i + 1 < argc) path = argv[++i];
        else if (!strcmp(argv[i], "--model") && i + 1 < argc) model = argv[++i];
        else if (!strcmp(argv[i], "--frames") && i + 1 < argc) frames = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--seed") && i + 1 < argc)
            g_rng = 88172645463325252ull ^ (uint64_t)atoll(argv[++i]) * 2654435761ull;
        else if (!strcmp(argv[i], "--method") && i + 1 < argc) {
            i++;
            method = !strcmp(argv[i], "asm") ? FT_FIT_ASM : FT_FIT_ERT;
        } else {
            fprintf(stderr, "usage: bench_track [--image FILE] [--model FILE] [--frames N] "
                            "[--seed S] [--method ert|asm]\n");
            return 2;
        }
    }
    if (frames < 2 || frames > 10000)
        frames = 100;
    if (ft_image_load(path, NULL, &img) != FT_OK) {
        printf("SKIP: cannot load %s\n", path);
        return 0;
    }
    if (ft_shape_model_load(model, &m) != FT_OK ||
        ft_detector_load(NULL, &det) != FT_OK) {
        fprintf(stderr, "bench_track: %s\n", ft_last_error());
        return 1;
    }
    trk = calloc((size_t)frames, sizeof *trk);
    fit = calloc((size_t)frames, sizeof *fit);
    sx = calloc((size_t)frames, sizeof *sx);
    sy = calloc((size_t)frames, sizeof *sy);
    if (!trk || !fit || !sx || !sy ||
        ft_image_create(img->width, img->height, img->channels, &fr) != FT_OK)
        return 1;
    for (k = 0; k < frames; k++) {
        ft_fit_opts fo;
        ft_face *faces = NULL;
        int nf = 0;
        double r = 1 + urand(), a = 6.283185307179586 * urand();
        float conf = 0;
        sx[k] = r * cos(a);
        sy[k] = r * sin(a);
        make_frame(img, sx[k], sy[k], fr);
        ft_fit_opts_init(&fo);
        fo.method = method;
        if (ft_detect(det, fr, NULL, &faces, &nf) != FT_OK || nf < 1) {
            fprintf(stderr, "bench_track: no face in frame %d\n", k);
            return 1;
        }
        fo.angle = faces[0].angle;
        if (getenv("BT_DEBUG"))
            fprintf(stderr, "frame %d: %d faces, box %.0f %.0f %.0f %.0f angle %.0f\n", k, nf,
                    faces[0].box.x, faces[0].box.y, faces[0].box.w, faces[0].box.h, faces[0].angle);
        if (ft_shape_fit(m, fr, &faces[0].box, NULL, &fo, &fit[k]) != FT_OK)
            return 1;
        ft_faces_free(faces);
        if (k == 0) {
            trk[0] = fit[0];
            ref = fit[0];
        } else {
            double t0 = ft_bench_cpu_ms();
            if (ft_shape_track(m, fr, &prev, &fo, &trk[k], &conf) != FT_OK)
                return 1;
            ms += ft_bench_cpu_ms() - t0;
            conf_sum += conf;
            if (conf < conf_min)
                conf_min = conf;
        }
        prev = trk[k];
    }
    /* undo the shifts */
    for (k = 0; k < frames; k++)
        for (i = 0; i < FT_NLANDMARKS; i++) {
            trk[k].pt[i].x -= (float)sx[k];
            trk[k].pt[i].y -= (float)sy[k];
            fit[k].pt[i].x -= (float)sx[k];
            fit[k].pt[i].y -= (float)sy[k];
        }
    printf("%s, %d frames, shift 1-2 px, noise sigma 3, method %s, eye-corner distance %.1f px\n",
           path, frames, method == FT_FIT_ASM ? "asm" : "ert",
           hypot(ref.pt[36].x - ref.pt[45].x, ref.pt[36].y - ref.pt[45].y));
    jitter(trk, frames, &ref, &rms, &worst);
    printf("ft_shape_track   landmark std %.4f of the eye-corner distance (worst point %.4f); "
           "confidence mean %.3f min %.3f; %.3f ms CPU/call\n",
           rms, worst, conf_sum / (frames - 1), conf_min, ms / (frames - 1));
    jitter(fit, frames, &ref, &rms, &worst);
    printf("detect + fit     landmark std %.4f of the eye-corner distance (worst point %.4f)\n",
           rms, worst);
    free(trk);
    free(fit);
    free(sx);
    free(sy);
    ft_image_destroy(fr);
    ft_image_destroy(img);
    ft_detector_destroy(det);
    ft_shape_model_destroy(m);
    return 0;
}
