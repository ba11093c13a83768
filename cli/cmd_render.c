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
           "                      names: happiness (happy, joy), sadness (sad),\n"
           "                      fear (afraid), anger (angry), disgust (disgusted),\n"
           "                      surprise (surprised); weights 0..2 (1 = full)\n"
           "      --eyes X        eye opening relative to the photo: 1 as\n"
           "                      photographed, 0 closed, above 1 wider (0..2)\n"
           "      --mouth X       extra inner-lip opening as a fraction of the mouth\n"
           "                      width: 0 as photographed (-0.5..0.8)\n"
           "      --brows X       -1 fully lowered, 0 as photographed, +1 fully raised\n"
           "      --points FILE   landmarks (.pts or JSON) instead of detecting them\n"
           "      --face N        which detected face (0 = the largest)\n"
           "      --model FILE    shape model (default: the shipped one)\n"
           "      --method M      landmark fit: ert (the regression cascade alone) or asm\n"
           "                      (Active Shape Model); default from the detector: the\n"
           "                      cascade, re-fitted from the ASM where it is unsure\n"
           "      --size N        scale the photo so its longer side is N pixels\n"
           "      --points-out F  write the frame's moved landmarks (.pts)\n"
           "      --threads N     resampling threads (1..64, default 1)\n"
           "%s"
           "  -h, --help          show this help\n\n"
           "Default style: toon. Exit status: 0 ok, 1 failure, 2 usage error.\n",
           FT_CLI_STYLE_HELP FT_CLI_WORK_SIZE_HELP);
}

enum { FT__R_POINTS_OUT = 0x1300 };

int ft_cmd_render(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"points-out", required_argument, NULL, FT__R_POINTS_OUT},
        {"help", no_argument, NULL, 'h'},
        FT_CLI_FACE_LONGOPTS,
        FT_CLI_STYLE_LONGOPTS,
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *out = NULL, *image = NULL;
    ft_cli_anim_opts o;
    int opt;
    size_t len;

    ft_cli_anim_opts_init(&o, "toon");
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:h", longopts, NULL)) != -1) {
        int r = ft_cli_face_style_option(&o, cmd, opt, optarg);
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
        case FT__R_POINTS_OUT:
            o.points_out = optarg;
            break;
        case ':':
            return ft_cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default:
            return ft_cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (ft_cli_one_image(cmd, argc, argv, optind, &image) != FT_EXIT_OK)
        return FT_EXIT_USAGE;
    if (!out)
        return ft_cli_usage(cmd, "missing -o OUT.png");
    len = strlen(out);
    if (!((len > 4 && (strcasecmp(out + len - 4, ".png") == 0 ||
                       strcasecmp(out + len - 4, ".jpg") == 0)) ||
          (len > 5 && strcasecmp(out + len - 5, ".jpeg") == 0)))
        return ft_cli_usage(cmd, "-o must name a .png or .jpg file, not '%s'", out);
    len = o.points_out ? strlen(o.points_out) : 0;
    if (o.points_out && !(len > 4 && strcasecmp(o.points_out + len - 4, ".pts") == 0))
        return ft_cli_usage(cmd, "--points-out must name a .pts file, not '%s'", o.points_out);
    return ft_cli_render_one(cmd, image, out, &o);
}
