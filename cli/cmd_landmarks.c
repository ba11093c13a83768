/* facetoon landmarks IMAGE [-o OUT.pts|OUT.json] [--box x,y,w,h]
 *                          [--from START.pts] [--draw OUT.png] [--face N]
 * 68 ASM landmarks (iBUG layout, 0-based coordinates). Without -o the .pts
 * of the chosen face (default: the largest) goes to stdout. */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "safety.h"

static void ft__lm_help(void)
{
    printf("Usage: facetoon landmarks IMAGE [options]\n"
           "\n"
           "Locate 68 facial landmarks (iBUG layout: jaw 0-16, brows 17-26, nose\n"
           "27-35, eyes 36-47, mouth 48-67; 0-based pixel coordinates) with the\n"
           "regression cascade from the face detector's box (or --box),\n"
           "re-fitted from the Active Shape Model's result where the cascade is\n"
           "unsure, the eyes, mouth, brows and nose then refined by the model's\n"
           "component cascades (--method ert: the cascade alone; --method asm:\n"
           "the ASM alone; --from: the ASM refines the given points).\n"
           "\n"
           "  -o, --output FILE   write FILE.pts (one face) or FILE.json (every\n"
           "                      face: {\"faces\":[{\"box\":[x,y,w,h],\"points\":...}]});\n"
           "                      default: the .pts of one face on stdout\n"
           "  -b, --box X,Y,W,H   face box instead of the detector (300-W style box)\n"
           "      --from FILE     refine these .pts/JSON points instead\n"
           "  -f, --face N        which detected face, 0 = largest (default 0)\n"
           "  -d, --draw FILE     also save a PNG of the points over the photo\n"
           "  -m, --model FILE    shape model (default: %s)\n"
           "      --no-weights    all component weights 1 (ASM)\n"
           "      --method M      ert (the regression cascade alone) or asm (the\n"
           "                      Active Shape Model alone; always with --from)\n"
           "  -h, --help          show this help\n"
           "\n"
           "Exit status: 0 ok, 1 runtime error (no face, bad box, bad model), 2 usage.\n",
           ft_shape_default_model_path() ? ft_shape_default_model_path()
                                         : "none found: set FACETOON_DATA_DIR");
}

static int ft__parse_box(const char *s, ft_rect *r)
{
    double v[4];
    char *end;
    const char *p = s;
    int i;
    for (i = 0; i < 4; i++) {
        v[i] = strtod(p, &end);
        if (end == p || !isfinite(v[i]))
            return 0;
        p = end;
        if (i < 3) {
            if (*p != ',')
                return 0;
            p++;
        }
    }
    if (*p != '\0' || v[2] <= 0 || v[3] <= 0 || fabs(v[0]) > 1e6 ||
        fabs(v[1]) > 1e6 || v[2] > 1e6 || v[3] > 1e6)
        return 0;
    r->x = (float)v[0];
    r->y = (float)v[1];
    r->w = (float)v[2];
    r->h = (float)v[3];
    return 1;
}

static int ft__ends_with(const char *s, const char *suf)
{
    size_t n = strlen(s), k = strlen(suf);
    return n >= k && strcasecmp(s + n - k, suf) == 0;
}

static void ft__put(ft_image *im, int x, int y, const uint8_t *c)
{
    uint8_t *p;
    if (x < 0 || y < 0 || x >= im->width || y >= im->height)
        return;
    p = ft_image_px(im, x, y);
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
}

static void ft__line(ft_image *im, double x0, double y0, double x1, double y1,
                     const uint8_t *c)
{
    double len = hypot(x1 - x0, y1 - y0);
    int n = (int)ceil(len) + 1, k;
    for (k = 0; k <= n; k++) {
        double t = (double)k / n;
        ft__put(im, (int)lround(x0 + t * (x1 - x0)), (int)lround(y0 + t * (y1 - y0)), c);
    }
}

/* Points (coloured by component), the contours joining them, and the box. */
static ft_status ft__draw(const ft_image *img, const ft_landmarks *lms,
                          const ft_rect *boxes, int n, const char *path)
{
    static const uint8_t col[5][3] = {
        {40, 220, 255}, {255, 200, 0}, {60, 255, 60}, {255, 60, 160}, {255, 255, 255}};
    static const int runs[][2] = {{0, 16}, {17, 21}, {22, 26}, {27, 30}, {31, 35},
                                  {36, 41}, {42, 47}, {48, 59}, {60, 67}};
    static const uint8_t boxc[3] = {255, 0, 0};
    ft_image *rgb = NULL;
    ft_status st = ft_image_convert(img, 3, &rgb);
    int f, i, r, rad;
    if (st != FT_OK)
        return st;
    for (f = 0; f < n; f++) {
        const ft_landmarks *lm = &lms[f];
        const ft_rect *b = &boxes[f];
        double io = hypot(lm->pt[36].x - lm->pt[45].x, lm->pt[36].y - lm->pt[45].y);
        rad = io > 120 ? 3 : (io > 50 ? 2 : 1);
        ft__line(rgb, b->x, b->y, b->x + b->w, b->y, boxc);
        ft__line(rgb, b->x, b->y + b->h, b->x + b->w, b->y + b->h, boxc);
        ft__line(rgb, b->x, b->y, b->x, b->y + b->h, boxc);
        ft__line(rgb, b->x + b->w, b->y, b->x + b->w, b->y + b->h, boxc);
        for (r = 0; r < (int)(sizeof runs / sizeof runs[0]); r++) {
            int closed = r >= 5;
            const uint8_t *c = col[ft_shape_component(runs[r][0])];
            for (i = runs[r][0]; i < runs[r][1] + (closed ? 1 : 0); i++) {
                int j = i < runs[r][1] ? i + 1 : runs[r][0];
                ft__line(rgb, lm->pt[i].x, lm->pt[i].y, lm->pt[j].x, lm->pt[j].y, c);
            }
        }
        for (i = 0; i < FT_NLANDMARKS; i++) {
            int dx, dy, cx = (int)lround(lm->pt[i].x), cy = (int)lround(lm->pt[i].y);
            static const uint8_t dot[3] = {255, 0, 0};
            for (dy = -rad; dy <= rad; dy++)
                for (dx = -rad; dx <= rad; dx++)
                    if (dx * dx + dy * dy <= rad * rad)
                        ft__put(rgb, cx + dx, cy + dy, dot);
        }
    }
    st = ft_image_save_png(rgb, path);
    ft_image_destroy(rgb);
    return st;
}

int ft_cmd_landmarks(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"box", required_argument, NULL, 'b'},
        {"from", required_argument, NULL, 'F'},
        {"face", required_argument, NULL, 'f'},
        {"draw", required_argument, NULL, 'd'},
        {"model", required_argument, NULL, 'm'},
        {"no-weights", no_argument, NULL, 'W'},
        {"method", required_argument, NULL, 'M'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *outp = NULL, *draw = NULL, *model = NULL,
               *from = NULL, *path;
    int opt, have_box = 0, face_index = -1, nout = 0, i, rc = FT_EXIT_FAIL;
    ft_rect box = {0, 0, 0, 0};
    ft_fit_opts fo;
    ft_image *img = NULL;
    ft_shape_model *m = NULL;
    ft_landmarks *lms = NULL;
    ft_rect *boxes = NULL;
    ft_face *faces = NULL;
    ft_status st;
    char *text = NULL;

    ft_fit_opts_init(&fo);
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, "o:b:f:d:m:h", longopts, NULL)) != -1) {
        switch (opt) {
        case 'o': outp = optarg; break;
        case 'b':
            if (!ft__parse_box(optarg, &box))
                return ft_cli_usage(cmd, "--box wants X,Y,W,H with W,H > 0, not '%s'",
                                    optarg);
            have_box = 1;
            break;
        case 'F': from = optarg; break;
        case 'f':
            if (ft_cli_parse_face(cmd, optarg, &face_index) != FT_EXIT_OK)
                return FT_EXIT_USAGE;
            break;
        case 'd': draw = optarg; break;
        case 'm': model = optarg; break;
        case 'W': fo.use_weights = 0; break;
        case 'M': {
            int method;
            if (ft_cli_parse_method(optarg, &method) != 0)
                return ft_cli_usage(cmd, "--method must be ert or asm, not '%s'", optarg);
            fo.method = (ft_fit_method)method;
            break;
        }
        case 'h': ft__lm_help(); return FT_EXIT_OK;
        default:
            return ft_cli_bad_option(cmd, argv, optind, optopt);
        }
    }
    if (ft_cli_one_image(cmd, argc, argv, optind, &path) != FT_EXIT_OK)
        return FT_EXIT_USAGE;
    if (have_box && from)
        return ft_cli_usage(cmd, "--box and --from exclude each other");
    if (outp && !ft__ends_with(outp, ".pts") && !ft__ends_with(outp, ".json"))
        return ft_cli_usage(cmd, "-o must name a .pts or .json file, not '%s'", outp);
    {
        const char *outs[] = {outp, draw}, *ins[] = {path, from, model};
        if (ft_cli_check_outputs(cmd, outs, 2, ins, 3) != FT_EXIT_OK)
            return FT_EXIT_USAGE;
    }

    st = ft_image_load(path, NULL, &img);
    if (st != FT_OK)
        return ft_cli_fail_status(path, st);
    st = ft_shape_model_load(model, &m);
    if (st != FT_OK) {
        rc = ft_cli_fail(model ? model : "model", "%s", ft_last_error());
        goto done;
    }
    if (from) {
        ft_landmarks start;
        /* --face N picks the N-th face of a JSON file (a .pts holds one) */
        st = ft_landmarks_load(from, face_index < 0 ? 0 : face_index, &start, NULL);
        if (st != FT_OK) {
            rc = ft_cli_fail_status(from, st);
            goto done;
        }
        lms = calloc(1, sizeof *lms);
        boxes = calloc(1, sizeof *boxes);
        if (!lms || !boxes) {
            rc = ft_cli_fail(cmd, "out of memory");
            goto done;
        }
        st = ft_shape_fit_from(m, img, &start, &fo, &lms[0]);
        if (st == FT_ERR_RANGE) {
            rc = ft_cli_fail(from, "the points lie outside the image");
            goto done;
        }
        if (st != FT_OK) {
            rc = ft_cli_fail_status(path, st);
            goto done;
        }
        boxes[0] = ft_landmarks_bbox(&lms[0]);
        nout = 1;
    } else if (have_box) {
        lms = calloc(1, sizeof *lms);
        boxes = calloc(1, sizeof *boxes);
        if (!lms || !boxes) {
            rc = ft_cli_fail(cmd, "out of memory");
            goto done;
        }
        fo.box_kind = FT_BOX_300W;
        st = ft_shape_fit(m, img, &box, NULL, &fo, &lms[0]);
        if (st == FT_ERR_RANGE) {
            if (!(box.w >= 4 && box.h >= 4))
                rc = ft_cli_fail(cmd, "box %g,%g,%g,%g is too small (at least 4x4 pixels)",
                                 box.x, box.y, box.w, box.h);
            else
                rc = ft_cli_fail(cmd, "box %g,%g,%g,%g lies outside the %dx%d image",
                                 box.x, box.y, box.w, box.h, img->width, img->height);
            goto done;
        }
        if (st != FT_OK) {
            rc = ft_cli_fail_status(path, st);
            goto done;
        }
        boxes[0] = box;
        nout = 1;
    } else {
        ft_detector *det = NULL;
        ft_detect_opts dop;
        int nf = 0, first, last;
        /* JSON output without --face: every face; otherwise one */
        const int every = face_index < 0 && outp && ft__ends_with(outp, ".json");
        st = ft_detector_load(NULL, &det);
        if (st != FT_OK) {
            rc = ft_cli_fail("detector", "%s", ft_last_error());
            goto done;
        }
        ft_detect_opts_init(&dop);
        /* the eyes are for the ASM's start; the cascade starts from the box */
        fo.box_kind = FT_BOX_DETECTOR;
        dop.find_eyes = ft_shape_fit_method(m, &fo) == FT_FIT_ASM;
        if (face_index > 0 || every)
            ft_cli_detect_every_size(&dop, img); /* another face than the largest, or all */
        st = ft_detect(det, img, &dop, &faces, &nf);
        if (st != FT_OK) {
            ft_detector_destroy(det);
            rc = ft_cli_fail_status(path, st);
            goto done;
        }
        if (nf == 0) {
            ft_detector_destroy(det);
            rc = ft_cli_fail(path, "no face found (give one with --box X,Y,W,H)");
            goto done;
        }
        if (face_index >= nf) {
            ft_detector_destroy(det);
            rc = ft_cli_fail(path, "--face %d: only %d face%s found", face_index, nf,
                             nf == 1 ? "" : "s");
            goto done;
        }
        if (every) {
            first = 0;
            last = nf - 1;
        } else {
            first = last = face_index < 0 ? 0 : face_index;
        }
        lms = calloc((size_t)(last - first + 1), sizeof *lms);
        boxes = calloc((size_t)(last - first + 1), sizeof *boxes);
        if (!lms || !boxes) {
            ft_detector_destroy(det);
            rc = ft_cli_fail(cmd, "out of memory");
            goto done;
        }
        for (i = first; i <= last; i++) {
            ft_face used;
            /* the detector's other boxes of the face where the fit is unsure */
            st = ft_shape_fit_face(m, det, img, &faces[i], &fo, &lms[nout], &used);
            if (st != FT_OK) {
                ft_detector_destroy(det);
                rc = ft_cli_fail_status(path, st);
                goto done;
            }
            boxes[nout++] = used.box;
        }
        ft_detector_destroy(det);
    }

    if (outp && ft__ends_with(outp, ".json"))
        st = ft_landmarks_format_json(lms, boxes, nout, &text);
    else
        st = ft_landmarks_format_pts(&lms[0], &text);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(cmd, st);
        goto done;
    }
    if (outp) {
        st = ft_write_file_atomic(outp, text, strlen(text));
        if (st != FT_OK) {
            rc = ft_cli_fail_detail(outp, st);
            goto done;
        }
    } else {
        fputs(text, stdout);
        if (fflush(stdout) != 0 || ferror(stdout)) {
            rc = ft_cli_fail(cmd, "cannot write to stdout: %s",
                             errno ? strerror(errno) : "write error");
            goto done;
        }
    }
    if (draw) {
        st = ft__draw(img, lms, boxes, nout, draw);
        if (st != FT_OK) {
            rc = ft_cli_fail_detail(draw, st);
            goto done;
        }
    }
    rc = FT_EXIT_OK;
done:
    ft_free(text);
    free(lms);
    free(boxes);
    ft_faces_free(faces);
    ft_shape_model_destroy(m);
    ft_image_destroy(img);
    return rc;
}
