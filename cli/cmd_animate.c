/* facetoon animate: a looping animation of one photo. */
#define _GNU_SOURCE
#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "batch.h"
#include "face.h"
#include "animate_audio.h"
#include "safety.h"

static void ft__animate_help(void)
{
    printf("Usage: facetoon animate IMAGE -o OUT [OPTIONS]\n"
           "       facetoon animate IMAGE... -o OUTDIR/ [--format F] [OPTIONS]\n"
           "Animate the face in IMAGE: the expression eases in, holds and eases\n"
           "out, with natural blinks. With several photos, all cores work on them\n"
           "and OUTDIR/<name>.<format> is written for each; one bad photo does not\n"
           "stop the others (exit 1 if any failed). OUTDIR/ is made when absent,\n"
           "and removed again if every photo fails (a folder that was there stays).\n\n"
           "  -o, --output OUT    .gif .mp4 .webm .webp, or a folder of PNG frames\n"
           "                      (a path ending in '/' or an existing folder);\n"
           "                      '-' writes to stdout (GIF unless --format)\n"
           "      --format F      gif, mp4, webm, webp or png (frames): overrides\n"
           "                      the extension; the batch format (default gif)\n"
           "      --expr MIX      expression mix, e.g. happiness=0.8,surprise=0.2;\n"
           "                      names: happiness (happy, joy), sadness (sad),\n"
           "                      fear (afraid), anger (angry), disgust (disgusted),\n"
           "                      surprise (surprised); weights 0..2\n"
           "      --duration S    length in seconds (0 < S <= 600, default 3)\n"
           "      --fps N         frames per second (1..120, default 25)\n"
           "      --size N        scale the photo so its longer side is N pixels\n"
           "      --loop          end where it starts (seamless loop)\n"
           "      --no-blink      no automatic blinks\n"
           "      --seed N        blink schedule, 0..4294967295 (default 1)\n"
           "      --audio WAV     lip-sync to a voice (WAV, or any sound FFmpeg\n"
           "                      reads): the duration follows it, .mp4/.webm carry it\n"
           "      --timeline F    keyframes from a JSON file, which sets what --expr,\n"
           "                      --duration, --fps, --loop, --seed, --eyes, --mouth\n"
           "                      and --brows set (not given with it); see\n"
           "                      doc/timeline.md\n"
           "      --eyes X        eye opening multiplier over the whole clip (0..2)\n"
           "      --mouth X       extra mouth opening over the whole clip (-0.5..0.8)\n"
           "      --brows X       brow raise over the whole clip (-1..1)\n"
           "      --points FILE   landmarks (.pts or JSON) instead of detecting them\n"
           "      --face N        which detected face (0 = the largest)\n"
           "      --model FILE    shape model (default: the shipped one)\n"
           "      --method M      landmark fit: ert (the regression cascade alone) or asm\n"
           "                      (Active Shape Model); default from the detector: the\n"
           "                      cascade, re-fitted from the ASM where it is unsure\n"
           "      --threads N     resampling threads (1..64, default 1); with several\n"
           "                      photos the threads in all, at most N photos at a time\n"
           "                      (default: one photo per CPU)\n"
           "  -q, --quiet         no progress on stderr\n"
           "%s"
           "  -h, --help          show this help\n\n"
           "Default style: toon. Exit status: 0 ok, 1 failure, 2 usage error.\n",
           FT_CLI_STYLE_HELP FT_CLI_WORK_SIZE_HELP);
}

enum {
    FT__A_DURATION = 0x1300, FT__A_FPS, FT__A_LOOP, FT__A_NOBLINK, FT__A_SEED,
    FT__A_TIMELINE, FT__A_FORMAT, FT__A_AUDIO
};

/* --seed: 0..4294967295, the range of a timeline file's "seed" and of the
 * studio's (a long may be 32 bits) */
static int ft__parse_seed(const char *s, unsigned *out)
{
    char *end;
    unsigned long long v;
    if (!s || !isdigit((unsigned char)*s))
        return 0;
    errno = 0;
    v = strtoull(s, &end, 10);
    if (errno || *end || v > 4294967295ull)
        return 0;
    *out = (unsigned)v;
    return 1;
}

/* One photo of a batch: messages are captured into err (one line). */
static int ft__animate_job(void *ctx, int index, const char *input,
                           const char *output, char *err, size_t cap)
{
    const ft_cli_anim_opts *o = ctx;
    int rc;
    (void)index;
    ft_cli_capture_begin(err, cap, input);
    rc = ft_cli_animate_one("animate", input, output, o);
    ft_cli_capture_end();
    return rc;
}

static int ft__animate_batch(const char *cmd, char **inputs, int n,
                             const char *outdir, const char *format_opt,
                             ft_cli_anim_opts *o)
{
    ft_anim_format f = FT_ANIM_GIF;
    ft_batch_opts bo;
    char err[256], **outs = NULL, ext[16];
    ft_shape_model *model = NULL;
    ft_detector *det = NULL;
    ft_status st;
    int rc, made = 0;
    size_t len = strlen(outdir);
    struct stat sb;

    if (strcmp(outdir, "-") == 0)
        return ft_cli_usage(cmd, "several photos cannot go to stdout; give -o OUTDIR/");
    if (!(len > 0 && outdir[len - 1] == '/') &&
        !(stat(outdir, &sb) == 0 && S_ISDIR(sb.st_mode)))
        return ft_cli_usage(cmd, "with several photos -o must name a folder ('%s/')",
                            outdir);
    if (format_opt) {
        f = ft_anim_format_from_name(format_opt);
        if (f == FT_ANIM_UNKNOWN)
            return ft_cli_usage(cmd, "unknown format '%s' (gif, mp4, webm, webp or png)",
                                format_opt);
    }
    snprintf(ext, sizeof ext, "%s", ft_anim_format_extension(f));
    ft_batch_opts_init(&bo);
    bo.label = cmd;
    bo.quiet = o->quiet;
    o->format = (int)f;
    /* --threads N is the threads in all: N photos at a time at most, the
     * rest shared among them; without it one photo per CPU */
    bo.threads = o->threads_given ? o->threads : 0;
    o->threads = ft_batch_job_threads(&bo, n);
    o->quiet = 1; /* the batch reports progress over the photos */
    if (ft_batch_output_paths((const char *const *)inputs, n, outdir, ext, &outs, &made,
                              err, sizeof err) != 0)
        return ft_cli_fail(outdir, "%s", err);
    /* The cascade and the shape model are loaded once for all the photos. */
    rc = FT_EXIT_OK;
    if (!o->points || ft_cli_style_needs_mean(&o->style)) {
        st = ft_shape_model_load(o->model, &model);
        if (st != FT_OK)
            rc = ft_cli_fail(o->model ? o->model : "model", "%s", ft_last_error());
    }
    if (rc == FT_EXIT_OK && !o->points) {
        st = ft_detector_load(NULL, &det);
        if (st != FT_OK)
            rc = ft_cli_fail("detector", "%s (give the landmarks with --points)",
                             ft_last_error());
    }
    if (rc == FT_EXIT_OK) {
        o->shared_model = model;
        o->shared_detector = det;
        rc = ft_batch_run((const char *const *)inputs, outs, n, ft__animate_job, o, &bo);
    }
    ft_detector_destroy(det);
    ft_shape_model_destroy(model);
    ft_batch_free_paths(outs, n);
    if (rc != FT_EXIT_OK)
        ft_batch_remove_made_dir(outdir, &made);
    ft_cli_remove_on_signal(NULL);
    return rc;
}

int ft_cmd_animate(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"duration", required_argument, NULL, FT__A_DURATION},
        {"fps", required_argument, NULL, FT__A_FPS},
        {"loop", no_argument, NULL, FT__A_LOOP},
        {"no-blink", no_argument, NULL, FT__A_NOBLINK},
        {"seed", required_argument, NULL, FT__A_SEED},
        {"timeline", required_argument, NULL, FT__A_TIMELINE},
        {"format", required_argument, NULL, FT__A_FORMAT},
        {"audio", required_argument, NULL, FT__A_AUDIO},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        FT_CLI_FACE_LONGOPTS,
        FT_CLI_STYLE_LONGOPTS,
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *out = NULL, *format_opt = NULL;
    const char *timeline_sets = NULL;   /* an option a --timeline file sets */
    ft_cli_anim_opts o;
    double v;
    long n;
    int opt;

    ft_cli_anim_opts_init(&o, "toon");
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:qh", longopts, NULL)) != -1) {
        int r;
        switch (opt) {
        case FT_CLI_OPT_EXPR: timeline_sets = "--expr"; break;
        case FT_CLI_OPT_EYES: timeline_sets = "--eyes"; break;
        case FT_CLI_OPT_MOUTH: timeline_sets = "--mouth"; break;
        case FT_CLI_OPT_BROWS: timeline_sets = "--brows"; break;
        case FT__A_DURATION: timeline_sets = "--duration"; break;
        case FT__A_FPS: timeline_sets = "--fps"; break;
        case FT__A_LOOP: timeline_sets = "--loop"; break;
        case FT__A_SEED: timeline_sets = "--seed"; break;
        default: break;
        }
        r = ft_cli_face_style_option(&o, cmd, opt, optarg);
        if (r < 0)
            return FT_EXIT_USAGE;
        if (r > 0)
            continue;
        switch (opt) {
        case 'h':
            ft__animate_help();
            return FT_EXIT_OK;
        case 'o':
            out = optarg;
            break;
        case 'q':
            o.quiet = 1;
            break;
        case FT__A_DURATION:
            if (!ft_cli_parse_float(optarg, 0.0, 600.0, &v) || !((float)v > 0.0f))
                return ft_cli_usage(cmd, "--duration must be a number of seconds in (0, 600], not '%s'", optarg);
            o.duration = (float)v;
            break;
        case FT__A_FPS:
            if (!ft_cli_parse_int(optarg, 1, 120, &n))
                return ft_cli_usage(cmd, "--fps must be an integer in 1..120, not '%s'", optarg);
            o.fps = (int)n;
            break;
        case FT__A_LOOP:
            o.loop = 1;
            break;
        case FT__A_NOBLINK:
            o.blink = 0;
            break;
        case FT__A_SEED:
            if (!ft__parse_seed(optarg, &o.seed))
                return ft_cli_usage(cmd, "--seed must be an integer in 0..4294967295, not '%s'",
                                    optarg);
            break;
        case FT__A_TIMELINE:
            o.timeline = optarg;
            break;
        case FT__A_FORMAT:
            format_opt = optarg;
            break;
        case FT__A_AUDIO:
            o.audio = optarg;
            break;
        case ':':
            return ft_cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default:
            return ft_cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind >= argc)
        return ft_cli_usage(cmd, "missing IMAGE");
    if (!out)
        return ft_cli_usage(cmd, "missing -o OUT");
    if (o.audio && (argc - optind > 1 || o.timeline))
        return ft_cli_usage(cmd, "--audio takes one photo and no --timeline");
    if (o.timeline && timeline_sets) /* it was silently ignored */
        return ft_cli_usage(cmd, "%s is set by the --timeline file: not both", timeline_sets);
    if (argc - optind > 1)
        return ft__animate_batch(cmd, argv + optind, argc - optind, out, format_opt, &o);
    {
        char err[256];
        int f;
        if (ft_batch_resolve_format(out, format_opt, FT_ANIM_GIF, &f, err, sizeof err) != 0)
            return ft_cli_usage(cmd, "%s", err);
        o.format = f;
    }
    if (o.audio)
        return ft_cli_animate_audio(cmd, argv[optind], out, &o);
    return ft_cli_animate_one(cmd, argv[optind], out, &o);
}
