/* Shared --exaggerate / --trapezoid / --style parsing. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "style_opts.h"

void ft_cli_style_init(ft_cli_style *s, const char *style)
{
    ft_toon_opts to;
    memset(s, 0, sizeof *s);
    ft_caricature_opts_init(&s->caricature);
    if (style && strcmp(style, "photo") != 0 && ft_toon_preset(style, &to) == FT_OK)
        snprintf(s->name, sizeof s->name, "%s", style);
    else
        snprintf(s->name, sizeof s->name, "photo");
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
    ft_toon_opts to;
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
        if (strcmp(arg, "photo") != 0 && ft_toon_preset(arg, &to) != FT_OK) {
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
