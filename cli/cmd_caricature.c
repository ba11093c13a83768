/* facetoon caricature IMAGE -o OUT.png [--exaggerate K]
 *     [--trapezoid upright|inverted[-stretch|-shrink][:AMOUNT]]
 *     [--style photo|toon|PRESET] [--points FILE] [--face N] [--model FILE]
 *     [--points-out FILE.pts]
 * One caricatured portrait: Brennan exaggeration from the model's mean face
 * and/or a trapezoid mapping, then optionally the cartoon style: the
 * pipeline's neutral frame. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cli.h"
#include "safety.h"
#include "face.h"

static void ft__car_help(void)
{
    printf("Usage: facetoon caricature IMAGE -o OUT.png [options]\n"
           "\n"
           "Exaggerate a face like a caricature: the 68 landmarks move away from\n"
           "the shape model's mean face (Brennan) and/or the face is mapped onto an\n"
           "upright or inverted trapezoid; the picture follows through one smooth,\n"
           "fold-free warp that fades back to the untouched background.\n"
           "\n"
           "  -o, --output FILE   the result, .png or .jpg (required)\n"
           FT_CLI_STYLE_HELP
           "                      (default: photo)\n"
           "  -p, --points FILE   landmarks of the face (.pts or JSON) instead of\n"
           "                      the detector + shape model\n"
           "  -f, --face N        which detected face / JSON face, 0 = largest\n"
           "  -m, --model FILE    shape model (default: the shipped one)\n"
           "      --points-out F  also write the caricatured landmarks (.pts)\n"
           "  -h, --help          show this help\n"
           "\n"
           "Example: facetoon caricature face.jpg -o out.png --exaggerate 1.8 \\\n"
           "             --trapezoid inverted:0.3 --style comic\n"
           "\n"
           "Exit status: 0 ok, 1 runtime error (unreadable image, no face), 2 usage.\n");
}

static int ft__ends_with(const char *s, const char *suf)
{
    size_t n = strlen(s), k = strlen(suf);
    return n >= k && strcasecmp(s + n - k, suf) == 0;
}

int ft_cmd_caricature(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"points", required_argument, NULL, 'p'},
        {"face", required_argument, NULL, 'f'},
        {"model", required_argument, NULL, 'm'},
        {"points-out", required_argument, NULL, 'P'},
        {"help", no_argument, NULL, 'h'},
        FT_CLI_STYLE_LONGOPTS,
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *outp = NULL, *points = NULL, *model = NULL,
               *points_out = NULL, *path;
    int opt, face_index = 0, rc = FT_EXIT_FAIL, jpeg;
    ft_cli_style sty;
    ft_cli_anim_opts o;
    ft_cli_face f;
    ft_image *styled = NULL;
    ft_landmarks out_pts;
    ft_status st;
    char *text = NULL;

    ft_cli_style_init(&sty, "photo");
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, "o:p:f:m:h", longopts, NULL)) != -1) {
        int r = ft_cli_style_option(&sty, cmd, opt, optarg);
        if (r < 0)
            return FT_EXIT_USAGE;
        if (r > 0)
            continue;
        switch (opt) {
        case 'o': outp = optarg; break;
        case 'p': points = optarg; break;
        case 'f':
            if (ft_cli_parse_face(cmd, optarg, &face_index) != FT_EXIT_OK)
                return FT_EXIT_USAGE;
            break;
        case 'm': model = optarg; break;
        case 'P': points_out = optarg; break;
        case 'h': ft__car_help(); return FT_EXIT_OK;
        default:
            return ft_cli_bad_option(cmd, argv, optind, optopt);
        }
    }
    if (ft_cli_one_image(cmd, argc, argv, optind, &path) != FT_EXIT_OK)
        return FT_EXIT_USAGE;
    if (!outp)
        return ft_cli_usage(cmd, "missing -o OUT.png");
    jpeg = ft__ends_with(outp, ".jpg") || ft__ends_with(outp, ".jpeg");
    if (!jpeg && !ft__ends_with(outp, ".png"))
        return ft_cli_usage(cmd, "-o must name a .png or .jpg file, not '%s'", outp);
    if (points_out && !ft__ends_with(points_out, ".pts"))
        return ft_cli_usage(cmd, "--points-out must name a .pts file, not '%s'",
                            points_out);
    {
        const char *outs[] = {outp, points_out}, *ins[] = {path, points, model};
        if (ft_cli_check_outputs(cmd, outs, 2, ins, 3) != FT_EXIT_OK)
            return FT_EXIT_USAGE;
    }

    ft_cli_anim_opts_init(&o, "photo");
    o.style = sty;
    o.points = points;
    o.face_index = face_index;
    o.model = model;
    rc = ft_cli_face_create(path, &o, &f);
    if (rc != FT_EXIT_OK)
        return rc;
    /* the caricature alone: the neutral frame (its landmarks are the
     * caricatured ones) */
    st = ft_pipeline_render(f.pl, NULL, &styled, &out_pts);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(cmd, st);
        goto done;
    }
    st = jpeg ? ft_image_save_jpeg(styled, 92, outp) : ft_image_save_png(styled, outp);
    if (st != FT_OK) {
        rc = ft_cli_fail_detail(outp, st);
        goto done;
    }
    if (points_out) {
        st = ft_landmarks_format_pts(&out_pts, &text);
        if (st == FT_OK)
            st = ft_write_file_atomic(points_out, text, strlen(text));
        if (st != FT_OK) {
            rc = ft_cli_fail_detail(points_out, st);
            goto done;
        }
    }
    rc = FT_EXIT_OK;
done:
    ft_free(text);
    ft_image_destroy(styled);
    ft_cli_face_free(&f);
    return rc;
}
