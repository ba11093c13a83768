/* The --exaggerate / --trapezoid / --style options shared by the caricature,
 * render, animate and demo subcommands (the pipeline applies them:
 * ft_pipeline_opts.caricature and .style).
 *
 * In a subcommand (which defines _GNU_SOURCE and includes <getopt.h>):
 *
 *     static const struct option longopts[] = {
 *         ... its own options ...,
 *         FT_CLI_STYLE_LONGOPTS,
 *         {NULL, 0, NULL, 0},
 *     };
 *     ft_cli_style sty;
 *     ft_cli_style_init(&sty, "toon");              // default style
 *     while ((opt = getopt_long(...)) != -1) {
 *         int r = ft_cli_style_option(&sty, cmd, opt, optarg);
 *         if (r < 0) return FT_EXIT_USAGE;          // message printed
 *         if (r > 0) continue;                      // was a style option
 *         switch (opt) { ... }
 *     }
 *     printf(FT_CLI_STYLE_HELP);                    // in --help
 */
#ifndef FT_CLI_STYLE_OPTS_H
#define FT_CLI_STYLE_OPTS_H

#include "facetoon/caricature.h"
#include "facetoon/toon.h"
#include "cli.h"

/* getopt_long codes of the shared options (outside the char range). */
enum {
    FT_CLI_OPT_EXAGGERATE = 0x1100,
    FT_CLI_OPT_TRAPEZOID,
    FT_CLI_OPT_STYLE
};

#define FT_CLI_STYLE_LONGOPTS                                                 \
    {"exaggerate", required_argument, NULL, FT_CLI_OPT_EXAGGERATE},           \
    {"trapezoid", required_argument, NULL, FT_CLI_OPT_TRAPEZOID},             \
    {"style", required_argument, NULL, FT_CLI_OPT_STYLE}

#define FT_CLI_STYLE_HELP                                                     \
    "      --exaggerate K  caricature: move the face away from the model's\n" \
    "                      mean face, shape' = mean + K (shape - mean);\n"     \
    "                      K in 0..3, 1 = none (default), 1.5-2.5 = caricature\n" \
    "      --trapezoid T   trapezoid mapping of the face: none | upright (narrow\n" \
    "                      top) | inverted (wide top), optionally -stretch\n"  \
    "                      (default: the wide side widens) or -shrink (the\n"  \
    "                      narrow side narrows), optionally :AMOUNT in 0..1\n" \
    "                      (default 0.3); e.g. inverted-shrink:0.5\n"          \
    "      --style S       photo (no cartoon pass) | toon | comic | soft |\n"  \
    "                      poster | sketch\n"

typedef struct ft_cli_style {
    ft_caricature_opts caricature;
    char name[16];             /* the style's name: "photo" or a toon preset */
} ft_cli_style;

/* Defaults: no exaggeration, no trapezoid, style `style` ("photo" or a
 * preset name; an unknown name falls back to "photo"). */
void ft_cli_style_init(ft_cli_style *s, const char *style);

/* Parse one getopt_long result. Returns 0 when opt is not a style option,
 * 1 when it was parsed, -1 when its value is invalid (a usage message is
 * already on stderr: return FT_EXIT_USAGE). */
int ft_cli_style_option(ft_cli_style *s, const char *cmd, int opt,
                        const char *arg);

/* 1 when the caricature needs the model's aligned mean (exaggerate != 1). */
int ft_cli_style_needs_mean(const ft_cli_style *s);

#endif
