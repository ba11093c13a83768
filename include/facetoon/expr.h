/*
 * facetoon/expr.h - the expression driving unit (six basic expressions as
 * rig parameters) and the animation timeline.
 *
 * Usage:
 *     ft_expr_mix mix;
 *     if (ft_expr_mix_parse("happiness=0.8,surprise=0.2", &mix) != FT_OK) ...
 *     ft_rig_params p;
 *     ft_expr_to_params(&mix, &p);              // weighted sum of the units
 *
 *     ft_timeline *tl;
 *     if (ft_timeline_create_default(&mix, 3.0f, 25, 1, 1, &tl) != FT_OK) ...
 *     for (i = 0; i < ft_timeline_frames(tl); i++) {
 *         ft_timeline_eval(tl, ft_timeline_frame_time(tl, i), &p);
 *         if (ft_animator_render(an, img, &p, NULL, frame) != FT_OK) ...
 *     }
 *     ft_timeline_destroy(tl);
 *
 * The six units come from the EMFACS prototypes (Ekman & Friesen; table in
 * Ekman, Friesen & Hager, FACS Investigator's Guide, 2002):
 *
 *     happiness  AU6 + AU12                      cheek raiser, lip corner puller
 *     sadness    AU1 + AU4 + AU15                inner brow raiser, brow lowerer,
 *                                                lip corner depressor
 *     surprise   AU1 + AU2 + AU5B + AU26         brow raisers, upper lid raiser
 *                                                (slight), jaw drop
 *     fear       AU1 + AU2 + AU4 + AU5 + AU7 + AU20 + AU26
 *                                                brows up and together, lids
 *                                                raised and tensed, lips stretched,
 *                                                jaw drop
 *     anger      AU4 + AU5 + AU7 + AU23          brow lowerer, lid raiser and
 *                                                tightener, lip tightener
 *     disgust    AU9 + AU15 + AU16               nose wrinkler (upper lip up),
 *                                                lip corner and lower lip depressors
 *
 * A mix holds a weight per unit; weights are >= 0 and mix as weighted sums of
 * the units' parameter offsets. Weights above 1 are allowed up to
 * FT_EXPR_MAX_WEIGHT (exaggeration); the resulting parameters are clamped to
 * what the rig can show (the eyeball bound is applied by the renderer).
 */
#ifndef FACETOON_EXPR_H
#define FACETOON_EXPR_H

#include "facetoon/rig.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum ft_expr {
    FT_EXPR_HAPPINESS = 0,
    FT_EXPR_SADNESS,
    FT_EXPR_FEAR,
    FT_EXPR_ANGER,
    FT_EXPR_DISGUST,
    FT_EXPR_SURPRISE,
    FT_EXPR_COUNT
} ft_expr;

#define FT_EXPR_MAX_WEIGHT 2.0f

typedef struct ft_expr_mix {
    float w[FT_EXPR_COUNT];
} ft_expr_mix;

/* "happiness", ...; NULL for an invalid value. */
FT_API const char *ft_expr_name(ft_expr e);
/* Full or short name ("happy", "sad", "fear"/"afraid", "anger"/"angry",
 * "disgust"/"disgusted", "surprise"/"surprised"), case-insensitive;
 * -1 when unknown. */
FT_API int ft_expr_from_name(const char *name);

FT_API void ft_expr_mix_zero(ft_expr_mix *m);
/* Parse "name=w,name=w" (a bare name means weight 1; "" names none: the
 * neutral mix, as a timeline's "expr": {}; only commas or spaces are an
 * error). Weights must be
 * finite and in [0, FT_EXPR_MAX_WEIGHT]; each expression is named at
 * most once (an alias counts as its expression). Errors: FT_ERR_INVALID_ARG
 * (syntax, unknown name), FT_ERR_RANGE (weight); ft_last_error() says why. */
FT_API FT_NODISCARD ft_status ft_expr_mix_parse(const char *s, ft_expr_mix *out);

/* The parameters of one unit at weight 1 (neutral + the unit's offsets). */
FT_API void ft_expr_unit(ft_expr e, ft_rig_params *delta);
/* Neutral + sum_i w_i * unit_i, clamped to the rig's ranges. */
FT_API void ft_expr_to_params(const ft_expr_mix *mix, ft_rig_params *out);
/* Clamp parameters to the ranges the rig accepts. */
FT_API void ft_rig_params_clamp(ft_rig_params *p);

/* ------------------------------------------------------------------ */
/* Timeline                                                            */
/* ------------------------------------------------------------------ */

typedef enum ft_ease {
    FT_EASE_LINEAR = 0,
    FT_EASE_SMOOTH,       /* smoothstep in and out (default) */
    FT_EASE_IN,           /* quadratic ease-in */
    FT_EASE_OUT,          /* quadratic ease-out */
    FT_EASE_HOLD          /* keep this key's values until the next key */
} ft_ease;

/* One keyframe: the state at time t. eyes/mouth/brows follow the meaning of
 * the render options: eyes = eye opening (1 photo), mouth = extra opening as
 * a fraction of the mouth width, brows = -1 lowered .. +1 raised, roll =
 * the head's in-plane rotation in degrees (ft_rig_params.roll; + clockwise
 * on screen, |roll| <= FT_ROLL_MAX_DEG, default 0). The ease shapes the
 * segment from this key to the next. */
typedef struct ft_keyframe {
    float t;              /* seconds from the start */
    ft_expr_mix mix;
    float eyes, mouth, brows;
    ft_ease ease;
    float roll;
} ft_keyframe;

#define FT_TIMELINE_MAX_KEYS 256
#define FT_TIMELINE_MAX_SECONDS 600.0f
#define FT_TIMELINE_MAX_FPS 120

typedef struct ft_timeline ft_timeline;

/* Empty timeline (use ft_timeline_add_key). duration in (0, 600] s,
 * fps 1..120. loop: the last key eases back to the first at the end.
 * blink: natural automatic blinks (deterministic for a given seed).
 * Errors: FT_ERR_RANGE, FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_timeline_create(float duration, int fps, int loop,
                                          int blink, ft_timeline **out);
/* Keys may come in any order; they are kept sorted by time. Errors:
 * FT_ERR_RANGE (t outside [0, duration], too many keys). */
FT_API FT_NODISCARD ft_status ft_timeline_add_key(ft_timeline *tl,
                                           const ft_keyframe *k);
/* Neutral -> mix -> hold -> neutral over `duration` (the default of
 * `facetoon animate --expr`). */
FT_API FT_NODISCARD ft_status ft_timeline_create_default(const ft_expr_mix *mix,
                                                  float duration, int fps,
                                                  int loop, int blink,
                                                  ft_timeline **out);
/* Parse a JSON timeline:
 *   {"duration": 4, "fps": 25, "loop": true, "blink": true, "seed": 7,
 *    "keyframes": [ {"t": 0, "expr": {"happiness": 0.5}, "eyes": 1,
 *                    "mouth": 0, "brows": 0, "roll": 0, "ease": "smooth"},
 *                  ... ]}
 * Every field but "keyframes" is optional. Errors: FT_ERR_CORRUPT (not
 * JSON / wrong types), FT_ERR_RANGE, FT_ERR_INVALID_ARG (unknown
 * expression or ease); ft_last_error() says where. */
FT_API FT_NODISCARD ft_status ft_timeline_parse_json(const char *json, size_t len,
                                              ft_timeline **out);
FT_API void ft_timeline_destroy(ft_timeline *tl);   /* NULL is a no-op */

/* Seed of the blink schedule (default 1). */
FT_API void ft_timeline_set_seed(ft_timeline *tl, unsigned seed);
FT_API void ft_timeline_set_blink(ft_timeline *tl, int blink);
FT_API int ft_timeline_frames(const ft_timeline *tl);          /* round(duration * fps) */
FT_API int ft_timeline_fps(const ft_timeline *tl);
FT_API float ft_timeline_duration(const ft_timeline *tl);
FT_API int ft_timeline_loop(const ft_timeline *tl);
FT_API float ft_timeline_frame_time(const ft_timeline *tl, int frame);
/* Blink factor at time t: 1 open .. 0 closed (1 when blinks are off). */
FT_API float ft_timeline_blink(const ft_timeline *tl, float t);
/* Parameters at time t (seconds): keys interpolated with their easing, the
 * mix turned into parameters, eyes/mouth/brows applied, blinks multiplied
 * into the eye openings. */
FT_API void ft_timeline_eval(const ft_timeline *tl, float t, ft_rig_params *out);

/* Apply the render-option style controls on top of parameters:
 * eyes (opening multiplier, both eyes), mouth (extra opening), brows
 * (-1..1). */
FT_API void ft_rig_params_apply_controls(ft_rig_params *p, float eyes, float mouth,
                                  float brows);

#ifdef __cplusplus
}
#endif
#endif
