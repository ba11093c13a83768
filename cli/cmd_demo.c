/* facetoon demo: the main job on the built-in sample portrait. The face
 * (detected, 68 landmarks fitted) cycles through the six basic expressions
 * with natural blinks, in the cartoon style, as a looping animation. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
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

/* The demo's timeline: per expression, ease in from neutral, hold, ease out. */
static int ft__demo_timeline(char *buf, size_t cap, double hold, int fps, int blink)
{
    static const char *const names[6] = {"happiness", "sadness", "fear",
                                         "anger", "disgust", "surprise"};
    double seg = hold, t = 0.0;
    size_t n = 0;
    int i;
    n += (size_t)snprintf(buf + n, cap - n,
                          "{\"duration\":%.3f,\"fps\":%d,\"loop\":true,\"blink\":%s,"
                          "\"seed\":3,\"keyframes\":[",
                          6 * seg, fps, blink ? "true" : "false");
    for (i = 0; i < 6 && n < cap; i++, t += seg) {
        n += (size_t)snprintf(buf + n, cap - n,
                              "%s{\"t\":%.3f,\"expr\":{}},"
                              "{\"t\":%.3f,\"expr\":{\"%s\":1},\"ease\":\"hold\"},"
                              "{\"t\":%.3f,\"expr\":{\"%s\":1}}",
                              i ? "," : "", t, t + 0.3 * seg, names[i],
                              t + 0.75 * seg, names[i]);
    }
    if (n < cap)
        n += (size_t)snprintf(buf + n, cap - n, "]}");
    return n < cap;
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
    char json[4096], err[256];
    ft_cli_anim_opts o;
    double hold = 1.5, v;
    long n;
    int opt, fps = 25, blink = 1, f;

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
    if (!ft__demo_timeline(json, sizeof json, hold, fps, blink))
        return ft_cli_fail(cmd, "internal error: timeline too long");
    o.timeline_json = json;
    o.blink = blink;
    if (ft_cli_animate_one(cmd, image, out, &o) != FT_EXIT_OK)
        return FT_EXIT_FAIL;
    if (!o.quiet && strcmp(out, "-") != 0)
        fprintf(stderr, "facetoon: demo: wrote %s\n", out);
    return FT_EXIT_OK;
}
