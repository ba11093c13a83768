/* facetoon render: one still with an expression. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "face.h"

static void ft__render_help(void)
{
    printf("Usage: facetoon render IMAGE -o OUT.png [OPTIONS]\n"
           "Render one still of the face in IMAGE with an expression.\n\n"
           "  -o, --output FILE   the still (.png or .jpg)\n"
           "      --expr MIX      expression mix, e.g. happiness=0.8,surprise=0.2;\n"
           "                      names: happiness (happy), sadness (sad), fear,\n"
           "                      anger, disgust, surprise; weights 0..2 (1 = full)\n"
           "      --eyes X        eye opening relative to the photo: 1 as\n"
           "                      photographed, 0 closed, above 1 wider (0..2)\n"
           "      --mouth X       extra inner-lip opening as a fraction of the mouth\n"
           "                      width: 0 as photographed (-0.5..0.8)\n"
           "      --brows X       -1 fully lowered, 0 as photographed, +1 fully raised\n"
           "      --points FILE   landmarks (.pts or JSON) instead of detecting them\n"
           "      --face N        which detected face (0 = the largest)\n"
           "      --model FILE    shape model (default: the shipped one)\n"
           "      --size N        scale the photo so its longer side is N pixels\n"
           "      --points-out F  write the frame's moved landmarks (.pts)\n"
           "      --threads N     resampling threads (1..64, default 1)\n"
           "%s"
           "  -h, --help          show this help\n\n"
           "Default style: toon. Exit status: 0 ok, 1 failure, 2 usage error.\n",
           FT_CLI_STYLE_HELP);
}

enum {
    FT__R_EXPR = 0x1200, FT__R_EYES, FT__R_MOUTH, FT__R_BROWS, FT__R_POINTS,
    FT__R_FACE, FT__R_MODEL, FT__R_SIZE, FT__R_POINTS_OUT, FT__R_THREADS
};

int ft_cmd_render(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"expr", required_argument, NULL, FT__R_EXPR},
        {"eyes", required_argument, NULL, FT__R_EYES},
        {"mouth", required_argument, NULL, FT__R_MOUTH},
        {"brows", required_argument, NULL, FT__R_BROWS},
        {"points", required_argument, NULL, FT__R_POINTS},
        {"face", required_argument, NULL, FT__R_FACE},
        {"model", required_argument, NULL, FT__R_MODEL},
        {"size", required_argument, NULL, FT__R_SIZE},
        {"points-out", required_argument, NULL, FT__R_POINTS_OUT},
        {"threads", required_argument, NULL, FT__R_THREADS},
        {"help", no_argument, NULL, 'h'},
        FT_CLI_STYLE_LONGOPTS,
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *out = NULL;
    ft_cli_anim_opts o;
    double v;
    long n;
    int opt;
    size_t len;

    ft_cli_anim_opts_init(&o, "toon");
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:h", longopts, NULL)) != -1) {
        int r = ft_cli_style_option(&o.style, cmd, opt, optarg);
        if (r < 0)
            return FT_EXIT_USAGE;
        if (r > 0)
            continue;
        switch (opt) {
        case 'h':
            ft__render_help();
            return FT_EXIT_OK;
        case 'o':
            out = optarg;
            break;
        case FT__R_EXPR:
            if (!ft_cli_parse_expr(cmd, optarg, &o.mix))
                return FT_EXIT_USAGE;
            break;
        case FT__R_EYES:
            if (!ft_cli_parse_float(optarg, 0.0, 2.0, &v))
                return ft_cli_usage(cmd, "--eyes must be a number in 0..2, not '%s'", optarg);
            o.eyes = (float)v;
            break;
        case FT__R_MOUTH:
            if (!ft_cli_parse_float(optarg, -0.5, 0.8, &v))
                return ft_cli_usage(cmd, "--mouth must be a number in -0.5..0.8, not '%s'", optarg);
            o.mouth = (float)v;
            break;
        case FT__R_BROWS:
            if (!ft_cli_parse_float(optarg, -1.0, 1.0, &v))
                return ft_cli_usage(cmd, "--brows must be a number in -1..1, not '%s'", optarg);
            o.brows = (float)v;
            break;
        case FT__R_POINTS:
            o.points = optarg;
            break;
        case FT__R_FACE:
            if (!ft_cli_parse_int(optarg, 0, 1000, &n))
                return ft_cli_usage(cmd, "--face must be an integer in 0..1000, not '%s'", optarg);
            o.face_index = (int)n;
            break;
        case FT__R_MODEL:
            o.model = optarg;
            break;
        case FT__R_SIZE:
            if (!ft_cli_parse_int(optarg, 16, 8192, &n))
                return ft_cli_usage(cmd, "--size must be an integer in 16..8192, not '%s'", optarg);
            o.size = (int)n;
            break;
        case FT__R_POINTS_OUT:
            o.points_out = optarg;
            break;
        case FT__R_THREADS:
            if (!ft_cli_parse_int(optarg, 1, 64, &n))
                return ft_cli_usage(cmd, "--threads must be an integer in 1..64, not '%s'", optarg);
            o.threads = (int)n;
            break;
        case ':':
            return ft_cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default:
            return ft_cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind >= argc)
        return ft_cli_usage(cmd, "missing IMAGE");
    if (argc - optind > 1)
        return ft_cli_usage(cmd, "one IMAGE expected, got %d arguments", argc - optind);
    if (!out)
        return ft_cli_usage(cmd, "missing -o OUT.png");
    len = strlen(out);
    if (!((len > 4 && (strcasecmp(out + len - 4, ".png") == 0 ||
                       strcasecmp(out + len - 4, ".jpg") == 0)) ||
          (len > 5 && strcasecmp(out + len - 5, ".jpeg") == 0)))
        return ft_cli_usage(cmd, "-o must name a .png or .jpg file, not '%s'", out);
    return ft_cli_render_one(cmd, argv[optind], out, &o);
}
