/* facetoon drive and animate --audio through the built binary: a driver
 * clip made with facetoon itself, frame counts and timing, the audio track,
 * drivers as phones and cameras write them (tests/ft_test_avmux.h: turned
 * by a display matrix, sound starting late or far longer than the video,
 * cut short), sound at rates the encoders do not take, and the bad inputs
 * (one line, exit 1, no output). */
#define _DEFAULT_SOURCE
#include <sndfile.h>
#include <libavformat/avformat.h>

#include "ft_test_cli.h"
#include "ft_test_avmux.h"
#include "av/av_decode.h"

#define SAMPLE FT_DATA_DIR "/astronaut.png"

static char tmp[512], drv[600], tl[600];

static int run(const char *fmt, ...)
{
    char args[3000], out[256], err[2048];
    va_list ap;
    int rc;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    rc = ft_test_run_cli(args, out, sizeof out, err, sizeof err);
    if (rc != 0)
        printf("facetoon %s\n  -> %d: %s", args, rc, err);
    return rc;
}

static int run_err(char *err, size_t cap, const char *fmt, ...)
{
    char args[3000], out[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    return ft_test_run_cli(args, out, sizeof out, err, cap);
}

static long count_frames(const char *path, double *first, double *last)
{
    ft_video_reader *r = NULL;
    const ft_image *f;
    double t;
    long n = 0;
    assert_int_equal(ft_video_open(path, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while (ft_video_read(r, &f, &t) == FT_OK && f) {
        if (n == 0 && first)
            *first = t;
        if (last)
            *last = t;
        n++;
    }
    ft_video_close(r);
    return n;
}

/* Start and end (seconds) of each stream: [0] video, [1] audio; returns
 * the number of streams. */
static int stream_span(const char *path, double span[2][2])
{
    AVFormatContext *fc = NULL;
    AVPacket *p = av_packet_alloc();
    unsigned i;
    int n;
    for (i = 0; i < 2; i++) {
        span[i][0] = 1e30;
        span[i][1] = -1e30;
    }
    assert_true(avformat_open_input(&fc, path, NULL, NULL) >= 0);
    assert_true(avformat_find_stream_info(fc, NULL) >= 0);
    while (av_read_frame(fc, p) >= 0) {
        AVStream *s = fc->streams[p->stream_index];
        int k = s->codecpar->codec_type == AVMEDIA_TYPE_AUDIO;
        double tb = av_q2d(s->time_base);
        if (p->pts != AV_NOPTS_VALUE) {
            span[k][0] = fmin(span[k][0], p->pts * tb);
            span[k][1] = fmax(span[k][1], (p->pts + p->duration) * tb);
        }
        av_packet_unref(p);
    }
    n = (int)fc->nb_streams;
    av_packet_free(&p);
    avformat_close_input(&fc);
    return n;
}

/* The durations (seconds) of the video [0] and audio [1] streams as the
 * file states them; returns the number of streams. */
static int stream_durations(const char *path, double d[2])
{
    AVFormatContext *fc = NULL;
    unsigned i;
    int n;
    d[0] = d[1] = -1.0;
    assert_true(avformat_open_input(&fc, path, NULL, NULL) >= 0);
    assert_true(avformat_find_stream_info(fc, NULL) >= 0);
    for (i = 0; i < fc->nb_streams; i++) {
        AVStream *s = fc->streams[i];
        int k = s->codecpar->codec_type == AVMEDIA_TYPE_AUDIO;
        if (s->duration != AV_NOPTS_VALUE)
            d[k] = s->duration * av_q2d(s->time_base);
    }
    n = (int)fc->nb_streams;
    avformat_close_input(&fc);
    return n;
}

static int setup(void **state)
{
    FILE *f;
    (void)state;
    snprintf(tmp, sizeof tmp, "%s", ft_test_tmpdir());
    snprintf(drv, sizeof drv, "%s/driver.mp4", tmp);
    snprintf(tl, sizeof tl, "%s/tl.json", tmp);
    f = fopen(tl, "w");
    if (!f)
        return -1;
    /* eyes shut at 0.4 s, mouth open at 0.8 s, 1.2 s at 10 fps */
    fputs("{\"duration\":1.2,\"fps\":10,\"blink\":false,\"keyframes\":["
          "{\"t\":0,\"eyes\":1},{\"t\":0.3,\"eyes\":1},{\"t\":0.4,\"eyes\":0.1},"
          "{\"t\":0.5,\"eyes\":1},{\"t\":0.7,\"mouth\":0},{\"t\":0.8,\"mouth\":0.3},"
          "{\"t\":0.9,\"mouth\":0},{\"t\":1.2,\"eyes\":1}]}\n", f);
    fclose(f);
    remove(drv);
    return run("animate %s --timeline %s --style photo --size 200 -o %s -q", SAMPLE, tl, drv);
}

static void test_drive_video(void **state)
{
    char out[600], dir[600], err[2048];
    double first = -1, last = -1;
    (void)state;
    snprintf(out, sizeof out, "%s/driven.webm", tmp);
    remove(out);
    assert_int_equal(count_frames(drv, NULL, NULL), 12);
    assert_int_equal(run_err(err, sizeof err, "drive %s --video %s --size 128 -o %s", SAMPLE,
                             drv, out), 0);
    /* the summary line counts the lost frames */
    assert_non_null(strstr(err, "made from 12 driver frames, face lost in 0"));
    assert_int_equal(count_frames(out, &first, &last), 12);
    assert_float_equal(first, 0.0, 1e-3);
    assert_float_equal(last, 1.1, 0.002);
    /* a folder of frames in, a folder of frames out (256 px: the face in
     * them 30 px between the eye corners; at 200 px, 24 px, the open mouth
     * of that folder's frames is below what the landmarks resolve, and
     * whether the clip driven from it moved at all was the landmarks'
     * noise) */
    snprintf(dir, sizeof dir, "%s/frames/", tmp);
    assert_int_equal(run("drive %s --video %s --size 256 --style photo -q -o %s", SAMPLE, drv,
                         dir), 0);
    snprintf(out, sizeof out, "%s/again.gif", tmp);
    remove(out);
    assert_int_equal(run("drive %s --video %s --fps 10 --neutral 2 --gain 1.5 --smooth 0.5 "
                         "--no-blink -q --size 96 -o %s", SAMPLE, dir, out), 0);
    /* the GIF shows a frame identical to the one before it by showing
     * that one longer (src/encode/enc_gif.c): the rest frames before the
     * mouth opens are one; the last frame still starts at 1.1 s */
    {
        long n = count_frames(out, &first, &last);
        assert_true(n >= 2 && n <= 12);
        assert_float_equal(first, 0.0, 1e-3);
        assert_float_equal(last, 1.1, 0.002);
    }
}

static void write_wav(const char *path, double secs, int rate)
{
    SF_INFO info;
    SNDFILE *sf;
    size_t n = (size_t)(secs * rate), i;
    float *s = calloc(n, sizeof *s);
    for (i = 0; i < n; i++) {
        double t = (double)i / rate;
        if ((t > 0.2 && t < 0.5) || (t > 0.8 && t < 1.1))
            s[i] = (float)(0.3 * sin(2 * M_PI * 700 * t) * (0.6 + 0.4 * sin(2 * M_PI * 120 * t)));
    }
    memset(&info, 0, sizeof info);
    info.samplerate = rate;
    info.channels = 1;
    info.format = SF_FORMAT_WAV | SF_FORMAT_PCM_16;
    sf = sf_open(path, SFM_WRITE, &info);
    assert_non_null(sf);
    sf_writef_float(sf, s, (sf_count_t)n);
    sf_close(sf);
    free(s);
}

static void test_animate_audio(void **state)
{
    char wav[600], out[600], out2[600], withaudio[600];
    double span[2][2];
    (void)state;
    snprintf(wav, sizeof wav, "%s/voice.wav", tmp);
    snprintf(out, sizeof out, "%s/talk.mp4", tmp);
    snprintf(out2, sizeof out2, "%s/talk.webm", tmp);
    write_wav(wav, 1.3, 16000);
    remove(out);
    {   /* the encoder that cannot start says why (it said only 'unsupported
         * feature', e.g. for a module that failed to map under ulimit -v) */
        char err[2048];
        setenv("FT_AV_MODULE", "/nonexistent/facetoon-av.so", 1);
        assert_int_equal(run_err(err, sizeof err, "animate %s --audio %s --size 128 -q -o %s",
                                 SAMPLE, wav, out), 1);
        unsetenv("FT_AV_MODULE");
        assert_non_null(strstr(err, "cannot start the animation: video support module not "
                                    "found: /nonexistent/facetoon-av.so"));
        assert_int_not_equal(access(out, F_OK), 0);
    }
    /* the photo style: this clip is the driver video below, and the face
     * detector looks for photographed faces (it misses the drawn toon face
     * at 128 px) */
    assert_int_equal(run("animate %s --audio %s --size 128 --fps 20 --style photo -q -o %s", SAMPLE,
                         wav, out),
                     0);
    /* 1.3 s at 20 fps = 26 frames; audio and video start together and end
     * within a frame */
    assert_int_equal(count_frames(out, NULL, NULL), 26);
    assert_int_equal(stream_span(out, span), 2);
    assert_float_equal(span[0][0], 0.0, 0.001);
    /* the AAC encoder's 1024 priming samples sit before 0 (the edit list
     * hides them) */
    assert_true(span[1][0] > -1100.0 / 16000 && span[1][0] <= 0.001);
    assert_true(fabs(span[0][1] - span[1][1]) <= 0.0501);
    assert_float_equal(span[0][1], 1.3, 0.05);
    remove(out2);
    assert_int_equal(run("animate %s --audio %s --size 128 -q -o %s", SAMPLE, wav, out2), 0);
    assert_int_equal(stream_span(out2, span), 2);
    assert_true(fabs(span[0][1] - span[1][1]) <= 0.0401);
    /* drive keeps the driver's audio track */
    snprintf(withaudio, sizeof withaudio, "%s/driven_talk.mp4", tmp);
    remove(withaudio);
    assert_int_equal(run("drive %s --video %s --size 96 -q -o %s", SAMPLE, out, withaudio), 0);
    assert_int_equal(stream_span(withaudio, span), 2);
    assert_int_equal(count_frames(withaudio, NULL, NULL), 26);
}

/* drv's frames stored turned a quarter counter-clockwise (200 x 200: the
 * face lies on its side), as sideways.mp4; and as phone.mp4 with the
 * display matrix a phone writes for them (rotate=90: show them turned
 * clockwise). */
static void sideways_driver(const char *sideways, const char *phone)
{
    ft_video_reader *r = NULL;
    ft_image *frames[12];
    const ft_image *f;
    int32_t m[9];
    ft_test_mux mx;
    double t;
    int n = 0, i, x, y;
    assert_int_equal(ft_video_open(drv, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while (ft_video_read(r, &f, &t) == FT_OK && f && n < 12) {
        assert_int_equal(ft_image_create(f->height, f->width, 3, &frames[n]), FT_OK);
        for (y = 0; y < frames[n]->height; y++)
            for (x = 0; x < frames[n]->width; x++)
                memcpy(frames[n]->data + (size_t)y * frames[n]->stride + (size_t)x * 3,
                       f->data + (size_t)x * f->stride + (size_t)(f->width - 1 - y) * 3, 3);
        n++;
    }
    ft_video_close(r);
    assert_int_equal(n, 12);
    assert_int_equal(ft_test_write_mp4(sideways, frames, n, 10), 0);
    for (i = 0; i < n; i++)
        ft_image_destroy(frames[i]);
    av_display_rotation_set(m, 90.0);
    memset(&mx, 0, sizeof mx);
    mx.matrix = m;
    assert_int_equal(ft_test_remux(sideways, phone, "mp4", &mx), 0);
}

/* Frames of path where the tracker finds a face with its eyes level
 * (within 10 degrees): an upright face; *n the frames. */
static int level_faces(const char *path, int *n)
{
    ft_shape_model *model = NULL;
    ft_detector *det = NULL;
    ft_tracker *tr = NULL;
    ft_video_reader *r = NULL;
    const ft_image *f;
    double t;
    int level = 0;
    assert_int_equal(ft_shape_model_load(NULL, &model), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &det), FT_OK);
    assert_int_equal(ft_tracker_create(model, det, &tr), FT_OK);
    assert_int_equal(ft_video_open(path, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    *n = 0;
    while (ft_video_read(r, &f, &t) == FT_OK && f) {
        ft_landmarks lm;
        int found = 0, k;
        double ex = 0, ey = 0, fx = 0, fy = 0;
        assert_int_equal(ft_tracker_next(tr, f, &lm, &found), FT_OK);
        (*n)++;
        if (!found)
            continue;
        for (k = 0; k < 6; k++) {
            ex += lm.pt[36 + k].x;
            ey += lm.pt[36 + k].y;
            fx += lm.pt[42 + k].x;
            fy += lm.pt[42 + k].y;
        }
        if (fabs(atan2(fy - ey, fx - ex)) * 180.0 / M_PI < 10.0)
            level++;
    }
    ft_video_close(r);
    ft_tracker_destroy(tr);
    ft_detector_destroy(det);
    ft_shape_model_destroy(model);
    return level;
}

/* The frame count and lost count of drive's summary line. */
static void summary(const char *err, int *frames, int *lost)
{
    const char *p = strstr(err, " driver frames, face lost in ");
    *frames = *lost = -1;
    assert_non_null(p);
    while (p > err && p[-1] >= '0' && p[-1] <= '9')
        p--;
    assert_int_equal(sscanf(p, "%d driver frames, face lost in %d", frames, lost), 2);
}

static void test_drive_phone_video(void **state)
{
    char side[600], phone[600], out[600], err[2048];
    int frames, lost, np, ns, lp, ls;
    (void)state;
    snprintf(side, sizeof side, "%s/sideways.mp4", tmp);
    snprintf(phone, sizeof phone, "%s/phone.mp4", tmp);
    snprintf(out, sizeof out, "%s/phone_driven.mp4", tmp);
    /* a phone's video: read upright, the face found in every frame */
    sideways_driver(side, phone);
    remove(out);
    assert_int_equal(run_err(err, sizeof err, "drive %s --video %s --size 96 -o %s", SAMPLE,
                             phone, out), 0);
    summary(err, &frames, &lost);
    printf("rotate=90 driver: %d frames, face lost in %d\n", frames, lost);
    /* (the writer shows a frame the same as the one before it longer) */
    assert_int_equal(frames, count_frames(phone, NULL, NULL));
    assert_true(frames >= 10);
    assert_int_equal(lost, 0);
    /* the frames drive tracks: an upright face in every one (the stored
     * frames have none: the tracker's fit on them, where it reports one,
     * is not level) */
    lp = level_faces(phone, &np);
    ls = level_faces(side, &ns);
    printf("level faces: phone %d of %d frames, sideways %d of %d\n", lp, np, ls, ns);
    assert_int_equal(lp, np);
    assert_int_equal(ls, 0);
}

/* The driver cut short in its last packet (a download that stopped): the
 * frames before it. */
static void test_drive_cut_short(void **state)
{
    char cut[600], out[600], err[2048];
    int64_t pos[64];
    int size[64], np, last = 0, k, frames, lost;
    (void)state;
    snprintf(cut, sizeof cut, "%s/cut.mp4", tmp);
    snprintf(out, sizeof out, "%s/cut_driven.mp4", tmp);
    np = ft_test_packet_spans(drv, pos, size, 64);
    assert_int_equal(np, 12);
    for (k = 1; k < np; k++)
        if (pos[k] > pos[last])
            last = k;
    assert_true(size[last] > 4);
    assert_int_equal(ft_test_copy_prefix(drv, cut, (long)(pos[last] + size[last] / 2)), 0);
    remove(out);
    assert_int_equal(run_err(err, sizeof err, "drive %s --video %s --size 96 -o %s", SAMPLE, cut,
                             out), 0);
    summary(err, &frames, &lost);
    printf("cut short: %d frames\n", frames);
    assert_int_equal(frames, 11);
    assert_int_equal(count_frames(out, NULL, NULL), 11);
}

/* drive's summary line counts the driver's frames and says so: the GIF
 * driven by a 100 fps clip holds fewer (a GIF frame is on screen 2 cs at
 * least: src/encode/enc_gif.c), and the line named it with the driver's
 * count ("OUT: 30 frames, ..."). */
static void test_drive_summary_counts(void **state)
{
    char fast[600], out[600], err[2048], want[800];
    long nd, ng;
    (void)state;
    snprintf(fast, sizeof fast, "%s/fast.mp4", tmp);
    snprintf(out, sizeof out, "%s/fast_driven.gif", tmp);
    remove(fast);
    remove(out);
    assert_int_equal(run("animate %s --duration 0.3 --fps 100 --style photo --size 200 -o %s -q",
                         SAMPLE, fast), 0);
    nd = count_frames(fast, NULL, NULL);
    assert_int_equal(nd, 30);
    assert_int_equal(run_err(err, sizeof err, "drive %s --video %s --size 96 -o %s", SAMPLE, fast,
                             out), 0);
    ng = count_frames(out, NULL, NULL);
    printf("100 fps driver: %ld frames, the GIF %ld; %s", nd, ng, err);
    assert_true(ng >= 2 && ng < nd);
    snprintf(want, sizeof want, "facetoon: drive: %s: made from %ld driver frames, face lost in ",
             out, nd);
    assert_non_null(strstr(err, want));
    snprintf(want, sizeof want, "%s: %ld frames", out, nd);
    assert_null(strstr(err, want));
}

/* The driver's sound where it lies against the video: starting 1 s after
 * the first frame, and 700 s long under the 1.2 s video. */
static void test_drive_sound_timing(void **state)
{
    char mux[600], out[600];
    ft_test_mux mx;
    ft_audio a;
    double d[2];
    size_t n, i;
    int16_t *pcm;
    (void)state;
    snprintf(out, sizeof out, "%s/sound_driven.mp4", tmp);
    /* starting 1 s late: the output's sound starts there too */
    n = 16000;
    pcm = ft_test_tone16(n, 16384.0, 440.0, 16000);
    snprintf(mux, sizeof mux, "%s/late_sound.mov", tmp);
    memset(&mx, 0, sizeof mx);
    mx.pcm = pcm;
    mx.n = n;
    mx.rate = 16000;
    mx.audio_start = 1.0;
    assert_int_equal(ft_test_remux(drv, mux, "mov", &mx), 0);
    remove(out);
    assert_int_equal(run("drive %s --video %s --size 96 -q -o %s", SAMPLE, mux, out), 0);
    assert_int_equal(ft_av_read_audio(out, &a), FT_OK);
    assert_true(a.frames > 0);
    for (i = 0; i < a.frames; i++)
        if (fabsf(a.samples[i * (size_t)a.channels]) > 0.05f)
            break;
    printf("late sound: the output's from %.3f s\n", (double)i / a.sample_rate);
    assert_float_equal((double)i / a.sample_rate, 1.0, 0.05);
    ft_audio_free(&a);
    free(pcm);
    remove(mux);
    /* 700 s (over the 600 s a sound track may have): the part under the
     * video */
    n = (size_t)700 * 8000;
    pcm = ft_test_tone16(n, 8000.0, 300.0, 8000);
    snprintf(mux, sizeof mux, "%s/long_sound.mkv", tmp);
    mx.pcm = pcm;
    mx.n = n;
    mx.rate = 8000;
    mx.audio_start = 0.0;
    assert_int_equal(ft_test_remux(drv, mux, "matroska", &mx), 0);
    remove(out);
    assert_int_equal(run("drive %s --video %s --size 96 -q -o %s", SAMPLE, mux, out), 0);
    assert_int_equal(stream_durations(out, d), 2);
    printf("long sound: video %.3f s, audio %.3f s\n", d[0], d[1]);
    assert_float_equal(d[0], 1.2, 0.01);
    assert_float_equal(d[1], 1.2, 0.05);
    free(pcm);
    remove(mux);
}

/* A voice at 4 kHz (under what the MP4 and WebM audio take) and at
 * 384 kHz (over what the lip-sync takes): resampled, not refused. */
static void test_animate_audio_rates(void **state)
{
    static const int rates[2] = {4000, 384000};
    char wav[600], out[600];
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        double span[2][2];
        snprintf(wav, sizeof wav, "%s/voice_%d.wav", tmp, rates[k]);
        snprintf(out, sizeof out, "%s/talk_%d.mp4", tmp, rates[k]);
        write_wav(wav, 1.3, rates[k]);
        remove(out);
        assert_int_equal(run("animate %s --audio %s --size 96 --fps 20 -q -o %s", SAMPLE, wav,
                             out),
                         0);
        assert_int_equal(count_frames(out, NULL, NULL), 26);
        assert_int_equal(stream_span(out, span), 2);
        assert_float_equal(span[1][1], 1.3, 0.05);
        remove(wav);
    }
}

static void expect_fail(const char *what, const char *args, const char *out)
{
    char err[2048];
    int rc;
    struct stat sb;
    rc = run_err(err, sizeof err, "%s", args);
    if (rc != 1 || ft_test_count_lines(err) != 1)
        printf("%s: rc %d, stderr: %s", what, rc, err);
    assert_int_equal(rc, 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_int_not_equal(stat(out, &sb), 0);
}

static void test_bad_input(void **state)
{
    char out[600], args[3000], empty[600], garbage[600], flat[600], flatimg[600];
    FILE *f;
    ft_image *im = NULL;
    (void)state;
    snprintf(out, sizeof out, "%s/never.mp4", tmp);
    snprintf(empty, sizeof empty, "%s/empty.mp4", tmp);
    snprintf(garbage, sizeof garbage, "%s/garbage.wav", tmp);
    snprintf(flat, sizeof flat, "%s/flat.mp4", tmp);
    snprintf(flatimg, sizeof flatimg, "%s/flat.png", tmp);
    remove(out);
    f = fopen(empty, "w");
    fclose(f);
    f = fopen(garbage, "w");
    fputs("RIFF but not really a wave file, just text to fool nobody\n", f);
    fclose(f);
    /* a driver without a face: a flat grey clip */
    assert_int_equal(ft_image_create(160, 120, 3, &im), FT_OK);
    memset(im->data, 120, (size_t)im->stride * im->height);
    assert_int_equal(ft_image_save_png(im, flatimg), FT_OK);
    ft_image_destroy(im);
    assert_int_equal(run("animate %s --points /dev/null -o %s -q 2>/dev/null; true", flatimg,
                         flat), 0);
    {
        ft_anim_writer *w = NULL;
        ft_anim_opts ao;
        int i;
        ft_anim_opts_init(&ao);
        ao.format = FT_ANIM_MP4;
        assert_int_equal(ft_image_create(160, 120, 3, &im), FT_OK);
        memset(im->data, 120, (size_t)im->stride * im->height);
        assert_int_equal(ft_anim_writer_create(160, 120, &ao, &w), FT_OK);
        for (i = 0; i < 5; i++)
            assert_int_equal(ft_anim_writer_add(w, im, i * 40), FT_OK);
        assert_int_equal(ft_anim_writer_finish(w, flat, 200), FT_OK);
        ft_anim_writer_destroy(w);
        ft_image_destroy(im);
    }
    snprintf(args, sizeof args, "drive %s --video %s -q -o %s", SAMPLE, flat, out);
    expect_fail("no face", args, out);
    snprintf(args, sizeof args, "drive %s --video %s -q -o %s", SAMPLE, empty, out);
    expect_fail("empty video", args, out);
    snprintf(args, sizeof args, "drive %s --video %s -q -o %s", SAMPLE, garbage, out);
    expect_fail("unreadable video", args, out);
    snprintf(args, sizeof args, "drive %s --video %s/none.mp4 -q -o %s", SAMPLE, tmp, out);
    expect_fail("missing video", args, out);
    snprintf(args, sizeof args, "drive %s --camera /dev/video99 -q -o %s", SAMPLE, out);
    expect_fail("missing camera", args, out);
    /* cameras that do not exist as V4L2 devices: a device node that is not
     * a camera, a regular file, a folder; and other outputs (a GIF, a
     * folder of frames) are not left behind either */
    snprintf(args, sizeof args, "drive %s --camera /dev/null -q -o %s", SAMPLE, out);
    expect_fail("not a camera", args, out);
    snprintf(args, sizeof args, "drive %s --camera %s -q -o %s", SAMPLE, garbage, out);
    expect_fail("a file as the camera", args, out);
    snprintf(args, sizeof args, "drive %s --camera %s -q -o %s", SAMPLE, tmp, out);
    expect_fail("a folder as the camera", args, out);
    {
        char gif[600], dir[600];
        snprintf(gif, sizeof gif, "%s/never.gif", tmp);
        snprintf(dir, sizeof dir, "%s/never_frames/", tmp);
        remove(gif);
        rmdir(dir);
        snprintf(args, sizeof args, "drive %s --camera /dev/video99 -o %s", SAMPLE, gif);
        expect_fail("missing camera, GIF", args, gif);
        snprintf(args, sizeof args, "drive %s --camera /dev/null -o %s", SAMPLE, dir);
        expect_fail("not a camera, folder of frames", args, dir);
    }
    snprintf(args, sizeof args, "animate %s --audio %s -q -o %s", SAMPLE, empty, out);
    expect_fail("empty wav", args, out);
    snprintf(args, sizeof args, "animate %s --audio %s -q -o %s", SAMPLE, garbage, out);
    expect_fail("unreadable wav", args, out);
    /* usage errors */
    assert_int_equal(run_err(args, sizeof args, "drive %s -o %s", SAMPLE, out), 2);
    assert_int_equal(run_err(args, sizeof args, "drive %s --video a --camera b -o %s", SAMPLE,
                             out), 2);
    assert_int_equal(run_err(args, sizeof args, "drive %s --video %s --gain 9 -o %s", SAMPLE,
                             drv, out), 2);
    {   /* an output drive cannot tell the format of is not taken for a frame
         * folder (x.png/ was made); a bad style is refused before any work */
        char odd[700];
        struct stat sb;
        snprintf(odd, sizeof odd, "%s/typo.mp5", tmp);
        assert_int_equal(run_err(args, sizeof args, "drive %s --video %s -q -o %s", SAMPLE,
                                 drv, odd), 2);
        assert_non_null(strstr(args, "cannot tell the format"));
        assert_true(stat(odd, &sb) != 0);
        assert_int_equal(run_err(args, sizeof args, "drive %s --video %s -q -o %s --format gif",
                                 SAMPLE, drv, odd), 0);
        assert_int_equal(stat(odd, &sb), 0);
        assert_true(S_ISREG(sb.st_mode));
        remove(odd);
        assert_int_equal(run_err(args, sizeof args, "drive %s --video %s --style oil -o %s",
                                 SAMPLE, drv, out), 2);
        assert_non_null(strstr(args, "--style wants one of"));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_drive_video),
        cmocka_unit_test(test_animate_audio),
        cmocka_unit_test(test_drive_phone_video),
        cmocka_unit_test(test_drive_cut_short),
        cmocka_unit_test(test_drive_summary_counts),
        cmocka_unit_test(test_drive_sound_timing),
        cmocka_unit_test(test_animate_audio_rates),
        cmocka_unit_test(test_bad_input),
    };
    FT_TEST_REQUIRE_PATH(SAMPLE);
    FT_TEST_REQUIRE_PATH(FT_CLI);
    return cmocka_run_group_tests(tests, setup, NULL);
}
