/* The animation timeline: keyframes, easing, looping, automatic blinks. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include <cJSON.h>

#include "anim_internal.h"

#define FT__MAX_BLINKS 512
/* A natural blink: ~80 ms closing, ~40 ms closed, ~140 ms opening. */
#define FT__BLINK_CLOSE 0.08f
#define FT__BLINK_HOLD 0.04f
#define FT__BLINK_OPEN 0.14f
#define FT__BLINK_LEN (FT__BLINK_CLOSE + FT__BLINK_HOLD + FT__BLINK_OPEN)

struct ft_timeline {
    float duration;
    int fps, loop, blink;
    unsigned seed;
    int nkeys;
    ft_keyframe keys[FT_TIMELINE_MAX_KEYS];
    int nblinks;
    float blinks[FT__MAX_BLINKS];   /* start times */
};

/* Small deterministic generator (no global state). */
static float ft__rand01(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (float)((*s >> 8) & 0xFFFFFF) / 16777216.0f;
}

static void ft__schedule_blinks(ft_timeline *tl)
{
    unsigned s = tl->seed * 2654435761u + 12345u;
    float t, end = tl->duration - FT__BLINK_LEN - 0.05f;
    tl->nblinks = 0;
    if (!tl->blink)
        return;
    /* People blink about every 2-6 s (15-20 a minute at rest). */
    t = 0.5f + 1.2f * ft__rand01(&s);
    while (t <= end && tl->nblinks < FT__MAX_BLINKS) {
        tl->blinks[tl->nblinks++] = t;
        t += FT__BLINK_LEN + 2.0f + 3.5f * ft__rand01(&s);
    }
    if (tl->nblinks == 0 && tl->duration >= 0.6f)
        tl->blinks[tl->nblinks++] = 0.5f * (tl->duration - FT__BLINK_LEN);
}

static ft_status ft__timeline_create_impl(float duration, int fps, int loop, int blink,
                             ft_timeline **out)
{
    ft_timeline *tl;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!(duration > 0.0f && duration <= FT_TIMELINE_MAX_SECONDS) || fps < 1 ||
        fps > FT_TIMELINE_MAX_FPS)
        return FT_ERR_RANGE;
    tl = ft__calloc(1, sizeof *tl);
    if (!tl)
        return FT_ERR_NOMEM;
    tl->duration = duration;
    tl->fps = fps;
    tl->loop = loop ? 1 : 0;
    tl->blink = blink ? 1 : 0;
    tl->seed = 1;
    ft__schedule_blinks(tl);
    *out = tl;
    return FT_OK;
}

ft_status ft_timeline_create(float duration, int fps, int loop, int blink,
                             ft_timeline **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__timeline_create_impl(duration, fps, loop, blink, out), seq);
}

void ft_timeline_destroy(ft_timeline *tl)
{
    ft__free(tl);
}

void ft_timeline_set_seed(ft_timeline *tl, unsigned seed)
{
    if (!tl)
        return;
    tl->seed = seed;
    ft__schedule_blinks(tl);
}

void ft_timeline_set_blink(ft_timeline *tl, int blink)
{
    if (!tl)
        return;
    tl->blink = blink ? 1 : 0;
    ft__schedule_blinks(tl);
}

static int ft__key_ok(const ft_keyframe *k)
{
    int i;
    if (!isfinite(k->t) || !isfinite(k->eyes) || !isfinite(k->mouth) ||
        !isfinite(k->brows) || !(fabsf(k->roll) <= FT_ROLL_MAX_DEG))
        return 0;
    if (k->eyes < 0.0f || k->eyes > 2.0f || k->mouth < -0.5f || k->mouth > 0.8f ||
        k->brows < -1.0f || k->brows > 1.0f || (int)k->ease < 0 ||
        k->ease > FT_EASE_HOLD)
        return 0;
    for (i = 0; i < FT_EXPR_COUNT; i++)
        if (!(k->mix.w[i] >= 0.0f && k->mix.w[i] <= FT_EXPR_MAX_WEIGHT))
            return 0;
    return 1;
}

static ft_status ft__timeline_add_key_impl(ft_timeline *tl, const ft_keyframe *k)
{
    int i;
    if (!tl || !k)
        return FT_ERR_INVALID_ARG;
    if (!ft__key_ok(k) || k->t < 0.0f || k->t > tl->duration ||
        tl->nkeys >= FT_TIMELINE_MAX_KEYS)
        return FT_ERR_RANGE;
    i = tl->nkeys;
    while (i > 0 && tl->keys[i - 1].t > k->t) {
        tl->keys[i] = tl->keys[i - 1];
        i--;
    }
    tl->keys[i] = *k;
    tl->nkeys++;
    return FT_OK;
}

ft_status ft_timeline_add_key(ft_timeline *tl, const ft_keyframe *k)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__timeline_add_key_impl(tl, k), seq);
}

static void ft__key_neutral(ft_keyframe *k, float t)
{
    memset(k, 0, sizeof *k);
    k->t = t;
    k->eyes = 1.0f;
    k->ease = FT_EASE_SMOOTH;
}

static ft_status ft__timeline_create_default_impl(const ft_expr_mix *mix, float duration,
                                     int fps, int loop, int blink,
                                     ft_timeline **out)
{
    ft_keyframe k;
    ft_status st = ft_timeline_create(duration, fps, loop, blink, out);
    if (st != FT_OK)
        return st;
    ft__key_neutral(&k, 0.0f);
    st = ft_timeline_add_key(*out, &k);
    if (mix && st == FT_OK) {
        k.mix = *mix;
        k.t = 0.3f * duration;
        st = ft_timeline_add_key(*out, &k);
        k.t = 0.7f * duration;
        if (st == FT_OK)
            st = ft_timeline_add_key(*out, &k);
        if (!loop && st == FT_OK) {
            ft__key_neutral(&k, duration);
            st = ft_timeline_add_key(*out, &k);
        }
    }
    if (st != FT_OK) {
        ft_timeline_destroy(*out);
        *out = NULL;
    }
    return st;
}

ft_status ft_timeline_create_default(const ft_expr_mix *mix, float duration,
                                     int fps, int loop, int blink,
                                     ft_timeline **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__timeline_create_default_impl(mix, duration, fps, loop, blink, out), seq);
}

int ft_timeline_frames(const ft_timeline *tl)
{
    long n;
    if (!tl)
        return 0;
    n = lroundf(tl->duration * (float)tl->fps);
    return n < 1 ? 1 : (int)n;
}

int ft_timeline_fps(const ft_timeline *tl)
{
    return tl ? tl->fps : 0;
}

float ft_timeline_duration(const ft_timeline *tl)
{
    return tl ? tl->duration : 0.0f;
}

int ft_timeline_loop(const ft_timeline *tl)
{
    return tl ? tl->loop : 0;
}

float ft_timeline_frame_time(const ft_timeline *tl, int frame)
{
    if (!tl || tl->fps < 1)
        return 0.0f;
    return (float)frame / (float)tl->fps;
}

float ft_timeline_blink(const ft_timeline *tl, float t)
{
    int i;
    if (!tl || !tl->blink)
        return 1.0f;
    for (i = 0; i < tl->nblinks; i++) {
        float u = t - tl->blinks[i];
        if (u < 0.0f)
            break;
        if (u < FT__BLINK_CLOSE)
            return 1.0f - ft__smooth01(u / FT__BLINK_CLOSE);
        if (u < FT__BLINK_CLOSE + FT__BLINK_HOLD)
            return 0.0f;
        if (u < FT__BLINK_LEN)
            return ft__smooth01((u - FT__BLINK_CLOSE - FT__BLINK_HOLD) / FT__BLINK_OPEN);
    }
    return 1.0f;
}

static float ft__ease(ft_ease e, float u)
{
    u = ft__clampf(u, 0.0f, 1.0f);
    switch (e) {
    case FT_EASE_LINEAR: return u;
    case FT_EASE_IN: return u * u;
    case FT_EASE_OUT: return 1.0f - (1.0f - u) * (1.0f - u);
    case FT_EASE_HOLD: return 0.0f;
    case FT_EASE_SMOOTH:
    default: return ft__smooth01(u);
    }
}

static void ft__lerp_key(const ft_keyframe *a, const ft_keyframe *b, float u,
                         ft_keyframe *o)
{
    int i;
    for (i = 0; i < FT_EXPR_COUNT; i++)
        o->mix.w[i] = a->mix.w[i] + (b->mix.w[i] - a->mix.w[i]) * u;
    o->eyes = a->eyes + (b->eyes - a->eyes) * u;
    o->mouth = a->mouth + (b->mouth - a->mouth) * u;
    o->brows = a->brows + (b->brows - a->brows) * u;
    o->roll = a->roll + (b->roll - a->roll) * u;
}

void ft_timeline_eval(const ft_timeline *tl, float t, ft_rig_params *out)
{
    ft_keyframe cur;
    const ft_keyframe *a, *b;
    float ta, tb;
    int i, n;
    if (!out)
        return;
    ft__key_neutral(&cur, t);
    if (tl && tl->nkeys > 0) {
        n = tl->nkeys;
        if (tl->loop)
            t = fmodf(t, tl->duration) + (t < 0.0f ? tl->duration : 0.0f);
        if (n == 1 || (!tl->loop && t <= tl->keys[0].t)) {
            cur = tl->keys[t <= tl->keys[0].t ? 0 : n - 1];
            if (n == 1)
                cur = tl->keys[0];
        } else if (!tl->loop && t >= tl->keys[n - 1].t) {
            cur = tl->keys[n - 1];
        } else {
            for (i = 0; i < n - 1; i++)
                if (t < tl->keys[i + 1].t)
                    break;
            if (t < tl->keys[0].t || i == n - 1) {
                /* Looping: between the last key and the first of the next
                 * cycle. */
                a = &tl->keys[n - 1];
                b = &tl->keys[0];
                ta = a->t;
                tb = b->t + tl->duration;
                if (t < tl->keys[0].t)
                    t += tl->duration;
            } else {
                a = &tl->keys[i];
                b = &tl->keys[i + 1];
                ta = a->t;
                tb = b->t;
            }
            ft__lerp_key(a, b, tb > ta ? ft__ease(a->ease, (t - ta) / (tb - ta)) : 0.0f,
                         &cur);
            t = fmodf(t, tl->duration);
        }
    }
    ft_expr_to_params(&cur.mix, out);
    ft_rig_params_apply_controls(out, cur.eyes * ft_timeline_blink(tl, t), cur.mouth,
                                 cur.brows);
    out->roll = isfinite(cur.roll) ? ft__clampf(cur.roll, -FT_ROLL_MAX_DEG, FT_ROLL_MAX_DEG)
                                   : 0.0f;
}

/* ------------------------------------------------------------------ */
/* JSON                                                                */
/* ------------------------------------------------------------------ */

static int ft__json_num(const cJSON *o, const char *name, double lo, double hi,
                        double *v, char *detail, size_t cap, ft_status *st)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, name);
    if (!it)
        return 0;
    if (!cJSON_IsNumber(it)) {
        ft__set_detail(detail, cap, "\"%s\" must be a number", name);
        *st = FT_ERR_CORRUPT;
        return -1;
    }
    if (!(it->valuedouble >= lo && it->valuedouble <= hi)) {
        ft__set_detail(detail, cap, "\"%s\" must be in [%g, %g]", name, lo, hi);
        *st = FT_ERR_RANGE;
        return -1;
    }
    *v = it->valuedouble;
    return 1;
}

static int ft__json_bool(const cJSON *o, const char *name, int *v, char *detail,
                         size_t cap, ft_status *st)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, name);
    if (!it)
        return 0;
    if (!cJSON_IsBool(it)) {
        ft__set_detail(detail, cap, "\"%s\" must be true or false", name);
        *st = FT_ERR_CORRUPT;
        return -1;
    }
    *v = cJSON_IsTrue(it) ? 1 : 0;
    return 1;
}

static ft_status ft__timeline_parse_json_d(const char *json, size_t len, ft_timeline **out,
                                 char *detail, size_t cap)
{
    cJSON *root = NULL;
    const cJSON *keys, *k;
    ft_status st = FT_OK;
    double duration = 3.0, fps = 25.0, seed = 1.0, v;
    int loop = 1, blink = 1, idx = 0;
    double prev_t = 0;
    ft_timeline *tl = NULL;

    if (!out || !json)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (len == 0) {
        ft__set_detail(detail, cap, "empty timeline");
        return FT_ERR_EMPTY;
    }
    {
        const char *end = NULL;
        size_t at;
        root = cJSON_ParseWithLengthOpts(json, len, &end, 0);
        if (!root || !cJSON_IsObject(root)) {
            ft__set_detail(detail, cap, "not a JSON object");
            cJSON_Delete(root);
            return FT_ERR_CORRUPT;
        }
        /* only white space (or a C string's NUL) may follow the object */
        for (at = (size_t)(end - json); at < len; at++)
            if (json[at] != ' ' && json[at] != '\t' && json[at] != '\n' &&
                json[at] != '\r' && json[at] != '\0')
                break;
        if (at < len) {
            ft__set_detail(detail, cap,
                           "unexpected text after the timeline's JSON object "
                           "(at byte %zu)", at);
            cJSON_Delete(root);
            return FT_ERR_CORRUPT;
        }
    }
    if (ft__json_num(root, "duration", 1e-3, FT_TIMELINE_MAX_SECONDS, &duration,
                     detail, cap, &st) < 0 ||
        ft__json_num(root, "fps", 1, FT_TIMELINE_MAX_FPS, &fps, detail, cap, &st) < 0 ||
        ft__json_num(root, "seed", 0, 4294967295.0, &seed, detail, cap, &st) < 0 ||
        ft__json_bool(root, "loop", &loop, detail, cap, &st) < 0 ||
        ft__json_bool(root, "blink", &blink, detail, cap, &st) < 0)
        goto done;
    if (fps != floor(fps)) {
        ft__set_detail(detail, cap, "\"fps\" must be an integer");
        st = FT_ERR_RANGE;
        goto done;
    }
    keys = cJSON_GetObjectItemCaseSensitive(root, "keyframes");
    if (!keys || !cJSON_IsArray(keys) || cJSON_GetArraySize(keys) < 1) {
        ft__set_detail(detail, cap, "\"keyframes\" must be a non-empty array");
        st = FT_ERR_CORRUPT;
        goto done;
    }
    st = ft_timeline_create((float)duration, (int)fps, loop, blink, &tl);
    if (st != FT_OK) {
        ft__set_detail(detail, cap, "bad duration or fps");
        goto done;
    }
    ft_timeline_set_seed(tl, (unsigned)seed);
    cJSON_ArrayForEach(k, keys) {
        ft_keyframe kf;
        const cJSON *ex, *ease;
        ft__key_neutral(&kf, 0.0f);
        if (!cJSON_IsObject(k)) {
            ft__set_detail(detail, cap, "keyframe %d is not an object", idx);
            st = FT_ERR_CORRUPT;
            goto done;
        }
        if (ft__json_num(k, "t", 0, duration, &v, detail, cap, &st) <= 0) {
            if (st == FT_OK) {
                ft__set_detail(detail, cap, "keyframe %d needs \"t\"", idx);
                st = FT_ERR_CORRUPT;
            } else {
                ft__set_detail(detail, cap, "keyframe %d: \"t\" must be in [0, %g]",
                               idx, duration);
            }
            goto done;
        }
        if (idx > 0 && v <= prev_t) {
            ft__set_detail(detail, cap,
                           v == prev_t
                               ? "keyframe %d: \"t\" %g repeats keyframe %d's time"
                               : "keyframe %d: \"t\" %g comes before keyframe %d's "
                                 "(keyframes must be in time order)",
                           idx, v, idx - 1);
            st = FT_ERR_INVALID_ARG;
            goto done;
        }
        prev_t = v;
        kf.t = (float)v;
        if (ft__json_num(k, "eyes", 0, 2, &v, detail, cap, &st) < 0)
            goto done;
        else if (st == FT_OK && cJSON_GetObjectItemCaseSensitive(k, "eyes"))
            kf.eyes = (float)v;
        if (ft__json_num(k, "mouth", -0.5, 0.8, &v, detail, cap, &st) < 0)
            goto done;
        else if (cJSON_GetObjectItemCaseSensitive(k, "mouth"))
            kf.mouth = (float)v;
        if (ft__json_num(k, "brows", -1, 1, &v, detail, cap, &st) < 0)
            goto done;
        else if (cJSON_GetObjectItemCaseSensitive(k, "brows"))
            kf.brows = (float)v;
        if (ft__json_num(k, "roll", -FT_ROLL_MAX_DEG, FT_ROLL_MAX_DEG, &v, detail, cap, &st) < 0)
            goto done;
        else if (cJSON_GetObjectItemCaseSensitive(k, "roll"))
            kf.roll = (float)v;
        ex = cJSON_GetObjectItemCaseSensitive(k, "expr");
        if (ex && cJSON_IsString(ex)) {
            st = ft_expr_mix_parse(ex->valuestring, &kf.mix);
            if (st != FT_OK) {
                ft__set_detail(detail, cap, "%s", ft_last_error());
                goto done;
            }
        } else if (ex && cJSON_IsObject(ex)) {
            const cJSON *w;
            unsigned seen = 0;
            cJSON_ArrayForEach(w, ex) {
                int e = ft_expr_from_name(w->string);
                if (e < 0) {
                    ft__set_detail(detail, cap, "keyframe %d: unknown expression '%s'",
                                   idx, w->string ? w->string : "");
                    st = FT_ERR_INVALID_ARG;
                    goto done;
                }
                if (!cJSON_IsNumber(w) || !(w->valuedouble >= 0 &&
                                            w->valuedouble <= FT_EXPR_MAX_WEIGHT)) {
                    ft__set_detail(detail, cap, "keyframe %d: weight of '%s' must be in [0, %g]",
                                   idx, w->string, (double)FT_EXPR_MAX_WEIGHT);
                    st = FT_ERR_RANGE;
                    goto done;
                }
                if (seen & (1u << e)) {
                    char twice[96];
                    ft__expr_twice_detail(twice, sizeof twice, w->string, e);
                    ft__set_detail(detail, cap, "keyframe %d: %s", idx, twice);
                    st = FT_ERR_INVALID_ARG;
                    goto done;
                }
                seen |= 1u << e;
                kf.mix.w[e] = (float)w->valuedouble;
            }
        } else if (ex) {
            ft__set_detail(detail, cap, "keyframe %d: \"expr\" must be an object or a string", idx);
            st = FT_ERR_CORRUPT;
            goto done;
        }
        ease = cJSON_GetObjectItemCaseSensitive(k, "ease");
        if (ease) {
            static const char *const names[] = {"linear", "smooth", "in", "out", "hold"};
            int e, found = -1;
            if (cJSON_IsString(ease))
                for (e = 0; e < 5; e++)
                    if (strcasecmp(ease->valuestring, names[e]) == 0)
                        found = e;
            if (found < 0) {
                ft__set_detail(detail, cap,
                               "keyframe %d: \"ease\" must be linear, smooth, in, out or hold", idx);
                st = FT_ERR_INVALID_ARG;
                goto done;
            }
            kf.ease = (ft_ease)found;
        }
        st = ft_timeline_add_key(tl, &kf);
        if (st != FT_OK) {
            ft__set_detail(detail, cap, "keyframe %d out of range (or more than %d keys)",
                           idx, FT_TIMELINE_MAX_KEYS);
            goto done;
        }
        idx++;
    }
done:
    cJSON_Delete(root);
    if (st != FT_OK) {
        ft_timeline_destroy(tl);
        return st;
    }
    *out = tl;
    return FT_OK;
}

ft_status ft_timeline_parse_json(const char *json, size_t len, ft_timeline **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__timeline_parse_json_d(json, len, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}
