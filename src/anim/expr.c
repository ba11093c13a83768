/* The expression driving unit: six EMFACS prototypes as rig parameters. */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "anim_internal.h"

static const char *const ft__expr_names[FT_EXPR_COUNT] = {
    "happiness", "sadness", "fear", "anger", "disgust", "surprise"};

const char *ft_expr_name(ft_expr e)
{
    if ((int)e < 0 || e >= FT_EXPR_COUNT)
        return NULL;
    return ft__expr_names[e];
}

int ft_expr_from_name(const char *name)
{
    static const struct {
        const char *name;
        ft_expr e;
    } alias[] = {
        {"happiness", FT_EXPR_HAPPINESS}, {"happy", FT_EXPR_HAPPINESS},
        {"joy", FT_EXPR_HAPPINESS},       {"sadness", FT_EXPR_SADNESS},
        {"sad", FT_EXPR_SADNESS},         {"fear", FT_EXPR_FEAR},
        {"afraid", FT_EXPR_FEAR},         {"anger", FT_EXPR_ANGER},
        {"angry", FT_EXPR_ANGER},         {"disgust", FT_EXPR_DISGUST},
        {"disgusted", FT_EXPR_DISGUST},   {"surprise", FT_EXPR_SURPRISE},
        {"surprised", FT_EXPR_SURPRISE},
    };
    size_t i;
    if (!name)
        return -1;
    for (i = 0; i < sizeof alias / sizeof alias[0]; i++)
        if (strcasecmp(name, alias[i].name) == 0)
            return (int)alias[i].e;
    return -1;
}

void ft_expr_mix_zero(ft_expr_mix *m)
{
    if (m)
        memset(m, 0, sizeof *m);
}

void ft__expr_twice_detail(char *detail, size_t cap, const char *name, int e)
{
    const char *canon = ft_expr_name((ft_expr)e);
    if (strcasecmp(name, canon) == 0)
        ft__set_detail(detail, cap, "%s is given twice", canon);
    else
        ft__set_detail(detail, cap, "'%s' is %s again", name, canon);
}

static ft_status ft__expr_mix_parse_d(const char *s, ft_expr_mix *out, char *detail,
                            size_t cap)
{
    ft_expr_mix mix;
    const char *p = s;
    unsigned seen = 0;
    if (!s || !out) {
        ft__set_detail(detail, cap, "no expression given");
        return FT_ERR_INVALID_ARG;
    }
    ft_expr_mix_zero(&mix);
    while (*p) {
        char name[32];
        size_t n = 0;
        double w = 1.0;
        int e;
        while (*p == ' ' || *p == ',')
            p++;
        if (!*p)
            break;
        while (*p && *p != '=' && *p != ',' && *p != ' ' && n + 1 < sizeof name)
            name[n++] = *p++;
        name[n] = '\0';
        while (*p == ' ')
            p++;
        e = ft_expr_from_name(name);
        if (e < 0 || n == 0) {
            ft__set_detail(detail, cap,
                           "unknown expression '%s' (happiness, sadness, fear, "
                           "anger, disgust, surprise)", name);
            return FT_ERR_INVALID_ARG;
        }
        if (*p == '=') {
            char *end;
            p++;
            w = strtod(p, &end);
            if (end == p || (*end && *end != ',' && *end != ' ')) {
                ft__set_detail(detail, cap, "bad weight for '%s'", name);
                return FT_ERR_INVALID_ARG;
            }
            p = end;
            if (!(w >= 0.0 && w <= (double)FT_EXPR_MAX_WEIGHT)) {
                ft__set_detail(detail, cap, "weight of '%s' must be in [0, %g]",
                               name, (double)FT_EXPR_MAX_WEIGHT);
                return FT_ERR_RANGE;
            }
        } else if (*p && *p != ',') {
            ft__set_detail(detail, cap, "expected '=' or ',' after '%s'", name);
            return FT_ERR_INVALID_ARG;
        }
        if (seen & (1u << e)) {
            ft__expr_twice_detail(detail, cap, name, e);
            return FT_ERR_INVALID_ARG;
        }
        seen |= 1u << e;
        mix.w[e] = (float)w;
    }
    if (!seen && *s) {   /* "," or "  ": a typo, not the neutral "" */
        ft__set_detail(detail, cap, "'%s' names no expression (happiness, sadness, fear, "
                       "anger, disgust, surprise)", s);
        return FT_ERR_INVALID_ARG;
    }
    *out = mix;
    return FT_OK;
}

ft_status ft_expr_mix_parse(const char *s, ft_expr_mix *out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__expr_mix_parse_d(s, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

/*
 * The units (weight 1), from the EMFACS prototypes. Each line names the
 * action unit it renders; lid and brow amounts are in units of the eye half
 * width a, lip amounts in units of the mouth half width M.
 */
void ft_expr_unit(ft_expr e, ft_rig_params *p)
{
    if (!p)
        return;
    ft_rig_params_neutral(p);
    switch (e) {
    case FT_EXPR_HAPPINESS:              /* AU6 + AU12 */
        p->corner_lift = 0.42f;          /* AU12 lip corner puller: up ... */
        p->mouth_width = 0.22f;          /* ... and outwards */
        p->teeth = 1.0f;
        p->lower_lid[0] = p->lower_lid[1] = 0.45f;  /* AU6 cheek raiser pushes the lower lid up */
        p->eye_open[0] = p->eye_open[1] = 0.85f;    /* ... and narrows the eye */
        break;
    case FT_EXPR_SADNESS:                /* AU1 + AU4 + AU15 */
        p->brow_head[0] = p->brow_head[1] = 0.45f;  /* AU1 inner brow raiser */
        p->brow_tail[0] = p->brow_tail[1] = -0.2f;
        p->brow_in[0] = p->brow_in[1] = 0.12f;      /* AU4 draws the brows together */
        p->brow_raise[0] = p->brow_raise[1] = -0.05f;
        p->corner_lift = -0.38f;                    /* AU15 lip corner depressor */
        p->mouth_width = -0.05f;
        p->lower_lip = -0.03f;
        p->eye_open[0] = p->eye_open[1] = 0.75f;    /* heavy lids */
        break;
    case FT_EXPR_FEAR:                   /* AU1 + AU2 + AU4 + AU5 + AU7 + AU20 + AU26 */
        p->brow_raise[0] = p->brow_raise[1] = 0.35f;   /* AU1 + AU2 */
        p->brow_head[0] = p->brow_head[1] = 0.25f;     /* AU1 stronger at the head */
        p->brow_in[0] = p->brow_in[1] = 0.15f;         /* AU4 pulls them together */
        p->eye_open[0] = p->eye_open[1] = 1.35f;       /* AU5 upper lid raiser */
        p->lower_lid[0] = p->lower_lid[1] = 0.7f;      /* AU7 lid tightener */
        p->mouth_width = 0.28f;                        /* AU20 lip stretcher */
        p->corner_lift = -0.12f;
        p->mouth_open = 0.14f;                         /* AU26 jaw drop */
        p->teeth = 0.9f;
        break;
    case FT_EXPR_ANGER:                  /* AU4 + AU5 + AU7 + AU23 */
        p->brow_raise[0] = p->brow_raise[1] = -0.4f;   /* AU4 brow lowerer */
        p->brow_head[0] = p->brow_head[1] = -0.45f;
        p->brow_tail[0] = p->brow_tail[1] = 0.08f;
        p->brow_in[0] = p->brow_in[1] = 0.22f;
        p->eye_open[0] = p->eye_open[1] = 1.1f;        /* AU5 glare */
        p->lower_lid[0] = p->lower_lid[1] = 0.55f;     /* AU7 lid tightener */
        p->mouth_width = -0.2f;                        /* AU23 lip tightener */
        p->mouth_open = -0.2f;                         /* lips pressed */
        p->corner_lift = -0.22f;
        break;
    case FT_EXPR_DISGUST:                /* AU9 + AU15 + AU16 */
        p->upper_lip = 0.24f;            /* AU9 nose wrinkler lifts the upper lip */
        p->lower_lip = 0.16f;            /* AU16 lower lip depressor */
        p->corner_lift = -0.28f;         /* AU15 lip corner depressor */
        p->mouth_width = -0.04f;
        p->brow_raise[0] = p->brow_raise[1] = -0.22f;  /* AU9 lowers the brows */
        p->brow_head[0] = p->brow_head[1] = -0.15f;
        p->brow_in[0] = p->brow_in[1] = 0.1f;
        p->eye_open[0] = p->eye_open[1] = 0.8f;
        p->lower_lid[0] = p->lower_lid[1] = 0.6f;      /* AU9 raises the cheeks */
        p->teeth = 0.7f;
        break;
    case FT_EXPR_SURPRISE:               /* AU1 + AU2 + AU5B + AU26 */
        p->brow_raise[0] = p->brow_raise[1] = 0.55f;   /* AU1 + AU2 */
        p->brow_head[0] = p->brow_head[1] = 0.08f;
        p->brow_tail[0] = p->brow_tail[1] = 0.06f;
        p->eye_open[0] = p->eye_open[1] = 1.35f;       /* AU5B slight upper lid raise */
        p->lower_lid[0] = p->lower_lid[1] = 1.05f;
        p->mouth_open = 0.32f;                         /* AU26 jaw drop */
        p->mouth_width = -0.18f;
        p->teeth = 0.6f;
        break;
    default:
        break;
    }
}

void ft_rig_params_clamp(ft_rig_params *p)
{
    int i;
    if (!p)
        return;
    for (i = 0; i < 2; i++) {
        p->eye_open[i] = ft__clampf(isfinite(p->eye_open[i]) ? p->eye_open[i] : 1.0f, 0.0f, 2.0f);
        p->lower_lid[i] = ft__clampf(isfinite(p->lower_lid[i]) ? p->lower_lid[i] : 1.0f, 0.0f, 2.0f);
        p->brow_raise[i] = ft__clampf(isfinite(p->brow_raise[i]) ? p->brow_raise[i] : 0.0f, -1.0f, 1.0f);
        p->brow_head[i] = ft__clampf(isfinite(p->brow_head[i]) ? p->brow_head[i] : 0.0f, -1.0f, 1.0f);
        p->brow_tail[i] = ft__clampf(isfinite(p->brow_tail[i]) ? p->brow_tail[i] : 0.0f, -1.0f, 1.0f);
        p->brow_in[i] = ft__clampf(isfinite(p->brow_in[i]) ? p->brow_in[i] : 0.0f, -0.5f, 0.5f);
    }
#define FT__CL(f, lo, hi) p->f = ft__clampf(isfinite(p->f) ? p->f : 0.0f, lo, hi)
    FT__CL(mouth_open, -0.5f, 0.8f);
    FT__CL(mouth_width, -0.5f, 0.8f);
    FT__CL(corner_lift, -1.0f, 1.0f);
    FT__CL(upper_lip, -0.5f, 0.8f);
    FT__CL(lower_lip, -0.5f, 0.8f);
    FT__CL(teeth, 0.0f, 1.0f);
    FT__CL(roll, -FT_ROLL_MAX_DEG, FT_ROLL_MAX_DEG);
#undef FT__CL
}

void ft_expr_to_params(const ft_expr_mix *mix, ft_rig_params *out)
{
    int e;
    if (!out)
        return;
    ft_rig_params_neutral(out);
    if (!mix)
        return;
    for (e = 0; e < FT_EXPR_COUNT; e++) {
        ft_rig_params u;
        float w = mix->w[e];
        if (!isfinite(w) || w <= 0.0f)
            continue;
        if (w > FT_EXPR_MAX_WEIGHT)
            w = FT_EXPR_MAX_WEIGHT;
        ft_expr_unit((ft_expr)e, &u);
        ft_rig_params_add(out, &u, w);
    }
    /* The teeth band is a switch, not an amount: the largest weighted one. */
    {
        float t = 0.0f;
        for (e = 0; e < FT_EXPR_COUNT; e++) {
            ft_rig_params u;
            ft_expr_unit((ft_expr)e, &u);
            if (mix->w[e] > 0.0f && isfinite(mix->w[e]))
                t = fmaxf(t, u.teeth * fminf(1.0f, mix->w[e] * 2.0f));
        }
        out->teeth = t;
    }
    ft_rig_params_clamp(out);
}

void ft_rig_params_apply_controls(ft_rig_params *p, float eyes, float mouth,
                                  float brows)
{
    int i;
    if (!p)
        return;
    if (!isfinite(eyes) || eyes < 0.0f)
        eyes = 1.0f;
    if (!isfinite(mouth))
        mouth = 0.0f;
    if (!isfinite(brows))
        brows = 0.0f;
    for (i = 0; i < 2; i++) {
        p->eye_open[i] *= eyes;
        /* Closing brings both lids to the corner line. */
        if (eyes < 1.0f)
            p->lower_lid[i] *= eyes;
        p->brow_raise[i] += 0.6f * brows;
        p->brow_head[i] += 0.1f * brows;
    }
    p->mouth_open += mouth;
    if (mouth > 0.0f && p->teeth < 0.6f)
        p->teeth = 0.6f;
    ft_rig_params_clamp(p);
}
