/* The video module's readers (av/av_decode.h) on driver files made here
 * (tests/ft_test_avmux.h: the library's own MP4 writer, then libavformat):
 * a display matrix turns the frames upright, a file cut short keeps its
 * frames, a huge frame's memory is "out of memory", and the audio track
 * sits on the video's timeline (offsets, holes), is cut to a maximum, and
 * comes at a rate the lip-sync and the writers take. */
#define _DEFAULT_SOURCE
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <libavcodec/avcodec.h>

#include "ft_test.h"
#include "ft_test_avmux.h"
#include "av/av_decode.h"
#include "facetoon/driver.h"

/* ------------------------------------------------------------------ */
/* Display matrices                                                     */
/* ------------------------------------------------------------------ */

/* The upright picture: four flat quadrants (red, green / blue, white) on
 * a 64 x 48 frame, and a dark square near the top-left corner. */
static ft_image *upright(void)
{
    ft_image *im = NULL;
    int x, y;
    assert_int_equal(ft_image_create(64, 48, 3, &im), FT_OK);
    for (y = 0; y < 48; y++)
        for (x = 0; x < 64; x++) {
            uint8_t *p = im->data + (size_t)y * im->stride + (size_t)x * 3;
            int right = x >= 32, low = y >= 24;
            static const uint8_t col[4][3] = {
                {220, 30, 30}, {30, 200, 40}, {40, 50, 210}, {235, 235, 235}};
            static const uint8_t dark[3] = {10, 10, 10};
            const uint8_t *c = col[low * 2 + right];
            if (x >= 4 && x < 12 && y >= 4 && y < 12)
                c = dark;
            p[0] = c[0];
            p[1] = c[1];
            p[2] = c[2];
        }
    return im;
}

/* The stored picture of a camera whose frames must be shown `how`:
 * 'l' stored turned a quarter counter-clockwise (shown turned clockwise:
 * the phone's rotate=90), 'r' the other way, 'u' upside down, 'm'
 * mirrored left-right, 't' transposed (rows stored as columns), '0' as
 * shown. */
static ft_image *stored(const ft_image *u, char how)
{
    int W = u->width, H = u->height, tr = how == 'l' || how == 'r' || how == 't';
    int w = tr ? H : W, h = tr ? W : H, x, y;
    ft_image *s = NULL;
    assert_int_equal(ft_image_create(w, h, 3, &s), FT_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int ux = x, uy = y;   /* the upright pixel stored at (x, y) */
            switch (how) {
            case 'l': ux = W - 1 - y; uy = x; break;
            case 'r': ux = y; uy = H - 1 - x; break;
            case 'u': ux = W - 1 - x; uy = H - 1 - y; break;
            case 'm': ux = W - 1 - x; break;
            case 't': ux = y; uy = x; break;
            default: break;
            }
            memcpy(s->data + (size_t)y * s->stride + (size_t)x * 3,
                   u->data + (size_t)uy * u->stride + (size_t)ux * 3, 3);
        }
    return s;
}

static void test_display_matrix(void **state)
{
    static const struct {
        char how;
        double angle;     /* av_display_rotation_set; NAN: the matrix below */
        int32_t m[4];     /* a, b, c, d (16.16) when angle is NAN */
        int has;          /* 0: no display matrix */
    } cases[] = {
        {'l', 90.0, {0}, 1},      /* the phone's: a = 0, b = 1, c = -1, d = 0 */
        {'r', -90.0, {0}, 1},
        {'u', 180.0, {0}, 1},
        {'m', NAN, {-65536, 0, 0, 65536}, 1},
        {'t', NAN, {0, 65536, 65536, 0}, 1},
        {'0', 0.0, {0}, 0},
    };
    ft_image *u = upright();
    char mp4[600], rot[600];
    size_t k;
    (void)state;
    snprintf(mp4, sizeof mp4, "%s/stored.mp4", ft_test_tmpdir());
    snprintf(rot, sizeof rot, "%s/rotated.mp4", ft_test_tmpdir());
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        ft_image *s = stored(u, cases[k].how), *frames[3] = {s, s, s};
        int32_t m[9];
        ft_test_mux mx;
        ft_video_reader *r = NULL;
        const ft_image *f;
        double t;
        int n = 0;
        if (isnan(cases[k].angle)) {
            memset(m, 0, sizeof m);
            m[0] = cases[k].m[0];
            m[1] = cases[k].m[1];
            m[3] = cases[k].m[2];
            m[4] = cases[k].m[3];
            m[8] = 1 << 30;
        } else {
            av_display_rotation_set(m, cases[k].angle);
        }
        if (cases[k].how == 'l') {
            /* what a phone filming upright on its sideways sensor writes */
            assert_int_equal(m[0], 0);
            assert_int_equal(m[1], 65536);
            assert_int_equal(m[3], -65536);
            assert_int_equal(m[4], 0);
        }
        memset(&mx, 0, sizeof mx);
        mx.matrix = cases[k].has ? m : NULL;
        assert_int_equal(ft_test_write_mp4(mp4, frames, 3, 10), 0);
        assert_int_equal(ft_test_remux(mp4, rot, "mp4", &mx), 0);
        assert_int_equal(ft_video_open(rot, FT_VIDEO_FILE, 25.0, &r), FT_OK);
        while (ft_video_read(r, &f, &t) == FT_OK && f) {
            double psnr_up = ft_test_psnr(f, u);
            printf("case %c: frame %d %d x %d, %.1f dB against the upright picture\n",
                   cases[k].how, n, f->width, f->height, psnr_up);
            /* upright: its size and its pixels (H.264 keeps flat colours
             * within a few levels; a frame left turned or mirrored is
             * another picture, under 12 dB) */
            assert_int_equal(f->width, 64);
            assert_int_equal(f->height, 48);
            assert_true(psnr_up > 22.0);
            n++;
        }
        assert_true(n >= 1);
        ft_video_close(r);
        ft_image_destroy(s);
        /* the stored picture itself is not upright (but for '0') */
        if (cases[k].how == 'm' || cases[k].how == 'u') {
            ft_image *again = stored(u, cases[k].how);
            assert_true(ft_test_psnr(again, u) < 12.0);
            ft_image_destroy(again);
        }
    }
    ft_image_destroy(u);
}

/* ------------------------------------------------------------------ */
/* Files cut short                                                      */
/* ------------------------------------------------------------------ */

/* A textured clip whose every frame moves (each packet holds data). */
static void textured_clip(const char *path, int n)
{
    ft_image *frames[40];
    int i, x, y;
    assert_true(n <= 40);
    for (i = 0; i < n; i++) {
        assert_int_equal(ft_image_create(160, 120, 3, &frames[i]), FT_OK);
        for (y = 0; y < 120; y++)
            for (x = 0; x < 160; x++) {
                uint8_t *p = frames[i]->data + (size_t)y * frames[i]->stride + (size_t)x * 3;
                unsigned v = (unsigned)((x + 3 * i) * 7 ^ (y * 13)) * 2654435761u;
                p[0] = (uint8_t)(v >> 24);
                p[1] = (uint8_t)(v >> 16);
                p[2] = (uint8_t)((x + y + 5 * i) * 3);
            }
    }
    assert_int_equal(ft_test_write_mp4(path, frames, n, 25), 0);
    for (i = 0; i < n; i++)
        ft_image_destroy(frames[i]);
}

/* Frames read to the end (-1 - the status on an error). */
static int read_all(const char *path, double *last)
{
    ft_video_reader *r = NULL;
    const ft_image *f;
    double t, prev = -1.0;
    int n = 0;
    ft_status st;
    assert_int_equal(ft_video_open(path, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while ((st = ft_video_read(r, &f, &t)) == FT_OK && f) {
        assert_true(t > prev);
        prev = t;
        n++;
    }
    ft_video_close(r);
    if (last)
        *last = prev;
    return st == FT_OK ? n : -1 - (int)st;
}

static void test_truncated(void **state)
{
    char clip[600], cut[600];
    int64_t pos[64];
    int size[64], np, k, n;
    double last;
    FILE *f;
    (void)state;
    snprintf(clip, sizeof clip, "%s/whole.mp4", ft_test_tmpdir());
    snprintf(cut, sizeof cut, "%s/cut.mp4", ft_test_tmpdir());
    textured_clip(clip, 30);
    np = ft_test_packet_spans(clip, pos, size, 64);
    assert_int_equal(np, 30);
    assert_int_equal(read_all(clip, NULL), 30);
    /* cut in the middle of packet 20 (file order: decoding order): the
     * 20 whole packets before it are 20 frames */
    k = 20;
    assert_true(pos[k] > 0 && size[k] > 8);
    assert_int_equal(ft_test_copy_prefix(clip, cut, (long)(pos[k] + size[k] / 2)), 0);
    n = read_all(cut, &last);
    printf("cut in packet %d of %d: %d frames, the last at %.3f s\n", k, np, n, last);
    assert_true(n >= k && n <= k + 1);
    assert_true(last >= (k - 1) / 25.0 - 1e-6);
    /* cut just after a whole packet: the same, no error either */
    assert_int_equal(ft_test_copy_prefix(clip, cut, (long)(pos[k] + size[k])), 0);
    n = read_all(cut, NULL);
    assert_true(n >= k + 1 && n <= k + 2);
    /* cut inside the first packet: nothing decodes, the file is corrupt */
    assert_int_equal(ft_test_copy_prefix(clip, cut, (long)(pos[0] + size[0] / 2)), 0);
    assert_int_equal(read_all(cut, NULL), -1 - (int)FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "cannot decode the video"));
    /* damage with more video after it stays an error: packet 20's first
     * NAL length made larger than the packet */
    assert_int_equal(ft_test_copy_prefix(clip, cut, 1L << 30), 0);
    f = fopen(cut, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, (long)pos[k], SEEK_SET), 0);
    assert_int_equal(fwrite("\x7f\xff\xff\xff", 1, 4, f), 4);
    fclose(f);
    assert_int_equal(read_all(cut, NULL), -1 - (int)FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "cannot decode the video"));
    remove(clip);
    remove(cut);
}

/* Two MPEG-TS recordings joined end to end (cat a.ts b.ts): the second
 * one's timestamps start over. Its frames go on at the clip's own pace
 * after the first's (they were read half a frame apart: played twice as
 * fast). */
static void append_file(FILE *out, const char *path)
{
    char buf[4096];
    size_t n;
    FILE *in = fopen(path, "rb");
    assert_non_null(in);
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
        assert_int_equal(fwrite(buf, 1, n, out), n);
    fclose(in);
}

static void test_joined_segments(void **state)
{
    static const ft_test_mux plain = {0};
    char clip[600], seg[600], joined[600];
    ft_video_reader *r = NULL;
    const ft_image *f;
    double t, prev = -1.0;
    int n = 0;
    FILE *out;
    (void)state;
    snprintf(clip, sizeof clip, "%s/seg.mp4", ft_test_tmpdir());
    snprintf(seg, sizeof seg, "%s/seg.ts", ft_test_tmpdir());
    snprintf(joined, sizeof joined, "%s/joined.ts", ft_test_tmpdir());
    textured_clip(clip, 12);
    assert_int_equal(ft_test_remux(clip, seg, "mpegts", &plain), 0);
    out = fopen(joined, "wb");
    assert_non_null(out);
    append_file(out, seg);
    append_file(out, seg);
    fclose(out);
    assert_int_equal(ft_video_open(joined, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while (ft_video_read(r, &f, &t) == FT_OK && f) {
        if (n > 0 && fabs(t - prev - 0.04) > 0.002)
            printf("frame %d at %.3f s, the one before at %.3f s\n", n, t, prev);
        if (n > 0)
            assert_float_equal(t - prev, 0.04, 0.002);
        prev = t;
        n++;
    }
    ft_video_close(r);
    assert_int_equal(n, 24);
    assert_float_equal(prev, 23 * 0.04, 0.002);
    remove(clip);
    remove(seg);
    remove(joined);
}

/* ------------------------------------------------------------------ */
/* A frame too large for the memory                                     */
/* ------------------------------------------------------------------ */

/* One 16000 x 16000 black-and-white PNG frame in Matroska (a few KB; as
 * RGB 768 MB). */
static void huge_frame_clip(const char *path)
{
    const AVCodec *codec = avcodec_find_encoder(AV_CODEC_ID_PNG);
    AVCodecContext *cc;
    AVFormatContext *oc = NULL;
    AVStream *st;
    AVFrame *fr = av_frame_alloc();
    AVPacket *p = av_packet_alloc();
    int y;
    assert_non_null(codec);
    cc = avcodec_alloc_context3(codec);
    assert_non_null(cc);
    cc->width = cc->height = 16000;
    cc->pix_fmt = AV_PIX_FMT_MONOBLACK;
    cc->time_base = (AVRational){1, 25};
    assert_true(avcodec_open2(cc, codec, NULL) >= 0);
    fr->format = cc->pix_fmt;
    fr->width = fr->height = 16000;
    assert_true(av_frame_get_buffer(fr, 0) >= 0);
    for (y = 0; y < 16000; y++)
        memset(fr->data[0] + (size_t)y * (size_t)fr->linesize[0], y & 64 ? 0xff : 0,
               16000 / 8);
    fr->pts = 0;
    assert_true(avformat_alloc_output_context2(&oc, NULL, "matroska", path) >= 0);
    st = avformat_new_stream(oc, NULL);
    assert_non_null(st);
    assert_true(avcodec_parameters_from_context(st->codecpar, cc) >= 0);
    st->time_base = cc->time_base;
    assert_true(avio_open(&oc->pb, path, AVIO_FLAG_WRITE) >= 0);
    assert_true(avformat_write_header(oc, NULL) >= 0);
    assert_true(avcodec_send_frame(cc, fr) >= 0);
    assert_true(avcodec_send_frame(cc, NULL) >= 0);
    while (avcodec_receive_packet(cc, p) >= 0) {
        av_packet_rescale_ts(p, cc->time_base, st->time_base);
        p->stream_index = st->index;
        assert_true(av_interleaved_write_frame(oc, p) >= 0);
    }
    assert_true(av_write_trailer(oc) >= 0);
    avio_closep(&oc->pb);
    avformat_free_context(oc);
    av_packet_free(&p);
    av_frame_free(&fr);
    avcodec_free_context(&cc);
}

static long vm_bytes(void)
{
    long pages = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f)
        return -1;
    if (fscanf(f, "%ld", &pages) != 1)
        pages = -1;
    fclose(f);
    return pages < 0 ? -1 : pages * sysconf(_SC_PAGESIZE);
}

static void test_huge_frame_nomem(void **state)
{
    char clip[600];
    pid_t pid;
    int status;
    (void)state;
#if defined(__SANITIZE_ADDRESS__)
    printf("SKIP (test_huge_frame_nomem): the address sanitizer reserves the address space\n");
    skip();
#endif
    snprintf(clip, sizeof clip, "%s/huge.mkv", ft_test_tmpdir());
    huge_frame_clip(clip);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        /* the child: the reader open (the module loaded), then 400 MB more
         * address space than it holds: the 768 MB frame cannot be had */
        ft_video_reader *r = NULL;
        const ft_image *f = NULL;
        double t;
        struct rlimit rl;
        ft_status st;
        long vm;
        if (ft_video_open(clip, FT_VIDEO_FILE, 25.0, &r) != FT_OK)
            _exit(10);
        vm = vm_bytes();
        if (vm < 0)
            _exit(11);
        rl.rlim_cur = rl.rlim_max = (rlim_t)vm + ((rlim_t)400 << 20);
        if (setrlimit(RLIMIT_AS, &rl) != 0)
            _exit(12);
        st = ft_video_read(r, &f, &t);
        printf("huge frame: status %d, '%s'\n", (int)st, ft_last_error());
        fflush(stdout);
        if (st != FT_ERR_NOMEM)
            _exit(13);
        if (!strstr(ft_last_error(), "out of memory for a 16000 x 16000 frame"))
            _exit(14);
        ft_video_close(r);
        _exit(0);
    }
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    remove(clip);
}

/* ------------------------------------------------------------------ */
/* The audio track on the video's timeline                              */
/* ------------------------------------------------------------------ */

#define RATE 16000

/* 1 s of sound: silence, then from 0.3 s a 440 Hz tone at half scale. */
static int16_t *marker_sound(size_t *n)
{
    size_t i;
    int16_t *s = calloc(RATE, sizeof *s);
    assert_non_null(s);
    for (i = (size_t)(0.3 * RATE); i < RATE; i++)
        s[i] = (int16_t)lrint(16384.0 * sin(2 * M_PI * 440.0 * (double)i / RATE));
    *n = RATE;
    return s;
}

/* A 1.2 s clip (10 fps, 64 x 48) to carry the sound. */
static void carrier_clip(const char *path, int nframes)
{
    ft_image *u = upright(), *frames[64];
    int i;
    assert_true(nframes <= 64);
    for (i = 0; i < nframes; i++)
        frames[i] = u;
    assert_int_equal(ft_test_write_mp4(path, frames, nframes, 10), 0);
    ft_image_destroy(u);
}

/* The first sample louder than 0.05, in seconds (-1: none). */
static double onset(const ft_audio *a, double from)
{
    size_t i;
    for (i = (size_t)(from * a->sample_rate); i < a->frames; i++)
        if (fabsf(a->samples[i * (size_t)a->channels]) > 0.05f)
            return (double)i / a->sample_rate;
    return -1.0;
}

/* a's samples from t0 to t1 s against src's from t0 - shift: the largest
 * difference. */
static double max_diff(const ft_audio *a, const int16_t *src, size_t n, double shift, double t0,
                       double t1)
{
    size_t i;
    double worst = 0.0;
    for (i = (size_t)(t0 * RATE); i < (size_t)(t1 * RATE) && i < a->frames; i++) {
        long j = (long)i - lround(shift * RATE);
        double want = j >= 0 && (size_t)j < n ? src[j] / 32768.0 : 0.0;
        worst = fmax(worst, fabs(a->samples[i] - want));
    }
    return worst;
}

static void test_audio_timeline(void **state)
{
    char clip[600], mux[600];
    size_t n;
    int16_t *pcm = marker_sound(&n);
    ft_test_mux mx;
    ft_audio a;
    const char *fmts[2] = {"matroska", "mov"};
    int k;
    (void)state;
    snprintf(clip, sizeof clip, "%s/carrier.mp4", ft_test_tmpdir());
    carrier_clip(clip, 12);
    for (k = 0; k < 2; k++) {
        double on;
        snprintf(mux, sizeof mux, "%s/late_audio.%s", ft_test_tmpdir(), k ? "mov" : "mkv");
        /* the sound starts 1 s after the first frame: 1 s of silence
         * before it, every sample at its time */
        memset(&mx, 0, sizeof mx);
        mx.pcm = pcm;
        mx.n = n;
        mx.rate = RATE;
        mx.audio_start = 1.0;
        assert_int_equal(ft_test_remux(clip, mux, fmts[k], &mx), 0);
        assert_int_equal(ft_av_read_audio(mux, &a), FT_OK);
        assert_int_equal(a.sample_rate, RATE);
        assert_int_equal(a.channels, 1);
        on = onset(&a, 0.0);
        printf("%s, audio 1 s late: %zu frames, the tone from %.4f s\n", fmts[k], a.frames, on);
        assert_float_equal(on, 1.3, 0.001);
        assert_true(max_diff(&a, pcm, n, 1.0, 0.0, 2.0) < 1e-3);
        assert_int_equal(a.frames, 2 * RATE);
        ft_audio_free(&a);
        /* the video starts 0.2 s after the sound: its first 0.2 s are
         * dropped */
        mx.audio_start = 0.0;
        mx.video_start = 0.2;
        assert_int_equal(ft_test_remux(clip, mux, fmts[k], &mx), 0);
        assert_int_equal(ft_av_read_audio(mux, &a), FT_OK);
        on = onset(&a, 0.0);
        printf("%s, video 0.2 s late: %zu frames, the tone from %.4f s\n", fmts[k], a.frames, on);
        assert_float_equal(on, 0.1, 0.001);
        assert_true(max_diff(&a, pcm, n, -0.2, 0.0, 0.8) < 1e-3);
        assert_int_equal(a.frames, (size_t)(0.8 * RATE));
        ft_audio_free(&a);
    }
    /* a hole in the timestamps (Matroska keeps them): packets from
     * 0.512 s to 0.768 s left out; silence there, the rest at its time */
    snprintf(mux, sizeof mux, "%s/hole.mkv", ft_test_tmpdir());
    memset(&mx, 0, sizeof mx);
    mx.pcm = pcm;
    mx.n = n;
    mx.rate = RATE;
    mx.gap_at = 0.5;
    mx.gap_len = 0.25;
    assert_int_equal(ft_test_remux(clip, mux, "matroska", &mx), 0);
    assert_int_equal(ft_av_read_audio(mux, &a), FT_OK);
    assert_int_equal(a.frames, RATE);
    assert_true(max_diff(&a, pcm, n, 0.0, 0.0, 0.512) < 1e-3);
    assert_true(onset(&a, 0.512) > 0.7679 && onset(&a, 0.512) < 0.7681);
    assert_true(max_diff(&a, pcm, n, 0.0, 0.768, 1.0) < 1e-3);
    ft_audio_free(&a);
    remove(clip);
    remove(mux);
    free(pcm);
}

/* A file with sound cut short in its last audio packet (AAC, the library's
 * writer): the sound up to there, no error. */
static void test_audio_cut_short(void **state)
{
    char clip[600], cut[600];
    ft_image *u = upright();
    ft_anim_writer *w = NULL;
    ft_anim_opts ao;
    float *s = calloc(RATE * 2, sizeof *s);
    int64_t pos[256];
    int size[256], np, i, last = -1;
    ft_audio a;
    (void)state;
    assert_non_null(s);
    for (i = 0; i < RATE * 2; i++)
        s[i] = (float)(0.5 * sin(2 * M_PI * 440.0 * i / RATE));
    snprintf(clip, sizeof clip, "%s/with_sound.mp4", ft_test_tmpdir());
    snprintf(cut, sizeof cut, "%s/with_sound_cut.mp4", ft_test_tmpdir());
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_MP4;
    assert_int_equal(ft_anim_writer_create(64, 48, &ao, &w), FT_OK);
    assert_int_equal(ft_anim_writer_set_audio(w, s, RATE * 2, 1, RATE), FT_OK);
    for (i = 0; i < 20; i++)
        assert_int_equal(ft_anim_writer_add(w, u, i * 100), FT_OK);
    assert_int_equal(ft_anim_writer_finish(w, clip, 2000), FT_OK);
    ft_anim_writer_destroy(w);
    ft_image_destroy(u);
    free(s);
    /* the audio packet furthest into the file (of those that hold sound:
     * the encoder's last ones are a few bytes) */
    {
        AVFormatContext *fc = NULL;
        AVPacket *p = av_packet_alloc();
        np = 0;
        assert_true(avformat_open_input(&fc, clip, NULL, NULL) >= 0);
        assert_true(avformat_find_stream_info(fc, NULL) >= 0);
        while (av_read_frame(fc, p) >= 0 && np < 256) {
            if (fc->streams[p->stream_index]->codecpar->codec_type == AVMEDIA_TYPE_AUDIO &&
                p->size > 64 && (last < 0 || p->pos > pos[last])) {
                pos[np] = p->pos;
                size[np] = p->size;
                last = np++;
            }
            av_packet_unref(p);
        }
        av_packet_free(&p);
        avformat_close_input(&fc);
    }
    assert_true(last >= 0);
    assert_int_equal(ft_test_copy_prefix(clip, cut, (long)(pos[last] + size[last] / 2)), 0);
    assert_int_equal(ft_av_read_audio(clip, &a), FT_OK);
    printf("whole: %zu frames", a.frames);
    assert_true(a.frames >= (size_t)(1.9 * RATE));
    ft_audio_free(&a);
    assert_int_equal(ft_av_read_audio(cut, &a), FT_OK);
    printf(", cut short: %zu frames\n", a.frames);
    assert_true(a.frames > (size_t)RATE / 2);
    ft_audio_free(&a);
    remove(clip);
    remove(cut);
}

/* An audio track far longer than its video (and than the 600 s cap). */
static void test_audio_max(void **state)
{
    char clip[600], mux[600];
    size_t n = (size_t)700 * 8000, i;
    int16_t *pcm = ft_test_tone16(n, 8000.0, 300.0, 8000);
    ft_test_mux mx;
    ft_audio a;
    (void)state;
    snprintf(clip, sizeof clip, "%s/carrier.mp4", ft_test_tmpdir());
    snprintf(mux, sizeof mux, "%s/long_audio.mkv", ft_test_tmpdir());
    carrier_clip(clip, 12);
    memset(&mx, 0, sizeof mx);
    mx.pcm = pcm;
    mx.n = n;
    mx.rate = 8000;
    assert_int_equal(ft_test_remux(clip, mux, "matroska", &mx), 0);
    /* all of it: too long */
    assert_int_equal(ft_av_read_audio(mux, &a), FT_ERR_TOO_LARGE);
    assert_non_null(strstr(ft_last_error(), "longer than 600 s"));
    assert_null(a.samples);
    /* the part under the video (1.2 s and a margin) */
    assert_int_equal(ft_av_read_audio_max(mux, 2.2, &a), FT_OK);
    assert_int_equal(a.sample_rate, 8000);
    assert_int_equal(a.frames, 17600);
    for (i = 0; i < a.frames; i++)
        assert_true(fabs(a.samples[i] - pcm[i] / 32768.0) < 1e-4);
    ft_audio_free(&a);
    /* a maximum over 600 s is 600 s */
    assert_int_equal(ft_av_read_audio_max(mux, 1e9, &a), FT_OK);
    assert_int_equal(a.frames, (size_t)600 * 8000);
    ft_audio_free(&a);
    assert_int_equal(ft_av_read_audio_max(mux, -1.0, &a), FT_ERR_INVALID_ARG);
    remove(clip);
    remove(mux);
    free(pcm);
}

/* ------------------------------------------------------------------ */
/* Sample rates                                                         */
/* ------------------------------------------------------------------ */

/* A 16-bit mono WAV of f(t) for secs at rate. */
static void write_wav16(const char *path, int rate, double secs, double (*f)(double))
{
    FILE *fp = fopen(path, "wb");
    size_t n = (size_t)(secs * rate), i;
    uint32_t data = (uint32_t)(n * 2), v32;
    uint16_t v16;
    assert_non_null(fp);
#define PUT32(x) (v32 = (uint32_t)(x), fwrite(&v32, 4, 1, fp))
#define PUT16(x) (v16 = (uint16_t)(x), fwrite(&v16, 2, 1, fp))
    fwrite("RIFF", 1, 4, fp);
    PUT32(36 + data);
    fwrite("WAVEfmt ", 1, 8, fp);
    PUT32(16);
    PUT16(1);
    PUT16(1);
    PUT32(rate);
    PUT32(rate * 2);
    PUT16(2);
    PUT16(16);
    fwrite("data", 1, 4, fp);
    PUT32(data);
    for (i = 0; i < n; i++)
        PUT16((int16_t)lrint(32767.0 * f((double)i / rate)));
#undef PUT32
#undef PUT16
    fclose(fp);
}

static double tone500(double t)
{
    return 0.5 * sin(2 * M_PI * 500.0 * t);
}

static double tone1k(double t)
{
    return 0.5 * sin(2 * M_PI * 1000.0 * t);
}

/* 1 kHz and, above what 48 kHz holds, 150 kHz (which a rate going down
 * without a filter folds back to 6 kHz) */
static double tone1k_150k(double t)
{
    return 0.5 * sin(2 * M_PI * 1000.0 * t) + 0.3 * sin(2 * M_PI * 150000.0 * t);
}

/* RMS of a's samples (first channel) minus f, over the middle 80 %. */
static double rms_error(const ft_audio *a, double (*f)(double))
{
    size_t i, i0 = a->frames / 10, i1 = a->frames - a->frames / 10;
    double e = 0.0;
    for (i = i0; i < i1; i++) {
        double d = a->samples[i * (size_t)a->channels] - f((double)i / a->sample_rate);
        e += d * d;
    }
    return sqrt(e / (double)(i1 - i0));
}

/* 1 s at `from` Hz read through FFmpeg: resampled to `to` Hz, within 0.01
 * RMS of f, and what the lip-sync takes. a: free with ft_audio_free. */
static void read_resampled(const char *path, int from, int to, double (*f)(double),
                           ft_audio *a)
{
    ft_lipsync *ls = NULL;
    double e;
    assert_int_equal(ft_av_read_audio(path, a), FT_OK);
    e = rms_error(a, f);
    printf("ft_av_read_audio: %d Hz -> %d Hz, %zu frames, error %.5f\n", from, a->sample_rate,
           a->frames, e);
    assert_int_equal(a->sample_rate, to);
    assert_true(a->frames >= (size_t)to - 10 && a->frames <= (size_t)to + 10);
    assert_true(e < 0.01);
    assert_int_equal(ft_lipsync_create(a->sample_rate, 25.0f, NULL, &ls), FT_OK);
    ft_lipsync_destroy(ls);
}

static void test_audio_rates(void **state)
{
    char low[600], high[600];
    ft_audio a;
    (void)state;
    snprintf(low, sizeof low, "%s/4k.wav", ft_test_tmpdir());
    snprintf(high, sizeof high, "%s/384k.wav", ft_test_tmpdir());
    write_wav16(low, 4000, 1.0, tone500);
    write_wav16(high, 384000, 1.0, tone1k_150k);
    /* libsndfile's loader refuses the rates, saying so; FFmpeg's resamples
     * them (libswresample), and `animate --audio` falls back to it */
    assert_int_equal(ft_audio_load(low, &a), FT_ERR_UNSUPPORTED);
    assert_string_equal(ft_last_error(), "sampled at 4000 Hz: 8000..192000 Hz are read here");
    assert_int_equal(ft_audio_load(high, &a), FT_ERR_UNSUPPORTED);
    assert_non_null(strstr(ft_last_error(), "384000 Hz"));
    {
        ft_anim_writer *w = NULL;
        ft_anim_opts ao;
        read_resampled(low, 4000, 8000, tone500, &a);
        /* what an MP4's audio takes */
        ft_anim_opts_init(&ao);
        ao.format = FT_ANIM_MP4;
        assert_int_equal(ft_anim_writer_create(64, 48, &ao, &w), FT_OK);
        assert_int_equal(ft_anim_writer_set_audio(w, a.samples, a.frames, a.channels,
                                                  a.sample_rate),
                         FT_OK);
        ft_anim_writer_destroy(w);
        ft_audio_free(&a);
        /* the 150 kHz tone is filtered out, not folded to 6 kHz (an error of
         * 0.21 RMS) */
        read_resampled(high, 384000, 48000, tone1k, &a);
        ft_audio_free(&a);
    }
    remove(low);
    remove(high);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_display_matrix),
        cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_joined_segments),
        cmocka_unit_test(test_huge_frame_nomem),
        cmocka_unit_test(test_audio_timeline),
        cmocka_unit_test(test_audio_cut_short),
        cmocka_unit_test(test_audio_max),
        cmocka_unit_test(test_audio_rates),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
