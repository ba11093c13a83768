/* facetoon drive --camera end to end, against a fake V4L2 webcam: the
 * built tool runs with tests/fakecam/fakecam.c preloaded, which makes one
 * file of the test folder a capture device serving, in real time, the
 * frames of a driver clip made with `facetoon animate` (a face whose eyes
 * shut and whose mouth opens). SIGINT ends the recording as Ctrl-C would.
 * No real webcam is needed (none was available where this was written). */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>

#include <webp/demux.h>

#include "ft_test_cli.h"
#include "av/av_decode.h"

#define SAMPLE FT_DATA_DIR "/astronaut.png"
#define CAM_W 320
#define CAM_H 240
#define CAM_FPS 20
/* the driver clip: 1.5 s at 20 fps (setup's timeline: at rest in frames
 * 0-8 and 26-29, the eyes shut in 11-13, the mouth open in 20-22) */
#define CLIP_N 30

static char tmp[512], dev[600], raw[600], mjpg[600], logp[600];

/* The checks that need the tool to keep up with the 20 fps camera (every
 * frame delivered, none dropped for want of a free buffer) are skipped in
 * a ThreadSanitizer build, whose tool runs 10-100x slower (about 2 frames
 * a second here). The other tests still run the capture under TSan. */
#if defined(__SANITIZE_THREAD__)
#define SKIP_IF_TOO_SLOW(name)                                                \
    do {                                                                      \
        printf("SKIP (%s): ThreadSanitizer runs the tool too slowly for a "  \
               "20 fps camera\n", name);                                     \
        skip();                                                               \
    } while (0)
#else
#define SKIP_IF_TOO_SLOW(name) ((void)0)
#endif

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void sleep_ms(int ms)
{
    struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static uint8_t clamp8(double v)
{
    return (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : lround(v));
}

/* The driver clip as the camera's frames: each RGB frame centred on a
 * grey CAM_W x CAM_H frame, in YUYV (BT.601, limited range: what a webcam
 * sends and what libswscale assumes for it) to `path` and as JPEG (a
 * 4-byte little-endian length, then the bytes: the shim's MJPG frames) to
 * `jpath`. */
static int write_camera_frames(const char *clip, const char *path, const char *jpath)
{
    ft_video_reader *r = NULL;
    ft_image *full = NULL;
    const ft_image *f;
    double t;
    int n = 0;
    uint8_t *yuyv = malloc((size_t)CAM_W * CAM_H * 2);
    FILE *out = fopen(path, "wb"), *jout = fopen(jpath, "wb");
    assert_non_null(yuyv);
    assert_non_null(out);
    assert_non_null(jout);
    assert_int_equal(ft_image_create(CAM_W, CAM_H, 3, &full), FT_OK);
    assert_int_equal(ft_video_open(clip, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while (ft_video_read(r, &f, &t) == FT_OK && f) {
        int x, y, c, ox = (CAM_W - f->width) / 2, oy = (CAM_H - f->height) / 2;
        uint8_t *jpg = NULL, len4[4];
        size_t jlen = 0;
        assert_true(f->width <= CAM_W && f->height <= CAM_H);
        for (y = 0; y < CAM_H; y++)
            for (x = 0; x < CAM_W; x++)
                for (c = 0; c < 3; c++) {
                    int sx = x - ox, sy = y - oy;
                    ft_image_px(full, x, y)[c] =
                        sx >= 0 && sy >= 0 && sx < f->width && sy < f->height
                            ? ft_image_px(f, sx, sy)[c]
                            : 110;
                }
        for (y = 0; y < CAM_H; y++)
            for (x = 0; x < CAM_W; x += 2) {
                uint8_t *d = yuyv + ((size_t)y * CAM_W + x) * 2;
                double u = 128, v = 128;
                int i;
                for (i = 0; i < 2; i++) {
                    const uint8_t *p = ft_image_px(full, x + i, y);
                    double R = p[0], G = p[1], B = p[2];
                    d[i * 2] = clamp8(16 + (65.481 * R + 128.553 * G + 24.966 * B) / 255.0);
                    u += (-37.797 * R - 74.203 * G + 112.0 * B) / 255.0 / 2;
                    v += (112.0 * R - 93.786 * G - 18.214 * B) / 255.0 / 2;
                }
                d[1] = clamp8(u);
                d[3] = clamp8(v);
            }
        assert_int_equal(fwrite(yuyv, (size_t)CAM_W * CAM_H * 2, 1, out), 1);
        assert_int_equal(ft_image_encode_jpeg(full, 90, &jpg, &jlen), FT_OK);
        len4[0] = (uint8_t)jlen;
        len4[1] = (uint8_t)(jlen >> 8);
        len4[2] = (uint8_t)(jlen >> 16);
        len4[3] = (uint8_t)(jlen >> 24);
        assert_int_equal(fwrite(len4, 4, 1, jout), 1);
        assert_int_equal(fwrite(jpg, jlen, 1, jout), 1);
        ft_free(jpg);
        n++;
    }
    ft_video_close(r);
    ft_image_destroy(full);
    fclose(out);
    fclose(jout);
    free(yuyv);
    return n;
}

/* The test folder's paths and the device node: any file (stat() must
 * find it). */
static int init_paths(void)
{
    FILE *f;
    snprintf(tmp, sizeof tmp, "%s", ft_test_tmpdir());
    snprintf(dev, sizeof dev, "%s/video0", tmp);
    snprintf(raw, sizeof raw, "%s/camera.yuyv", tmp);
    snprintf(mjpg, sizeof mjpg, "%s/camera.mjpg", tmp);
    snprintf(logp, sizeof logp, "%s/camera.log", tmp);
    f = fopen(dev, "w");
    if (!f)
        return -1;
    fclose(f);
    return 0;
}

static int setup(void **state)
{
    char clip[600], tl[600];
    FILE *f;
    (void)state;
    snprintf(clip, sizeof clip, "%s/performer.mp4", tmp);
    snprintf(tl, sizeof tl, "%s/performer.json", tmp);
    f = fopen(tl, "w");
    if (!f)
        return -1;
    /* rest, eyes shut at 0.6 s, rest, mouth open at 1.0-1.1 s, rest */
    fputs("{\"duration\":1.5,\"fps\":20,\"blink\":false,\"keyframes\":["
          "{\"t\":0,\"eyes\":1,\"mouth\":0},{\"t\":0.45,\"eyes\":1},{\"t\":0.55,\"eyes\":0.1},"
          "{\"t\":0.65,\"eyes\":0.1},{\"t\":0.75,\"eyes\":1},{\"t\":0.85,\"mouth\":0},"
          "{\"t\":1.0,\"mouth\":0.4},{\"t\":1.1,\"mouth\":0.4},{\"t\":1.25,\"mouth\":0},"
          "{\"t\":1.5,\"eyes\":1,\"mouth\":0}]}\n", f);
    fclose(f);
    remove(clip);
    {
        char args[2000], out[256], err[2048];
        snprintf(args, sizeof args, "animate %s --timeline %s --style photo --size 200 -q -o %s",
                 SAMPLE, tl, clip);
        if (ft_test_run_cli(args, out, sizeof out, err, sizeof err) != 0) {
            printf("facetoon %s: %s", args, err);
            return -1;
        }
    }
    if (write_camera_frames(clip, raw, mjpg) != CLIP_N) {
        printf("the driver clip does not have %d frames\n", CLIP_N);
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ */
/* Running the tool with the fake camera                               */
/* ------------------------------------------------------------------ */

typedef struct {
    const char *fourcc, *fail, *stop;
    int stop_after, bad_every;
    /* send SIGINT when the camera has delivered this many frames and, if
     * wait_phases, the frames phases_seen() wants, then waited
     * sigint_delay_ms (both 0: no SIGINT) */
    int sigint_after, wait_phases, sigint_delay_ms;
    double timeout_s;
    /* the leak checker of a sanitized build ignores libavdevice's leaks
     * (tests/fakecam/lsan.supp: its v4l2 input's, when STREAMON fails) */
    int libav_leaks;
} cam_run;

typedef struct {
    int rc;            /* exit status, -1 killed by a signal, -2 hung */
    double secs;       /* wall time */
    double stop_secs;  /* from SIGINT to the exit */
    char err[4096];    /* its stderr */
    /* from the camera's log */
    int opened, closed, streamon, streamoff, mmaps, munmaps, ndq, ndamaged;
    long seq[4096];
    int ndrop;
} cam_result;

static void read_log(cam_result *res)
{
    FILE *f = fopen(logp, "r");
    char line[512];
    res->opened = res->closed = res->streamon = res->streamoff = 0;
    res->mmaps = res->munmaps = res->ndq = res->ndrop = res->ndamaged = 0;
    if (!f)
        return;
    while (fgets(line, sizeof line, f)) {
        long seq;
        if (!strncmp(line, "open ", 5))
            res->opened++;
        else if (!strncmp(line, "close ", 6))
            res->closed++;
        else if (!strncmp(line, "streamon ", 9))
            res->streamon++;
        else if (!strncmp(line, "streamoff", 9))
            res->streamoff++;
        else if (!strncmp(line, "mmap ", 5))
            res->mmaps++;
        else if (!strncmp(line, "munmap ", 7))
            res->munmaps++;
        else if (!strncmp(line, "drop ", 5))
            res->ndrop++;
        else if (sscanf(line, "dqbuf seq=%ld", &seq) == 1 && res->ndq < 4096) {
            res->seq[res->ndq++] = seq;
            res->ndamaged += strstr(line, " damaged") != NULL;
        }
    }
    fclose(f);
}

/* Whether the camera delivered clip frame ka and one of kb..ke in the same
 * loop of the clip. */
static int has_pair(const cam_result *res, int ka, int kb, int ke)
{
    int i, j;
    for (i = 0; i < res->ndq && i < 512; i++) {
        long k = res->seq[i] % CLIP_N, loop = res->seq[i] / CLIP_N;
        if (k >= kb && k <= ke)
            for (j = 0; j < res->ndq && j < 512; j++)
                if (res->seq[j] == loop * CLIP_N + ka)
                    return 1;
    }
    return 0;
}

/* Frames to compare for the motion: each phase and the rest frame before. */
static int phases_seen(const cam_result *res)
{
    return has_pair(res, 4, 8, 8) && has_pair(res, 26, 29, 29) && has_pair(res, 8, 11, 13) &&
           has_pair(res, 16, 20, 22);
}

static void setenv_opt(const char *name, const char *v)
{
    if (v)
        setenv(name, v, 1);
    else
        unsetenv(name);
}

/* `facetoon drive SAMPLE --camera dev ARGS...` with the fake camera. */
static void run_camera(const cam_run *cr, cam_result *res, const char *const *args)
{
    char errpath[600], num[32], asan[1024], *argv[32];
    pid_t pid;
    int status, i, n = 0, sent = 0;
    double t0, t_sig = 0;
    memset(res, 0, sizeof *res);
    snprintf(errpath, sizeof errpath, "%s/camera.stderr", tmp);
    remove(logp);
    argv[n++] = (char *)FT_CLI;
    argv[n++] = (char *)"drive";
    argv[n++] = (char *)SAMPLE;
    argv[n++] = (char *)"--camera";
    argv[n++] = dev;
    for (i = 0; args[i] && n < 31; i++)
        argv[n++] = (char *)args[i];
    argv[n] = NULL;
    t0 = now_s();
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int fd = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        int nul = open("/dev/null", O_RDWR);
        const char *a = getenv("ASAN_OPTIONS");
        dup2(nul, 0);
        dup2(nul, 1);
        dup2(fd, 2);
        setenv("LD_PRELOAD", FT_FAKECAM_SO, 1);
        /* a sanitized tool wants libasan first in the library list */
        snprintf(asan, sizeof asan, "%s%sverify_asan_link_order=0", a ? a : "", a && *a ? ":" : "");
        setenv("ASAN_OPTIONS", asan, 1);
        if (cr->libav_leaks)
            setenv("LSAN_OPTIONS",
                   "suppressions=" FT_SOURCE_DIR "/tests/fakecam/lsan.supp"
                   ":fast_unwind_on_malloc=0:print_suppressions=0",
                   1);
        setenv("FT_FAKECAM_PATH", dev, 1);
        /* (main's first run, before setup writes the frames: grey frames) */
        setenv_opt("FT_FAKECAM_FRAMES", access(raw, R_OK) != 0 ? NULL
                                        : cr->fourcc && !strcmp(cr->fourcc, "MJPG") ? mjpg
                                                                                    : raw);
        snprintf(num, sizeof num, "%dx%d", CAM_W, CAM_H);
        setenv("FT_FAKECAM_SIZE", num, 1);
        snprintf(num, sizeof num, "%d", CAM_FPS);
        setenv("FT_FAKECAM_FPS", num, 1);
        setenv("FT_FAKECAM_LOG", logp, 1);
        setenv_opt("FT_FAKECAM_FOURCC", cr->fourcc);
        setenv_opt("FT_FAKECAM_FAIL", cr->fail);
        setenv_opt("FT_FAKECAM_STOP", cr->stop);
        snprintf(num, sizeof num, "%d", cr->bad_every);
        setenv("FT_FAKECAM_BAD_EVERY", num, 1);
        if (cr->stop) {
            snprintf(num, sizeof num, "%d", cr->stop_after);
            setenv("FT_FAKECAM_STOP_AFTER", num, 1);
        } else {
            unsetenv("FT_FAKECAM_STOP_AFTER");
        }
        execv(FT_CLI, argv);
        _exit(127);
    }
    for (;;) {
        pid_t w = waitpid(pid, &status, WNOHANG);
        double t = now_s();
        if (w == pid) {
            res->rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
            break;
        }
        if (t - t0 > cr->timeout_s) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            res->rc = -2;
            break;
        }
        if ((cr->sigint_after > 0 || cr->sigint_delay_ms > 0) && !sent) {
            read_log(res);
            if (res->streamon && res->ndq >= cr->sigint_after &&
                (!cr->wait_phases || phases_seen(res))) {
                if (cr->sigint_delay_ms)
                    sleep_ms(cr->sigint_delay_ms);
                kill(pid, SIGINT);
                sent = 1;
                t_sig = now_s();
            }
        }
        sleep_ms(10);
    }
    res->secs = now_s() - t0;
    res->stop_secs = sent ? now_s() - t_sig : 0;
    {
        FILE *e = fopen(errpath, "r");
        size_t len = e ? fread(res->err, 1, sizeof res->err - 1, e) : 0;
        res->err[len] = '\0';
        if (e)
            fclose(e);
    }
    read_log(res);
    if (res->rc == -2)
        printf("facetoon drive --camera hung (killed after %.1f s); stderr: %s", res->secs,
               res->err);
}

/* The summary line's counts ("OUT: made from N driver frames, face lost
 * in L (x%)"); -1 when absent. */
static int summary(const char *err, int *lost)
{
    const char *p = strstr(err, " driver frames, face lost in "), *q;
    *lost = -1;
    if (!p)
        return -1;
    for (q = p; q > err && q[-1] >= '0' && q[-1] <= '9'; q--)
        ;
    if (q == p || sscanf(p, " driver frames, face lost in %d", lost) != 1)
        return -1;
    return atoi(q);
}

typedef struct {
    int n;
    double t[4096];
    ft_image *img[512];
} clip_frames;

/* Decode path (libavformat through the library's reader): frames and
 * timestamps; keeps the first 512 images. */
static void read_clip(const char *path, clip_frames *c)
{
    ft_video_reader *r = NULL;
    const ft_image *f;
    double t;
    memset(c, 0, sizeof *c);
    assert_int_equal(ft_video_open(path, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while (ft_video_read(r, &f, &t) == FT_OK && f && c->n < 4096) {
        if (c->n < 512)
            assert_int_equal(ft_image_convert(f, f->channels, &c->img[c->n]), FT_OK);
        c->t[c->n++] = t;
    }
    ft_video_close(r);
}

static void free_clip(clip_frames *c)
{
    int i;
    for (i = 0; i < 512; i++)
        ft_image_destroy(c->img[i]);
}

/* How much two RGB images differ where they differ most: the largest mean
 * absolute difference of an 8 x 8 block (the eyes and the mouth are small
 * parts of the portrait). */
static double block_diff(const ft_image *a, const ft_image *b)
{
    double best = 0;
    int bx, by, x, y, c;
    for (by = 0; by + 8 <= a->height; by += 4)
        for (bx = 0; bx + 8 <= a->width; bx += 4) {
            double s = 0;
            for (y = by; y < by + 8; y++)
                for (x = bx; x < bx + 8; x++)
                    for (c = 0; c < 3; c++)
                        s += fabs((double)ft_image_px(a, x, y)[c] -
                                  (double)ft_image_px(b, x, y)[c]);
            best = fmax(best, s / (8 * 8 * 3));
        }
    return best;
}

/* block_diff of the output frames of clip frames k (kb <= k <= ke) and
 * ka of the same loop of the clip, over the loops the camera delivered
 * both in: the largest (want_max) or the smallest; -1 when none. */
static double pair_diff(const cam_result *res, const clip_frames *c, int ka, int kb, int ke,
                        int want_max)
{
    double best = -1;
    int i, j;
    for (i = 0; i < res->ndq && i < c->n && i < 512; i++) {
        long k = res->seq[i] % CLIP_N, loop = res->seq[i] / CLIP_N;
        if (k < kb || k > ke)
            continue;
        for (j = 0; j < res->ndq && j < c->n && j < 512; j++)
            if (res->seq[j] == loop * CLIP_N + ka) {
                double d = block_diff(c->img[i], c->img[j]);
                if (getenv("FT_CAMERA_DUMP"))
                    printf("  seq %ld against %ld: %.2f\n", res->seq[i], res->seq[j], d);
                if (best < 0 || (want_max ? d > best : d < best))
                    best = d;
            }
    }
    return best;
}

/* The device was opened once and closed; after streaming, the stream was
 * stopped and every buffer unmapped. (libavdevice 59's v4l2 input leaves
 * its buffers mapped when STREAMON fails; the process exit frees them.) */
static void expect_clean_close(const cam_result *res)
{
    assert_int_equal(res->opened, 1);
    assert_int_equal(res->closed, 1);
    if (res->ndq > 0) {
        assert_int_equal(res->streamoff, 1);
        assert_int_equal(res->mmaps, res->munmaps);
    }
}

/* A device that is not a capture device: one line, exit 1, no output.
 * (main runs it first to see whether the preload takes the device.) */
static void run_not_capture(cam_result *res, const char *out)
{
    cam_run cr = {0};
    const char *args[] = {"-q", "-o", out, NULL};
    cr.fail = "querycap";
    cr.timeout_s = 30;
    remove(out);
    run_camera(&cr, res, args);
}

static void test_camera_not_capture(void **state)
{
    cam_result res;
    char out[600];
    (void)state;
    snprintf(out, sizeof out, "%s/never.mp4", tmp);
    run_not_capture(&res, out);
    assert_int_equal(res.rc, 1);
    assert_int_equal(ft_test_count_lines(res.err), 1);
    assert_non_null(strstr(res.err, "cannot open the camera"));
    assert_int_not_equal(access(out, F_OK), 0);
    expect_clean_close(&res);
}

/* Record until SIGINT: a complete MP4 with every frame the camera
 * delivered, at the camera's timestamps, moving as the performer does. */
static void check_recording(const char *fourcc, const char *name)
{
    cam_run cr = {0};
    cam_result res;
    char out[600];
    const char *args[] = {"--size", "256", "--style", "photo", "-o", out, NULL};
    clip_frames c;
    int n, lost, i;
    double rest_max, eyes_min, mouth_min;
    cr.fourcc = fourcc;
    snprintf(out, sizeof out, "%s/%s", tmp, name);
    remove(out);
    cr.sigint_after = CLIP_N + 2;
    cr.wait_phases = 1;
    cr.timeout_s = 60;
    run_camera(&cr, &res, args);
    if (res.rc != 0)
        printf("exit %d: %s", res.rc, res.err);
    assert_int_equal(res.rc, 0);
    /* Ctrl-C ends the file at once: the frame being read, then the end */
    assert_true(res.stop_secs < 3.0);
    n = summary(res.err, &lost);
    assert_true(n > CLIP_N);
    /* every frame read from the camera is in the file */
    assert_int_equal(n, res.ndq);
    expect_clean_close(&res);
    assert_int_equal(res.streamon, 1);
    read_clip(out, &c);
    assert_int_equal(c.n, n);
    /* the camera's timing: frame i at (sequence_i - sequence_0) / fps */
    for (i = 0; i < n; i++)
        assert_float_equal(c.t[i], (double)(res.seq[i] - res.seq[0]) / CAM_FPS, 0.0015);
    /* the driven portrait moves with the performer: the frames of shut
     * eyes and of the open mouth differ from the rest frame just before
     * far more (here 4 and 40 times) than two rest frames do */
    rest_max = fmax(pair_diff(&res, &c, 4, 8, 8, 1), pair_diff(&res, &c, 26, 29, 29, 1));
    eyes_min = pair_diff(&res, &c, 8, 11, 13, 0);
    mouth_min = pair_diff(&res, &c, 16, 20, 22, 0);
    printf("camera %s: %d frames (%d dropped by the camera), lost %d; difference to the rest "
           "frame before: rest %.2f, eyes shut %.2f, mouth open %.2f\n", fourcc, n, res.ndrop, lost,
           rest_max, eyes_min, mouth_min);
    assert_true(rest_max >= 0 && eyes_min >= 0 && mouth_min >= 0);
    assert_true(eyes_min > 2 * rest_max + 1.0);
    assert_true(mouth_min > 2 * rest_max + 1.0);
    free_clip(&c);
}

static void test_camera_mp4(void **state)
{
    (void)state;
    SKIP_IF_TOO_SLOW("test_camera_mp4");
    check_recording("YUYV", "live.mp4");
}

/* A camera that sends JPEG frames (most webcams above 640 x 480) */
static void test_camera_mjpeg(void **state)
{
    (void)state;
    SKIP_IF_TOO_SLOW("test_camera_mjpeg");
    check_recording("MJPG", "live_mjpeg.mp4");
}

/* A toon GIF from the camera: complete, and its last frame starts at the
 * last camera frame's time (a GIF shows a frame identical to the one
 * before by showing that one longer, so it may have fewer frames). */
static void test_camera_gif(void **state)
{
    cam_run cr = {0};
    cam_result res;
    char out[600];
    const char *args[] = {"--size", "96", "-o", out, NULL};
    clip_frames c;
    int n, lost;
    (void)state;
    snprintf(out, sizeof out, "%s/live.gif", tmp);
    remove(out);
    cr.sigint_after = 14;
    cr.timeout_s = 60;
    run_camera(&cr, &res, args);
    if (res.rc != 0)
        printf("exit %d: %s", res.rc, res.err);
    assert_int_equal(res.rc, 0);
    n = summary(res.err, &lost);
    assert_int_equal(n, res.ndq);
    assert_true(n >= 14);
    expect_clean_close(&res);
    read_clip(out, &c);
    assert_true(c.n >= 2 && c.n <= n);
    assert_float_equal(c.t[0], 0.0, 1e-3);
    assert_float_equal(c.t[c.n - 1], (double)(res.seq[n - 1] - res.seq[0]) / CAM_FPS, 0.011);
    free_clip(&c);
}

/* An animated WebP from the camera: complete (libwebp decodes every frame)
 * and it ends one camera frame after the last frame's start. */
static void test_camera_webp(void **state)
{
    cam_run cr = {0};
    cam_result res;
    char out[600];
    const char *args[] = {"--size", "96", "-q", "-o", out, NULL};
    WebPData data;
    WebPAnimDecoderOptions dopt;
    WebPAnimDecoder *dec;
    WebPAnimInfo info;
    FILE *f;
    long len;
    int nf = 0, ts = 0;
    (void)state;
    snprintf(out, sizeof out, "%s/live.webp", tmp);
    remove(out);
    cr.sigint_after = 10;
    cr.timeout_s = 60;
    run_camera(&cr, &res, args);
    if (res.rc != 0)
        printf("exit %d: %s", res.rc, res.err);
    assert_int_equal(res.rc, 0);
    assert_true(res.ndq >= 10);
    expect_clean_close(&res);
    f = fopen(out, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    assert_true(len > 0);
    data.size = (size_t)len;
    data.bytes = malloc(data.size);
    assert_non_null(data.bytes);
    assert_int_equal(fread((void *)data.bytes, 1, data.size, f), data.size);
    fclose(f);
    assert_true(WebPAnimDecoderOptionsInit(&dopt));
    dopt.color_mode = MODE_RGBA;
    dec = WebPAnimDecoderNew(&data, &dopt);
    assert_non_null(dec);
    assert_true(WebPAnimDecoderGetInfo(dec, &info));
    assert_true(info.frame_count >= 2 && (int)info.frame_count <= res.ndq);
    while (WebPAnimDecoderHasMoreFrames(dec)) {
        uint8_t *px;
        assert_true(WebPAnimDecoderGetNext(dec, &px, &ts));
        nf++;
    }
    assert_int_equal(nf, (int)info.frame_count);
    /* libwebp gives each frame's end */
    assert_int_equal(ts, (int)lround((res.seq[res.ndq - 1] - res.seq[0] + 1) * 1000.0 / CAM_FPS));
    WebPAnimDecoderDelete(dec);
    free((void *)data.bytes);
}

/* A camera unplugged while recording (DQBUF fails with EIO or ENODEV, as
 * uvcvideo does): the recording so far is kept, complete, exit 0, and a
 * line says why it ended. */
static void test_camera_unplugged(void **state)
{
    static const char *const how[] = {"eio", "enodev"};
    char out[600];
    const char *args[] = {"--size", "96", "-o", out, NULL};
    unsigned i;
    (void)state;
    SKIP_IF_TOO_SLOW("test_camera_unplugged");
    for (i = 0; i < 2; i++) {
        cam_run cr = {0};
        cam_result res;
        clip_frames c;
        int n, lost;
        snprintf(out, sizeof out, "%s/unplugged_%s.mp4", tmp, how[i]);
        remove(out);
        cr.stop = how[i];
        cr.stop_after = 12;
        cr.timeout_s = 30;
        run_camera(&cr, &res, args);
        if (res.rc != 0)
            printf("%s: exit %d: %s", how[i], res.rc, res.err);
        assert_int_equal(res.rc, 0);
        assert_non_null(strstr(res.err, "the camera stopped"));
        assert_non_null(strstr(res.err, "ends after 12 camera frames"));
        assert_non_null(strstr(res.err, i == 0 ? "Input/output error" : "No such device"));
        n = summary(res.err, &lost);
        assert_int_equal(n, 12);
        assert_int_equal(res.ndq, 12);
        expect_clean_close(&res);
        read_clip(out, &c);
        assert_int_equal(c.n, 12);
        assert_float_equal(c.t[11], 11.0 / CAM_FPS, 0.0015);
        free_clip(&c);
    }
}

/* A camera that sends a damaged frame now and then (a USB transfer that
 * lost packets: V4L2_BUF_FLAG_ERROR, which libavdevice passes on as an
 * empty packet): the damaged frames are left out, the recording goes on. */
static void test_camera_damaged_frames(void **state)
{
    static const char *const fourcc[] = {"YUYV", "MJPG"};
    char out[600];
    const char *args[] = {"--size", "96", "-o", out, NULL};
    unsigned i;
    (void)state;
    SKIP_IF_TOO_SLOW("test_camera_damaged_frames");
    for (i = 0; i < 2; i++) {
        cam_run cr = {0};
        cam_result res;
        clip_frames c;
        int n, lost;
        snprintf(out, sizeof out, "%s/damaged_%s.mp4", tmp, fourcc[i]);
        remove(out);
        cr.fourcc = fourcc[i];
        cr.bad_every = 4;
        cr.sigint_after = 16;
        cr.timeout_s = 30;
        run_camera(&cr, &res, args);
        if (res.rc != 0)
            printf("%s: exit %d: %s", fourcc[i], res.rc, res.err);
        assert_int_equal(res.rc, 0);
        assert_true(res.ndamaged >= 4);
        n = summary(res.err, &lost);
        assert_int_equal(n, res.ndq - res.ndamaged);
        /* the summary line counts them */
        {
            char want[64];
            snprintf(want, sizeof want, "; %d damaged camera frames left out\n", res.ndamaged);
            assert_non_null(strstr(res.err, want));
        }
        expect_clean_close(&res);
        read_clip(out, &c);
        assert_int_equal(c.n, n);
        free_clip(&c);
    }
}

/* A camera that stops sending frames without an error (frozen): Ctrl-C
 * still ends the file at once with the frames it sent. */
static void test_camera_frozen(void **state)
{
    cam_run cr = {0};
    cam_result res;
    char out[600];
    const char *args[] = {"--size", "96", "-q", "-o", out, NULL};
    clip_frames c;
    (void)state;
    SKIP_IF_TOO_SLOW("test_camera_frozen");
    snprintf(out, sizeof out, "%s/frozen.mp4", tmp);
    remove(out);
    cr.stop = "stall";
    cr.stop_after = 10;
    cr.sigint_after = 10;
    cr.sigint_delay_ms = 400;
    cr.timeout_s = 30;
    run_camera(&cr, &res, args);
    assert_int_equal(res.rc, 0);
    assert_true(res.stop_secs < 3.0);
    assert_string_equal(res.err, ""); /* -q */
    assert_int_equal(res.ndq, 10);
    expect_clean_close(&res);
    read_clip(out, &c);
    assert_int_equal(c.n, 10);
    free_clip(&c);
}

/* Cameras that give no frame: one line, exit 1, no output file (nor its
 * temporary), the device closed; never a hang. */
static void expect_camera_fail(const char *what, const cam_run *cr, const char *needle)
{
    cam_result res;
    char out[600];
    const char *args[] = {"--size", "96", "-o", out, NULL};
    snprintf(out, sizeof out, "%s/never.mp4", tmp);
    remove(out);
    run_camera(cr, &res, args);
    if (res.rc != 1 || ft_test_count_lines(res.err) != 1 || !strstr(res.err, needle))
        printf("%s: exit %d, stderr: %s", what, res.rc, res.err);
    assert_int_equal(res.rc, 1);
    assert_int_equal(ft_test_count_lines(res.err), 1);
    assert_non_null(strstr(res.err, needle));
    assert_int_not_equal(access(out, F_OK), 0);
    assert_int_equal(ft_test_temps_left(), 0);
    if (res.opened) /* (not when the open itself failed: busy) */
        expect_clean_close(&res);
}

static void test_camera_bad(void **state)
{
    static const struct {
        const char *what, *needle;
        cam_run cr;
    } cases[] = {
        /* STREAMON refused (a USB camera without the bandwidth) */
        {"streamon", "cannot open the camera: No space left on device",
         {.fail = "streamon", .libav_leaks = 1}},
        /* in use by another program */
        {"busy", "cannot open the camera: Device or resource busy", {.fail = "busy"}},
        /* a pixel format libavdevice cannot use */
        {"unknown pixel format", "cannot open the camera", {.fourcc = "XXXX"}},
        /* unplugged before its first frame */
        {"unplugged at once", "cannot read the camera: Input/output error",
         {.stop = "eio", .stop_after = 0}},
        /* no frame ever, then Ctrl-C */
        {"interrupted before a frame", "interrupted before the camera sent a frame",
         {.stop = "stall", .stop_after = 0, .sigint_delay_ms = 1000}},
    };
    unsigned i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        cam_run cr = cases[i].cr;
        cr.timeout_s = 20;
        expect_camera_fail(cases[i].what, &cr, cases[i].needle);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera_not_capture),
        cmocka_unit_test(test_camera_mp4),
        cmocka_unit_test(test_camera_mjpeg),
        cmocka_unit_test(test_camera_gif),
        cmocka_unit_test(test_camera_webp),
        cmocka_unit_test(test_camera_unplugged),
        cmocka_unit_test(test_camera_frozen),
        cmocka_unit_test(test_camera_damaged_frames),
        cmocka_unit_test(test_camera_bad),
    };
    cam_result probe;
    char out[600];
    FT_TEST_REQUIRE_PATH(SAMPLE);
    FT_TEST_REQUIRE_PATH(FT_CLI);
    FT_TEST_REQUIRE_PATH(FT_FAKECAM_SO);
    if (init_paths() != 0)
        return 1;
    /* the fake camera needs the dynamic loader's LD_PRELOAD to reach the
     * tool's libc calls: skip, loudly, where it does not */
    snprintf(out, sizeof out, "%s/never.mp4", tmp);
    run_not_capture(&probe, out);
    if (probe.opened == 0) {
        printf("SKIP: LD_PRELOAD=%s did not take %s (exit %d: %s)\n", FT_FAKECAM_SO, dev,
               probe.rc, probe.err);
        return FT_TEST_SKIP;
    }
    return cmocka_run_group_tests(tests, setup, NULL);
}
