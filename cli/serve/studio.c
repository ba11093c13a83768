/* facetoon serve: a face session's work, over the pipeline API. */
#define _GNU_SOURCE
#include <cjson/cJSON.h>
#include <malloc.h>
#include <math.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "studio.h"

struct ft_srv_face {
    ft_pipeline *pl;
    char style[16];              /* the pipeline's current style */
    ft_caricature_opts car;      /* and caricature */
    ft_image *frame;             /* the last frame, reused (NULL until one) */
    ft_jpeg_stream *jpeg;        /* its JPEG, re-transformed where it changed */
};

static int ft__fail(ft_srv_result *r, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int ft__fail(ft_srv_result *r, int status, const char *fmt, ...)
{
    va_list ap;
    r->status = status;
    va_start(ap, fmt);
    vsnprintf(r->err, sizeof r->err, fmt, ap);
    va_end(ap);
    return -1;
}

static const char *ft__detail(const ft_pipeline *pl, ft_status st)
{
    const char *d = ft_last_error();
    return d && d[0] ? d : ft_strerror(st);
}

int ft_srv_face_create(const ft_srv_env *env, const uint8_t *buf, size_t len,
                       ft_srv_face **out, ft_srv_result *r)
{
    ft_load_opts lo;
    ft_image *img = NULL;
    ft_pipeline_opts po;
    ft_srv_face *f;
    ft_status st;
    int longer;

    *out = NULL;
    r->status = 0;
    r->err[0] = '\0';
    if (len == 0)
        return ft__fail(r, 415, "empty body: send the image bytes (PNG or JPEG)");
    if (ft_detect_format(buf, len) == FT_FORMAT_UNKNOWN)
        return ft__fail(r, 415, "not an image: the body is neither PNG nor JPEG");
    ft_load_opts_init(&lo);
    lo.max_pixels = env->max_pixels;
    lo.max_side = env->decode_side;
    st = ft_image_load_mem(buf, len, &lo, &img);
    if (st == FT_ERR_TOO_LARGE)   /* which limit, and the image's size */
        return ft__fail(r, 413, "%s", ft__detail(NULL, st));
    if (st == FT_ERR_NOMEM)
        return ft__fail(r, 503, "out of memory decoding the image");
    if (st != FT_OK)
        return ft__fail(r, 415, "cannot decode the image: %s", ft_strerror(st));
    f = calloc(1, sizeof *f);
    if (!f) {
        ft_image_destroy(img);
        return ft__fail(r, 503, "out of memory");
    }
    ft_pipeline_opts_init(&po);
    po.model = env->model;
    po.detector = env->detector;
    longer = img->width > img->height ? img->width : img->height;
    po.size = longer > env->max_side ? env->max_side : 0;
    po.style = "toon";
    st = ft_pipeline_create(img, &po, &f->pl);
    ft_image_destroy(img);
    if (st != FT_OK) {
        free(f);
        if (st == FT_ERR_NO_FACE)
            return ft__fail(r, 422, "no face found in the image");
        if (st == FT_ERR_NOMEM)
            return ft__fail(r, 503, "out of memory");
        return ft__fail(r, 500, "cannot prepare the face: %s", ft__detail(NULL, st));
    }
    snprintf(f->style, sizeof f->style, "toon");
    ft_caricature_opts_init(&f->car);
    *out = f;
    return 0;
}

void ft_srv_face_destroy(void *face)
{
    ft_srv_face *f = face;
    if (!f)
        return;
    ft_pipeline_destroy(f->pl);
    ft_image_destroy(f->frame);
    ft_jpeg_stream_destroy(f->jpeg);
    free(f);
    /* A face holds megabytes spread over the connection threads' malloc
     * arenas; give the freed pages back so a deleted session's memory
     * leaves the process (glibc keeps it otherwise). */
    malloc_trim(0);
}

/* Round to 1/100 px for the JSON. */
static double ft__r2(float v)
{
    return round((double)v * 100.0) / 100.0;
}

char *ft_srv_face_json(const ft_srv_face *f, const char *id)
{
    cJSON *o = cJSON_CreateObject(), *box, *pts, *p;
    ft_landmarks lm;
    ft_rect b;
    char *text = NULL;
    int i, ok;
    if (!o)
        return NULL;
    ft_pipeline_landmarks(f->pl, &lm);
    ft_pipeline_box(f->pl, &b);
    ok = cJSON_AddStringToObject(o, "id", id) != NULL &&
         cJSON_AddNumberToObject(o, "width", ft_pipeline_width(f->pl)) != NULL &&
         cJSON_AddNumberToObject(o, "height", ft_pipeline_height(f->pl)) != NULL;
    box = ok ? cJSON_AddArrayToObject(o, "box") : NULL;
    ok = box != NULL;
    if (ok) {
        const float v[4] = {b.x, b.y, b.w, b.h};
        for (i = 0; i < 4 && ok; i++) {
            cJSON *n = cJSON_CreateNumber(ft__r2(v[i]));
            ok = n && cJSON_AddItemToArray(box, n);
        }
    }
    pts = ok ? cJSON_AddArrayToObject(o, "landmarks") : NULL;
    ok = ok && pts;
    for (i = 0; i < FT_NLANDMARKS && ok; i++) {
        p = cJSON_CreateArray();
        ok = p && cJSON_AddItemToArray(pts, p);
        if (ok) {
            cJSON *x = cJSON_CreateNumber(ft__r2(lm.pt[i].x));
            ok = x && cJSON_AddItemToArray(p, x);
        }
        if (ok) {
            cJSON *y = cJSON_CreateNumber(ft__r2(lm.pt[i].y));
            ok = y && cJSON_AddItemToArray(p, y);
        }
    }
    if (ok)
        text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    return text;
}

int ft_srv_face_put_landmarks(ft_srv_face *f, const char *json, size_t len,
                              ft_srv_result *r)
{
    cJSON *o, *arr, *p;
    const char *end = NULL;
    ft_landmarks lm;
    ft_status st;
    int i, w = ft_pipeline_width(f->pl), h = ft_pipeline_height(f->pl);

    r->status = 0;
    o = cJSON_ParseWithLengthOpts(json, len, &end, 0);
    while (o && end < json + len && (*end == ' ' || *end == '\t' || *end == '\r' ||
                                     *end == '\n'))
        end++;
    if (!o || end != json + len) {
        cJSON_Delete(o);
        return ft__fail(r, 400, "bad parameter 'landmarks': the body is not JSON");
    }
    arr = cJSON_GetObjectItemCaseSensitive(o, "landmarks");
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) != FT_NLANDMARKS) {
        cJSON_Delete(o);
        return ft__fail(r, 400, "bad parameter 'landmarks': want an array of %d [x, y] pairs",
                        FT_NLANDMARKS);
    }
    memset(&lm, 0, sizeof lm);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        cJSON *x, *y;
        p = cJSON_GetArrayItem(arr, i);
        x = cJSON_GetArrayItem(p, 0);
        y = cJSON_GetArrayItem(p, 1);
        if (!cJSON_IsArray(p) || cJSON_GetArraySize(p) != 2 || !cJSON_IsNumber(x) ||
            !cJSON_IsNumber(y) || !isfinite(x->valuedouble) || !isfinite(y->valuedouble)) {
            cJSON_Delete(o);
            return ft__fail(r, 400, "bad parameter 'landmarks': point %d is not [x, y]", i);
        }
        {
            double px = x->valuedouble, py = y->valuedouble;
            if (px < 0 || py < 0 || px > w - 1 || py > h - 1) {
                cJSON_Delete(o);
                return ft__fail(r, 400,
                                "bad parameter 'landmarks': point %d (%g, %g) is outside "
                                "the %dx%d image", i, px, py, w, h);
            }
            lm.pt[i].x = (float)px;
            lm.pt[i].y = (float)py;
        }
    }
    cJSON_Delete(o);
    st = ft_pipeline_set_landmarks(f->pl, &lm);
    /* points the rig or the current caricature cannot take */
    if (st == FT_ERR_RANGE || st == FT_ERR_INVALID_ARG)
        return ft__fail(r, 400, "bad parameter 'landmarks': %s", ft__detail(f->pl, st));
    if (st != FT_OK)
        return ft__fail(r, st == FT_ERR_NOMEM ? 503 : 500, "cannot use the landmarks: %s",
                        ft__detail(f->pl, st));
    return 0;
}

static int ft__same_car(const ft_caricature_opts *a, const ft_caricature_opts *b)
{
    return a->exaggerate == b->exaggerate && a->trapezoid == b->trapezoid &&
           a->trapezoid_amount == b->trapezoid_amount &&
           a->trapezoid_shrink == b->trapezoid_shrink;
}

/* Bring the pipeline's style and caricature to the look's. */
static int ft__apply_look(ft_srv_face *f, const ft_srv_look *look, ft_srv_result *r)
{
    ft_status st;
    if (strcmp(f->style, look->style) != 0) {
        st = ft_pipeline_set_style(f->pl, look->style);
        if (st != FT_OK)
            return ft__fail(r, st == FT_ERR_INVALID_ARG ? 400 : 500,
                            "bad parameter 'style': %s", ft__detail(f->pl, st));
        snprintf(f->style, sizeof f->style, "%s", look->style);
    }
    if (!ft__same_car(&f->car, &look->caricature)) {
        st = ft_pipeline_set_caricature(f->pl, &look->caricature);
        if (st == FT_ERR_RANGE || st == FT_ERR_INVALID_ARG)
            return ft__fail(r, 400, "bad parameter 'exaggerate': %s",
                            ft__detail(f->pl, st));
        if (st != FT_OK)
            return ft__fail(r, 500, "cannot build the caricature: %s",
                            ft__detail(f->pl, st));
        f->car = look->caricature;
    }
    return 0;
}

int ft_srv_face_frame(ft_srv_face *f, const ft_srv_look *look, uint8_t **jpeg,
                      size_t *len, ft_srv_result *r)
{
    ft_rig_params p;
    ft_status st;

    *jpeg = NULL;
    *len = 0;
    r->status = 0;
    if (ft__apply_look(f, look, r) != 0)
        return -1;
    if (look->has_t) {
        ft_timeline *tl = NULL;
        st = ft_srv_look_timeline(look, look->duration, 25, 1, 1, 1, &tl);
        if (st != FT_OK)
            return ft__fail(r, 500, "cannot make the timeline: %s", ft_strerror(st));
        ft_timeline_eval(tl, fmodf(look->t, look->duration), &p);
        ft_timeline_destroy(tl);
    } else {
        ft_expr_to_params(&look->mix, &p);
        ft_rig_params_apply_controls(&p, look->eyes, look->mouth, look->brows);
    }
    if ((!f->frame && ft_image_create(ft_pipeline_width(f->pl), ft_pipeline_height(f->pl), 3,
                                      &f->frame) != FT_OK) ||
        (!f->jpeg && ft_jpeg_stream_create(85, &f->jpeg) != FT_OK))
        return ft__fail(r, 503, "cannot render: out of memory");
    st = ft_pipeline_render_into(f->pl, &p, f->frame, NULL);
    if (st != FT_OK)
        return ft__fail(r, st == FT_ERR_NOMEM ? 503 : 500, "cannot render: %s",
                        ft__detail(f->pl, st));
    st = ft_jpeg_stream_encode(f->jpeg, f->frame, jpeg, len);
    if (st != FT_OK)
        return ft__fail(r, 500, "cannot encode the frame: %s", ft_strerror(st));
    return 0;
}

typedef struct ft__export_watch {
    ft_srv_cancel_fn cancelled;
    void *user;
    struct timespec start;
    double limit;
    ft_srv_cancel why;
    int timed_out;
} ft__export_watch;

static int ft__export_progress(void *user, int done, int total)
{
    ft__export_watch *w = user;
    struct timespec now;
    (void)done;
    (void)total;
    if (w->cancelled && (w->why = w->cancelled(w->user)) != FT_SRV_GO_ON)
        return 1;
    clock_gettime(CLOCK_MONOTONIC, &now);
    if ((double)(now.tv_sec - w->start.tv_sec) +
            1e-9 * (double)(now.tv_nsec - w->start.tv_nsec) > w->limit) {
        w->timed_out = 1;
        return 1;
    }
    return 0;
}

int ft_srv_face_fork(const ft_srv_face *f, const ft_srv_env *env,
                     const ft_srv_look *look, ft_pipeline **out,
                     ft_srv_result *r)
{
    ft_pipeline_opts po;
    ft_landmarks lm;
    ft_status st;
    *out = NULL;
    r->status = 0;
    ft_pipeline_landmarks(f->pl, &lm);
    ft_pipeline_opts_init(&po);
    po.landmarks = &lm;
    po.model = env->model;
    po.detector = env->detector;
    po.caricature = look->caricature;
    po.style = look->style;
    st = ft_pipeline_create(ft_pipeline_image(f->pl), &po, out);
    if (st == FT_ERR_RANGE || st == FT_ERR_INVALID_ARG)
        return ft__fail(r, 400, "bad parameter 'exaggerate': %s", ft__detail(NULL, st));
    if (st != FT_OK)
        return ft__fail(r, st == FT_ERR_NOMEM ? 503 : 500, "cannot prepare the export: %s",
                        ft__detail(NULL, st));
    return 0;
}

/* The library's detail of a failed export, with the server's own names
 * hidden: the export file's path becomes "the export file" and any other
 * mention of the private folder "the server's temporary folder" (a full
 * disk still says so; where the folder is is nobody's business). */
static void ft__hide_paths(char *out, size_t cap, const char *detail, const char *path,
                           const char *dir)
{
    size_t pl = strlen(path), dl = strlen(dir), n = 0;
    const char *p = detail;
    while (*p && n + 1 < cap) {
        const char *word = NULL;
        size_t skip = 0;
        if (strncmp(p, path, pl) == 0) {
            word = "the export file";
            skip = pl;
        } else if (dl > 0 && strncmp(p, dir, dl) == 0) {
            word = "the server's temporary folder";
            skip = dl;
        }
        if (word) {
            int w = snprintf(out + n, cap - n, "%s", word);
            n = w < 0 || (size_t)w >= cap - n ? cap - 1 : n + (size_t)w;
            p += skip;
        } else {
            out[n++] = *p++;
        }
    }
    out[n] = '\0';
}

int ft_srv_export_run(ft_pipeline *pl, const ft_srv_env *env,
                      const ft_srv_export *ex, ft_anim_format fmt,
                      ft_srv_cancel_fn cancelled, void *user, uint8_t **buf,
                      size_t *len, ft_srv_result *r)
{
    static atomic_uint counter;
    char path[4096];
    ft_timeline *tl = NULL;
    ft_anim_opts ao;
    ft__export_watch w;
    ft_status st;
    int n;

    *buf = NULL;
    *len = 0;
    r->status = 0;
    st = ft_srv_look_timeline(&ex->look, ex->duration, ex->fps, ex->loop, ex->blink,
                              ex->seed, &tl);
    if (st != FT_OK) {
        ft_pipeline_destroy(pl);
        return ft__fail(r, 400, "bad parameter 'duration': %s", ft_strerror(st));
    }
    ft_anim_opts_init(&ao);
    ao.format = fmt;
    ao.threads = 1;
    /* The file name is the server's own (a counter), never the request's. */
    n = snprintf(path, sizeof path, "%s/export-%u%s", env->tmpdir,
                 atomic_fetch_add(&counter, 1u), ft_anim_format_extension(fmt));
    if (n < 0 || (size_t)n >= sizeof path) {
        ft_timeline_destroy(tl);
        ft_pipeline_destroy(pl);
        return ft__fail(r, 500, "temporary path too long");
    }
    memset(&w, 0, sizeof w);
    w.cancelled = cancelled;
    w.user = user;
    w.limit = env->export_seconds;
    clock_gettime(CLOCK_MONOTONIC, &w.start);
    st = ft_pipeline_run(pl, tl, &ao, path, ft__export_progress, &w);
    ft_timeline_destroy(tl);
    if (st != FT_OK) {
        char detail[200];
        ft__hide_paths(detail, sizeof detail, ft__detail(pl, st), path, env->tmpdir);
        ft_pipeline_destroy(pl);
        unlink(path);
        if (st == FT_ERR_CANCELLED && w.timed_out)
            return ft__fail(r, 503, "the export took longer than the %g s limit",
                            env->export_seconds);
        if (st == FT_ERR_CANCELLED && w.why == FT_SRV_CANCEL_DELETED)
            return ft__fail(r, 404, "the face was deleted during the export");
        if (st == FT_ERR_CANCELLED && w.why == FT_SRV_CANCEL_STOPPING)
            return ft__fail(r, 503, "the server is stopping");
        if (st == FT_ERR_CANCELLED)
            return ft__fail(r, 503, "the export was stopped: the client went away");
        return ft__fail(r, st == FT_ERR_NOMEM ? 503 : 500, "cannot export: %s", detail);
    }
    ft_pipeline_destroy(pl);
    st = ft_read_file(path, (size_t)1 << 31, buf, len);
    unlink(path);
    if (st != FT_OK)
        return ft__fail(r, 500, "cannot read the export back: %s", ft_strerror(st));
    return 0;
}
