/* facetoon caricature IMAGE -o OUT.png [--exaggerate K]
 *     [--trapezoid upright|inverted[-stretch|-shrink][:AMOUNT]]
 *     [--style photo|toon|PRESET] [--points FILE] [--face N] [--model FILE]
 *     [--points-out FILE.pts]
 * One caricatured portrait: Brennan exaggeration from the model's mean face
 * and/or a trapezoid mapping, then optionally the cartoon style. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cli.h"
#include "style_opts.h"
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
    ft_image *img = NULL, *warped = NULL, *styled = NULL;
    ft_shape_model *m = NULL;
    ft_map *map = NULL;
    ft_landmarks face, out_pts;
    ft_status st;
    char detail[256] = "";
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

    st = ft_image_load(path, NULL, &img);
    if (st != FT_OK)
        return ft_cli_fail_status(path, st);

    /* the model: for the detector route and for the mean face */
    if (!points || ft_cli_style_needs_mean(&sty)) {
        st = ft_shape_model_load(model, &m, detail, sizeof detail);
        if (st != FT_OK) {
            rc = ft_cli_fail(model ? model : "model", "%s",
                             detail[0] ? detail : ft_strerror(st));
            goto done;
        }
    }
    /* landmarks: from --points, else the detector + shape model */
    rc = ft_cli_get_landmarks(path, img, points, face_index, m, NULL, model, &face);
    if (rc != FT_EXIT_OK)
        goto done;

    st = ft_cli_style_caricature(&sty, m, &face, img->width, img->height, &map,
                                 &out_pts);
    if (st != FT_OK) {
        rc = ft_cli_fail(path, "cannot build the caricature: %s", ft_strerror(st));
        goto done;
    }
    st = ft_image_create(img->width, img->height, img->channels, &warped);
    if (st == FT_OK)
        st = ft_remap(img, map, NULL, warped);
    if (st == FT_OK)
        st = ft_cli_style_toon(&sty, NULL, warped, &styled);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(cmd, st);
        goto done;
    }
    st = jpeg ? ft_image_save_jpeg(styled, 92, outp) : ft_image_save_png(styled, outp);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(outp, st);
        goto done;
    }
    if (points_out) {
        st = ft_landmarks_format_pts(&out_pts, &text);
        if (st == FT_OK)
            st = ft_write_file_atomic(points_out, text, strlen(text));
        if (st != FT_OK) {
            rc = ft_cli_fail_status(points_out, st);
            goto done;
        }
    }
    rc = FT_EXIT_OK;
done:
    free(text);
    ft_map_destroy(map);
    ft_image_destroy(img);
    ft_image_destroy(warped);
    ft_image_destroy(styled);
    ft_shape_model_destroy(m);
    return rc;
}
