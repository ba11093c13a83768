/* Streaming animation writers (ft_anim_writer_start / _close): frames reach
 * the temporary file while the clip is still being added, the result
 * decodes to the frames given, a short GIF is byte-identical to finish(),
 * and a writer destroyed before close leaves nothing. */
#define _GNU_SOURCE
#include "ft_test.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <gif_lib.h>
#include <libavformat/avformat.h>
#include <webp/demux.h>

#include "encode/encode_internal.h" /* ft__webp_chunk_frames */

#define SW 512
#define SH 512

/* The whole canvas changes every frame (a gradient that slides), so a
 * GIF stores full-canvas rectangles: 48 MB are reached after ~37 frames. */
static ft_image *slide(int w, int h, int i)
{
    ft_image *im = NULL;
    int x, y;
    assert_int_equal(ft_image_create(w, h, 3, &im), FT_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            p[0] = (uint8_t)((x + 3 * i) * 255 / (w + 300));
            p[1] = (uint8_t)((y + 2 * i) * 255 / (h + 200));
            p[2] = (uint8_t)(((x / 32 + y / 32 + i / 8) & 1) ? 200 : 60);
        }
    return im;
}

/* slide() with noise: video encoders cannot squeeze it below their
 * buffers, so bytes reach the file while frames come. */
static ft_image *noisy(int w, int h, int i)
{
    ft_image *im = slide(w, h, i);
    uint32_t r = 2463534242u + (uint32_t)i * 7919u;
    size_t k, n = (size_t)w * h * 3;
    for (k = 0; k < n; k++) {
        r ^= r << 13;
        r ^= r >> 17;
        r ^= r << 5;
        im->data[k] = (uint8_t)(im->data[k] / 2 + (r & 127));
    }
    return im;
}

/* Size of the newest ".facetoon-" entry's data in the test folder (a file,
 * or the count of files in a folder), -1 when none. */
static long temp_bytes(void)
{
    DIR *d = opendir(ft_test_tmpdir());
    struct dirent *e;
    long best = -1;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL) {
        char p[1024];
        struct stat sb;
        if (!strstr(e->d_name, ".facetoon-"))
            continue;
        snprintf(p, sizeof p, "%s/%s", ft_test_tmpdir(), e->d_name);
        if (stat(p, &sb) != 0)
            continue;
        if (S_ISDIR(sb.st_mode)) {
            DIR *sd = opendir(p);
            struct dirent *f;
            long n = 0;
            while (sd && (f = readdir(sd)) != NULL)
                n += f->d_name[0] != '.';
            if (sd)
                closedir(sd);
            best = n;
        } else {
            best = (long)sb.st_size;
        }
    }
    closedir(d);
    return best;
}

static ft_anim_writer *start(ft_anim_format f, const char *path, int w, int h)
{
    ft_anim_opts o;
    ft_anim_writer *wr = NULL;
    ft_anim_opts_init(&o);
    o.format = f;
    o.threads = 2;
    assert_int_equal(ft_anim_writer_create(w, h, &o, &wr), FT_OK);
    assert_int_equal(ft_anim_writer_start(wr, path), FT_OK);
    return wr;
}

/* Frames are in the file before close (the old writers held everything in
 * memory until finish, so this fails for them). */
static void streams(ft_anim_format f, const char *name, int nf, int w, int h,
                    int step)
{
    char path[600];
    ft_anim_writer *wr;
    int i;
    long mid;
    struct stat sb;
    snprintf(path, sizeof path, "%s/%s", ft_test_tmpdir(), name);
    wr = start(f, path, w, h);
    for (i = 0; i < nf; i++) {
        ft_image *fr = noisy(w, h, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * step), FT_OK);
        ft_image_destroy(fr);
    }
    mid = temp_bytes();
    printf("# %s: %ld %s in the temporary before close\n", name, mid,
           f == FT_ANIM_PNG_FRAMES ? "frames" : "bytes");
    assert_true(mid > (f == FT_ANIM_PNG_FRAMES ? nf / 2 : 40000));
    assert_int_not_equal(stat(path, &sb), 0); /* nothing at the name yet */
    assert_int_equal(ft_anim_writer_close(wr, nf * step), FT_OK);
    ft_anim_writer_destroy(wr);
    assert_int_equal(stat(path, &sb), 0);
    assert_int_equal(temp_bytes(), -1);
}

static void test_streaming_formats(void **state)
{
    (void)state;
    streams(FT_ANIM_PNG_FRAMES, "frames", 20, 64, 48, 40);
    streams(FT_ANIM_MP4, "s.mp4", 60, 320, 240, 40);
    /* the WebM muxer writes a cluster every 5 s: 60 frames over 12 s */
    streams(FT_ANIM_WEBM, "s.webm", 60, 320, 240, 200);
}

/* Past 48 MB of held frames the GIF fixes its palette and writes on. */
static void test_streaming_gif_long(void **state)
{
    char path[600];
    ft_anim_writer *wr;
    int i, err = 0, nf = 56;
    long mid = 0;
    GifFileType *g;
    (void)state;
    snprintf(path, sizeof path, "%s/long.gif", ft_test_tmpdir());
    wr = start(FT_ANIM_GIF, path, SW, SH);
    for (i = 0; i < 4; i++) { /* palette samples over the clip */
        ft_image *fr = slide(SW, SH, i * nf / 4);
        assert_int_equal(ft_anim_writer_add_sample(wr, fr), FT_OK);
        ft_image_destroy(fr);
    }
    for (i = 0; i < nf; i++) {
        ft_image *fr = slide(SW, SH, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * 40), FT_OK);
        ft_image_destroy(fr);
        if (i == nf - 2)
            mid = temp_bytes();
    }
    printf("# long.gif: %ld bytes written before close\n", mid);
    assert_true(mid > 100000);
    assert_int_equal(ft_anim_writer_close(wr, nf * 40), FT_OK);
    ft_anim_writer_destroy(wr);
    /* decodes to the frames given */
    g = DGifOpenFileName(path, &err);
    assert_non_null(g);
    assert_int_equal(DGifSlurp(g), GIF_OK);
    assert_int_equal(g->ImageCount, nf);
    {
        ft_image *canvas = NULL;
        int k, x, y;
        double worst = 1e9;
        assert_int_equal(ft_image_create(SW, SH, 3, &canvas), FT_OK);
        for (k = 0; k < g->ImageCount; k++) {
            SavedImage *si = &g->SavedImages[k];
            GraphicsControlBlock gcb;
            ColorMapObject *cm = si->ImageDesc.ColorMap ? si->ImageDesc.ColorMap
                                                        : g->SColorMap;
            ft_image *ref;
            double p;
            assert_int_equal(DGifSavedExtensionToGCB(g, k, &gcb), GIF_OK);
            assert_int_equal(gcb.DelayTime, 4);
            for (y = 0; y < si->ImageDesc.Height; y++)
                for (x = 0; x < si->ImageDesc.Width; x++) {
                    int c = si->RasterBits[y * si->ImageDesc.Width + x];
                    uint8_t *q;
                    if (c == gcb.TransparentColor)
                        continue;
                    q = ft_image_px(canvas, si->ImageDesc.Left + x,
                                    si->ImageDesc.Top + y);
                    q[0] = cm->Colors[c].Red;
                    q[1] = cm->Colors[c].Green;
                    q[2] = cm->Colors[c].Blue;
                }
            ref = slide(SW, SH, k);
            p = ft_test_psnr(ref, canvas);
            ft_image_destroy(ref);
            if (p < worst)
                worst = p;
        }
        printf("# long.gif: worst frame PSNR %.1f dB\n", worst);
        assert_true(worst > 30.0);
        ft_image_destroy(canvas);
    }
    DGifCloseFile(g, &err);
    assert_int_equal(temp_bytes(), -1);
}

static long file_size(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 ? (long)sb.st_size : -1;
}

/* A short GIF streams to the same bytes finish() writes. */
static void test_short_gif_same_as_finish(void **state)
{
    char a[600], b[600];
    ft_anim_opts o;
    ft_anim_writer *wr = NULL;
    uint8_t *ba, *bb;
    size_t la, lb;
    int i;
    (void)state;
    snprintf(a, sizeof a, "%s/fin.gif", ft_test_tmpdir());
    snprintf(b, sizeof b, "%s/str.gif", ft_test_tmpdir());
    ft_anim_opts_init(&o);
    o.format = FT_ANIM_GIF;
    o.threads = 2;
    assert_int_equal(ft_anim_writer_create(96, 64, &o, &wr), FT_OK);
    for (i = 0; i < 10; i++) {
        ft_image *fr = slide(96, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * 40), FT_OK);
        ft_image_destroy(fr);
    }
    assert_int_equal(ft_anim_writer_finish(wr, a, 400), FT_OK);
    ft_anim_writer_destroy(wr);
    wr = start(FT_ANIM_GIF, b, 96, 64);
    for (i = 0; i < 10; i++) {
        ft_image *fr = slide(96, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * 40), FT_OK);
        ft_image_destroy(fr);
    }
    assert_int_equal(ft_anim_writer_close(wr, 400), FT_OK);
    ft_anim_writer_destroy(wr);
    assert_int_equal(ft_read_file(a, 1 << 24, &ba, &la), FT_OK);
    assert_int_equal(ft_read_file(b, 1 << 24, &bb, &lb), FT_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(ba, bb, la);
    free(ba);
    free(bb);
    assert_true(file_size(a) > 0);
}

static void test_destroy_without_close(void **state)
{
    char p[600];
    ft_anim_writer *wr;
    ft_image *fr;
    (void)state;
    snprintf(p, sizeof p, "%s/dropped.mp4", ft_test_tmpdir());
    wr = start(FT_ANIM_MP4, p, 64, 64);
    fr = slide(64, 64, 0);
    assert_int_equal(ft_anim_writer_add(wr, fr, 0), FT_OK);
    ft_image_destroy(fr);
    assert_true(temp_bytes() >= 0);
    ft_anim_writer_destroy(wr);
    assert_int_equal(temp_bytes(), -1);
    assert_int_equal(file_size(p), -1);
}

/* A streamed MP4 with audio given before the first frame keeps its track;
 * audio after frames were streamed is refused. */
static void test_streaming_with_audio(void **state)
{
    char p[600];
    ft_anim_writer *wr;
    float pcm[16000];
    AVFormatContext *fc = NULL;
    int i;
    (void)state;
    for (i = 0; i < 16000; i++)
        pcm[i] = 0.2f * (float)sin(i * 0.05);
    snprintf(p, sizeof p, "%s/audio.mp4", ft_test_tmpdir());
    wr = start(FT_ANIM_MP4, p, 64, 64);
    assert_int_equal(ft_anim_writer_set_audio(wr, pcm, 16000, 1, 16000), FT_OK);
    for (i = 0; i < 25; i++) {
        ft_image *fr = slide(64, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * 40), FT_OK);
        ft_image_destroy(fr);
    }
    assert_int_equal(ft_anim_writer_close(wr, 1000), FT_OK);
    ft_anim_writer_destroy(wr);
    assert_int_equal(avformat_open_input(&fc, p, NULL, NULL), 0);
    assert_true(avformat_find_stream_info(fc, NULL) >= 0);
    assert_int_equal(fc->nb_streams, 2);
    avformat_close_input(&fc);
    wr = start(FT_ANIM_MP4, p, 64, 64);
    for (i = 0; i < 40; i++) {
        ft_image *fr = noisy(64, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * 40), FT_OK);
        ft_image_destroy(fr);
    }
    assert_int_equal(ft_anim_writer_set_audio(wr, pcm, 16000, 1, 16000),
                     FT_ERR_INVALID_ARG);
    ft_anim_writer_destroy(wr);
}

static void test_start_misuse(void **state)
{
    char p[600];
    ft_anim_opts o;
    ft_anim_writer *wr = NULL;
    ft_image *fr = slide(32, 32, 0);
    (void)state;
    snprintf(p, sizeof p, "%s/m.gif", ft_test_tmpdir());
    ft_anim_opts_init(&o);
    o.format = FT_ANIM_PNG_FRAMES;
    assert_int_equal(ft_anim_writer_create(32, 32, &o, &wr), FT_OK);
    assert_int_equal(ft_anim_writer_start(wr, "-"), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "stdout"));
    ft_anim_writer_destroy(wr);
    o.format = FT_ANIM_GIF;
    assert_int_equal(ft_anim_writer_create(32, 32, &o, &wr), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, fr, 0), FT_OK);
    assert_int_equal(ft_anim_writer_start(wr, p), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_close(wr, 40), FT_ERR_INVALID_ARG);
    ft_anim_writer_destroy(wr);
    assert_int_equal(ft_anim_writer_create(32, 32, &o, &wr), FT_OK);
    assert_int_equal(ft_anim_writer_start(wr, "/nonexistent-dir/x.gif"), FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "No such file"));
    ft_anim_writer_destroy(wr);
    ft_image_destroy(fr);
}

/* Frame timestamps with uneven steps, so a wrong duration at a chunk
 * boundary shows. */
static int wts(int i)
{
    return i * 40 + (i % 3) * 7;
}

/* A moving opaque disc on a transparent canvas (alpha case: a chunk's
 * first frame is encoded as a rectangle over a transparent canvas). */
static ft_image *disc(int w, int h, int i)
{
    ft_image *im = NULL;
    int x, y, cx = 12 + 2 * i, cy = h / 2;
    assert_int_equal(ft_image_create(w, h, 4, &im), FT_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            int in = (x - cx) * (x - cx) + (y - cy) * (y - cy) < 100;
            p[0] = (uint8_t)(40 + x * 3);
            p[1] = (uint8_t)(200 - y * 2);
            p[2] = 90;
            p[3] = in ? 255 : 0;
        }
    return im;
}

/* Soft diagonal bands moving 5 px a frame: every frame differs clearly (a
 * lossy encoder would merge frames of slide() at this size). */
static ft_image *bands(int w, int h, int i)
{
    ft_image *im = NULL;
    int x, y;
    assert_int_equal(ft_image_create(w, h, 3, &im), FT_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            double v = sin((x + y + 5 * i) * (2 * M_PI / 48));
            p[0] = (uint8_t)(128 + 90 * v);
            p[1] = (uint8_t)(60 + y * 2);
            p[2] = (uint8_t)(128 - 60 * v);
        }
    return im;
}

static ft_image *make_frame(int alpha, int w, int h, int i)
{
    return alpha ? disc(w, h, i) : bands(w, h, i);
}

/* Decode path with WebPAnimDecoder: nf frames ending at wts(k + 1) (the
 * last at end), each close to the frame given (alpha exact-ish). */
static void check_webp(const char *path, int alpha, int w, int h, int nf,
                       int end)
{
    uint8_t *bytes;
    size_t len;
    WebPData data;
    WebPAnimDecoderOptions dopt;
    WebPAnimDecoder *dec;
    WebPAnimInfo info;
    int k = 0;
    double worst = 1e9;
    assert_int_equal(ft_read_file(path, 1 << 26, &bytes, &len), FT_OK);
    data.bytes = bytes;
    data.size = len;
    assert_int_equal(memcmp(bytes, "RIFF", 4), 0);
    assert_int_equal((size_t)(bytes[4] | bytes[5] << 8 | bytes[6] << 16 |
                              (size_t)bytes[7] << 24) + 8, len);
    assert_true(WebPAnimDecoderOptionsInit(&dopt));
    dopt.color_mode = MODE_RGBA;
    dec = WebPAnimDecoderNew(&data, &dopt);
    assert_non_null(dec);
    assert_true(WebPAnimDecoderGetInfo(dec, &info));
    assert_int_equal(info.frame_count, nf);
    assert_int_equal(info.canvas_width, w);
    assert_int_equal(info.canvas_height, h);
    while (WebPAnimDecoderHasMoreFrames(dec)) {
        uint8_t *px;
        int t, x, y, c, amax = 0;
        ft_image *ref = make_frame(alpha, w, h, k), *got = NULL;
        double p;
        assert_true(WebPAnimDecoderGetNext(dec, &px, &t));
        assert_int_equal(t, k + 1 < nf ? wts(k + 1) : end);
        assert_int_equal(ft_image_create(w, h, 3, &got), FT_OK);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                const uint8_t *q = px + ((size_t)y * w + x) * 4;
                uint8_t *r = ft_image_px(ref, x, y), *g = ft_image_px(got, x, y);
                int a = alpha ? r[3] : 255;
                int da = abs((int)q[3] - a);
                if (da > amax)
                    amax = da;
                for (c = 0; c < 3; c++)
                    g[c] = a ? q[c] : r[c]; /* colour counts where opaque */
            }
        assert_true(amax <= 8);
        if (alpha) { /* compare colours as RGB */
            ft_image *rgb = NULL;
            assert_int_equal(ft_image_create(w, h, 3, &rgb), FT_OK);
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++)
                    memcpy(ft_image_px(rgb, x, y), ft_image_px(ref, x, y), 3);
            p = ft_test_psnr(rgb, got);
            ft_image_destroy(rgb);
        } else {
            p = ft_test_psnr(ref, got);
        }
        if (p < worst)
            worst = p;
        ft_image_destroy(ref);
        ft_image_destroy(got);
        k++;
    }
    assert_int_equal(k, nf);
    printf("# %s: %d frames, worst PSNR %.1f dB\n", path, k, worst);
    assert_true(worst > 30.0);
    WebPAnimDecoderDelete(dec);
    free(bytes);
}

/* Count the ANMF chunks of a WebP file. */
static int anmf_count(const char *path)
{
    uint8_t *b;
    size_t len, off = 12;
    int n = 0;
    assert_int_equal(ft_read_file(path, 1 << 26, &b, &len), FT_OK);
    while (off + 8 <= len) {
        size_t sz = b[off + 4] | b[off + 5] << 8 | b[off + 6] << 16 |
                    (size_t)b[off + 7] << 24;
        n += memcmp(b + off, "ANMF", 4) == 0;
        off += 8 + sz + (sz & 1);
    }
    free(b);
    return n;
}

/* A WebP of several chunks (8 frames each) streams: bytes are in the
 * temporary before close, and it decodes to the frames and timestamps
 * given; finish() (through a scratch file) gives the same bytes. */
static void webp_chunks(int alpha)
{
    char a[600], b[600];
    ft_anim_writer *wr;
    ft_anim_opts o;
    int i, nf = 30, w = 96, h = 64, end = wts(30) + 13;
    long mid = -1;
    uint8_t *ba, *bb;
    size_t la, lb;
    struct stat sb;
    snprintf(a, sizeof a, "%s/chunks%d.webp", ft_test_tmpdir(), alpha);
    snprintf(b, sizeof b, "%s/chunks%d-fin.webp", ft_test_tmpdir(), alpha);
    ft__webp_chunk_frames = 8;
    wr = start(FT_ANIM_WEBP, a, w, h);
    for (i = 0; i < nf; i++) {
        ft_image *fr = make_frame(alpha, w, h, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, wts(i)), FT_OK);
        ft_image_destroy(fr);
        if (i == 20)
            mid = temp_bytes();
    }
    /* two chunks (16 frames) are in the file after frame 20 */
    printf("# chunks%d.webp: %ld bytes in the temporary at frame 20\n", alpha,
           mid);
    assert_true(mid > 44 + 16 * 24);
    assert_int_not_equal(stat(a, &sb), 0);
    assert_int_equal(ft_anim_writer_close(wr, end), FT_OK);
    ft_anim_writer_destroy(wr);
    assert_int_equal(temp_bytes(), -1);
    check_webp(a, alpha, w, h, nf, end);
    assert_int_equal(anmf_count(a), nf);

    ft_anim_opts_init(&o);
    o.format = FT_ANIM_WEBP;
    o.threads = 2;
    assert_int_equal(ft_anim_writer_create(w, h, &o, &wr), FT_OK);
    for (i = 0; i < nf; i++) {
        ft_image *fr = make_frame(alpha, w, h, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, wts(i)), FT_OK);
        ft_image_destroy(fr);
    }
    assert_int_equal(ft_anim_writer_finish(wr, b, end), FT_OK);
    ft_anim_writer_destroy(wr);
    ft__webp_chunk_frames = 0;
    assert_int_equal(ft_read_file(a, 1 << 26, &ba, &la), FT_OK);
    assert_int_equal(ft_read_file(b, 1 << 26, &bb, &lb), FT_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(ba, bb, la);
    free(ba);
    free(bb);
}

/* Several chunks to stdout (a scratch file in $TMPDIR, copied at close):
 * fd 1 is a file here. */
static void test_streaming_webp_stdout(void **state)
{
    char p[600];
    ft_anim_writer *wr;
    int i, fd, saved, nf = 20;
    (void)state;
    snprintf(p, sizeof p, "%s/stdout.webp", ft_test_tmpdir());
    setenv("TMPDIR", ft_test_tmpdir(), 1);
    ft__webp_chunk_frames = 6;
    fflush(stdout);
    saved = dup(1);
    fd = open(p, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    assert_true(saved >= 0 && fd >= 0);
    dup2(fd, 1);
    close(fd);
    wr = start(FT_ANIM_WEBP, "-", 96, 64);
    for (i = 0; i < nf; i++) {
        ft_image *fr = bands(96, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, wts(i)), FT_OK);
        ft_image_destroy(fr);
    }
    assert_true(temp_bytes() > 44); /* the scratch file */
    assert_int_equal(ft_anim_writer_close(wr, wts(nf)), FT_OK);
    ft_anim_writer_destroy(wr);
    fflush(stdout);
    dup2(saved, 1);
    close(saved);
    ft__webp_chunk_frames = 0;
    unsetenv("TMPDIR");
    assert_int_equal(temp_bytes(), -1);
    check_webp(p, 0, 96, 64, nf, wts(nf));
}

/* MP4 and WebM to stdout go through a scratch file in $TMPDIR: when it
 * cannot be written (the file size limit here, as a full $TMPDIR would),
 * the message says it was the scratch file and where, not only "cannot
 * finish the file" after the output's name ("-"), whose pipe is fine. In
 * a child: the limit is per process. */
static void test_stdout_scratch_failure_named(void **state)
{
    static const ft_anim_format fmts[] = {FT_ANIM_MP4, FT_ANIM_WEBM};
    size_t k;
    (void)state;
#if defined(__SANITIZE_THREAD__)
    /* The forked child starts the encoder's threads while the parent's
     * worker pool is running: TSan supports no thread creation in the child
     * of a multi-threaded process ("dup thread with used id"). */
    printf("SKIP (test_stdout_scratch_failure_named): ThreadSanitizer cannot "
           "run threads in a forked child\n");
    skip();
#endif
    for (k = 0; k < sizeof fmts / sizeof fmts[0]; k++) {
        pid_t pid;
        int status;
        fflush(stdout);
        pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            struct rlimit rl = {8192, 8192};
            ft_anim_writer *wr = NULL;
            ft_anim_opts o;
            ft_status st = FT_OK;
            char want[700];
            int i, fd = open("/dev/null", O_WRONLY);
            if (fd < 0 || dup2(fd, 1) < 0)
                _exit(3);
            signal(SIGXFSZ, SIG_IGN); /* the write then fails with EFBIG */
            if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
                _exit(3);
            setenv("TMPDIR", ft_test_tmpdir(), 1);
            ft_anim_opts_init(&o);
            o.format = fmts[k];
            if (ft_anim_writer_create(320, 240, &o, &wr) != FT_OK ||
                ft_anim_writer_start(wr, "-") != FT_OK)
                _exit(4);
            for (i = 0; i < 40 && st == FT_OK; i++) {
                ft_image *fr = noisy(320, 240, i);
                st = ft_anim_writer_add(wr, fr, i * 40);
                ft_image_destroy(fr);
            }
            if (st == FT_OK)
                st = ft_anim_writer_close(wr, 40 * 40);
            ft_anim_writer_destroy(wr);
            fprintf(stderr, "# %s to stdout, limited: %s\n", ft_anim_format_name(fmts[k]),
                    ft_last_error());
            snprintf(want, sizeof want, "(the scratch file in %s): %s", ft_test_tmpdir(),
                     strerror(EFBIG));
            _exit(st != FT_OK && strstr(ft_last_error(), want) ? 0 : 1);
        }
        assert_int_equal(waitpid(pid, &status, 0), pid);
        assert_true(WIFEXITED(status));
        assert_int_equal(WEXITSTATUS(status), 0);
        assert_int_equal(temp_bytes(), -1);
    }
}

static void test_streaming_webp_chunks(void **state)
{
    (void)state;
    webp_chunks(0);
}

static void test_streaming_webp_chunks_alpha(void **state)
{
    (void)state;
    webp_chunks(1);
}

/* One chunk (the default budget) streams to the bytes finish() writes,
 * which are WebPAnimEncoder's file as is. */
static void test_short_webp_same_as_finish(void **state)
{
    char a[600], b[600];
    ft_anim_opts o;
    ft_anim_writer *wr = NULL;
    uint8_t *ba, *bb;
    size_t la, lb;
    int i;
    (void)state;
    snprintf(a, sizeof a, "%s/fin.webp", ft_test_tmpdir());
    snprintf(b, sizeof b, "%s/str.webp", ft_test_tmpdir());
    ft_anim_opts_init(&o);
    o.format = FT_ANIM_WEBP;
    o.threads = 2;
    assert_int_equal(ft_anim_writer_create(96, 64, &o, &wr), FT_OK);
    for (i = 0; i < 10; i++) {
        ft_image *fr = bands(96, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, wts(i)), FT_OK);
        ft_image_destroy(fr);
    }
    assert_int_equal(ft_anim_writer_finish(wr, a, wts(10)), FT_OK);
    ft_anim_writer_destroy(wr);
    wr = start(FT_ANIM_WEBP, b, 96, 64);
    for (i = 0; i < 10; i++) {
        ft_image *fr = bands(96, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, wts(i)), FT_OK);
        ft_image_destroy(fr);
    }
    assert_int_equal(ft_anim_writer_close(wr, wts(10)), FT_OK);
    ft_anim_writer_destroy(wr);
    assert_int_equal(ft_read_file(a, 1 << 24, &ba, &la), FT_OK);
    assert_int_equal(ft_read_file(b, 1 << 24, &bb, &lb), FT_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(ba, bb, la);
    free(ba);
    free(bb);
    check_webp(a, 0, 96, 64, 10, wts(10));
}

/* A WebP writer destroyed after chunks were written (streamed, or to
 * finish()'s scratch file) leaves nothing. */
static void test_webp_destroy_without_close(void **state)
{
    char p[600];
    ft_anim_writer *wr;
    ft_anim_opts o;
    int i;
    (void)state;
    ft__webp_chunk_frames = 4;
    snprintf(p, sizeof p, "%s/dropped.webp", ft_test_tmpdir());
    wr = start(FT_ANIM_WEBP, p, 64, 64);
    for (i = 0; i < 10; i++) {
        ft_image *fr = slide(64, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * 40), FT_OK);
        ft_image_destroy(fr);
    }
    assert_true(temp_bytes() > 44);
    ft_anim_writer_destroy(wr);
    assert_int_equal(temp_bytes(), -1);
    assert_int_equal(file_size(p), -1);
    /* finish() mode spools to $TMPDIR (the test folder here) */
    setenv("TMPDIR", ft_test_tmpdir(), 1);
    ft_anim_opts_init(&o);
    o.format = FT_ANIM_WEBP;
    assert_int_equal(ft_anim_writer_create(64, 64, &o, &wr), FT_OK);
    for (i = 0; i < 10; i++) {
        ft_image *fr = slide(64, 64, i);
        assert_int_equal(ft_anim_writer_add(wr, fr, i * 40), FT_OK);
        ft_image_destroy(fr);
    }
    assert_true(temp_bytes() > 44);
    ft_anim_writer_destroy(wr);
    assert_int_equal(temp_bytes(), -1);
    unsetenv("TMPDIR");
    ft__webp_chunk_frames = 0;
}

int main(void)
{
    ft_test_clear_tmpdir();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_streaming_formats),
        cmocka_unit_test(test_streaming_gif_long),
        cmocka_unit_test(test_short_gif_same_as_finish),
        cmocka_unit_test(test_destroy_without_close),
        cmocka_unit_test(test_streaming_with_audio),
        cmocka_unit_test(test_start_misuse),
        cmocka_unit_test(test_streaming_webp_chunks),
        cmocka_unit_test(test_streaming_webp_chunks_alpha),
        cmocka_unit_test(test_streaming_webp_stdout),
        cmocka_unit_test(test_stdout_scratch_failure_named),
        cmocka_unit_test(test_short_webp_same_as_finish),
        cmocka_unit_test(test_webp_destroy_without_close),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
