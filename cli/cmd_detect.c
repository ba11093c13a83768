/* facetoon detect IMAGE [--json] [--cascade FILE] [--min-size N]
 * One line per face, largest first: "x y w h score"; or JSON
 * {"faces":[{"box":[x,y,w,h],"score":s}]}. Exit 1 when no face is found. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static void ft__detect_help(void)
{
    printf("Usage: facetoon detect IMAGE [--json] [--cascade FILE] [--min-size N]\n"
           "\n"
           "Find faces (Viola-Jones on an OpenCV cascade) and print one line per\n"
           "face, largest first: x y w h score (score = number of merged windows).\n"
           "\n"
           "  --json          print {\"faces\":[{\"box\":[x,y,w,h],\"score\":s}]}\n"
           "  --cascade FILE  OpenCV cascade XML, Haar or LBP (default:\n"
           "                  %s)\n"
           "  --min-size N    smallest face side in pixels (default: 8%% of the\n"
           "                  shorter image side)\n"
           "  -h, --help      show this help\n"
           "\n"
           "Exit status: 0 faces found, 1 no face or runtime error, 2 usage error.\n",
           ft_detector_default_path());
}

int ft_cmd_detect(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"json", no_argument, NULL, 'j'},
        {"cascade", required_argument, NULL, 'c'},
        {"min-size", required_argument, NULL, 'm'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *cascade = NULL, *path;
    int json = 0, opt, i, nfaces = 0, rc;
    long v;
    ft_detect_opts o;
    ft_detector *det = NULL;
    ft_image *img = NULL;
    ft_face *faces = NULL;
    ft_status st;

    ft_detect_opts_init(&o);
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, "h", longopts, NULL)) != -1) {
        switch (opt) {
        case 'j':
            json = 1;
            break;
        case 'c':
            cascade = optarg;
            break;
        case 'm':
            if (!ft_cli_parse_int(optarg, 1, FT_MAX_DIM, &v))
                return ft_cli_usage(cmd, "--min-size must be an integer in "
                                    "1..%d, not '%s'", FT_MAX_DIM, optarg);
            o.min_size = (int)v;
            break;
        case 'h':
            ft__detect_help();
            return FT_EXIT_OK;
        default: {
            int at = optind - 1 < argc ? optind - 1 : argc - 1;
            return ft_cli_usage(cmd, "unknown option or missing value: '%s'",
                                argv[at]);
        }
        }
    }
    if (ft_cli_one_image(cmd, argc, argv, optind, &path) != FT_EXIT_OK)
        return FT_EXIT_USAGE;

    st = ft_image_load(path, NULL, &img);
    if (st != FT_OK)
        return ft_cli_fail_status(path, st);
    st = ft_detector_load(cascade, &det);
    if (st != FT_OK) {
        ft_image_destroy(img);
        return ft_cli_fail(cmd, "%s", ft_last_error());
    }
    ft_cli_detect_every_size(&o, img); /* list every face */
    st = ft_detect(det, img, &o, &faces, &nfaces);
    ft_detector_destroy(det);
    ft_image_destroy(img);
    if (st != FT_OK)
        return ft_cli_fail_status(path, st);

    if (json) {
        printf("{\"faces\":[");
        for (i = 0; i < nfaces; i++)
            printf("%s{\"box\":[%.0f,%.0f,%.0f,%.0f],\"score\":%g}",
                   i ? "," : "", faces[i].box.x, faces[i].box.y, faces[i].box.w,
                   faces[i].box.h, (double)faces[i].score);
        printf("]}\n");
    } else {
        for (i = 0; i < nfaces; i++)
            printf("%.0f %.0f %.0f %.0f %g\n", faces[i].box.x, faces[i].box.y,
                   faces[i].box.w, faces[i].box.h, (double)faces[i].score);
    }
    ft_faces_free(faces);
    rc = FT_EXIT_OK;
    if (fflush(stdout) != 0 || ferror(stdout)) /* one line: the write's */
        return ft_cli_fail(cmd, "cannot write to stdout: %s",
                           errno ? strerror(errno) : "write error");
    if (nfaces == 0)
        rc = ft_cli_fail(path, "no face found");
    return rc;
}
