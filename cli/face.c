/* The per-photo pipeline of render / animate / demo. */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/resource.h>
#include <sys/stat.h>

#include "face.h"
#include "progress.h"
#include "safety.h"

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
        if (!ft_cli_parse_int(arg, 0, FT_CLI_MAX_FACE, &n))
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
        o->threads_given = 1;
        return 1;
    case FT_CLI_OPT_METHOD:
        if (ft_cli_parse_method(arg, &o->method) != 0)
            break;
        return 1;
    case FT_CLI_OPT_FULL_SIZE:
        o->full_size = 1;
        return 1;
    default:
        return 0;
    }
    {
        static const char *const what[] = {
            "--eyes must be a number in 0..2", "--mouth must be a number in -0.5..0.8",
            "--brows must be a number in -1..1", "", "--face must be an integer in 0..100000",
            "", "--size must be an integer in 16..8192", "--threads must be an integer in 1..64",
            "--method must be ert or asm"};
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
    ft_expr_mix m;
    if (ft_expr_mix_parse(arg, &m) != FT_OK) {
        ft_cli_usage(cmd, "--expr '%s': %s", arg, ft_last_error());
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

/* The landmarks of --points FILE (face face_index of a JSON file), checked
 * against a w x h photo: a point may lie a little outside (a chin cut by
 * the frame: 10% of the shorter side); all of them in one spot are
 * degenerate. */
static int ft__cli_points(const char *points, int face_index, int w, int h,
                          ft_landmarks *out)
{
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f, margin;
    int i;
    ft_status st = ft_landmarks_load(points, face_index, out, NULL);
    if (st == FT_ERR_TOO_LARGE)
        return ft_cli_fail(points, "landmarks file over the %zu MB limit",
                           FT_LANDMARKS_MAX_BYTES >> 20);
    if (st != FT_OK)
        return ft_cli_fail_status(points, st);
    margin = 0.1f * (float)(w < h ? w : h) + 2.0f;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        float x = out->pt[i].x, y = out->pt[i].y;
        if (!isfinite(x) || !isfinite(y) || x < -margin || y < -margin ||
            x > (float)w - 1 + margin || y > (float)h - 1 + margin)
            return ft_cli_fail(points, "point %d (%g, %g) lies outside the %dx%d image",
                               i + 1, (double)x, (double)y, w, h);
        if (x < x0) x0 = x;
        if (x > x1) x1 = x;
        if (y < y0) y0 = y;
        if (y > y1) y1 = y;
    }
    if (x1 - x0 < 4.0f || y1 - y0 < 4.0f)
        return ft_cli_fail(points, "the points are degenerate (they span %gx%g "
                           "pixels; a face needs at least 4x4)",
                           (double)(x1 - x0), (double)(y1 - y0));
    return FT_EXIT_OK;
}

unsigned long long ft_cli_memory_available(void)
{
    unsigned long long avail = 0;
    struct rlimit rl;
    FILE *fp = fopen("/proc/meminfo", "r");
    char line[256];
    while (fp && fgets(line, sizeof line, fp))
        if (sscanf(line, "MemAvailable: %llu kB", &avail) == 1) {
            avail *= 1024ull;
            break;
        }
    if (fp)
        fclose(fp);
    if (getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY &&
        (avail == 0 || rl.rlim_cur < avail))
        avail = rl.rlim_cur;
    if (getrlimit(RLIMIT_DATA, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY &&
        (avail == 0 || rl.rlim_cur < avail))
        avail = rl.rlim_cur;
    return avail;
}

long ft_cli_memory_limit(ft_load_opts *lo)
{
    unsigned long long avail = ft_cli_memory_available(), px;
    if (avail == 0)
        return 0;
    px = avail / FT_CLI_BYTES_PER_PIXEL;
    if (px < lo->max_pixels || lo->max_pixels == 0)
        lo->max_pixels = px ? px : 1;
    return (long)(avail >> 20);
}

void ft_cli_face_free(ft_cli_face *f)
{
    ft_pipeline_destroy(f->pl);
    ft_shape_model_destroy(f->model);
    f->pl = NULL;
    f->model = NULL;
}

int ft_cli_face_create(const char *in, const ft_cli_anim_opts *o, ft_cli_face *f)
{
    ft_image *img = NULL;
    ft_shape_model *model = NULL;
    ft_detector *det = NULL;
    ft_pipeline_opts po;
    ft_landmarks lm;
    ft_status st;
    int rc = FT_EXIT_OK;

    int full_w = 0, full_h = 0;
    long mem_mb = 0;
    ft_load_opts lo;

    f->pl = NULL;
    f->model = NULL;
    /* A capped working size unless --full-size: a 40 MP photo is decoded
     * straight to FT_CLI_WORK_SIZE (rows averaged as they are decoded), and
     * at full size the memory is checked from the header first. */
    ft_load_opts_init(&lo);
    if (!o->full_size)
        lo.max_side = o->size > FT_CLI_WORK_SIZE ? o->size : FT_CLI_WORK_SIZE;
    if (o->full_size) {
        mem_mb = ft_cli_memory_limit(&lo);
    } else if (o->size > FT_CLI_WORK_SIZE) {
        /* decoded shrunk (or grown) to --size: at most size x size pixels
         * to work on, whatever the photo's own size */
        unsigned long long avail = ft_cli_memory_available(),
                           need = (unsigned long long)o->size * (unsigned long long)o->size *
                                  FT_CLI_BYTES_PER_PIXEL;
        if (avail > 0 && need > avail)
            return ft_cli_fail(in, "--size %d needs up to %llu MB of memory, %llu MB are "
                               "available: give a smaller --size", o->size, need >> 20,
                               avail >> 20);
    }
    st = ft_image_load_sized(in, &lo, &img, &full_w, &full_h);
    /* the memory's pixel limit, not the side or the file size limit (their
     * refusals say so, and are printed as they are) */
    if (st == FT_ERR_TOO_LARGE && mem_mb > 0 && lo.max_pixels < FT_DEFAULT_MAX_PIXELS &&
        strstr(ft_last_error(), "pixel limit"))
        return ft_cli_fail(in, "too large to work on at full size with the %ld MB of "
                           "memory available (%d bytes a pixel are needed): drop "
                           "--full-size or give --size", mem_mb, FT_CLI_BYTES_PER_PIXEL);
    if (st != FT_OK)
        return ft_cli_fail_status(in, st);
    ft_pipeline_opts_init(&po);
    /* The model and the cascades are loaded here (rather than by the
     * pipeline) so that their errors name the file and the way around. */
    po.model = o->shared_model;
    if (!po.model && (!o->points || ft_cli_style_needs_mean(&o->style))) {
        st = ft_shape_model_load(o->model, &model);
        if (st != FT_OK) {
            rc = ft_cli_fail(o->model ? o->model : "model", "%s", ft_last_error());
            goto done;
        }
        po.model = model;
    }
    if (o->points) {
        /* the points are on the full-size photo: checked there, then moved
         * onto the working image (pixel centres, as ft_image_resize) */
        rc = ft__cli_points(o->points, o->face_index, full_w, full_h, &lm);
        if (rc != FT_EXIT_OK)
            goto done;
        if (full_w != img->width || full_h != img->height) {
            double s = (double)(img->width >= img->height ? img->width : img->height) /
                       (double)(full_w >= full_h ? full_w : full_h);
            int i;
            for (i = 0; i < FT_NLANDMARKS; i++) {
                lm.pt[i].x = (float)((lm.pt[i].x + 0.5) * s - 0.5);
                lm.pt[i].y = (float)((lm.pt[i].y + 0.5) * s - 0.5);
            }
        }
        po.landmarks = &lm;
    } else {
        po.detector = o->shared_detector;
        if (!po.detector) {
            st = ft_detector_load(NULL, &det);
            if (st != FT_OK) {
                rc = ft_cli_fail("detector", "%s (give the landmarks with --points)",
                                 ft_last_error());
                goto done;
            }
            po.detector = det;
        }
    }
    po.face_index = o->face_index;
    po.model_path = o->model;
    po.size = o->size;
    po.caricature = o->style.caricature;
    po.style = o->style.name;
    po.threads = o->threads;
    po.fit_method = o->method;
    if (!o->timeline && !o->timeline_obj) {
        po.eyes = o->eyes;
        po.mouth = o->mouth;
        po.brows = o->brows;
    }
    st = ft_pipeline_create(img, &po, &f->pl);
    if (st != FT_OK) {
        const char *d = ft_last_error();
        if (st == FT_ERR_NO_FACE && strncmp(d, "no face", 7) == 0)
            rc = ft_cli_fail(in, "%s (give the landmarks with --points)", d);
        else if (st == FT_ERR_NO_FACE)
            rc = ft_cli_fail(in, "--face %d: %s", o->face_index, d);
        else
            rc = ft_cli_fail(in, "%s", *d ? d : ft_strerror(st));
    }
done:
    /* The pipeline reads the model it was given until it is destroyed. */
    if (f->pl)
        f->model = model;
    else
        ft_shape_model_destroy(model);
    ft_detector_destroy(det);
    ft_image_destroy(img);
    return rc;
}

static int ft__ends_with(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcasecmp(s + n - m, suffix) == 0;
}

int ft_cli_render_one(const char *cmd, const char *in, const char *out,
                      const ft_cli_anim_opts *o)
{
    ft_cli_face f;
    ft_rig_params p;
    ft_landmarks moved;
    ft_image *styled = NULL;
    ft_status st;
    int rc;
    {
        const char *ins[] = {in, o->points, o->model, o->timeline}, *outs[] = {out,
                                                                        o->points_out};
        rc = ft_cli_check_outputs(cmd, outs, 2, ins, 4);
        if (rc != FT_EXIT_OK)
            return rc;
    }
    rc = ft_cli_face_create(in, o, &f);
    if (rc != FT_EXIT_OK)
        return rc;
    ft_expr_to_params(&o->mix, &p);
    ft_rig_params_apply_controls(&p, o->eyes, o->mouth, o->brows);
    st = ft_pipeline_render(f.pl, &p, &styled, &moved);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(in, st);
        goto done;
    }
    st = (ft__ends_with(out, ".jpg") || ft__ends_with(out, ".jpeg"))
             ? ft_image_save_jpeg(styled, 92, out)
             : ft_image_save_png(styled, out);
    if (st != FT_OK) {
        rc = ft_cli_fail_detail(out, st);
        goto done;
    }
    if (o->points_out) {
        char *text = NULL;
        st = ft_landmarks_format_pts(&moved, &text);
        if (st == FT_OK)
            st = ft_write_file_atomic(o->points_out, text, strlen(text));
        ft_free(text);
        if (st != FT_OK)
            rc = ft_cli_fail_detail(o->points_out, st);
    }
done:
    ft_image_destroy(styled);
    ft_cli_face_free(&f);
    return rc;
}

/* The timeline of an animate / demo run: o->timeline_obj, the JSON file
 * o->timeline, or the default one from --expr / --duration / --fps. *own
 * is set when the caller must destroy it. */
static int ft__cli_timeline(const char *cmd, const ft_cli_anim_opts *o,
                            const ft_timeline **tl, ft_timeline **own)
{
    ft_status st;
    *own = NULL;
    *tl = o->timeline_obj;
    if (o->timeline_obj)
        return FT_EXIT_OK;
    if (o->timeline) {
        uint8_t *buf = NULL;
        size_t len = 0;
        st = ft_read_file(o->timeline, (size_t)1 << 20, &buf, &len);
        if (st == FT_ERR_TOO_LARGE)
            return ft_cli_fail(o->timeline, "timeline file over the 1 MB limit");
        if (st != FT_OK)
            return ft_cli_fail_status(o->timeline, st);
        st = ft_timeline_parse_json((const char *)buf, len, own);
        ft_free(buf);
        if (st != FT_OK)
            return ft_cli_fail(o->timeline, "%s", ft_last_error());
        if (!o->blink)
            ft_timeline_set_blink(*own, 0);
    } else {
        st = ft_timeline_create_default(&o->mix, o->duration, o->fps, o->loop,
                                        o->blink, own);
        if (st != FT_OK)
            return ft_cli_fail(cmd, "cannot make the timeline: %s", ft_strerror(st));
        ft_timeline_set_seed(*own, o->seed);
    }
    *tl = *own;
    return FT_EXIT_OK;
}

static int ft__cli_progress(void *user, int done, int total)
{
    (void)done;
    (void)total;
    ft_progress_step(user, 1);
    return 0;
}

int ft_cli_animate_one(const char *cmd, const char *in, const char *out,
                       const ft_cli_anim_opts *o)
{
    const ft_timeline *tl = NULL;
    ft_timeline *own = NULL;
    ft_progress *prog = NULL;
    ft_cli_face f;
    ft_anim_opts ao;
    ft_status st;
    int rc;

    {
        const char *ins[] = {in, o->points, o->model, o->timeline};
        rc = ft_cli_check_output(cmd, out, ins, 4);
        if (rc != FT_EXIT_OK)
            return rc;
    }
    rc = ft__cli_timeline(cmd, o, &tl, &own);
    if (rc != FT_EXIT_OK)
        return rc;
    rc = ft_cli_face_create(in, o, &f);
    if (rc != FT_EXIT_OK) {
        ft_timeline_destroy(own);
        return rc;
    }
    ft_anim_opts_init(&ao);
    ao.format = o->format ? (ft_anim_format)o->format : ft_anim_format_from_path(out);
    if (ao.format == FT_ANIM_UNKNOWN)
        ao.format = FT_ANIM_PNG_FRAMES;
    ao.loop_count = 0;
    prog = ft_progress_start(in, ft_timeline_frames(tl), o->quiet);
    st = ft_pipeline_run(f.pl, tl, &ao, out, ft__cli_progress, prog);
    if (st != FT_OK)
        rc = ft_cli_fail(out, "%s", ft_last_error());
    ft_progress_end(prog, rc == FT_EXIT_OK);
    ft_timeline_destroy(own);
    ft_cli_face_free(&f);
    return rc;
}
