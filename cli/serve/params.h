/* facetoon serve: query parameters of the frame and export routes, parsed
 * and checked with the names and ranges of the CLI options (render /
 * animate: --expr weights 0..2, --eyes 0..2, --mouth -0.5..0.8, --brows
 * -1..1, --exaggerate 0..3, --trapezoid SPEC, --style NAME, --duration
 * (0, 600], --fps 1..120, --loop, --seed). Every failure names the
 * parameter in a one-line message. No I/O, no global state. */
#ifndef FT_SERVE_PARAMS_H
#define FT_SERVE_PARAMS_H

#include <stddef.h>

#include "facetoon/caricature.h"
#include "facetoon/expr.h"

#define FT_SRV_MAX_PARAMS 48

typedef struct ft_srv_kv {
    const char *key, *value; /* value NULL for a bare "?key" */
} ft_srv_kv;

typedef struct ft_srv_query {
    ft_srv_kv kv[FT_SRV_MAX_PARAMS];
    int n;
    int overflow; /* more than FT_SRV_MAX_PARAMS were given */
} ft_srv_query;

void ft_srv_query_init(ft_srv_query *q);
/* Append one pair (kept by pointer); sets overflow when full. */
void ft_srv_query_add(ft_srv_query *q, const char *key, const char *value);

/* What one frame shows. Parameters not given keep these defaults: no
 * expression, eyes 1, mouth 0, brows 0, exaggerate 1, no trapezoid,
 * style "toon"; a request is complete by itself (no state carries over). */
typedef struct ft_srv_look {
    ft_expr_mix mix;
    float eyes, mouth, brows;
    ft_caricature_opts caricature;
    char style[16];
    /* Frame route only: t (seconds) picks the frame of the looping
     * animation (neutral -> mix -> neutral with blinks, length `duration`)
     * instead of the still. */
    int has_t;
    float t;
    float duration;
} ft_srv_look;

typedef struct ft_srv_export {
    ft_srv_look look;
    float duration; /* (0, 600], default 3 */
    int fps;        /* 1..120, default 25 */
    int loop;       /* 0/1, default 0 */
    int blink;      /* 0/1, default 1 */
    unsigned seed;  /* default 1 */
} ft_srv_export;

void ft_srv_look_init(ft_srv_look *l);
void ft_srv_export_init(ft_srv_export *e);

/* 0 on success; -1 with a message in err ("bad parameter 'eyes': ...")
 * for an unknown parameter, a repeated one or a value out of range. */
int ft_srv_parse_frame(const ft_srv_query *q, ft_srv_look *out, char *err,
                       size_t cap);
int ft_srv_parse_export(const ft_srv_query *q, ft_srv_export *out, char *err,
                        size_t cap);

/* The timeline both routes animate with: neutral -> look's mix (0.3 to
 * 0.7 of the duration) -> neutral (or back to the start when loop), with
 * the look's eyes / mouth / brows on every key. Caller destroys. */
ft_status ft_srv_look_timeline(const ft_srv_look *l, float duration, int fps,
                               int loop, int blink, unsigned seed,
                               ft_timeline **out);

#endif
