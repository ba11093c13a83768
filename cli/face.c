/* The per-photo pipeline of render / animate / demo. */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "face.h"
#include "progress.h"

int ft_cli_get_landmarks(const char *image_path, const ft_image *img,
                         const char *points, int face_index,
                         const ft_shape_model *model, const ft_detector *detector,
                         const char *model_path, ft_landmarks *out)
{
    char detail[256] = "";
    ft_status st;
    ft_shape_model *own = NULL;
    ft_detector *det = NULL;
    ft_detect_opts dop;
    ft_fit_opts fo;
    ft_face *faces = NULL;
    int nf = 0, rc = FT_EXIT_OK;

    if (points) {
        st = ft_landmarks_load(points, face_index, out, NULL);
        if (st != FT_OK)
            return ft_cli_fail_status(points, st);
        if (ft_landmarks_check(out, img->width, img->height,
                               0.25f * (float)(img->width + img->height)) != FT_OK)
            return ft_cli_fail(points, "the points lie outside the %dx%d image",
                               img->width, img->height);
        return FT_EXIT_OK;
    }
    if (!model) {
        st = ft_shape_model_load(model_path, &own, detail, sizeof detail);
        if (st != FT_OK)
            return ft_cli_fail(model_path ? model_path : "model", "%s",
                               detail[0] ? detail : ft_strerror(st));
        model = own;
    }
    if (!detector) {
        st = ft_detector_load(NULL, &det, detail, sizeof detail);
        if (st != FT_OK) {
            rc = ft_cli_fail("detector", "%s (give the landmarks with --points)",
                             detail[0] ? detail : ft_strerror(st));
            goto done;
        }
        detector = det;
    }
    ft_detect_opts_init(&dop);
    dop.find_eyes = 1;
    if (face_index > 0)
        ft_cli_detect_every_size(&dop, img); /* not the largest face */
    st = ft_detect(detector, img, &dop, &faces, &nf);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(image_path, st);
        goto done;
    }
    if (nf == 0) {
        rc = ft_cli_fail(image_path, "no face found (give the landmarks with --points)");
        goto done;
    }
    if (face_index >= nf) {
        rc = ft_cli_fail(image_path, "--face %d: only %d face%s found", face_index,
                         nf, nf == 1 ? "" : "s");
        goto done;
    }
    ft_fit_opts_init(&fo);
    fo.box_kind = FT_BOX_DETECTOR;
    st = ft_shape_fit(model, img, &faces[face_index].box,
                      faces[face_index].has_eyes ? faces[face_index].eye : NULL, &fo,
                      out);
    if (st != FT_OK)
        rc = ft_cli_fail(image_path, "cannot locate the landmarks: %s", ft_strerror(st));
done:
    ft_faces_free(faces);
    ft_detector_destroy(det);
    ft_shape_model_destroy(own);
    return rc;
}

void ft_cli_anim_opts_init(ft_cli_anim_opts *o, const char *style)
{
    memset(o, 0, sizeof *o);
    ft_expr_mix_zero(&o->mix);
    o->eyes = 1.0f;
    o->duration = 3.0f;
    o->fps = 25;
    o->blink = 1;
    o->seed = 1;
    o->threads = 1;
    ft_cli_style_init(&o->style, style);
}

int ft_cli_face_option(ft_cli_anim_opts *o, const char *cmd, int opt,
                       const char *arg)
{
    double v;
    long n;
    switch (opt) {
    case FT_CLI_OPT_EXPR:
        return ft_cli_parse_expr(cmd, arg, &o->mix) ? 1 : -1;
    case FT_CLI_OPT_EYES:
        if (!ft_cli_parse_float(arg, 0.0, 2.0, &v))
            break;
        o->eyes = (float)v;
        return 1;
    case FT_CLI_OPT_MOUTH:
        if (!ft_cli_parse_float(arg, -0.5, 0.8, &v))
            break;
        o->mouth = (float)v;
        return 1;
    case FT_CLI_OPT_BROWS:
        if (!ft_cli_parse_float(arg, -1.0, 1.0, &v))
            break;
        o->brows = (float)v;
        return 1;
    case FT_CLI_OPT_POINTS:
        o->points = arg;
        return 1;
    case FT_CLI_OPT_FACE:
        if (!ft_cli_parse_int(arg, 0, 1000, &n))
            break;
        o->face_index = (int)n;
        return 1;
    case FT_CLI_OPT_MODEL:
        o->model = arg;
        return 1;
    case FT_CLI_OPT_SIZE:
        if (!ft_cli_parse_int(arg, 16, 8192, &n))
            break;
        o->size = (int)n;
        return 1;
    case FT_CLI_OPT_THREADS:
        if (!ft_cli_parse_int(arg, 1, 64, &n))
            break;
        o->threads = (int)n;
        return 1;
    default:
        return 0;
    }
    {
        static const char *const what[] = {
            "--eyes must be a number in 0..2", "--mouth must be a number in -0.5..0.8",
            "--brows must be a number in -1..1", "", "--face must be an integer in 0..1000",
            "", "--size must be an integer in 16..8192", "--threads must be an integer in 1..64"};
        ft_cli_usage(cmd, "%s, not '%s'", what[opt - FT_CLI_OPT_EYES], arg);
        return -1;
    }
}

int ft_cli_face_style_option(ft_cli_anim_opts *o, const char *cmd, int opt,
                             const char *arg)
{
    int r = ft_cli_style_option(&o->style, cmd, opt, arg);
    return r ? r : ft_cli_face_option(o, cmd, opt, arg);
}

int ft_cli_parse_expr(const char *cmd, const char *arg, ft_expr_mix *mix)
{
    char detail[160] = "";
    ft_expr_mix m;
    if (ft_expr_mix_parse(arg, &m, detail, sizeof detail) != FT_OK) {
        ft_cli_usage(cmd, "--expr '%s': %s", arg, detail);
        return 0;
    }
    /* Several --expr options combine: a later one overrides the weights it
     * names and keeps the others. */
    {
        int i;
        for (i = 0; i < FT_EXPR_COUNT; i++)
            if (m.w[i] > 0.0f)
                mix->w[i] = m.w[i];
    }
    return 1;
}

/* Area-average downscale / bilinear upscale so the longer side is `size`;
 * the landmarks follow (pixel centres: p' = (p + 0.5) s - 0.5). */
static ft_status ft__resize(ft_image **img, ft_landmarks *lm, int size)
{
    ft_image *src = *img, *dst = NULL;
    int w = src->width, h = src->height, nw, nh, x, y, c, ch = src->channels, i;
    double s;
    ft_status st;
    if (size <= 0 || (w >= h ? w : h) == size)
        return FT_OK;
    s = (double)size / (double)(w >= h ? w : h);
    nw = (int)lround(w * s);
    nh = (int)lround(h * s);
    if (nw < 1) nw = 1;
    if (nh < 1) nh = 1;
    st = ft_image_create(nw, nh, ch, &dst);
    if (st != FT_OK)
        return st;
    if (s < 1.0) {
        for (y = 0; y < nh; y++) {
            int y0 = (int)floor(y / s), y1 = (int)floor((y + 1) / s);
            if (y1 <= y0) y1 = y0 + 1;
            if (y1 > h) y1 = h;
            for (x = 0; x < nw; x++) {
                int x0 = (int)floor(x / s), x1 = (int)floor((x + 1) / s), xx, yy;
                unsigned long acc[4] = {0, 0, 0, 0}, n;
                if (x1 <= x0) x1 = x0 + 1;
                if (x1 > w) x1 = w;
                for (yy = y0; yy < y1; yy++)
                    for (xx = x0; xx < x1; xx++) {
                        const uint8_t *p = ft_image_px(src, xx, yy);
                        for (c = 0; c < ch; c++)
                            acc[c] += p[c];
                    }
                n = (unsigned long)(x1 - x0) * (unsigned long)(y1 - y0);
                for (c = 0; c < ch; c++)
                    ft_image_px(dst, x, y)[c] = (uint8_t)((acc[c] + n / 2) / n);
            }
        }
    } else {
        ft_map *m = NULL;
        st = ft_map_create(nw, nh, &m);
        if (st != FT_OK) {
            ft_image_destroy(dst);
            return st;
        }
        for (y = 0; y < nh; y++)
            for (x = 0; x < nw; x++) {
                m->xy[((size_t)y * nw + x) * 2] = (float)((x + 0.5) / s - 0.5);
                m->xy[((size_t)y * nw + x) * 2 + 1] = (float)((y + 0.5) / s - 0.5);
            }
        ft_map_roi_add(m, 0, 0, nw, nh);
        st = ft_remap(src, m, NULL, dst);
        ft_map_destroy(m);
        if (st != FT_OK) {
            ft_image_destroy(dst);
            return st;
        }
    }
    for (i = 0; i < FT_NLANDMARKS; i++) {
        lm->pt[i].x = (float)((lm->pt[i].x + 0.5) * s - 0.5);
        lm->pt[i].y = (float)((lm->pt[i].y + 0.5) * s - 0.5);
    }
    ft_image_destroy(src);
    *img = dst;
    return FT_OK;
}

/* Everything a photo needs before its frames. */
typedef struct ft__cli_job {
    ft_image *img;          /* RGB, resized */
    ft_landmarks lm;        /* on img */
    ft_landmarks face;      /* the rig's landmarks (caricatured when styled) */
    ft_map *car;            /* caricature map, NULL when none */
    ft_animator *an;
    ft_image *frame;
    ft_toon *toon;
} ft__cli_job;

static void ft__job_free(ft__cli_job *j)
{
    ft_image_destroy(j->img);
    ft_image_destroy(j->frame);
    ft_map_destroy(j->car);
    ft_animator_destroy(j->an);
    ft_toon_destroy(j->toon);
}

static int ft__job_setup(const char *cmd, const char *in, const ft_cli_anim_opts *o,
                         ft__cli_job *j)
{
    char detail[256] = "";
    ft_shape_model *model = NULL;
    const ft_shape_model *use;
    ft_image *img = NULL;
    ft_status st;
    ft_rig rig;
    int rc;

    memset(j, 0, sizeof *j);
    st = ft_image_load(in, NULL, &img);
    if (st != FT_OK)
        return ft_cli_fail_status(in, st);
    if (img->channels != 3) {
        ft_image *rgb = NULL;
        st = ft_image_convert(img, 3, &rgb);
        ft_image_destroy(img);
        if (st != FT_OK)
            return ft_cli_fail_status(in, st);
        img = rgb;
    }
    j->img = img;
    if (!o->shared_model && (!o->points || ft_cli_style_needs_mean(&o->style))) {
        st = ft_shape_model_load(o->model, &model, detail, sizeof detail);
        if (st != FT_OK) {
            rc = ft_cli_fail(o->model ? o->model : "model", "%s",
                             detail[0] ? detail : ft_strerror(st));
            goto fail;
        }
    }
    use = o->shared_model ? o->shared_model : model;
    rc = ft_cli_get_landmarks(in, j->img, o->points, o->face_index, use,
                              o->shared_detector, o->model, &j->lm);
    if (rc != FT_EXIT_OK)
        goto fail;
    st = ft__resize(&j->img, &j->lm, o->size);
    if (st != FT_OK) {
        rc = ft_cli_fail(in, "cannot resize: %s", ft_strerror(st));
        goto fail;
    }
    j->face = j->lm;
    if (ft_cli_style_has_caricature(&o->style)) {
        st = ft_cli_style_caricature(&o->style, use, &j->lm, j->img->width,
                                     j->img->height, &j->car, &j->face);
        if (st != FT_OK) {
            rc = ft_cli_fail(in, "cannot build the caricature: %s", ft_strerror(st));
            goto fail;
        }
    }
    st = ft_rig_from_landmarks(&j->face, j->img->width, j->img->height, &rig);
    if (st != FT_OK) {
        rc = ft_cli_fail(in, "cannot rig the face: %s", ft_strerror(st));
        goto fail;
    }
    st = ft_animator_create(&rig, j->img->width, j->img->height, &j->an);
    if (st == FT_OK)
        st = ft_image_create(j->img->width, j->img->height, 3, &j->frame);
    if (st == FT_OK && o->style.toon)
        st = ft_toon_create(&o->style.toon_opts, &j->toon);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(cmd, st);
        goto fail;
    }
    ft_shape_model_destroy(model);
    return FT_EXIT_OK;
fail:
    ft_shape_model_destroy(model);
    ft__job_free(j);
    memset(j, 0, sizeof *j);
    return rc;
}

/* One frame for parameters p: expression map o caricature map, one remap,
 * then the style. *out is new (caller destroys). */
static ft_status ft__job_frame(ft__cli_job *j, const ft_cli_anim_opts *o,
                               const ft_rig_params *p, ft_image **out)
{
    ft_render_opts ro;
    ft_status st;
    ft_render_opts_init(&ro);
    ro.threads = o->threads;
    st = ft_animator_render_with(j->an, j->img, p, j->car, &ro, j->frame);
    if (st != FT_OK)
        return st;
    return ft_cli_style_toon(&o->style, j->toon, j->frame, out);
}

static int ft__ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

int ft_cli_render_one(const char *cmd, const char *in, const char *out,
                      const ft_cli_anim_opts *o)
{
    ft__cli_job j;
    ft_rig_params p;
    ft_image *styled = NULL;
    ft_status st;
    int rc = ft__job_setup(cmd, in, o, &j);
    if (rc != FT_EXIT_OK)
        return rc;
    ft_expr_to_params(&o->mix, &p);
    ft_rig_params_apply_controls(&p, o->eyes, o->mouth, o->brows);
    st = ft__job_frame(&j, o, &p, &styled);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(in, st);
        goto done;
    }
    st = (ft__ends_with(out, ".jpg") || ft__ends_with(out, ".jpeg"))
             ? ft_image_save_jpeg(styled, 92, out)
             : ft_image_save_png(styled, out);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(out, st);
        goto done;
    }
    if (o->points_out) {
        ft_landmarks moved;
        char *text = NULL;
        ft_animator_landmarks(j.an, &p, &moved);
        st = ft_landmarks_format_pts(&moved, &text);
        if (st == FT_OK)
            st = ft_write_file_atomic(o->points_out, text, strlen(text));
        free(text);
        if (st != FT_OK)
            rc = ft_cli_fail_status(o->points_out, st);
    }
done:
    ft_image_destroy(styled);
    ft__job_free(&j);
    return rc;
}

int ft_cli_animate_one(const char *cmd, const char *in, const char *out,
                       const ft_cli_anim_opts *o)
{
    ft__cli_job j;
    ft_timeline *tl = NULL;
    ft_anim_writer *w = NULL;
    ft_progress *prog = NULL;
    ft_anim_opts ao;
    ft_status st;
    char detail[256] = "";
    int rc, i, n, fps;

    if (o->timeline || o->timeline_json) {
        uint8_t *buf = NULL;
        size_t len = 0;
        const char *name = o->timeline ? o->timeline : "timeline";
        if (o->timeline) {
            st = ft_read_file(o->timeline, (size_t)1 << 20, &buf, &len);
            if (st != FT_OK)
                return ft_cli_fail_status(o->timeline, st);
        }
        st = o->timeline
                 ? ft_timeline_parse_json((const char *)buf, len, &tl, detail, sizeof detail)
                 : ft_timeline_parse_json(o->timeline_json, strlen(o->timeline_json), &tl,
                                          detail, sizeof detail);
        free(buf);
        if (st != FT_OK)
            return ft_cli_fail(name, "%s", detail[0] ? detail : ft_strerror(st));
        if (!o->blink)
            ft_timeline_set_blink(tl, 0);
    } else {
        st = ft_timeline_create_default(&o->mix, o->duration, o->fps, o->loop,
                                        o->blink, &tl);
        if (st != FT_OK)
            return ft_cli_fail(cmd, "cannot make the timeline: %s", ft_strerror(st));
        ft_timeline_set_seed(tl, o->seed);
    }
    rc = ft__job_setup(cmd, in, o, &j);
    if (rc != FT_EXIT_OK) {
        ft_timeline_destroy(tl);
        return rc;
    }
    ft_anim_opts_init(&ao);
    ao.format = o->format ? (ft_anim_format)o->format : ft_anim_format_from_path(out);
    if (ao.format == FT_ANIM_UNKNOWN)
        ao.format = FT_ANIM_PNG_FRAMES;
    ao.loop_count = 0;
    st = ft_anim_writer_create(j.img->width, j.img->height, &ao, &w);
    if (st != FT_OK) {
        rc = ft_cli_fail(out, "cannot start the animation: %s", ft_strerror(st));
        goto done;
    }
    n = ft_timeline_frames(tl);
    fps = ft_timeline_fps(tl);
    prog = ft_progress_start(in, n, o->quiet);
    for (i = 0; i < n; i++) {
        ft_rig_params p;
        ft_image *styled = NULL;
        ft_timeline_eval(tl, ft_timeline_frame_time(tl, i), &p);
        if (!o->timeline && !o->timeline_json)
            ft_rig_params_apply_controls(&p, o->eyes, o->mouth, o->brows);
        st = ft__job_frame(&j, o, &p, &styled);
        if (st == FT_OK)
            st = ft_anim_writer_add(w, styled, (int)((long)i * 1000 / fps));
        ft_image_destroy(styled);
        if (st != FT_OK) {
            const char *msg = ft_anim_writer_last_error(w);
            rc = ft_cli_fail(out, "frame %d: %s", i,
                             msg && *msg ? msg : ft_strerror(st));
            goto done;
        }
        ft_progress_step(prog, 1);
    }
    st = ft_anim_writer_finish(w, out, (int)((long)n * 1000 / fps));
    if (st != FT_OK) {
        const char *msg = ft_anim_writer_last_error(w);
        rc = ft_cli_fail(out, "%s", msg && *msg ? msg : ft_strerror(st));
    }
done:
    ft_progress_end(prog, rc == FT_EXIT_OK);
    ft_anim_writer_destroy(w);
    ft_timeline_destroy(tl);
    ft__job_free(&j);
    return rc;
}
