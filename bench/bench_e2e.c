/* End to end: one photo to a 2 s, 25 fps, 512 px looping GIF, the way
 * `facetoon animate photo.jpg -o out.gif` does it, with the time of each
 * stage: load, detect, fit (ASM), frames (rig maps + remap), toon, encode
 * (GIF writer add + finish). Goal (issue 7): <= 1.0 s wall on this machine.
 * Usage: bench_e2e [PHOTO] [REPEATS] [THREADS] [OUT.gif]
 *        (default data/astronaut.png, 3, 1, /tmp/ft_bench_e2e.gif)
 * THREADS goes to the remap and the GIF writer; stages run one after the
 * other in one process, as in the CLI. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_common.h"
#include "facetoon/facetoon.h"
#include "facetoon/detect.h"
#include "facetoon/expr.h"
#include "facetoon/rig.h"
#include "facetoon/shape.h"
#include "facetoon/toon.h"

#define FPS 25
#define SECONDS 2.0f

typedef struct {
    double load, detect, fit, setup, frames, toon, encode, total;
} split;

static int fail(const char *what, ft_status st)
{
    fprintf(stderr, "bench_e2e: %s: %s\n", what, ft_strerror(st));
    return 1;
}

static int run_once(const char *path, int threads, const char *out,
                    ft_detector *det, ft_shape_model *model, split *sp,
                    int *nframes)
{
    double t0 = ft_bench_now_ms(), t;
    ft_image *img = NULL, *rgb = NULL, *frame = NULL, *toon = NULL;
    ft_face *faces = NULL;
    int nf = 0, i, n;
    ft_detect_opts dopt;
    ft_fit_opts fo;
    ft_landmarks lm;
    ft_rig rig;
    ft_animator *an = NULL;
    ft_timeline *tl = NULL;
    ft_expr_mix mix;
    ft_render_opts ro;
    ft_toon_opts to;
    ft_toon *tn = NULL;
    ft_anim_opts ao;
    ft_anim_writer *wr = NULL;
    ft_status st;

    memset(sp, 0, sizeof *sp);
    /* load */
    if ((st = ft_image_load(path, NULL, &img)) != FT_OK)
        return fail(path, st);
    if (img->channels != 3) {
        if ((st = ft_image_convert(img, 3, &rgb)) != FT_OK)
            return fail("convert", st);
        ft_image_destroy(img);
        img = rgb;
    }
    t = ft_bench_now_ms();
    sp->load = t - t0;
    /* detect */
    ft_detect_opts_init(&dopt);
    dopt.find_eyes = 1;
    if ((st = ft_detect(det, img, &dopt, &faces, &nf)) != FT_OK)
        return fail("detect", st);
    if (nf < 1) {
        fprintf(stderr, "bench_e2e: no face in %s\n", path);
        return 1;
    }
    sp->detect = ft_bench_now_ms() - t;
    t = ft_bench_now_ms();
    /* fit */
    ft_fit_opts_init(&fo);
    st = ft_shape_fit(model, img, &faces[0].box,
                      faces[0].has_eyes ? faces[0].eye : NULL, &fo, &lm);
    ft_faces_free(faces);
    if (st != FT_OK)
        return fail("fit", st);
    sp->fit = ft_bench_now_ms() - t;
    t = ft_bench_now_ms();
    /* rig, timeline, renderers, writer */
    if ((st = ft_rig_from_landmarks(&lm, img->width, img->height, &rig)) != FT_OK)
        return fail("rig", st);
    if ((st = ft_animator_create(&rig, img->width, img->height, &an)) != FT_OK)
        return fail("animator", st);
    ft_expr_mix_zero(&mix);
    mix.w[FT_EXPR_HAPPINESS] = 1.0f;
    if ((st = ft_timeline_create_default(&mix, SECONDS, FPS, 1, 1, &tl)) != FT_OK)
        return fail("timeline", st);
    ft_render_opts_init(&ro);
    ro.threads = threads;
    ft_toon_opts_init(&to);
    if ((st = ft_toon_create(&to, &tn)) != FT_OK)
        return fail("toon", st);
    if ((st = ft_image_create(img->width, img->height, 3, &frame)) != FT_OK ||
        (st = ft_image_create(img->width, img->height, 3, &toon)) != FT_OK)
        return fail("frames", st);
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_GIF;
    ao.threads = threads;
    if ((st = ft_anim_writer_create(img->width, img->height, &ao, &wr)) != FT_OK)
        return fail("writer", st);
    sp->setup = ft_bench_now_ms() - t;
    /* frames */
    n = ft_timeline_frames(tl);
    for (i = 0; i < n; i++) {
        ft_rig_params p;
        double a = ft_bench_now_ms(), b, c;
        ft_timeline_eval(tl, ft_timeline_frame_time(tl, i), &p);
        if ((st = ft_animator_render(an, img, &p, &ro, frame)) != FT_OK)
            return fail("render", st);
        b = ft_bench_now_ms();
        if ((st = ft_toon_render(tn, frame, toon)) != FT_OK)
            return fail("toon", st);
        c = ft_bench_now_ms();
        if ((st = ft_anim_writer_add(wr, toon, i * 1000 / FPS)) != FT_OK)
            return fail(ft_last_error(), st);
        sp->frames += b - a;
        sp->toon += c - b;
        sp->encode += ft_bench_now_ms() - c;
    }
    t = ft_bench_now_ms();
    if ((st = ft_anim_writer_finish(wr, out, n * 1000 / FPS)) != FT_OK)
        return fail(ft_last_error(), st);
    sp->encode += ft_bench_now_ms() - t;
    sp->total = ft_bench_now_ms() - t0;
    *nframes = n;
    ft_anim_writer_destroy(wr);
    ft_toon_destroy(tn);
    ft_timeline_destroy(tl);
    ft_animator_destroy(an);
    ft_image_destroy(frame);
    ft_image_destroy(toon);
    ft_image_destroy(img);
    return 0;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : FT_DATA_DIR "/astronaut.png";
    int reps = argc > 2 ? atoi(argv[2]) : 3;
    int threads = argc > 3 ? atoi(argv[3]) : 1;
    const char *out = argc > 4 ? argv[4] : "/tmp/ft_bench_e2e.gif";
    ft_detector *det = NULL;
    ft_shape_model *model = NULL;
    split best, sp;
    double tinit;
    int r, n = 0;
    ft_status st;

    if (reps < 1)
        reps = 1;
    tinit = ft_bench_now_ms();
    if ((st = ft_detector_load(NULL, &det)) != FT_OK) {
        fprintf(stderr, "bench_e2e: detector: %s %s\n", ft_strerror(st), ft_last_error());
        return 1;
    }
    if ((st = ft_shape_model_load(NULL, &model)) != FT_OK) {
        fprintf(stderr, "bench_e2e: shape model: %s %s\n", ft_strerror(st), ft_last_error());
        return 1;
    }
    tinit = ft_bench_now_ms() - tinit;
    memset(&best, 0, sizeof best);
    best.total = 1e30;
    for (r = 0; r < reps; r++) {
        if (run_once(path, threads, out, det, model, &sp, &n) != 0)
            return 1;
        if (sp.total < best.total)
            best = sp;
    }
    printf("bench_e2e: %s -> %s, %d frames (%.0f s at %d fps), threads %d, "
           "best of %d\n", path, out, n, (double)SECONDS, FPS, threads, reps);
    printf("  %-34s %8.1f ms (once per process, not in the total)\n",
           "load detector + shape model", tinit);
    printf("  %-34s %8.1f ms\n", "load photo", best.load);
    printf("  %-34s %8.1f ms\n", "detect", best.detect);
    printf("  %-34s %8.1f ms\n", "fit (ASM)", best.fit);
    printf("  %-34s %8.1f ms\n", "rig + timeline + set-up", best.setup);
    printf("  %-34s %8.1f ms  (%.2f ms/frame)\n", "frames (maps + remap)",
           best.frames, best.frames / (n ? n : 1));
    printf("  %-34s %8.1f ms  (%.2f ms/frame)\n", "toon", best.toon,
           best.toon / (n ? n : 1));
    printf("  %-34s %8.1f ms  (%.2f ms/frame)\n", "encode GIF (add + finish)",
           best.encode, best.encode / (n ? n : 1));
    printf("  %-34s %8.1f ms  (goal <= 1000 ms)\n", "total", best.total);
    ft_shape_model_destroy(model);
    ft_detector_destroy(det);
    return 0;
}
