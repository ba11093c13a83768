/* facetoon demo: the main job on the built-in sample portrait. The face
 * (detected, 68 landmarks fitted) cycles through the six basic expressions
 * with natural blinks, in the cartoon style, as a looping animation. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "batch.h"
#include "face.h"

static void ft__demo_help(void)
{
    printf("Usage: facetoon demo [-o OUT] [OPTIONS]\n"
           "Animate the built-in sample portrait (NASA photo of Eileen Collins,\n"
           "public domain): its face cycles through happiness, sadness, fear,\n"
           "anger, disgust and surprise, with blinks, as a seamless loop.\n\n"
           "  -o, --output OUT    .gif (default facetoon-demo.gif), .mp4, .webm,\n"
           "                      .webp, or a folder/ of PNG frames; '-' = stdout\n"
           "      --format F      gif, mp4, webm, webp or png: overrides the extension\n"
           "      --hold S        seconds per expression (0.6..10, default 1.5)\n"
           "      --duration S    length of the loop (3.6..60 s; sets --hold to S/6)\n"
           "      --fps N         frames per second (1..60, default 25)\n"
           "      --size N        longer side of the frames (64..2048, default 512)\n"
           "      --no-blink      no automatic blinks\n"
           "      --threads N     resampling threads (1..64, default 2)\n"
           "      --image FILE    use another photo instead of the sample\n"
           "  -q, --quiet         no progress on stderr\n"
           "%s"
           "  -h, --help          show this help\n\n"
           "Default style: toon. Exit status: 0 ok, 1 failure, 2 usage error.\n",
           FT_CLI_STYLE_HELP);
}

enum { FT__D_FORMAT = 0x1500, FT__D_HOLD, FT__D_FPS, FT__D_SIZE, FT__D_NOBLINK,
       FT__D_THREADS, FT__D_IMAGE, FT__D_DURATION };

/* Seconds rounded to the millisecond, as the demo's timeline has always
 * had them (it was JSON text with "%.3f" times). */
static float ft__ms(double t)
{
    char buf[64];
    snprintf(buf, sizeof buf, "%.3f", t);
    return (float)strtod(buf, NULL);
}

/* The demo's timeline: per expression, ease in from neutral, hold, ease
 * out; a seamless loop of 6 x hold seconds. */
static ft_status ft__demo_timeline(double hold, int fps, int blink, ft_timeline **out)
{
    static const ft_expr order[6] = {FT_EXPR_HAPPINESS, FT_EXPR_SADNESS, FT_EXPR_FEAR,
                                     FT_EXPR_ANGER, FT_EXPR_DISGUST, FT_EXPR_SURPRISE};
    double t = 0.0;
    ft_timeline *tl = NULL;
    ft_status st;
    int i;
    st = ft_timeline_create(ft__ms(6 * hold), fps, 1, blink, &tl);
    if (st != FT_OK)
        return st;
    ft_timeline_set_seed(tl, 3);
    for (i = 0; i < 6 && st == FT_OK; i++, t += hold) {
        ft_keyframe k;
        memset(&k, 0, sizeof k);
        k.eyes = 1.0f;
        k.t = ft__ms(t);
        k.ease = FT_EASE_SMOOTH;
        st = ft_timeline_add_key(tl, &k);           /* neutral */
        k.mix.w[order[i]] = 1.0f;
        k.t = ft__ms(t + 0.3 * hold);
        k.ease = FT_EASE_HOLD;
        if (st == FT_OK)
            st = ft_timeline_add_key(tl, &k);       /* the expression, held */
        k.t = ft__ms(t + 0.75 * hold);
        k.ease = FT_EASE_SMOOTH;
        if (st == FT_OK)
            st = ft_timeline_add_key(tl, &k);       /* easing out */
    }
    if (st != FT_OK) {
        ft_timeline_destroy(tl);
        tl = NULL;
    }
    *out = tl;
    return st;
}

int ft_cmd_demo(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"format", required_argument, NULL, FT__D_FORMAT},
        {"hold", required_argument, NULL, FT__D_HOLD},
        {"duration", required_argument, NULL, FT__D_DURATION},
        {"fps", required_argument, NULL, FT__D_FPS},
        {"size", required_argument, NULL, FT__D_SIZE},
        {"no-blink", no_argument, NULL, FT__D_NOBLINK},
        {"threads", required_argument, NULL, FT__D_THREADS},
        {"image", required_argument, NULL, FT__D_IMAGE},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        FT_CLI_STYLE_LONGOPTS,
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *out = "facetoon-demo.gif", *format_opt = NULL;
    const char *image = NULL;
    char err[256];
    ft_cli_anim_opts o;
    ft_timeline *tl = NULL;
    ft_status st;
    double hold = 1.5, v;
    long n;
    int opt, fps = 25, blink = 1, f, rc;

    ft_cli_anim_opts_init(&o, "toon");
    o.size = 512;
    o.threads = 2;
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:qh", longopts, NULL)) != -1) {
        int r = ft_cli_style_option(&o.style, cmd, opt, optarg);
        if (r < 0)
            return FT_EXIT_USAGE;
        if (r > 0)
            continue;
        switch (opt) {
        case 'h':
            ft__demo_help();
            return FT_EXIT_OK;
        case 'o':
            out = optarg;
            break;
        case 'q':
            o.quiet = 1;
            break;
        case FT__D_FORMAT:
            format_opt = optarg;
            break;
        case FT__D_HOLD:
            if (!ft_cli_parse_float(optarg, 0.6, 10.0, &v))
                return ft_cli_usage(cmd, "--hold must be a number of seconds in 0.6..10, not '%s'", optarg);
            hold = v;
            break;
        case FT__D_DURATION:
            if (!ft_cli_parse_float(optarg, 3.6, 60.0, &v))
                return ft_cli_usage(cmd, "--duration must be a number of seconds in 3.6..60, not '%s'", optarg);
            hold = v / 6.0;
            break;
        case FT__D_FPS:
            if (!ft_cli_parse_int(optarg, 1, 60, &n))
                return ft_cli_usage(cmd, "--fps must be an integer in 1..60, not '%s'", optarg);
            fps = (int)n;
            break;
        case FT__D_SIZE:
            if (!ft_cli_parse_int(optarg, 64, 2048, &n))
                return ft_cli_usage(cmd, "--size must be an integer in 64..2048, not '%s'", optarg);
            o.size = (int)n;
            break;
        case FT__D_NOBLINK:
            blink = 0;
            break;
        case FT__D_THREADS:
            if (!ft_cli_parse_int(optarg, 1, 64, &n))
                return ft_cli_usage(cmd, "--threads must be an integer in 1..64, not '%s'", optarg);
            o.threads = (int)n;
            break;
        case FT__D_IMAGE:
            image = optarg;
            break;
        case ':':
            return ft_cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default:
            return ft_cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind < argc)
        return ft_cli_usage(cmd, "unexpected argument '%s'", argv[optind]);
    if (ft_batch_resolve_format(out, format_opt, FT_ANIM_GIF, &f, err, sizeof err) != 0)
        return ft_cli_usage(cmd, "%s", err);
    o.format = f;
    if (!image) {
        image = ft_cli_sample_path();
        if (!image)
            return ft_cli_fail(cmd, "the sample photo data/astronaut.png is missing "
                               "(run scripts/setup.sh)");
    }
    st = ft__demo_timeline(hold, fps, blink, &tl);
    if (st != FT_OK)
        return ft_cli_fail(cmd, "cannot make the timeline: %s", ft_strerror(st));
    o.timeline_obj = tl;
    o.blink = blink;
    rc = ft_cli_animate_one(cmd, image, out, &o);
    ft_timeline_destroy(tl);
    if (rc != FT_EXIT_OK)
        return rc;   /* a usage error (the output is the --image) stays one */
    if (!o.quiet && strcmp(out, "-") != 0)
        fprintf(ft_cli_stderr(), "facetoon: demo: wrote %s\n", out);
    return FT_EXIT_OK;
}
