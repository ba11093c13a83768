/*
 * bench_anim: expression frames per second (map build + one remap) at
 * 512x512 and 1920x1080, 1 and 2 threads, against the naive float remap.
 * Also writes the contact sheet of the six expressions.
 *
 *   bench_anim [--frames N] [--sheet OUT.png [--toon] [--scale S]] [IMAGE PTS]
 *   bench_anim --hd|--photo [--threads T] [--rounds R] [--frames N] [IMAGE PTS]
 *                                      the 1920x1080 canvas (or the photo)
 *                                      only: T threads (callgrind), or R
 *                                      rounds of 1 and 2 threads in turn
 *                                      with the per-round ratio (a noisy
 *                                      machine slows both sides alike)
 *   bench_anim --real DIR [--max N]    checks on real faces (NAME.jpg + NAME.pts,
 *                                      e.g. ../shared/faces300w/val)
 *
 * Default IMAGE: data/astronaut.png (public domain) with its 68 points
 * below (located by `facetoon landmarks`); without it, a synthetic image
 * with the same points (timings only).
 */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "facetoon/facetoon.h"
#include "facetoon/rig.h"
#include "facetoon/expr.h"
#include "facetoon/toon.h"
#include "bench_common.h"

static const float ft__astronaut_pts[68][2] = {
    {179.27f, 105.31f}, {179.81f, 118.45f}, {180.99f, 131.64f}, {181.78f, 145.03f}, 
    {183.75f, 158.14f}, {189.09f, 169.84f}, {197.31f, 179.99f}, {209.06f, 187.25f}, 
    {223.88f, 189.42f}, {238.40f, 187.10f}, {249.45f, 178.92f}, {257.08f, 168.27f}, 
    {262.06f, 156.32f}, {264.61f, 143.58f}, {266.97f, 131.39f}, {269.49f, 119.43f}, 
    {271.18f, 107.14f}, {185.72f, 94.25f}, {191.86f, 88.66f}, {200.62f, 87.41f}, 
    {209.40f, 89.04f}, {217.63f, 93.12f}, {232.39f, 94.34f}, {240.79f, 91.19f}, 
    {249.60f, 90.41f}, {258.20f, 92.25f}, {264.14f, 98.25f}, {225.43f, 100.87f}, 
    {225.34f, 109.51f}, {225.28f, 118.20f}, {225.23f, 127.17f}, {214.00f, 130.23f}, 
    {218.88f, 132.76f}, {224.33f, 135.15f}, {229.85f, 133.35f}, {234.72f, 131.36f}, 
    {194.96f, 101.52f}, {200.26f, 97.95f}, {206.72f, 98.42f}, {212.47f, 103.09f}, 
    {206.14f, 103.76f}, {199.75f, 103.57f}, {237.09f, 104.56f}, {243.24f, 100.51f}, 
    {249.72f, 100.85f}, {254.64f, 104.92f}, {249.65f, 106.34f}, {243.33f, 105.88f}, 
    {201.47f, 142.40f}, {209.74f, 139.64f}, {217.83f, 139.31f}, {224.03f, 140.78f}, 
    {230.32f, 139.91f}, {237.69f, 141.03f}, {244.90f, 144.67f}, {237.48f, 152.78f}, 
    {229.96f, 155.71f}, {223.23f, 156.10f}, {216.47f, 155.02f}, {208.66f, 151.23f}, 
    {204.53f, 143.29f}, {217.49f, 143.44f}, {223.83f, 144.27f}, {230.16f, 144.04f}, 
    {241.72f, 145.20f}, {230.04f, 149.74f}, {223.54f, 150.22f}, {217.03f, 149.19f}
};

typedef struct {
    double map_ms, remap_ms, total_ms, min_ms, med_ms;       /* wall */
    double cpu_map_ms, cpu_remap_ms, cpu_med_ms;             /* this thread */
} ft__bench_res;

static int ft__cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Scale an image (and points) into a w x h canvas, centred. */
static ft_image *ft__canvas(const ft_image *src, const ft_landmarks *lm, int w, int h,
                            ft_landmarks *out)
{
    ft_image *dst = NULL;
    ft_map *m = NULL;
    ft_remap_opts o;
    float s = (float)h / (float)src->height, ox = 0.5f * ((float)w - s * (float)src->width);
    int x, y, i;
    if (ft_image_create(w, h, src->channels, &dst) != FT_OK || ft_map_create(w, h, &m) != FT_OK)
        exit(1);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            m->xy[((size_t)y * w + x) * 2] = ((float)x + 0.5f - ox) / s - 0.5f;
            m->xy[((size_t)y * w + x) * 2 + 1] = ((float)y + 0.5f) / s - 0.5f;
        }
    ft_map_roi_add(m, 0, 0, w, h);
    ft_remap_opts_init(&o);
    o.extend = FT_EXTEND_BACKGROUND;
    o.background[0] = 90;
    o.background[1] = 100;
    o.background[2] = 120;
    if (ft_remap(src, m, &o, dst) != FT_OK)
        exit(1);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        out->pt[i].x = (lm->pt[i].x + 0.5f) * s - 0.5f + ox;
        out->pt[i].y = (lm->pt[i].y + 0.5f) * s - 0.5f;
    }
    ft_map_destroy(m);
    return dst;
}

static void ft__bench(const ft_image *img, const ft_landmarks *lm, int threads,
                      int frames, ft__bench_res *r)
{
    ft_rig rig;
    ft_animator *an = NULL;
    ft_image *dst = NULL;
    ft_timeline *tl = NULL;
    ft_render_opts ro;
    ft_remap_opts rm;
    ft_keyframe k;
    double *t = calloc((size_t)frames, sizeof *t), *ct = calloc((size_t)frames, sizeof *ct);
    int i, e;
    if (!t || !ct || ft_rig_from_landmarks(lm, img->width, img->height, &rig) != FT_OK ||
        ft_animator_create(&rig, img->width, img->height, &an) != FT_OK ||
        ft_image_create(img->width, img->height, img->channels, &dst) != FT_OK ||
        ft_timeline_create(12.0f, 25, 1, 1, &tl) != FT_OK)
        exit(1);
    /* the six expressions in turn, with blinks */
    for (e = 0; e < FT_EXPR_COUNT; e++) {
        memset(&k, 0, sizeof k);
        k.t = 2.0f * (float)e + 1.0f;
        k.eyes = 1.0f;
        k.mix.w[e] = 1.0f;
        k.ease = FT_EASE_SMOOTH;
        if (ft_timeline_add_key(tl, &k) != FT_OK)
            exit(1);
    }
    ft_render_opts_init(&ro);
    ro.threads = threads;
    ft_remap_opts_init(&rm);
    rm.threads = threads;
    memset(r, 0, sizeof *r);
    for (i = 0; i < frames; i++) {
        ft_rig_params p;
        double t0, t1, t2;
        double c0, c1, c2;
        ft_timeline_eval(tl, 12.0f * (float)i / (float)frames, &p);
        t0 = ft_bench_now_ms();
        c0 = ft_bench_cpu_ms();
        if (ft_animator_build_map(an, &p, &ro) != FT_OK)
            exit(1);
        t1 = ft_bench_now_ms();
        c1 = ft_bench_cpu_ms();
        if (ft_remap(img, ft_animator_map(an), &rm, dst) != FT_OK)
            exit(1);
        t2 = ft_bench_now_ms();
        c2 = ft_bench_cpu_ms();
        r->map_ms += t1 - t0;
        r->remap_ms += t2 - t1;
        r->cpu_map_ms += c1 - c0;
        r->cpu_remap_ms += c2 - c1;
        t[i] = t2 - t0;
        ct[i] = c2 - c0;
    }
    r->map_ms /= frames;
    r->remap_ms /= frames;
    r->total_ms = r->map_ms + r->remap_ms;
    r->cpu_map_ms /= frames;
    r->cpu_remap_ms /= frames;
    qsort(t, (size_t)frames, sizeof *t, ft__cmp);
    qsort(ct, (size_t)frames, sizeof *ct, ft__cmp);
    r->min_ms = t[0];
    r->med_ms = t[frames / 2];
    r->cpu_med_ms = ct[frames / 2];
    free(t);
    free(ct);
    ft_timeline_destroy(tl);
    ft_image_destroy(dst);
    ft_animator_destroy(an);
}

static double ft__bench_full_remap(const ft_image *img, int reference, int reps)
{
    ft_map *m = NULL;
    ft_image *dst = NULL;
    int x, y, i;
    double t0, best = 1e30;
    if (ft_map_create(img->width, img->height, &m) != FT_OK ||
        ft_image_create(img->width, img->height, img->channels, &dst) != FT_OK)
        exit(1);
    for (y = 0; y < img->height; y++)
        for (x = 0; x < img->width; x++) {
            m->xy[((size_t)y * img->width + x) * 2] = (float)x + 0.37f + 0.5f * sinf((float)y * 0.05f);
            m->xy[((size_t)y * img->width + x) * 2 + 1] = (float)y + 0.61f;
        }
    ft_map_roi_add(m, 0, 0, img->width, img->height);
    for (i = 0; i < reps; i++) {
        ft_status st;
        t0 = ft_bench_cpu_ms();
        st = reference ? ft_remap_reference(img, m, NULL, dst) : ft_remap(img, m, NULL, dst);
        if (st != FT_OK)
            exit(1);
        t0 = ft_bench_cpu_ms() - t0;
        if (t0 < best)
            best = t0;
    }
    ft_map_destroy(m);
    ft_image_destroy(dst);
    return best;
}

/* Contact sheet: neutral, the six units at weight 1, eyes closed; the face
 * cropped and shown at 2x. */
static int ft__sheet(const ft_image *img, const ft_landmarks *lm, const char *out, int toon,
                     int scale)
{
    static const char *const labels[8] = {"neutral", "happiness", "sadness", "fear",
                                          "anger", "disgust", "surprise", "eyes 0"};
    ft_rig rig;
    ft_animator *an = NULL;
    ft_image *frame = NULL, *styled = NULL, *sheet = NULL;
    ft_rect bb = ft_landmarks_bbox(lm);
    ft_toon_opts to;
    int cw, ch, cx, cy, k, x, y, c;
    if (ft_rig_from_landmarks(lm, img->width, img->height, &rig) != FT_OK ||
        ft_animator_create(&rig, img->width, img->height, &an) != FT_OK ||
        ft_image_create(img->width, img->height, 3, &frame) != FT_OK ||
        ft_image_create(img->width, img->height, 3, &styled) != FT_OK)
        return 1;
    cw = (int)(bb.w * 1.5f);
    ch = (int)(bb.h * 1.45f);
    cx = (int)(bb.x + 0.5f * bb.w) - cw / 2;
    cy = (int)(bb.y + 0.45f * bb.h) - ch / 2;
    if (ft_image_create(4 * cw * scale, 2 * ch * scale, 3, &sheet) != FT_OK)
        return 1;
    if (toon && ft_toon_preset("toon", &to) != FT_OK)
        return 1;
    for (k = 0; k < 8; k++) {
        ft_rig_params p;
        ft_expr_mix mix;
        const ft_image *show = frame;
        ft_expr_mix_zero(&mix);
        if (k >= 1 && k <= 6)
            mix.w[k - 1] = 1.0f;
        ft_expr_to_params(&mix, &p);
        if (k == 7)
            ft_rig_params_apply_controls(&p, 0.0f, 0.0f, 0.0f);
        if (ft_animator_render(an, img, &p, NULL, frame) != FT_OK)
            return 1;
        if (toon) {
            if (ft_toon_apply(frame, &to, styled) != FT_OK)
                return 1;
            show = styled;
        }
        for (y = 0; y < ch * scale; y++)
            for (x = 0; x < cw * scale; x++) {
                float sx = (float)cx + ((float)x + 0.5f) / scale - 0.5f;
                float sy = (float)cy + ((float)y + 0.5f) / scale - 0.5f;
                int ix = (int)sx, iy = (int)sy;
                float fx = sx - ix, fy = sy - iy;
                uint8_t *d = ft_image_px(sheet, (k % 4) * cw * scale + x, (k / 4) * ch * scale + y);
                if (ix < 0 || iy < 0 || ix + 1 >= img->width || iy + 1 >= img->height)
                    continue;
                for (c = 0; c < 3; c++) {
                    const uint8_t *a = ft_image_px(show, ix, iy), *b = ft_image_px(show, ix + 1, iy);
                    const uint8_t *e = ft_image_px(show, ix, iy + 1), *f = ft_image_px(show, ix + 1, iy + 1);
                    float v = (a[c] * (1 - fx) + b[c] * fx) * (1 - fy) + (e[c] * (1 - fx) + f[c] * fx) * fy;
                    d[c] = (uint8_t)(v + 0.5f);
                }
            }
        printf("sheet cell %d: %s\n", k, labels[k]);
    }
    if (ft_image_save_png(sheet, out) != FT_OK)
        return 1;
    printf("wrote %s (%dx%d): row 1 neutral happiness sadness fear, row 2 anger disgust surprise eyes-closed\n",
           out, sheet->width, sheet->height);
    ft_image_destroy(sheet);
    ft_image_destroy(frame);
    ft_image_destroy(styled);
    ft_animator_destroy(an);
    return 0;
}

/* Real faces: for every NAME.pts with its NAME.jpg, the rig builds, the six
 * units at weight 1 and 2 fold nowhere (finite-difference Jacobian > 0 away
 * from the lid seams and the mouth cavity), --eyes 0 closes the moved lid
 * landmarks (EAR <= 0.05), and the frame time. */
#include <dirent.h>

static float ft__ear(const ft_landmarks *lm, int o)
{
    const ft_point *p = lm->pt + o;
    float v1 = hypotf(p[1].x - p[5].x, p[1].y - p[5].y);
    float v2 = hypotf(p[2].x - p[4].x, p[2].y - p[4].y);
    float h = hypotf(p[0].x - p[3].x, p[0].y - p[3].y);
    return (v1 + v2) / (2.0f * h);
}

/* The same, with the lid distances measured across the eye's axis only
 * (annotations often put an upper and a lower lid point at different x). */
static float ft__vear(const ft_landmarks *lm, int o, const ft_eye_rig *e)
{
    const ft_point *p = lm->pt + o;
    float nx = e->uy, ny = -e->ux;
    float v1 = fabsf((p[1].x - p[5].x) * nx + (p[1].y - p[5].y) * ny);
    float v2 = fabsf((p[2].x - p[4].x) * nx + (p[2].y - p[4].y) * ny);
    float h = hypotf(p[0].x - p[3].x, p[0].y - p[3].y);
    return (v1 + v2) / (2.0f * h);
}

static long ft__folds(const ft_animator *an)
{
    const ft_map *m = ft_animator_map(an);
    long bad = 0;
    int x, y;
    for (y = m->roi_y0; y < m->roi_y1 - 1; y++)
        for (x = m->roi_x0; x < m->roi_x1 - 1; x++) {
            const float *a = m->xy + ((size_t)y * m->width + x) * 2;
            const float *b = a + 2, *c = a + (size_t)m->width * 2;
            float j00 = b[0] - a[0], j10 = b[1] - a[1], j01 = c[0] - a[0], j11 = c[1] - a[1];
            if (fabsf(j10) + fabsf(j11) > 2.5f || fabsf(j00) + fabsf(j01) > 2.5f)
                continue;
            if (ft_animator_cavity(an, x, y) > 0.0f || ft_animator_cavity(an, x + 1, y) > 0.0f ||
                ft_animator_cavity(an, x, y + 1) > 0.0f)
                continue;
            if (!(j00 * j11 - j01 * j10 > 0.0f))
                bad++;
        }
    return bad;
}

static int ft__real(const char *dir, int max)
{
    DIR *d = opendir(dir);
    struct dirent *de;
    int faces = 0, rig_fail = 0, fold_faces = 0, open_fail = 0, e, vopen_fail = 0;
    long folds = 0, folds1 = 0;
    double vear_max = 0.0;
    double ms = 0.0, ear_max = 0.0;
    if (!d) {
        printf("bench_anim: %s is absent, skipping the real-face checks\n", dir);
        return 0;
    }
    while ((de = readdir(d)) && faces < max) {
        char pts[1024], jpg[1024];
        size_t n = strlen(de->d_name);
        ft_landmarks lm, moved;
        ft_image *img = NULL, *dst = NULL;
        ft_rig rig;
        ft_animator *an = NULL;
        long f0 = 0;
        if (n < 5 || strcmp(de->d_name + n - 4, ".pts") != 0)
            continue;
        snprintf(pts, sizeof pts, "%s/%s", dir, de->d_name);
        snprintf(jpg, sizeof jpg, "%s/%.*s.jpg", dir, (int)(n - 4), de->d_name);
        if (ft_landmarks_load(pts, 0, &lm, NULL) != FT_OK ||
            ft_image_load(jpg, NULL, &img) != FT_OK)
            continue;
        faces++;
        if (ft_rig_from_landmarks(&lm, img->width, img->height, &rig) != FT_OK ||
            ft_animator_create(&rig, img->width, img->height, &an) != FT_OK ||
            ft_image_create(img->width, img->height, img->channels, &dst) != FT_OK) {
            rig_fail++;
            ft_image_destroy(img);
            ft_image_destroy(dst);
            continue;
        }
        for (e = 0; e < 2 * FT_EXPR_COUNT; e++) {
            ft_expr_mix mix;
            ft_rig_params p;
            double t0;
            ft_expr_mix_zero(&mix);
            mix.w[e % FT_EXPR_COUNT] = e < FT_EXPR_COUNT ? 1.0f : 2.0f;
            ft_expr_to_params(&mix, &p);
            t0 = ft_bench_now_ms();
            if (ft_animator_render(an, img, &p, NULL, dst) != FT_OK)
                return 1;
            ms += ft_bench_now_ms() - t0;
            {
                long nf = ft__folds(an);
                f0 += nf;
                if (e < FT_EXPR_COUNT)
                    folds1 += nf;
            }
        }
        {
            ft_rig_params p;
            ft_rig_params_neutral(&p);
            ft_rig_params_apply_controls(&p, 0.0f, 0.0f, 0.0f);
            ft_animator_landmarks(an, &p, &moved);
            if (ft__ear(&moved, 36) > ear_max) ear_max = ft__ear(&moved, 36);
            if (ft__ear(&moved, 42) > ear_max) ear_max = ft__ear(&moved, 42);
            if (ft__ear(&moved, 36) > 0.05f || ft__ear(&moved, 42) > 0.05f)
                open_fail++;
            {
                float v0 = ft__vear(&moved, 36, &rig.eye[0]), v1 = ft__vear(&moved, 42, &rig.eye[1]);
                if (v0 > vear_max) vear_max = v0;
                if (v1 > vear_max) vear_max = v1;
                if (v0 > 0.05f || v1 > 0.05f)
                    vopen_fail++;
            }
        }
        if (f0 > 0)
            fold_faces++;
        folds += f0;
        ft_animator_destroy(an);
        ft_image_destroy(img);
        ft_image_destroy(dst);
    }
    closedir(d);
    printf("real faces: %d (%s), rig refused %d\n", faces, dir, rig_fail);
    printf("  six units at weight 1 and 2: %ld folded pixel pairs (%ld at weight 1) on %d faces;"
           " ROI pixel pairs checked per frame ~1e4-1e5\n", folds, folds1, fold_faces);
    printf("  --eyes 0: max EAR of the moved lid landmarks %.4f (faces above 0.05: %d);\n"
           "           measured across the eye axis: max %.4f (faces above 0.05: %d)\n",
           ear_max, open_fail, vear_max, vopen_fail);
    printf("  mean render (map + remap + cavity) %.3f ms per frame, 1 thread, ~%dx%d crops\n",
           faces > rig_fail ? ms / (2.0 * FT_EXPR_COUNT * (faces - rig_fail)) : 0.0, 350, 350);
    return 0;
}

/* The 1920x1080 canvas (photo 0) or the photo alone (1): one thread
 * count, or rounds of 1 and 2 threads in turn (frames frames each) with
 * each round's 1 / 2 ratio of the mean frame time: both sides of a ratio
 * see the same machine load. */
static int ft__bench_hd(const ft_image *img, const ft_landmarks *lm, int frames,
                        int only_threads, int rounds, int photo)
{
    ft_landmarks lm_big = *lm;
    ft_image *big = NULL;
    ft__bench_res r1, r2;
    double ratio[64], cpu[64], best1 = 1e30, best2 = 1e30;
    int k, n;
    if (photo && ft_image_convert(img, img->channels, &big) != FT_OK)
        return 1;
    if (!photo)
        big = ft__canvas(img, lm, 1920, 1080, &lm_big);
    if (only_threads > 0) {
        ft__bench(big, &lm_big, only_threads, frames, &r1);
        printf("%dx%d, %d thread%s: %.3f ms/frame mean (map %.3f + remap %.3f), median %.3f, min %.3f over %d frames\n",
               big->width, big->height, only_threads, only_threads > 1 ? "s" : "", r1.total_ms, r1.map_ms, r1.remap_ms,
               r1.med_ms, r1.min_ms, frames);
        ft_image_destroy(big);
        return 0;
    }
    n = rounds < 1 ? 5 : (rounds > 64 ? 64 : rounds);
    for (k = 0; k < n; k++) {
        ft__bench(big, &lm_big, 1, frames, &r1);
        ft__bench(big, &lm_big, 2, frames, &r2);
        ratio[k] = r1.total_ms / r2.total_ms;
        if (r1.med_ms < best1) best1 = r1.med_ms;
        if (r2.med_ms < best2) best2 = r2.med_ms;
        cpu[k] = (r1.cpu_map_ms + r1.cpu_remap_ms) / (r2.cpu_map_ms + r2.cpu_remap_ms);
        printf("round %d: 1 thread %.3f ms/frame (median %.3f), 2 threads %.3f (median %.3f): %.2fx;"
               " calling thread's CPU %.3f vs %.3f ms: %.2fx\n",
               k + 1, r1.total_ms, r1.med_ms, r2.total_ms, r2.med_ms, ratio[k],
               r1.cpu_map_ms + r1.cpu_remap_ms, r2.cpu_map_ms + r2.cpu_remap_ms, cpu[k]);
    }
    qsort(ratio, (size_t)n, sizeof *ratio, ft__cmp);
    qsort(cpu, (size_t)n, sizeof *cpu, ft__cmp);
    printf("%dx%d map + remap, 2 threads vs 1: median ratio %.2fx over %d rounds "
           "(best round medians: %.3f vs %.3f ms, %.2fx); calling thread's CPU: median %.2fx\n",
           big->width, big->height, ratio[n / 2], n, best1, best2, best1 / best2, cpu[n / 2]);
    ft_image_destroy(big);
    return 0;
}

int main(int argc, char **argv)
{
    const char *img_path = FT_DATA_DIR "/astronaut.png", *pts_path = NULL, *sheet = NULL;
    ft_image *img = NULL, *big = NULL;
    ft_landmarks lm, lm_big;
    int frames = 150, toon = 0, scale = 2, max = 1000000, i, t, argi = 0;
    int hd = 0, photo = 0, only_threads = 0, rounds = 0;
    const char *real = NULL;
    ft__bench_res r;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--frames") == 0 && i + 1 < argc)
            frames = atoi(argv[++i]);
        else if (strcmp(argv[i], "--sheet") == 0 && i + 1 < argc)
            sheet = argv[++i];
        else if (strcmp(argv[i], "--scale") == 0 && i + 1 < argc)
            scale = atoi(argv[++i]);
        else if (strcmp(argv[i], "--real") == 0 && i + 1 < argc)
            real = argv[++i];
        else if (strcmp(argv[i], "--max") == 0 && i + 1 < argc)
            max = atoi(argv[++i]);
        else if (strcmp(argv[i], "--toon") == 0)
            toon = 1;
        else if (strcmp(argv[i], "--hd") == 0)
            hd = 1;
        else if (strcmp(argv[i], "--photo") == 0)
            hd = photo = 1;
        else if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc)
            only_threads = atoi(argv[++i]);
        else if (strcmp(argv[i], "--rounds") == 0 && i + 1 < argc)
            rounds = atoi(argv[++i]);
        else if (argi == 0) {
            img_path = argv[i];
            argi++;
        } else
            pts_path = argv[i];
    }
    if (frames < 1)
        frames = 1;
    if (real)
        return ft__real(real, max);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        lm.pt[i].x = ft__astronaut_pts[i][0];
        lm.pt[i].y = ft__astronaut_pts[i][1];
    }
    if (pts_path && ft_landmarks_load(pts_path, 0, &lm, NULL) != FT_OK) {
        fprintf(stderr, "bench_anim: cannot read %s\n", pts_path);
        return 1;
    }
    if (access(img_path, R_OK) == 0 && ft_image_load(img_path, NULL, &img) == FT_OK) {
        if (img->channels != 3) {
            ft_image *rgb = NULL;
            if (ft_image_convert(img, 3, &rgb) != FT_OK)
                return 1;
            ft_image_destroy(img);
            img = rgb;
        }
        printf("image: %s (%dx%d)\n", img_path, img->width, img->height);
    } else {
        int x, y;
        printf("image: %s absent, synthetic 512x512 (timings only)\n", img_path);
        if (ft_image_create(512, 512, 3, &img) != FT_OK)
            return 1;
        for (y = 0; y < 512; y++)
            for (x = 0; x < 512; x++) {
                uint8_t *q = ft_image_px(img, x, y);
                q[0] = (uint8_t)(x / 2);
                q[1] = (uint8_t)(y / 2);
                q[2] = (uint8_t)(((x / 8) + (y / 8)) & 1 ? 200 : 60);
            }
    }
    if (sheet)
        return ft__sheet(img, &lm, sheet, toon, scale < 1 ? 1 : (scale > 4 ? 4 : scale));

    if (hd)
        return ft__bench_hd(img, &lm, frames, only_threads, rounds, photo);
    printf("naive float bilinear remap, full %dx%dx3 frame: %.2f ms CPU (best of 20)\n",
           img->width, img->height, ft__bench_full_remap(img, 1, 20));
    printf("fixed-point remap, full %dx%dx3 frame, 1 thread: %.2f ms CPU (best of 20)\n",
           img->width, img->height, ft__bench_full_remap(img, 0, 20));
    big = ft__canvas(img, &lm, 1920, 1080, &lm_big);
    {
        /* the photo, then the 1920x1080 canvas; 1 and 2 threads each */
        const ft_image *ims[2] = {img, big};
        const ft_landmarks *lms[2] = {&lm, &lm_big};
        int c;
        for (c = 0; c < 2; c++)
            for (t = 1; t <= 2; t++) {
                ft__bench(ims[c], lms[c], t, frames, &r);
                printf("%dx%d, %d thread%s: %.3f ms/frame mean (map %.3f + remap %.3f), median %.3f, min %.3f over %d frames\n",
                       ims[c]->width, ims[c]->height, t, t > 1 ? "s" : "", r.total_ms,
                       r.map_ms, r.remap_ms, r.med_ms, r.min_ms, frames);
                /* the calling thread's CPU time: with 2 threads, the part
                 * of the work the helper did not take off it */
                printf("%dx%d, %d thread%s, calling thread's CPU time: %.3f ms/frame mean (map %.3f + remap %.3f), median %.3f\n",
                       ims[c]->width, ims[c]->height, t, t > 1 ? "s" : "",
                       r.cpu_map_ms + r.cpu_remap_ms, r.cpu_map_ms, r.cpu_remap_ms,
                       r.cpu_med_ms);
            }
    }
    ft_image_destroy(big);
    ft_image_destroy(img);
    return 0;
}
