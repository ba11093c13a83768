/* The video module's readers (av/av_decode.h) on driver files made here
 * (tests/ft_test_avmux.h: the library's own MP4 writer, then libavformat):
 * a display matrix turns the frames upright, a file cut short keeps its
 * frames, a huge frame's memory is "out of memory". */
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
            const uint8_t *c = col[low * 2 + right];
            if (x >= 4 && x < 12 && y >= 4 && y < 12)
                c = (const uint8_t[3]){10, 10, 10};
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_display_matrix),
        cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_huge_frame_nomem),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
