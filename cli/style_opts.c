/* Shared --exaggerate / --trapezoid / --style parsing and application. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "style_opts.h"

void ft_cli_style_init(ft_cli_style *s, const char *style)
{
    memset(s, 0, sizeof *s);
    ft_caricature_opts_init(&s->caricature);
    ft_toon_opts_init(&s->toon_opts);
    if (style && strcmp(style, "photo") != 0 &&
        ft_toon_preset(style, &s->toon_opts) == FT_OK) {
        s->toon = 1;
        snprintf(s->name, sizeof s->name, "%s", style);
    } else {
        s->toon = 0;
        snprintf(s->name, sizeof s->name, "photo");
    }
}

static void ft__style_names(char *buf, size_t cap)
{
    const char *n;
    int i;
    size_t len;
    snprintf(buf, cap, "photo");
    for (i = 0; (n = ft_toon_preset_name(i)) != NULL; i++) {
        len = strlen(buf);
        snprintf(buf + len, cap - len, ", %s", n);
    }
}

int ft_cli_style_option(ft_cli_style *s, const char *cmd, int opt,
                        const char *arg)
{
    double k;
    ft_status st;
    char names[128];
    switch (opt) {
    case FT_CLI_OPT_EXAGGERATE:
        if (!ft_cli_parse_float(arg, FT_EXAGGERATE_MIN, FT_EXAGGERATE_MAX, &k)) {
            ft_cli_usage(cmd, "--exaggerate wants a number in %g..%g, not '%s'",
                         (double)FT_EXAGGERATE_MIN, (double)FT_EXAGGERATE_MAX, arg);
            return -1;
        }
        s->caricature.exaggerate = (float)k;
        return 1;
    case FT_CLI_OPT_TRAPEZOID:
        st = ft_trapezoid_parse(arg, &s->caricature);
        if (st == FT_ERR_RANGE) {
            ft_cli_usage(cmd, "--trapezoid amount must be in 0..1, not '%s'", arg);
            return -1;
        }
        if (st != FT_OK) {
            ft_cli_usage(cmd,
                         "--trapezoid wants none, upright or inverted "
                         "[-stretch|-shrink][:AMOUNT], not '%s'", arg);
            return -1;
        }
        return 1;
    case FT_CLI_OPT_STYLE:
        if (strcmp(arg, "photo") == 0) {
            s->toon = 0;
        } else if (ft_toon_preset(arg, &s->toon_opts) == FT_OK) {
            s->toon = 1;
        } else {
            ft__style_names(names, sizeof names);
            ft_cli_usage(cmd, "--style wants one of %s, not '%s'", names, arg);
            return -1;
        }
        snprintf(s->name, sizeof s->name, "%s", arg);
        return 1;
    default:
        return 0;
    }
}

int ft_cli_style_needs_mean(const ft_cli_style *s)
{
    return s->caricature.exaggerate != 1.0f;
}

int ft_cli_style_has_caricature(const ft_cli_style *s)
{
    return ft_cli_style_needs_mean(s) ||
           (s->caricature.trapezoid != FT_TRAPEZOID_NONE &&
            s->caricature.trapezoid_amount > 0.0f);
}

ft_status ft_cli_style_caricature(const ft_cli_style *s,
                                  const ft_shape_model *model,
                                  const ft_landmarks *face, int width,
                                  int height, ft_map **map,
                                  ft_landmarks *out_points)
{
    ft_landmarks mean;
    ft_status st;
    *map = NULL;
    if (ft_cli_style_needs_mean(s) && !model)
        return FT_ERR_INVALID_ARG;
    st = ft_map_create(width, height, map);
    if (st != FT_OK)
        return st;
    if (ft_cli_style_needs_mean(s))
        ft_shape_align_mean(model, face, &mean);
    st = ft_caricature_build(face, ft_cli_style_needs_mean(s) ? &mean : NULL,
                             &s->caricature, *map, out_points);
    if (st != FT_OK) {
        ft_map_destroy(*map);
        *map = NULL;
    }
    return st;
}

ft_status ft_cli_style_toon(const ft_cli_style *s, ft_toon *toon,
                            const ft_image *src, ft_image **out)
{
    ft_status st;
    *out = NULL;
    st = ft_image_create(src->width, src->height, src->channels, out);
    if (st != FT_OK)
        return st;
    if (!s->toon)
        st = ft_image_copy_pixels(src, *out);
    else if (toon)
        st = ft_toon_render(toon, src, *out);
    else
        st = ft_toon_apply(src, &s->toon_opts, *out);
    if (st != FT_OK) {
        ft_image_destroy(*out);
        *out = NULL;
    }
    return st;
}
