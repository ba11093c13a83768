/* facetoon serve: query parameter parsing and validation. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facetoon/toon.h"
#include "params.h"

void ft_srv_query_init(ft_srv_query *q)
{
    memset(q, 0, sizeof *q);
}

void ft_srv_query_add(ft_srv_query *q, const char *key, const char *value)
{
    if (q->n >= FT_SRV_MAX_PARAMS) {
        q->overflow = 1;
        return;
    }
    q->kv[q->n].key = key;
    q->kv[q->n].value = value;
    q->n++;
}

void ft_srv_look_init(ft_srv_look *l)
{
    memset(l, 0, sizeof *l);
    ft_expr_mix_zero(&l->mix);
    l->eyes = 1.0f;
    ft_caricature_opts_init(&l->caricature);
    snprintf(l->style, sizeof l->style, "toon");
    l->duration = 3.0f;
}

void ft_srv_export_init(ft_srv_export *e)
{
    memset(e, 0, sizeof *e);
    ft_srv_look_init(&e->look);
    e->duration = 3.0f;
    e->fps = 25;
    e->loop = 0;
    e->blink = 1;
    e->seed = 1;
}

static int ft__bad(char *err, size_t cap, const char *key, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int ft__bad(char *err, size_t cap, const char *key, const char *fmt, ...)
{
    va_list ap;
    int n = snprintf(err, cap, "bad parameter '%s': ", key);
    if (n >= 0 && (size_t)n < cap) {
        va_start(ap, fmt);
        vsnprintf(err + n, cap - (size_t)n, fmt, ap);
        va_end(ap);
    }
    return -1;
}

/* The whole value a finite number in [lo, hi] (as ft_cli_parse_float). */
static int ft__num(const char *s, double lo, double hi, double *out)
{
    char *end;
    double v;
    if (!s || !*s)
        return 0;
    v = strtod(s, &end);
    if (*end != '\0' || !isfinite(v) || v < lo || v > hi)
        return 0;
    *out = v;
    return 1;
}

static int ft__flag(const char *s, int *out)
{
    if (!s || strcmp(s, "1") == 0 || strcmp(s, "true") == 0 || strcmp(s, "") == 0)
        *out = 1;
    else if (strcmp(s, "0") == 0 || strcmp(s, "false") == 0)
        *out = 0;
    else
        return 0;
    return 1;
}

static const char *const ft__expr_names[FT_EXPR_COUNT] = {
    "happiness", "sadness", "fear", "anger", "disgust", "surprise"};

static void ft__style_names(char *buf, size_t cap)
{
    const char *n;
    size_t len;
    int i;
    snprintf(buf, cap, "photo");
    for (i = 0; (n = ft_toon_preset_name(i)) != NULL; i++) {
        len = strlen(buf);
        snprintf(buf + len, cap - len, ", %s", n);
    }
}

/* One look parameter: 1 parsed, 0 not a look parameter, -1 bad value. */
static int ft__look_param(ft_srv_look *l, const char *key, const char *v,
                          int frame_route, char *err, size_t cap)
{
    double d;
    int i;
    for (i = 0; i < FT_EXPR_COUNT; i++)
        if (strcmp(key, ft__expr_names[i]) == 0) {
            if (!ft__num(v, 0.0, FT_EXPR_MAX_WEIGHT, &d))
                return ft__bad(err, cap, key, "wants a number in 0..%g, not '%s'",
                               (double)FT_EXPR_MAX_WEIGHT, v ? v : "");
            l->mix.w[i] = (float)d;
            return 1;
        }
    if (strcmp(key, "expr") == 0) {
        ft_expr_mix m;
        if (!v || ft_expr_mix_parse(v, &m) != FT_OK)
            return ft__bad(err, cap, key, "%s", v ? ft_last_error() : "empty mix");
        for (i = 0; i < FT_EXPR_COUNT; i++)
            if (m.w[i] > 0.0f)
                l->mix.w[i] = m.w[i];
        return 1;
    }
    if (strcmp(key, "eyes") == 0) {
        if (!ft__num(v, 0.0, 2.0, &d))
            return ft__bad(err, cap, key, "wants a number in 0..2, not '%s'", v ? v : "");
        l->eyes = (float)d;
        return 1;
    }
    if (strcmp(key, "mouth") == 0) {
        if (!ft__num(v, -0.5, 0.8, &d))
            return ft__bad(err, cap, key, "wants a number in -0.5..0.8, not '%s'",
                           v ? v : "");
        l->mouth = (float)d;
        return 1;
    }
    if (strcmp(key, "brows") == 0) {
        if (!ft__num(v, -1.0, 1.0, &d))
            return ft__bad(err, cap, key, "wants a number in -1..1, not '%s'", v ? v : "");
        l->brows = (float)d;
        return 1;
    }
    if (strcmp(key, "exaggerate") == 0) {
        if (!ft__num(v, FT_EXAGGERATE_MIN, FT_EXAGGERATE_MAX, &d))
            return ft__bad(err, cap, key, "wants a number in %g..%g, not '%s'",
                           (double)FT_EXAGGERATE_MIN, (double)FT_EXAGGERATE_MAX,
                           v ? v : "");
        l->caricature.exaggerate = (float)d;
        return 1;
    }
    if (strcmp(key, "trapezoid") == 0) {
        ft_status st = v ? ft_trapezoid_parse(v, &l->caricature) : FT_ERR_INVALID_ARG;
        if (st == FT_ERR_RANGE)
            return ft__bad(err, cap, key, "the amount must be in 0..1, not '%s'", v);
        if (st != FT_OK)
            return ft__bad(err, cap, key,
                           "wants none, upright or inverted [-stretch|-shrink]"
                           "[:AMOUNT], not '%s'", v ? v : "");
        return 1;
    }
    if (strcmp(key, "style") == 0) {
        ft_toon_opts to;
        if (!v || (strcmp(v, "photo") != 0 && ft_toon_preset(v, &to) != FT_OK)) {
            char names[128];
            ft__style_names(names, sizeof names);
            return ft__bad(err, cap, key, "wants one of %s, not '%s'", names,
                           v ? v : "");
        }
        snprintf(l->style, sizeof l->style, "%s", v);
        return 1;
    }
    if (frame_route && strcmp(key, "t") == 0) {
        if (!ft__num(v, 0.0, FT_TIMELINE_MAX_SECONDS, &d))
            return ft__bad(err, cap, key, "wants a time in 0..%g seconds, not '%s'",
                           (double)FT_TIMELINE_MAX_SECONDS, v ? v : "");
        l->has_t = 1;
        l->t = (float)d;
        return 1;
    }
    if (frame_route && strcmp(key, "duration") == 0) {
        if (!ft__num(v, 0.0, FT_TIMELINE_MAX_SECONDS, &d) || !((float)d > 0.0f))
            return ft__bad(err, cap, key, "wants a length in (0, %g] seconds, not '%s'",
                           (double)FT_TIMELINE_MAX_SECONDS, v ? v : "");
        l->duration = (float)d;
        return 1;
    }
    return 0;
}

static int ft__repeated(const ft_srv_query *q, int i)
{
    int j;
    for (j = 0; j < i; j++)
        if (strcmp(q->kv[j].key, q->kv[i].key) == 0)
            return 1;
    return 0;
}

static int ft__check_query(const ft_srv_query *q, char *err, size_t cap)
{
    if (q->overflow) {
        snprintf(err, cap, "too many parameters (at most %d)", FT_SRV_MAX_PARAMS);
        return -1;
    }
    return 0;
}

int ft_srv_parse_frame(const ft_srv_query *q, ft_srv_look *out, char *err,
                       size_t cap)
{
    int i, r;
    ft_srv_look_init(out);
    if (ft__check_query(q, err, cap) != 0)
        return -1;
    for (i = 0; i < q->n; i++) {
        const char *k = q->kv[i].key;
        if (ft__repeated(q, i))
            return ft__bad(err, cap, k, "given more than once");
        r = ft__look_param(out, k, q->kv[i].value, 1, err, cap);
        if (r < 0)
            return -1;
        if (r == 0)
            return ft__bad(err, cap, k, "unknown parameter");
    }
    return 0;
}

int ft_srv_parse_export(const ft_srv_query *q, ft_srv_export *out, char *err,
                        size_t cap)
{
    int i, r;
    double d;
    ft_srv_export_init(out);
    if (ft__check_query(q, err, cap) != 0)
        return -1;
    for (i = 0; i < q->n; i++) {
        const char *k = q->kv[i].key, *v = q->kv[i].value;
        if (ft__repeated(q, i))
            return ft__bad(err, cap, k, "given more than once");
        r = ft__look_param(&out->look, k, v, 0, err, cap);
        if (r < 0)
            return -1;
        if (r > 0)
            continue;
        if (strcmp(k, "duration") == 0) {
            if (!ft__num(v, 0.0, FT_TIMELINE_MAX_SECONDS, &d) || !((float)d > 0.0f))
                return ft__bad(err, cap, k, "wants a length in (0, %g] seconds, not '%s'",
                               (double)FT_TIMELINE_MAX_SECONDS, v ? v : "");
            out->duration = (float)d;
        } else if (strcmp(k, "fps") == 0) {
            if (!ft__num(v, 1.0, FT_TIMELINE_MAX_FPS, &d) || d != floor(d))
                return ft__bad(err, cap, k, "wants an integer in 1..%d, not '%s'",
                               FT_TIMELINE_MAX_FPS, v ? v : "");
            out->fps = (int)d;
        } else if (strcmp(k, "loop") == 0) {
            if (!ft__flag(v, &out->loop))
                return ft__bad(err, cap, k, "wants 0 or 1, not '%s'", v);
        } else if (strcmp(k, "blink") == 0) {
            if (!ft__flag(v, &out->blink))
                return ft__bad(err, cap, k, "wants 0 or 1, not '%s'", v);
        } else if (strcmp(k, "seed") == 0) {
            if (!ft__num(v, 0.0, 4294967295.0, &d) || d != floor(d))
                return ft__bad(err, cap, k, "wants an integer in 0..4294967295, not '%s'",
                               v ? v : "");
            out->seed = (unsigned)d;
        } else {
            return ft__bad(err, cap, k, "unknown parameter");
        }
    }
    return 0;
}

ft_status ft_srv_look_timeline(const ft_srv_look *l, float duration, int fps,
                               int loop, int blink, unsigned seed,
                               ft_timeline **out)
{
    ft_keyframe k;
    ft_status st = ft_timeline_create(duration, fps, loop, blink, out);
    if (st != FT_OK)
        return st;
    memset(&k, 0, sizeof k);
    ft_expr_mix_zero(&k.mix);
    k.eyes = l->eyes;
    k.mouth = l->mouth;
    k.brows = l->brows;
    k.ease = FT_EASE_SMOOTH;
    st = ft_timeline_add_key(*out, &k);
    k.mix = l->mix;
    k.t = 0.3f * duration;
    if (st == FT_OK)
        st = ft_timeline_add_key(*out, &k);
    k.t = 0.7f * duration;
    if (st == FT_OK)
        st = ft_timeline_add_key(*out, &k);
    if (!loop && st == FT_OK) {
        ft_expr_mix_zero(&k.mix);
        k.t = duration;
        st = ft_timeline_add_key(*out, &k);
    }
    if (st == FT_OK)
        ft_timeline_set_seed(*out, seed);
    if (st != FT_OK) {
        ft_timeline_destroy(*out);
        *out = NULL;
    }
    return st;
}
