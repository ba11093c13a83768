/* facetoon drive: animate a portrait from a performer's video or webcam. */
#define _GNU_SOURCE
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <string.h>

#include "batch.h"
#include "cli.h"
#include "progress.h"
#include "safety.h"
#include "style_opts.h"
#include "av/av_decode.h"
#include "facetoon/driver.h"
#include "facetoon/pipeline.h"

static void ft__drive_help(void)
{
    printf("Usage: facetoon drive PHOTO --video DRIVER -o OUT [OPTIONS]\n"
           "       facetoon drive PHOTO --camera /dev/video0 -o OUT [OPTIONS]\n"
           "Animate the face in PHOTO with the motion of a performer: each frame of\n"
           "DRIVER (any video FFmpeg reads, or a folder of PNG/JPEG frames) is\n"
           "tracked, the performer's eye, brow and mouth openings and head roll are\n"
           "measured against their rest values and the portrait follows them. OUT keeps the\n"
           "driver's timing and, as .mp4, .webm or PNG frames, its frame count (a GIF\n"
           "or WebP shows a frame the same as the one before by showing that one\n"
           "longer, and a GIF frame lasts 2 cs at least); .mp4/.webm keep its audio\n"
           "track (the part under the video, at most 600 s: audio beyond is dropped).\n"
           "A summary line counts the driver's frames and those where the face was lost.\n"
           "A camera is read until Ctrl-C, which ends the file cleanly; so does a\n"
           "camera unplugged while recording (a line says so).\n\n"
           "  -o, --output OUT    .gif .mp4 .webm .webp, or a folder of PNG frames\n"
           "                      (a path ending in '/' or an existing folder)\n"
           "      --format F      gif, mp4, webm, webp or png (frames): overrides\n"
           "                      the extension\n"
           "      --video DRIVER  the performer's video or folder of frames\n"
           "      --camera DEV    a V4L2 webcam instead (e.g. /dev/video0)\n"
           "      --fps N         frame rate of a folder of frames (1..120, default 25)\n"
           "      --size N        scale the photo so its longer side is N pixels\n"
           "      --style S       photo | toon (default) | comic | soft | poster | sketch\n"
           "      --gain X        motion scale (0..4, default 1)\n"
           "      --smooth X      filter strength (0 = none .. 10, default 1)\n"
           "      --no-blink      the portrait's eyes do not follow eye closing\n"
           "      --neutral N     the performer's rest pose is driver frame N\n"
           "                      (default: the median of the first 10 frames)\n"
           "      --model FILE    shape model (default: the shipped one)\n"
           "  -q, --quiet         no progress or summary on stderr\n"
           "  -h, --help          show this help\n\n"
           "Exit status: 0 ok, 1 failure (no face, unreadable input), 2 usage error.\n");
}

enum {
    FT__D_VIDEO = 0x1400, FT__D_CAMERA, FT__D_FPS, FT__D_SIZE, FT__D_STYLE, FT__D_GAIN,
    FT__D_SMOOTH, FT__D_NOBLINK, FT__D_NEUTRAL, FT__D_MODEL, FT__D_FORMAT
};

/* Set at SIGINT (by the tool's signal thread, ft_cli_on_signal): the
 * recording or the run ends at the next frame. */
static atomic_int ft__drive_stop;

static void ft__drive_sigint(int sig)
{
    (void)sig;
    atomic_store(&ft__drive_stop, 1);
}

/* The camera reader's stop function (ft_video_set_stop): Ctrl-C. */
static int ft__drive_stopped(void *arg)
{
    (void)arg;
    return atomic_load(&ft__drive_stop) != 0;
}

typedef struct {
    const char *photo, *video, *camera, *out, *style, *model;
    ft_anim_format format;   /* of out */
    int fps, size, blink, quiet;
    long neutral;
    float gain, smooth;
} ft__drive_opts;

/* The rest pose from driver frame `index` (a separate pass). */
static int ft__drive_neutral(const ft__drive_opts *o, ft_driver *d, const char *src)
{
    ft_video_reader *r = NULL;
    const ft_image *f = NULL;
    double t;
    long i;
    ft_status st = ft_video_open(src, FT_VIDEO_FILE, o->fps, &r);
    if (st != FT_OK)
        return ft_cli_fail(src, "%s", ft_last_error());
    for (i = 0; i <= o->neutral; i++) {
        st = ft_video_read(r, &f, &t);
        if (st != FT_OK || !f)
            break;
    }
    if (st != FT_OK) {
        ft_video_close(r);
        return ft_cli_fail(src, "%s", ft_last_error());
    }
    if (!f) {
        ft_video_close(r);
        return ft_cli_fail(src, "--neutral %ld: the driver has only %ld frames", o->neutral, i);
    }
    st = ft_driver_set_rest(d, f);
    ft_video_close(r);
    if (st == FT_ERR_NO_FACE)
        return ft_cli_fail(src, "no face in frame %ld (--neutral)", o->neutral);
    if (st != FT_OK)
        return ft_cli_fail_status(src, st);
    return FT_EXIT_OK;
}

static int ft__drive_run(const ft__drive_opts *o)
{
    const char *src = o->camera ? o->camera : o->video;
    ft_image *photo = NULL, *frame = NULL;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_driver *d = NULL;
    ft_driver_opts dopt;
    ft_video_reader *r = NULL;
    ft_anim_writer *w = NULL;
    ft_anim_opts ao;
    ft_progress *prog = NULL;
    ft_shape_model *model = NULL;
    ft_audio aud;
    ft_status st;
    int rc = FT_EXIT_FAIL, found_any = 0, last_ms = -1, n = 0;
    double fps, t_last = 0.0;
    long total;
    char cam_stopped[256] = "";

    memset(&aud, 0, sizeof aud);
    st = ft_image_load(o->photo, NULL, &photo);
    if (st != FT_OK)
        return ft_cli_fail_status(o->photo, st);
    st = ft_shape_model_load(o->model, &model);
    if (st != FT_OK) {
        rc = ft_cli_fail(o->model ? o->model : "model", "%s", ft_last_error());
        goto done;
    }
    ft_pipeline_opts_init(&po);
    po.size = o->size;
    po.style = o->style;
    po.model = model;
    st = ft_pipeline_create(photo, &po, &pl);
    if (st != FT_OK) {
        const char *msg = ft_last_error();
        rc = ft_cli_fail(o->photo, "%s", msg && *msg ? msg : ft_strerror(st));
        goto done;
    }
    ft_driver_opts_init(&dopt);
    dopt.model = model;
    dopt.gain = o->gain;
    dopt.smooth = o->smooth;
    dopt.blink = o->blink;
    st = ft_driver_create(&dopt, &d);
    if (st != FT_OK) {
        rc = ft_cli_fail("driver", "%s", ft_strerror(st));
        goto done;
    }
    if (o->neutral >= 0 && ft__drive_neutral(o, d, src) != FT_EXIT_OK)
        goto done;
    st = ft_video_open(src, o->camera ? FT_VIDEO_CAMERA : FT_VIDEO_FILE, o->fps, &r);
    if (st != FT_OK) {
        rc = ft_cli_fail(src, "%s", ft_last_error());
        goto done;
    }
    if (o->camera)
        ft_video_set_stop(r, ft__drive_stopped, NULL);
    fps = ft_video_fps(r);
    ft_anim_opts_init(&ao);
    ao.format = o->format;
    st = ft_anim_writer_create(ft_pipeline_width(pl), ft_pipeline_height(pl), &ao, &w);
    if (st != FT_OK) {
        rc = ft_cli_fail(o->out, "cannot start the animation: %s", ft_last_error());
        goto done;
    }
    if (!o->camera && (ao.format == FT_ANIM_MP4 || ao.format == FT_ANIM_WEBM)) {
        /* the audio under the video (and a margin): the rest is dropped */
        double vdur = ft_video_duration(r);
        st = ft_av_read_audio_max(src, vdur > 0.0 ? vdur + 1.0 : INFINITY, &aud);
        if (st == FT_OK && aud.frames > 0) {
            st = ft_anim_writer_set_audio(w, aud.samples, aud.frames, aud.channels,
                                          aud.sample_rate);
            if (st != FT_OK) {
                rc = ft_cli_fail(src, "audio track: %s", ft_strerror(st));
                goto done;
            }
        } else if (st == FT_ERR_FORMAT) {
            st = FT_OK; /* a folder of frames: no audio */
        }
        if (st != FT_OK) {
            rc = ft_cli_fail(src, "audio track: %s", ft_last_error());
            goto done;
        }
    }
    ft_cli_on_signal(SIGINT, ft__drive_sigint);
    total = ft_video_frame_count(r);
    prog = ft_progress_start(o->camera ? o->camera : o->video, total > 0 ? (int)total : 1,
                             o->quiet || total <= 0);
    for (;;) {
        const ft_image *f = NULL;
        ft_drive_result res;
        double t;
        int ms;
        if (ft__drive_stop) {
            if (!o->camera) {
                rc = ft_cli_fail(src, "interrupted");
                goto done_sig;
            }
            break;
        }
        st = ft_video_read(r, &f, &t);
        if (st != FT_OK && o->camera) {
            if (n > 0 && ft__drive_stop)
                break;
            if (n == 0 && ft__drive_stop) {
                rc = ft_cli_fail(src, "interrupted before the camera sent a frame");
                goto done_sig;
            }
            if (n > 0 && st == FT_ERR_IO) {
                /* unplugged: the recording so far is the user's; keep it */
                snprintf(cam_stopped, sizeof cam_stopped, "%s", ft_last_error());
                break;
            }
        }
        if (st != FT_OK) {
            rc = ft_cli_fail(src, "%s", ft_last_error());
            goto done_sig;
        }
        if (!f)
            break;
        st = ft_driver_feed(d, f, t, &res);
        if (st != FT_OK) {
            rc = ft_cli_fail(src, "frame %d: %s", n, ft_strerror(st));
            goto done_sig;
        }
        found_any |= res.found;
        st = ft_pipeline_render(pl, &res.params, &frame, NULL);
        if (st != FT_OK) {
            rc = ft_cli_fail(o->photo, "frame %d: %s", n, ft_last_error());
            goto done_sig;
        }
        /* past INT_MAX ms the writer refuses the frame (its limit) */
        ms = t * 1000.0 < (double)INT_MAX ? (int)lround(t * 1000.0) : INT_MAX;
        if (ms <= last_ms && last_ms < INT_MAX)
            ms = last_ms + 1;
        st = ft_anim_writer_add(w, frame, ms);
        ft_image_destroy(frame);
        frame = NULL;
        if (st != FT_OK) {
            /* an output failure names its file, which need not be this
             * frame's (see src/pipeline/run.c) */
            if (st == FT_ERR_IO)
                rc = ft_cli_fail(o->out, "%s", ft_last_error());
            else
                rc = ft_cli_fail(o->out, "frame %d: %s", n, ft_last_error());
            goto done_sig;
        }
        last_ms = ms;
        t_last = t;
        n++;
        ft_progress_step(prog, 1);
        if (o->camera && n == 1 && !o->quiet)
            fprintf(ft_cli_stderr(), "facetoon: drive: recording from %s to %s (Ctrl-C ends)\n",
                    src, o->out);
    }
    if (n == 0) {
        rc = ft_cli_fail(src, "the video has no frames");
        goto done_sig;
    }
    if (!found_any) {
        rc = ft_cli_fail(src, "no face in the driver video");
        goto done_sig;
    }
    {
        double dur = ft_video_duration(r);
        double end_s = t_last + 1.0 / fps;
        int end;
        if (!o->camera && dur > t_last && dur < t_last + 2.0 / fps)
            end_s = dur;
        end = end_s * 1000.0 < (double)INT_MAX ? (int)lround(end_s * 1000.0) : INT_MAX;
        if (end <= last_ms && last_ms < INT_MAX)
            end = last_ms + 1;
        st = ft_anim_writer_finish(w, o->out, end);
    }
    if (st != FT_OK) {
        rc = ft_cli_fail(o->out, "%s", ft_last_error());
        goto done_sig;
    }
    rc = FT_EXIT_OK;
done_sig:
    ft_cli_on_signal(SIGINT, NULL);
    ft_progress_end(prog, rc == FT_EXIT_OK);
    prog = NULL;
    if (rc == FT_EXIT_OK && cam_stopped[0])
        fprintf(ft_cli_stderr(), "facetoon: drive: %s: %s; %s ends after %d camera frames\n",
                src, cam_stopped, o->out, n);
    if (rc == FT_EXIT_OK && !o->quiet) {
        int lost = ft_driver_lost_frames(d);
        long skipped = ft_video_skipped(r);
        /* n counts the driver's frames, not the file's: a GIF or WebP shows
         * a frame the same as the one before by showing that one longer,
         * and a GIF frame lasts 2 cs at least (encode.h) */
        fprintf(ft_cli_stderr(),
                "facetoon: drive: %s: made from %d driver frames, face lost in %d (%.1f%%)",
                o->out, n, lost, n ? 100.0 * lost / n : 0.0);
        if (skipped > 0)
            fprintf(ft_cli_stderr(), "; %ld damaged camera frame%s left out", skipped,
                    skipped == 1 ? "" : "s");
        fputc('\n', ft_cli_stderr());
    }
done:
    ft_progress_end(prog, 0);
    ft_audio_free(&aud);
    ft_anim_writer_destroy(w);
    ft_video_close(r);
    ft_driver_destroy(d);
    ft_pipeline_destroy(pl);
    ft_shape_model_destroy(model);
    ft_image_destroy(photo);
    return rc;
}

int ft_cmd_drive(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"video", required_argument, NULL, FT__D_VIDEO},
        {"camera", required_argument, NULL, FT__D_CAMERA},
        {"fps", required_argument, NULL, FT__D_FPS},
        {"size", required_argument, NULL, FT__D_SIZE},
        {"style", required_argument, NULL, FT__D_STYLE},
        {"gain", required_argument, NULL, FT__D_GAIN},
        {"smooth", required_argument, NULL, FT__D_SMOOTH},
        {"no-blink", no_argument, NULL, FT__D_NOBLINK},
        {"neutral", required_argument, NULL, FT__D_NEUTRAL},
        {"model", required_argument, NULL, FT__D_MODEL},
        {"format", required_argument, NULL, FT__D_FORMAT},
        {"quiet", no_argument, NULL, 'q'},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *format_opt = NULL;
    ft__drive_opts o;
    double v;
    long n;
    int opt;

    memset(&o, 0, sizeof o);
    o.fps = 25;
    o.blink = 1;
    o.neutral = -1;
    o.gain = 1.0f;
    o.smooth = 1.0f;
    o.style = "toon";
    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":o:qh", longopts, NULL)) != -1) {
        switch (opt) {
        case 'h':
            ft__drive_help();
            return FT_EXIT_OK;
        case 'o':
            o.out = optarg;
            break;
        case 'q':
            o.quiet = 1;
            break;
        case FT__D_VIDEO:
            o.video = optarg;
            break;
        case FT__D_CAMERA:
            o.camera = optarg;
            break;
        case FT__D_FPS:
            if (!ft_cli_parse_int(optarg, 1, 120, &n))
                return ft_cli_usage(cmd, "--fps must be an integer in 1..120, not '%s'", optarg);
            o.fps = (int)n;
            break;
        case FT__D_SIZE:
            if (!ft_cli_parse_int(optarg, 16, 8192, &n))
                return ft_cli_usage(cmd, "--size must be an integer in 16..8192, not '%s'", optarg);
            o.size = (int)n;
            break;
        case FT__D_STYLE: {
            ft_cli_style check;
            ft_cli_style_init(&check, "toon");
            if (ft_cli_style_option(&check, cmd, FT_CLI_OPT_STYLE, optarg) < 0)
                return FT_EXIT_USAGE;
            o.style = optarg;
            break;
        }
        case FT__D_GAIN:
            if (!ft_cli_parse_float(optarg, 0.0, 4.0, &v))
                return ft_cli_usage(cmd, "--gain must be a number in 0..4, not '%s'", optarg);
            o.gain = (float)v;
            break;
        case FT__D_SMOOTH:
            if (!ft_cli_parse_float(optarg, 0.0, 10.0, &v))
                return ft_cli_usage(cmd, "--smooth must be a number in 0..10, not '%s'", optarg);
            o.smooth = (float)v;
            break;
        case FT__D_NOBLINK:
            o.blink = 0;
            break;
        case FT__D_NEUTRAL:
            if (!ft_cli_parse_int(optarg, 0, 10000000L, &n))
                return ft_cli_usage(cmd, "--neutral must be a frame index >= 0, not '%s'", optarg);
            o.neutral = n;
            break;
        case FT__D_MODEL:
            o.model = optarg;
            break;
        case FT__D_FORMAT:
            format_opt = optarg;
            break;
        case ':':
            return ft_cli_usage(cmd, "option '%s' needs a value", argv[optind - 1]);
        default:
            return ft_cli_usage(cmd, "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind >= argc)
        return ft_cli_usage(cmd, "missing PHOTO");
    if (argc - optind > 1)
        return ft_cli_usage(cmd, "one PHOTO only (got %d)", argc - optind);
    o.photo = argv[optind];
    if (!o.out)
        return ft_cli_usage(cmd, "missing -o OUT");
    if (!o.video == !o.camera)
        return ft_cli_usage(cmd, "give one of --video DRIVER or --camera DEV");
    if (o.camera && o.neutral >= 0)
        return ft_cli_usage(cmd, "--neutral needs --video (a camera cannot be rewound)");
    if (strcmp(o.out, "-") == 0)
        return ft_cli_usage(cmd, "-o - (stdout) is not supported by drive");
    {
        char err[256];
        int f;
        const char *ins[] = {o.photo, o.video, o.model};
        if (ft_batch_resolve_format(o.out, format_opt, FT_ANIM_UNKNOWN, &f, err, sizeof err) != 0)
            return ft_cli_usage(cmd, "%s", err);
        o.format = (ft_anim_format)f;
        if (ft_cli_check_output(cmd, o.out, ins, 3) != FT_EXIT_OK)
            return FT_EXIT_USAGE;
    }
    return ft__drive_run(&o);
}
