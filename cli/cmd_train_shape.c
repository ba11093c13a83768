/* facetoon train-shape: train the Active Shape Model from a folder of
 * NAME.jpg + NAME.pts (iBUG 68 points, 0-based), e.g. ../shared/faces300w/train. */
#define _GNU_SOURCE
#include <getopt.h>
#include <stdio.h>
#include <unistd.h>
#include <sys/stat.h>
#include <strings.h>
#include <errno.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "safety.h"

static void ft__train_usage(FILE *f)
{
    fprintf(f,
        "Usage: facetoon train-shape --data DIR -o MODEL.ftsm [options]\n"
        "Train the 68-point Active Shape Model (Procrustes + PCA shape model,\n"
        "per-landmark profile models on an image pyramid) and the regression\n"
        "cascade (ensembles of regression trees) from DIR/NAME.jpg|png\n"
        "+ DIR/NAME.pts; DIR/index.csv (300-W det_x0,det_y0,det_x1,det_y1) adds\n"
        "the 300-W detector box prior. The faces are mirrored too.\n"
        "  -d, --data DIR        training folder (required)\n"
        "  -o, --output FILE     model file to write (required)\n"
        "      --variance F      shape variance kept by the PCA (default 0.98)\n"
        "      --levels N        pyramid levels, 1..4 (default 3)\n"
        "      --max-faces N     use at most N faces (default all)\n"
        "      --no-mirror       do not add mirrored faces\n"
        "      --no-detector     do not learn the facetoon detector box prior\n"
        "      --contour-1d      1D normal profiles for the contour on every level\n"
        "                        (default: 2D descriptors above the finest level)\n"
        "      --cascade FILE    detector cascade for that prior (default built-in)\n"
        "      --seed N          random seed of the regression cascade (default 1)\n"
        "      --stages N        cascade stages, 1..32 (default 10)\n"
        "      --trees N         trees per stage, 1..4096 (default 500)\n"
        "      --depth N         tree depth, 1..7 (default 4)\n"
        "      --oversample N    starts per face and orientation, 1..100 (default 20)\n"
        "      --no-weights      no component weights on the cascade's residuals\n"
        "      --local PCT       percent of each stage's feature points sampled\n"
        "                        around the landmarks, 0..100 (default 50)\n"
        "      --mean-starts     the sampled starts use the mean shape (default:\n"
        "                        other faces' shapes)\n"
        "      --restart LIST    stages (comma list, 1..31) before which the cascade\n"
        "                        restarts from the mean in the pose found so far\n"
        "                        (default 0: none)\n"
        "      --augment N       also train the cascade on N synthetic variants of\n"
        "                        each face (turned, scaled, stretched, relit,\n"
        "                        blurred, noised; 0..16, default 0)\n"
        "      --augment-starts N  starts per variant and orientation, 1..100\n"
        "                        (default 5)\n"
        "      --augment-amount F  scale of the variants' random amounts, 0..3\n"
        "                        (default 1)\n"
        "      --closed-eyes N   also train the eye model on N copies of each face\n"
        "                        with the eyes closed part way by the rig (0..16,\n"
        "                        default 2)\n"
        "      --cascade-chroma N  chroma feature points per stage of the face's\n"
        "                        cascade, besides its 400 luma ones (0..1024,\n"
        "                        default 0)\n"
        "      --no-chroma       the component cascades read the luma only (no\n"
        "                        chroma feature points; a format 7 file)\n"
        "      --no-second-pass  no second runs of the cascades' last stages in\n"
        "                        the fit's component refinement (a format 8 or 7\n"
        "                        file; default: the face's last 4 stages and each\n"
        "                        component's last 3-9 run again)\n"
        "      --leaf-reg F      cascade leaves and split scores as sum / (n + F)\n"
        "                        over a node's n samples (default 0: the mean)\n"
        "      --no-ert          train the ASM only (no regression cascade)\n"
        "      --no-components   no component refinement cascades (eyes, mouth,\n"
        "                        brows, nose, jaw halves)\n"
        "      --components-from MODEL\n"
        "                        keep MODEL's ASM and cascade as they are (leaves\n"
        "                        rounded to format 7) and train only the component\n"
        "                        cascades onto it (the same bytes as a whole run\n"
        "                        with the same faces and seed)\n"
        "      --pts-origin N    the .pts points' top-left pixel centre: 1 at (1,1),\n"
        "                        as 300-W's (default), 0 at (0,0); the cascade and\n"
        "                        the component cascades mirror their faces by it\n"
        "      --threads N       worker threads, 1..8 (default 2)\n"
        "  -q, --quiet           no progress on stderr\n"
        "  -h, --help            this help\n");
}

/* what the library's callbacks report to */
typedef struct ft__train_report {
    int last;      /* last percentage printed */
    int skipped;   /* files the training went without */
} ft__train_report;

/* the first skipped files are named, the rest counted at the end */
#define FT__TRAIN_SKIPS_NAMED 10

static void ft__train_progress(void *user, int done, int total)
{
    ft__train_report *r = user;
    int pct = total > 0 ? done * 100 / total : 100;
    if (pct / 10 != r->last / 10 || done == total) {
        fprintf(ft_cli_stderr(), "train-shape: %d/%d\n", done, total);
        r->last = pct;
    }
}

static void ft__train_skip(void *user, const char *file, const char *why)
{
    ft__train_report *r = user;
    if (r->skipped++ < FT__TRAIN_SKIPS_NAMED)
        fprintf(ft_cli_stderr(), "facetoon: train-shape: skipped %s: %s\n", file, why);
}

/* Before the minutes of training: the model's file is none of the inputs,
 * not a photo or .pts file of the training folder, not a folder, and its
 * folder exists. */
static int ft__check_model_output(const char *cmd, const char *outp, const char *data,
                                  const char *from, const char *cascade)
{
    static const char *const ext[] = {".pts", ".png", ".jpg", ".jpeg", ".csv"};
    const char *ins[] = {from, cascade}, *slash = strrchr(outp, '/');
    char dir[4096];
    struct stat so, sd;
    size_t i, n = strlen(outp);
    if (ft_cli_check_output(cmd, outp, ins, 2) != FT_EXIT_OK)
        return FT_EXIT_USAGE;
    if (n == 0 || outp[n - 1] == '/' || (stat(outp, &so) == 0 && S_ISDIR(so.st_mode)))
        return ft_cli_usage(cmd, "-o must name the model's file, not a folder ('%s')", outp);
    snprintf(dir, sizeof dir, "%.*s", slash ? (int)(slash - outp) + 1 : 1, slash ? outp : ".");
    if (stat(dir, &so) != 0 || !S_ISDIR(so.st_mode))
        return ft_cli_usage(cmd, "-o %s: no folder %s to write it in", outp, dir);
    if (stat(data, &sd) == 0 && so.st_dev == sd.st_dev && so.st_ino == sd.st_ino)
        for (i = 0; i < sizeof ext / sizeof ext[0]; i++) {
            size_t m = strlen(ext[i]);
            if (n > m && strcasecmp(outp + n - m, ext[i]) == 0)
                return ft_cli_usage(cmd, "-o %s is a training file of %s: refusing to "
                                    "overwrite it", outp, data);
        }
    return FT_EXIT_OK;
}

int ft_cmd_train_shape(int argc, char **argv)
{
    static const struct option lo[] = {
        {"data", required_argument, 0, 'd'},
        {"output", required_argument, 0, 'o'},
        {"variance", required_argument, 0, 'v'},
        {"levels", required_argument, 0, 'l'},
        {"max-faces", required_argument, 0, 'm'},
        {"no-mirror", no_argument, 0, 'M'},
        {"no-detector", no_argument, 0, 'D'},
        {"cascade", required_argument, 0, 'c'},
        {"contour-1d", no_argument, 0, 'C'},
        {"seed", required_argument, 0, 'S'},
        {"stages", required_argument, 0, 'T'},
        {"trees", required_argument, 0, 'R'},
        {"depth", required_argument, 0, 'E'},
        {"oversample", required_argument, 0, 'O'},
        {"no-weights", no_argument, 0, 'W'},
        {"local", required_argument, 0, 'L'},
        {"mean-starts", no_argument, 0, 'A'},
        {"restart", required_argument, 0, 'P'},
        {"augment", required_argument, 0, 'G'},
        {"augment-starts", required_argument, 0, 'H'},
        {"augment-amount", required_argument, 0, 'I'},
        {"leaf-reg", required_argument, 0, 'Q'},
        {"closed-eyes", required_argument, 0, 'B'},
        {"no-chroma", no_argument, 0, 'U'},
        {"no-second-pass", no_argument, 0, 'V'},
        {"cascade-chroma", required_argument, 0, 'X'},
        {"no-ert", no_argument, 0, 'N'},
        {"no-components", no_argument, 0, 'K'},
        {"components-from", required_argument, 0, 'F'},
        {"pts-origin", required_argument, 0, 'Y'},
        {"threads", required_argument, 0, 'j'},
        {"quiet", no_argument, 0, 'q'},
        {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    const char *cmd = argv[0], *data = NULL, *outp = NULL, *from = NULL;
    ft_shape_train_opts to;
    ft_shape_model *m = NULL;
    ft_shape_model_info info;
    int c, quiet = 0;
    ft__train_report rep = {-100, 0};
    long lv;
    double dv;
    ft_status st;
    clock_t t0;
    struct timespec w0, w1;

    ft_shape_train_opts_init(&to);
    optind = 0;
    while ((c = getopt_long(argc, argv, "d:o:qh", lo, NULL)) != -1) {
        switch (c) {
        case 'd': data = optarg; break;
        case 'o': outp = optarg; break;
        case 'v':
            if (!ft_cli_parse_float(optarg, 0.51, 1.0, &dv))
                return ft_cli_usage(cmd, "--variance must be in [0.51, 1]");
            to.variance = (float)dv;
            break;
        case 'l':
            if (!ft_cli_parse_int(optarg, 1, 4, &lv))
                return ft_cli_usage(cmd, "--levels must be 1..4");
            to.n_levels = (int)lv;
            break;
        case 'm':
            if (!ft_cli_parse_int(optarg, 1, 1000000, &lv))
                return ft_cli_usage(cmd, "--max-faces must be a positive count");
            to.max_faces = (int)lv;
            break;
        case 'M': to.mirror = 0; break;
        case 'D': to.use_detector = 0; break;
        case 'c': to.detector_cascade = optarg; break;
        case 'C': to.contour_2d = 0; break;
        case 'S':
            if (!ft_cli_parse_int(optarg, 0, 2147483647L, &lv))
                return ft_cli_usage(cmd, "--seed must be a non-negative integer");
            to.seed = (unsigned)lv;
            break;
        case 'T':
            if (!ft_cli_parse_int(optarg, 1, 32, &lv))
                return ft_cli_usage(cmd, "--stages must be 1..32");
            to.ert_stages = (int)lv;
            break;
        case 'R':
            if (!ft_cli_parse_int(optarg, 1, 4096, &lv))
                return ft_cli_usage(cmd, "--trees must be 1..4096");
            to.ert_trees = (int)lv;
            break;
        case 'E':
            if (!ft_cli_parse_int(optarg, 1, 7, &lv))
                return ft_cli_usage(cmd, "--depth must be 1..7");
            to.ert_depth = (int)lv;
            break;
        case 'O':
            if (!ft_cli_parse_int(optarg, 1, 100, &lv))
                return ft_cli_usage(cmd, "--oversample must be 1..100");
            to.ert_oversample = (int)lv;
            break;
        case 'W': to.ert_weights = 0; break;
        case 'L':
            if (!ft_cli_parse_int(optarg, 0, 100, &lv))
                return ft_cli_usage(cmd, "--local must be 0..100");
            to.ert_local = (int)lv;
            break;
        case 'A': to.ert_shape_starts = 0; break;
        case 'P': {
            char *tok, *save = NULL, buf[128];
            unsigned mask = 0;
            if (strlen(optarg) >= sizeof buf)
                return ft_cli_usage(cmd, "--restart: a comma list of stages 1..31, or 0");
            memcpy(buf, optarg, strlen(optarg) + 1);
            for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
                if (!ft_cli_parse_int(tok, 0, 31, &lv))
                    return ft_cli_usage(cmd, "--restart: a comma list of stages 1..31, or 0");
                if (lv > 0)
                    mask |= 1u << lv;
            }
            to.ert_restart = mask;
            break;
        }
        case 'G':
            if (!ft_cli_parse_int(optarg, 0, 16, &lv))
                return ft_cli_usage(cmd, "--augment must be 0..16");
            to.ert_augment = (int)lv;
            break;
        case 'H':
            if (!ft_cli_parse_int(optarg, 1, 100, &lv))
                return ft_cli_usage(cmd, "--augment-starts must be 1..100");
            to.ert_augment_starts = (int)lv;
            break;
        case 'I':
            if (!ft_cli_parse_float(optarg, 0, 3, &dv))
                return ft_cli_usage(cmd, "--augment-amount must be in [0, 3]");
            to.ert_augment_amount = (float)dv;
            break;
        case 'B':
            if (!ft_cli_parse_int(optarg, 0, 16, &lv))
                return ft_cli_usage(cmd, "--closed-eyes must be 0..16");
            to.closed_eyes = (int)lv;
            break;
        case 'Q':
            if (!ft_cli_parse_float(optarg, 0, 1e6, &dv))
                return ft_cli_usage(cmd, "--leaf-reg must be in [0, 1e6]");
            to.ert_leaf_reg = (float)dv;
            break;
        case 'U': to.chroma = 0; break;
        case 'V': to.second_pass = 0; break;
        case 'X':
            if (!ft_cli_parse_int(optarg, 0, 1024, &lv))
                return ft_cli_usage(cmd, "--cascade-chroma must be 0..1024");
            to.ert_chroma = (int)lv;
            break;
        case 'N': to.cascade = 0; break;
        case 'K': to.components = 0; break;
        case 'Y':
            if (!ft_cli_parse_int(optarg, 0, 1, &lv))
                return ft_cli_usage(cmd, "--pts-origin must be 0 or 1");
            to.pts_origin = (int)lv;
            break;
        case 'F': from = optarg; break;
        case 'j':
            if (!ft_cli_parse_int(optarg, 1, 8, &lv))
                return ft_cli_usage(cmd, "--threads must be 1..8");
            to.threads = (int)lv;
            break;
        case 'q': quiet = 1; break;
        case 'h': ft__train_usage(stdout); return FT_EXIT_OK;
        default: return ft_cli_bad_option(cmd, argv, optind, optopt);
        }
    }
    if (optind < argc)
        return ft_cli_usage(cmd, "unexpected argument '%s'", argv[optind]);
    if (!data || !outp)
        return ft_cli_usage(cmd, "--data DIR and -o MODEL are required");
    if (ft__check_model_output(cmd, outp, data, from, to.detector_cascade) != FT_EXIT_OK)
        return FT_EXIT_USAGE;
    if (to.detector_cascade) {   /* the training would quietly do without it */
        struct stat sc;
        if (stat(to.detector_cascade, &sc) != 0 || access(to.detector_cascade, R_OK) != 0)
            return ft_cli_fail(to.detector_cascade, "%s", strerror(errno));
        if (!S_ISREG(sc.st_mode))
            return ft_cli_fail(to.detector_cascade, "not a cascade file");
    }
    to.user = &rep;
    to.skip = ft__train_skip;   /* said even with --quiet: not progress */
    if (!quiet)
        to.progress = ft__train_progress;
    t0 = clock();
    clock_gettime(CLOCK_MONOTONIC, &w0);
    if (from) {
        ft_shape_model *base = NULL;
        if (!to.components || !to.cascade)
            return ft_cli_usage(cmd, "--components-from trains the components: "
                                     "not with --no-components or --no-ert");
        st = ft_shape_model_load(from, &base);
        if (st != FT_OK)
            return ft_cli_fail_detail(from, st);
        st = ft_shape_train_components(data, &to, base, &m);
        ft_shape_model_destroy(base);
    } else {
        st = ft_shape_train(data, &to, &m);
    }
    if (rep.skipped > FT__TRAIN_SKIPS_NAMED)
        fprintf(ft_cli_stderr(), "facetoon: train-shape: skipped %d files in all "
                "(the first %d named above)\n", rep.skipped, FT__TRAIN_SKIPS_NAMED);
    if (st != FT_OK) /* the detail says it all ("no NAME.pts ... in DIR") */
        return ft_cli_fail_detail(cmd, st);
    st = ft_shape_model_save(m, outp);
    if (st != FT_OK) {
        ft_shape_model_destroy(m);
        return ft_cli_fail_detail(outp, st);
    }
    clock_gettime(CLOCK_MONOTONIC, &w1);
    ft_shape_model_get_info(m, &info);
    if (!quiet)
        fprintf(ft_cli_stderr(),
                "train-shape: %d shapes, %d modes (%.1f%% of the variance), "
                "%d levels, cascade %d x %d trees of depth %d, %.1f s CPU, "
                "%.1f s wall -> %s\n",
                info.n_train, info.n_modes, 100.0 * info.variance_kept,
                info.n_levels, info.ert_stages, info.ert_trees, info.ert_depth,
                (double)(clock() - t0) / CLOCKS_PER_SEC,
                (double)(w1.tv_sec - w0.tv_sec) + 1e-9 * (double)(w1.tv_nsec - w0.tv_nsec),
                outp);
    ft_shape_model_destroy(m);
    return FT_EXIT_OK;
}
