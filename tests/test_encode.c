/* Animation writers: every written file decodes back with the library that
 * reads its format (giflib, libavformat/libavcodec, libwebp's
 * WebPAnimDecoder, libpng), and a failed encode leaves no partial file. */
#define _GNU_SOURCE
#include "ft_test.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gif_lib.h>
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
#include <webp/demux.h>

#define W 64
#define H 48
#define NF 10

/* A moving scene: background gradient, a disc that moves, a bar whose
 * colour changes. */
static ft_image *scene(int w, int h, int channels, int i)
{
    ft_image *im = NULL;
    int x, y;
    assert_int_equal(ft_image_create(w, h, channels, &im), FT_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            int dx = x - (10 + 4 * i), dy = y - h / 2;
            int r = 40 + x * 150 / w, g = 60 + y * 120 / h, b = 140;
            if (dx * dx + dy * dy < 64) {
                r = 230;
                g = 200;
                b = 40;
            }
            if (y > h - 8 && x > w / 4 && x < w / 2) {
                r = 20 * i;
                g = 250 - 20 * i;
                b = 90;
            }
            p[0] = (uint8_t)r;
            p[1] = (uint8_t)g;
            p[2] = (uint8_t)b;
            if (channels == 4)
                p[3] = 255;
        }
    return im;
}

static int leftovers(void)
{
    DIR *d = opendir(ft_test_tmpdir());
    struct dirent *e;
    int n = 0;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL)
        if (strstr(e->d_name, ".facetoon-") || strstr(e->d_name, "facetoon-"))
            n++;
    closedir(d);
    return n;
}

static int g_threads = 1; /* encoder threads used by write_anim */

static ft_status write_anim(ft_anim_format f, const char *path, int quality,
                            int loop, int palette, int w, int h, int channels,
                            int nf, const int *ts, int end)
{
    ft_anim_opts o;
    ft_anim_writer *wr = NULL;
    ft_status st;
    int i;
    ft_anim_opts_init(&o);
    o.format = f;
    o.quality = quality;
    o.loop_count = loop;
    o.gif_palette = palette;
    o.threads = g_threads;
    st = ft_anim_writer_create(w, h, &o, &wr);
    if (st != FT_OK)
        return st;
    for (i = 0; i < nf; i++) {
        ft_image *fr = scene(w, h, channels, i);
        st = ft_anim_writer_add(wr, fr, ts ? ts[i] : i * 40);
        ft_image_destroy(fr);
        assert_int_equal(st, FT_OK);
    }
    st = ft_anim_writer_finish(wr, path, end ? end : nf * 40);
    if (st != FT_OK)
        printf("# finish: %s\n", ft_last_error());
    ft_anim_writer_destroy(wr);
    return st;
}

/* ---- GIF ------------------------------------------------------------ */

typedef struct {
    int n, loop, has_loop;
    int delay[64];
    ft_image *frame[64]; /* composited canvas after each image */
    int local_maps;
} gif_info;

static void gif_decode(const char *path, gif_info *gi)
{
    int err = 0, i, x, y;
    GifFileType *g = DGifOpenFileName(path, &err);
    ft_image *canvas = NULL;
    memset(gi, 0, sizeof *gi);
    gi->loop = -1;
    assert_non_null(g);
    assert_int_equal(DGifSlurp(g), GIF_OK);
    assert_true(g->ImageCount <= 64);
    gi->n = g->ImageCount;
    assert_int_equal(ft_image_create(g->SWidth, g->SHeight, 3, &canvas), FT_OK);
    for (i = 0; i < g->ImageCount; i++) {
        SavedImage *si = &g->SavedImages[i];
        GraphicsControlBlock gcb;
        ColorMapObject *cm = si->ImageDesc.ColorMap ? si->ImageDesc.ColorMap
                                                    : g->SColorMap;
        int e;
        assert_int_equal(DGifSavedExtensionToGCB(g, i, &gcb), GIF_OK);
        gi->delay[i] = gcb.DelayTime;
        if (si->ImageDesc.ColorMap)
            gi->local_maps++;
        for (e = 0; e < si->ExtensionBlockCount; e++) {
            ExtensionBlock *b = &si->ExtensionBlocks[e];
            if (b->Function == APPLICATION_EXT_FUNC_CODE && b->ByteCount == 11 &&
                memcmp(b->Bytes, "NETSCAPE2.0", 11) == 0 &&
                e + 1 < si->ExtensionBlockCount) {
                ExtensionBlock *sb = &si->ExtensionBlocks[e + 1];
                assert_int_equal(sb->ByteCount, 3);
                gi->has_loop = 1;
                gi->loop = sb->Bytes[1] | (sb->Bytes[2] << 8);
            }
        }
        assert_non_null(cm);
        for (y = 0; y < si->ImageDesc.Height; y++)
            for (x = 0; x < si->ImageDesc.Width; x++) {
                int c = si->RasterBits[y * si->ImageDesc.Width + x];
                uint8_t *p;
                if (c == gcb.TransparentColor)
                    continue;
                assert_true(c < cm->ColorCount);
                p = ft_image_px(canvas, si->ImageDesc.Left + x,
                                si->ImageDesc.Top + y);
                p[0] = cm->Colors[c].Red;
                p[1] = cm->Colors[c].Green;
                p[2] = cm->Colors[c].Blue;
            }
        {
            ft_image *copy = NULL;
            assert_int_equal(ft_image_create(canvas->width, canvas->height, 3,
                                             &copy), FT_OK);
            assert_int_equal(ft_image_copy_pixels(canvas, copy), FT_OK);
            gi->frame[i] = copy;
        }
    }
    ft_image_destroy(canvas);
    DGifCloseFile(g, &err);
}

static void gif_free(gif_info *gi)
{
    int i;
    for (i = 0; i < gi->n; i++)
        ft_image_destroy(gi->frame[i]);
}

static void test_gif_roundtrip(void **state)
{
    char path[512];
    gif_info gi;
    int i, sum = 0;
    (void)state;
    ft_test_tmp_path(path, sizeof path, "a.gif");
    assert_int_equal(write_anim(FT_ANIM_GIF, path, 80, 0, FT_GIF_PALETTE_GLOBAL,
                                W, H, 3, NF, NULL, 0), FT_OK);
    gif_decode(path, &gi);
    assert_int_equal(gi.n, NF);
    assert_true(gi.has_loop);
    assert_int_equal(gi.loop, 0);
    assert_int_equal(gi.local_maps, 0);
    for (i = 0; i < gi.n; i++) {
        ft_image *ref = scene(W, H, 3, i);
        double psnr = ft_test_psnr(ref, gi.frame[i]);
        assert_int_equal(gi.frame[i]->width, W);
        assert_int_equal(gi.frame[i]->height, H);
        assert_int_equal(gi.delay[i], 4);
        sum += gi.delay[i];
        if (psnr < 30.0)
            printf("# frame %d PSNR %.1f dB\n", i, psnr);
        assert_true(psnr >= 30.0);
        ft_image_destroy(ref);
    }
    assert_int_equal(sum, NF * 4);
    gif_free(&gi);
    assert_int_equal(leftovers(), 0);
}

static void test_gif_delays_exact(void **state)
{
    /* 30 fps: 33.3 ms frames; delays alternate 3/3/4 cs and add up. */
    char path[512];
    gif_info gi;
    int ts[NF], i, sum = 0;
    (void)state;
    for (i = 0; i < NF; i++)
        ts[i] = (int)(i * 1000.0 / 30.0 + 0.5);
    ft_test_tmp_path(path, sizeof path, "b.gif");
    assert_int_equal(write_anim(FT_ANIM_GIF, path, 80, 3, FT_GIF_PALETTE_AUTO,
                                W, H, 4, NF, ts, 333), FT_OK);
    gif_decode(path, &gi);
    assert_int_equal(gi.n, NF);
    assert_int_equal(gi.loop, 2); /* 3 plays = 2 repeats */
    for (i = 0; i < gi.n; i++) {
        assert_true(gi.delay[i] == 3 || gi.delay[i] == 4);
        sum += gi.delay[i];
        /* each frame starts at round(ts / 10) */
        if (i + 1 < gi.n)
            assert_int_equal(sum, (ts[i + 1] + 5) / 10);
    }
    assert_int_equal(sum, 33);
    gif_free(&gi);
}

/* Over 50 fps a GIF frame would last 1 cs, which browsers and FFmpeg show
 * as 10 cs (a 60 fps clip played ~4x slow, a 1000 fps one 10x): every
 * delay is 2 cs at least, frames are dropped, the timing kept. */
static void test_gif_fast_clips(void **state)
{
    static const int fps[] = {60, 100, 1000};
    char path[512];
    size_t k;
    (void)state;
    for (k = 0; k < sizeof fps / sizeof fps[0]; k++) {
        gif_info gi;
        int ts[NF], i, sum = 0, end = (int)(NF * 1000.0 / fps[k] + 0.5);
        for (i = 0; i < NF; i++)
            ts[i] = (int)(i * 1000.0 / fps[k] + 0.5);
        ft_test_tmp_path(path, sizeof path, "fast.gif");
        assert_int_equal(write_anim(FT_ANIM_GIF, path, 80, 0, FT_GIF_PALETTE_AUTO,
                                    W, H, 4, NF, ts, end), FT_OK);
        gif_decode(path, &gi);
        for (i = 0; i < gi.n; i++) {
            assert_true(gi.delay[i] >= 2);
            sum += gi.delay[i];
        }
        print_message("%d fps, %d frames of %d ms: %d GIF frames, %d cs\n", fps[k], NF,
                      end, gi.n, sum);
        assert_true(gi.n >= 1 && gi.n < NF);
        /* the clip's length (under 2 cs: 2 cs) */
        assert_int_equal(sum, (end + 5) / 10 < 2 ? 2 : (end + 5) / 10);
        gif_free(&gi);
    }
}

static void test_gif_merge_and_once(void **state)
{
    /* identical frames merge into one longer frame; loop 1 = no loop block;
     * a frame shorter than 5 ms is never shown and is dropped. */
    char path[512];
    ft_anim_opts o;
    ft_anim_writer *wr;
    ft_image *a = scene(W, H, 3, 0), *b = scene(W, H, 3, 5);
    gif_info gi;
    (void)state;
    ft_anim_opts_init(&o);
    o.format = FT_ANIM_GIF;
    o.loop_count = 1;
    assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, a, 0), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, a, 100), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, a, 200), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, b, 300), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, a, 302), FT_OK); /* 0 cs */
    assert_int_equal(ft_anim_writer_add(wr, b, 304), FT_OK);
    ft_test_tmp_path(path, sizeof path, "c.gif");
    assert_int_equal(ft_anim_writer_finish(wr, path, 500), FT_OK);
    ft_anim_writer_destroy(wr);
    gif_decode(path, &gi);
    assert_int_equal(gi.n, 2);
    assert_int_equal(gi.delay[0], 30);
    assert_int_equal(gi.delay[1], 20);
    assert_false(gi.has_loop);
    assert_true(ft_test_psnr(gi.frame[1], b) > 30.0);
    gif_free(&gi);
    ft_image_destroy(a);
    ft_image_destroy(b);
}

/* Frames of unrelated colours: one palette cannot serve them all. */
static ft_image *hue_frame(int i)
{
    ft_image *im = NULL;
    int x, y;
    assert_int_equal(ft_image_create(W, H, 3, &im), FT_OK);
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            int t = x * 4 + y;
            switch (i % 3) {
            case 0: p[0] = (uint8_t)t; p[1] = (uint8_t)(y * 5); p[2] = 0; break;
            case 1: p[0] = 0; p[1] = (uint8_t)t; p[2] = (uint8_t)(255 - y * 5); break;
            default: p[0] = (uint8_t)(255 - t); p[1] = 0; p[2] = (uint8_t)t; break;
            }
        }
    return im;
}

static double gif_hue_psnr(int palette, int *local_maps)
{
    char path[512];
    ft_anim_opts o;
    ft_anim_writer *wr;
    gif_info gi;
    double worst = 1e9;
    int i;
    ft_anim_opts_init(&o);
    o.format = FT_ANIM_GIF;
    o.quality = 100;
    o.gif_palette = palette;
    assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_OK);
    for (i = 0; i < 6; i++) {
        ft_image *f = hue_frame(i);
        assert_int_equal(ft_anim_writer_add(wr, f, i * 100), FT_OK);
        ft_image_destroy(f);
    }
    ft_test_tmp_path(path, sizeof path, "hue.gif");
    assert_int_equal(ft_anim_writer_finish(wr, path, 600), FT_OK);
    ft_anim_writer_destroy(wr);
    gif_decode(path, &gi);
    assert_int_equal(gi.n, 6);
    for (i = 0; i < 6; i++) {
        ft_image *f = hue_frame(i);
        double p = ft_test_psnr(f, gi.frame[i]);
        if (p < worst)
            worst = p;
        ft_image_destroy(f);
    }
    *local_maps = gi.local_maps;
    gif_free(&gi);
    return worst;
}

static void test_gif_palettes(void **state)
{
    int lg, lp, la;
    double g = gif_hue_psnr(FT_GIF_PALETTE_GLOBAL, &lg);
    double p = gif_hue_psnr(FT_GIF_PALETTE_PER_FRAME, &lp);
    double a = gif_hue_psnr(FT_GIF_PALETTE_AUTO, &la);
    (void)state;
    printf("# hue frames worst PSNR: global %.1f dB, per frame %.1f dB, auto %.1f dB\n",
           g, p, a);
    assert_int_equal(lg, 0);
    assert_int_equal(lp, 6);
    assert_true(p > g + 1.0);
    /* auto gives the frames the global palette serves badly their own */
    assert_true(la >= 1);
    assert_true(a > g + 3.0);
    assert_true(a >= 32.5); /* no frame left under AUTO's 33 dB threshold */
}

/* ---- MP4 / WebM ------------------------------------------------------ */

typedef struct {
    int n, w, h;
    int64_t first_pts_ms, last_end_ms;
    double worst_psnr;
    const char *codec;
} av_info;

static void av_decode(const char *path, int ref_w, int ref_h, av_info *ai)
{
    AVFormatContext *fc = NULL;
    AVCodecContext *dc;
    const AVCodec *codec;
    AVPacket *pkt = av_packet_alloc();
    AVFrame *fr = av_frame_alloc();
    struct SwsContext *sws = NULL;
    int si, err;
    AVRational tb;

    memset(ai, 0, sizeof *ai);
    ai->worst_psnr = 1e9;
    ai->first_pts_ms = -1;
    assert_int_equal(avformat_open_input(&fc, path, NULL, NULL), 0);
    assert_true(avformat_find_stream_info(fc, NULL) >= 0);
    si = av_find_best_stream(fc, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    assert_true(si >= 0);
    ai->codec = codec->name;
    tb = fc->streams[si]->time_base;
    dc = avcodec_alloc_context3(codec);
    assert_non_null(dc);
    assert_true(avcodec_parameters_to_context(dc, fc->streams[si]->codecpar) >= 0);
    dc->thread_count = 1;
    assert_int_equal(avcodec_open2(dc, codec, NULL), 0);
    ai->w = dc->width;
    ai->h = dc->height;
    /* Where the stream ends: the container's duration (the MP4 muxer
     * computes it from the last packet's duration). */
    if (fc->streams[si]->duration != AV_NOPTS_VALUE)
        ai->last_end_ms = av_rescale_q(
            fc->streams[si]->duration +
                (fc->streams[si]->start_time != AV_NOPTS_VALUE
                     ? fc->streams[si]->start_time
                     : 0),
            tb, (AVRational){1, 1000});
    else if (fc->duration != AV_NOPTS_VALUE)
        ai->last_end_ms = fc->duration / 1000;
    for (;;) {
        int eof = av_read_frame(fc, pkt) < 0;
        if (!eof && pkt->stream_index != si) {
            av_packet_unref(pkt);
            continue;
        }
        err = avcodec_send_packet(dc, eof ? NULL : pkt);
        av_packet_unref(pkt);
        assert_true(err >= 0 || err == AVERROR_EOF);
        while ((err = avcodec_receive_frame(dc, fr)) >= 0) {
            ft_image *rgb = NULL, *ref;
            uint8_t *dst[4];
            int ls[4];
            int64_t pts = av_rescale_q(fr->best_effort_timestamp, tb,
                                       (AVRational){1, 1000});
            double p;
            if (ai->first_pts_ms < 0)
                ai->first_pts_ms = pts;
            assert_int_equal(ft_image_create(fr->width, fr->height, 3, &rgb),
                             FT_OK);
            sws = sws_getCachedContext(sws, fr->width, fr->height, fr->format,
                                       fr->width, fr->height, AV_PIX_FMT_RGB24,
                                       SWS_BICUBIC | SWS_ACCURATE_RND |
                                           SWS_FULL_CHR_H_INT,
                                       NULL, NULL, NULL);
            assert_non_null(sws);
            sws_setColorspaceDetails(sws, sws_getCoefficients(SWS_CS_ITU709), 0,
                                     sws_getCoefficients(SWS_CS_DEFAULT), 1, 0,
                                     1 << 16, 1 << 16);
            dst[0] = rgb->data;
            ls[0] = (int)rgb->stride;
            sws_scale(sws, (const uint8_t *const *)fr->data, fr->linesize, 0,
                      fr->height, dst, ls);
            ref = scene(ref_w, ref_h, 3, ai->n);
            {
                ft_image v = ft_image_view(rgb, 0, 0, ref_w, ref_h);
                p = ft_test_psnr(ref, &v);
            }
            if (p < ai->worst_psnr)
                ai->worst_psnr = p;
            ft_image_destroy(ref);
            ft_image_destroy(rgb);
            ai->n++;
        }
        if (eof)
            break;
    }
    sws_freeContext(sws);
    av_frame_free(&fr);
    av_packet_free(&pkt);
    avcodec_free_context(&dc);
    avformat_close_input(&fc);
}

static void check_video(ft_anim_format f, const char *name, int w, int h,
                        const char *codec)
{
    char path[512];
    av_info ai;
    ft_test_tmp_path(path, sizeof path, name);
    assert_int_equal(write_anim(f, path, 80, 0, 0, w, h, 3, NF, NULL, 0), FT_OK);
    av_decode(path, w, h, &ai);
    printf("# %s %dx%d: %d frames, %s, ends at %lld ms, worst PSNR %.1f dB\n",
           name, ai.w, ai.h, ai.n, ai.codec, (long long)ai.last_end_ms,
           ai.worst_psnr);
    assert_string_equal(ai.codec, codec);
    assert_int_equal(ai.n, NF);
    assert_int_equal(ai.w, (w + 1) & ~1);
    assert_int_equal(ai.h, (h + 1) & ~1);
    assert_int_equal(ai.first_pts_ms, 0);
    assert_int_equal(ai.last_end_ms, NF * 40); /* last frame keeps its 40 ms */
    assert_true(ai.worst_psnr > 28.0);
    assert_int_equal(leftovers(), 0);
}

static void test_mp4(void **state)
{
    (void)state;
    check_video(FT_ANIM_MP4, "v.mp4", W, H, "h264");
    check_video(FT_ANIM_MP4, "odd.mp4", W - 1, H - 1, "h264");
}

static void test_webm(void **state)
{
    (void)state;
    check_video(FT_ANIM_WEBM, "v.webm", W, H, "vp9");
}

/* ---- WebP -------------------------------------------------------------- */

static void test_webp(void **state)
{
    char path[512];
    uint8_t *buf;
    size_t len;
    WebPData data;
    WebPAnimDecoderOptions dopt;
    WebPAnimDecoder *dec;
    WebPAnimInfo info;
    int n = 0, q;
    (void)state;
    for (q = 80; q <= 100; q += 20) {
        ft_test_tmp_path(path, sizeof path, "a.webp");
        assert_int_equal(write_anim(FT_ANIM_WEBP, path, q, 2, 0, W, H, 4, NF,
                                    NULL, 0), FT_OK);
        assert_int_equal(ft_read_file(path, 1 << 24, &buf, &len), FT_OK);
        data.bytes = buf;
        data.size = len;
        assert_true(WebPAnimDecoderOptionsInit(&dopt));
        dopt.color_mode = MODE_RGBA;
        dec = WebPAnimDecoderNew(&data, &dopt);
        assert_non_null(dec);
        assert_true(WebPAnimDecoderGetInfo(dec, &info));
        assert_int_equal(info.canvas_width, W);
        assert_int_equal(info.canvas_height, H);
        assert_int_equal(info.frame_count, NF);
        assert_int_equal(info.loop_count, 2);
        n = 0;
        while (WebPAnimDecoderHasMoreFrames(dec)) {
            uint8_t *px;
            int ts;
            ft_image view, *ref = scene(W, H, 4, n);
            assert_true(WebPAnimDecoderGetNext(dec, &px, &ts));
            n++;
            assert_int_equal(ts, n * 40); /* libwebp reports frame ends */
            view.width = W;
            view.height = H;
            view.channels = 4;
            view.stride = W * 4;
            view.data = px;
            view.owns = 0;
            if (q == 100)
                assert_int_equal(ft_test_diff_pixels(ref, &view), 0);
            else
                assert_true(ft_test_psnr(ref, &view) > 28.0);
            ft_image_destroy(ref);
        }
        assert_int_equal(n, NF);
        WebPAnimDecoderDelete(dec);
        ft_free(buf);
    }
}

/* ---- PNG frames -------------------------------------------------------- */

static void test_png_frames(void **state)
{
    char dir[512], f[600];
    int i;
    FILE *fp;
    (void)state;
    ft_test_tmp_path(dir, sizeof dir, "frames/");
    for (i = 0; i < 2; i++) { /* the second run replaces the first set */
        g_threads = i ? 3 : 1;  /* 3: frames encoded 3 at a time, 3+3+3+1 */
        assert_int_equal(write_anim(FT_ANIM_PNG_FRAMES, dir, 80, 0, 0, W, H, 3,
                                    NF, NULL, 0), FT_OK);
    }
    g_threads = 1;
    for (i = 0; i < NF; i++) {
        ft_image *im = NULL, *ref = scene(W, H, 3, i);
        snprintf(f, sizeof f, "%sframe_%05d.png", dir, i);
        assert_int_equal(ft_image_load(f, NULL, &im), FT_OK);
        assert_int_equal(im->width, W);
        assert_int_equal(ft_test_diff_pixels(im, ref), 0);
        ft_image_destroy(im);
        ft_image_destroy(ref);
    }
    snprintf(f, sizeof f, "%sframe_%05d.png", dir, NF);
    assert_int_not_equal(access(f, F_OK), 0);
    assert_int_equal(leftovers(), 0);
    /* A set of over 100000 frames (six digits from there on) is a frame
     * set too: replaced, not refused as a folder holding other files. */
    snprintf(f, sizeof f, "%sframe_%05d.png", dir, 100000);
    fp = fopen(f, "w");
    assert_non_null(fp);
    fclose(fp);
    assert_int_equal(write_anim(FT_ANIM_PNG_FRAMES, dir, 80, 0, 0, W, H, 3, NF,
                                NULL, 0), FT_OK);
    assert_int_not_equal(access(f, F_OK), 0);
    assert_int_equal(leftovers(), 0);
    /* A folder with other files is never replaced. */
    snprintf(f, sizeof f, "%snotes.txt", dir);
    fp = fopen(f, "w");
    assert_non_null(fp);
    fputs("keep me\n", fp);
    fclose(fp);
    assert_int_equal(write_anim(FT_ANIM_PNG_FRAMES, dir, 80, 0, 0, W, H, 3, NF,
                                NULL, 0), FT_ERR_IO);
    assert_int_equal(access(f, R_OK), 0);
    assert_int_equal(leftovers(), 0);
}

/* ---- failures ---------------------------------------------------------- */

static void test_failed_encode_leaves_nothing(void **state)
{
    static const ft_anim_format fmts[] = {FT_ANIM_GIF, FT_ANIM_MP4,
                                          FT_ANIM_WEBM, FT_ANIM_WEBP,
                                          FT_ANIM_PNG_FRAMES};
    static const char *const names[] = {"x.gif", "x.mp4", "x.webm", "x.webp",
                                        "x/"};
    char blocker[512], path[700];
    FILE *fp;
    size_t i;
    (void)state;
    /* The parent "folder" is a regular file: nothing can be created. */
    ft_test_tmp_path(blocker, sizeof blocker, "blocker");
    fp = fopen(blocker, "w");
    assert_non_null(fp);
    fclose(fp);
    for (i = 0; i < sizeof fmts / sizeof fmts[0]; i++) {
        snprintf(path, sizeof path, "%s/%s", blocker, names[i]);
        assert_int_equal(write_anim(fmts[i], path, 80, 0, 0, W, H, 3, 3, NULL,
                                    0), FT_ERR_IO);
    }
    assert_int_equal(leftovers(), 0);
    /* An existing output survives a failed rewrite untouched. */
    ft_test_tmp_path(path, sizeof path, "keep.gif");
    assert_int_equal(write_anim(FT_ANIM_GIF, path, 80, 0, 0, W, H, 3, 3, NULL, 0),
                     FT_OK);
    {
        struct stat a, b;
        ft_anim_opts o;
        ft_anim_writer *wr;
        ft_image *fr = scene(W, H, 3, 0);
        assert_int_equal(stat(path, &a), 0);
        ft_anim_opts_init(&o);
        o.format = FT_ANIM_GIF;
        assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_OK);
        assert_int_equal(ft_anim_writer_add(wr, fr, 0), FT_OK);
        /* end before the last frame: refused, nothing written */
        assert_int_equal(ft_anim_writer_finish(wr, path, 0), FT_ERR_INVALID_ARG);
        ft_anim_writer_destroy(wr);
        ft_image_destroy(fr);
        assert_int_equal(stat(path, &b), 0);
        assert_int_equal(a.st_size, b.st_size);
        assert_int_equal(a.st_mtime, b.st_mtime);
    }
}

/* A write that fails part way (the file size limit, as a full disk would)
 * names the frame in the folder asked for, not in the temporary one, and
 * leaves nothing behind. In a child: the limit is per process. */
static void test_failed_write_names_destination(void **state)
{
    char dir[512];
    pid_t pid;
    int status;
    (void)state;
    ft_test_tmp_path(dir, sizeof dir, "limited/");
    fflush(stdout);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        struct rlimit rl = {256, 256};
        ft_anim_opts o;
        ft_anim_writer *wr = NULL;
        ft_status st;
        int i, bad = 0;
        char want[600];
        signal(SIGXFSZ, SIG_IGN); /* the write then fails with EFBIG */
        if (setrlimit(RLIMIT_FSIZE, &rl) != 0)
            _exit(3);
        ft_anim_opts_init(&o);
        o.format = FT_ANIM_PNG_FRAMES;
        if (ft_anim_writer_create(W * 4, H * 4, &o, &wr) != FT_OK)
            _exit(4);
        for (i = 0; i < NF; i++) {
            ft_image *fr = scene(W * 4, H * 4, 3, i);
            bad |= ft_anim_writer_add(wr, fr, i * 40) != FT_OK;
            ft_image_destroy(fr);
        }
        st = ft_anim_writer_finish(wr, dir, NF * 40);
        printf("# limited: %s\n", ft_last_error());
        snprintf(want, sizeof want, "cannot write %sframe_", dir);
        bad |= st != FT_ERR_IO || !strstr(ft_last_error(), want) ||
               strstr(ft_last_error(), ".facetoon-") ||
               !strstr(ft_last_error(), strerror(EFBIG));
        ft_anim_writer_destroy(wr);
        fflush(stdout);
        _exit(bad ? 1 : 0);
    }
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    assert_int_equal(leftovers(), 0);
    assert_int_equal(access(dir, F_OK), -1);
}

static void test_invalid(void **state)
{
    ft_anim_opts o;
    ft_anim_writer *wr = (ft_anim_writer *)0x1;
    ft_image *fr = scene(W, H, 3, 0), *small = scene(8, 8, 3, 0);
    ft_image two;
    (void)state;
    ft_anim_opts_init(&o);
    assert_int_equal(o.quality, 80);
    assert_int_equal(o.loop_count, 0);
    /* unknown format */
    assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_ERR_INVALID_ARG);
    assert_null(wr);
    o.format = FT_ANIM_GIF;
    assert_int_equal(ft_anim_writer_create(0, H, &o, &wr), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_create(W, FT_MAX_DIM + 1, &o, &wr),
                     FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_create(W, H, NULL, &wr), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_create(W, H, &o, NULL), FT_ERR_INVALID_ARG);
    o.quality = 101;
    assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_ERR_INVALID_ARG);
    o.quality = 80;
    o.format = FT_ANIM_MP4;
    assert_int_equal(ft_anim_writer_create(1, 1, &o, &wr), FT_ERR_INVALID_ARG);
    o.format = FT_ANIM_PNG_FRAMES;
    assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_OK);
    /* finish without frames */
    assert_int_equal(ft_anim_writer_finish(wr, FT_TMP_DIR "/none/", 10),
                     FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "no frames"));
    assert_int_equal(ft_anim_writer_add(wr, small, 0), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_add(wr, NULL, 0), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_add(wr, fr, -1), FT_ERR_INVALID_ARG);
    two = *fr;
    two.channels = 2;
    assert_int_equal(ft_anim_writer_add(wr, &two, 0), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_add(wr, fr, 2000000000), FT_ERR_RANGE);
    assert_int_equal(ft_anim_writer_add(wr, fr, 100), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, fr, 100), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_add(wr, fr, 50), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "timestamp"));
    /* PNG frames cannot go to stdout */
    assert_int_equal(ft_anim_writer_finish(wr, "-", 200), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_finish(wr, NULL, 200), FT_ERR_INVALID_ARG);
    ft_anim_writer_destroy(wr);
    ft_anim_writer_destroy(NULL);
    assert_int_equal(ft_anim_writer_add(NULL, fr, 0), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_anim_writer_finish(NULL, "x.gif", 0), FT_ERR_INVALID_ARG);
    assert_non_null(ft_last_error());
    ft_image_destroy(fr);
    ft_image_destroy(small);
}

static void test_formats(void **state)
{
    (void)state;
    assert_int_equal(ft_anim_format_from_path("a.gif"), FT_ANIM_GIF);
    assert_int_equal(ft_anim_format_from_path("dir.x/A.GIF"), FT_ANIM_GIF);
    assert_int_equal(ft_anim_format_from_path("a.mp4"), FT_ANIM_MP4);
    assert_int_equal(ft_anim_format_from_path("a.webm"), FT_ANIM_WEBM);
    assert_int_equal(ft_anim_format_from_path("a.webp"), FT_ANIM_WEBP);
    assert_int_equal(ft_anim_format_from_path("frames/"), FT_ANIM_PNG_FRAMES);
    assert_int_equal(ft_anim_format_from_path(ft_test_tmpdir()),
                     FT_ANIM_PNG_FRAMES);
    assert_int_equal(ft_anim_format_from_path("a.png"), FT_ANIM_UNKNOWN);
    assert_int_equal(ft_anim_format_from_path("dir.gif/a"), FT_ANIM_UNKNOWN);
    assert_int_equal(ft_anim_format_from_path("-"), FT_ANIM_UNKNOWN);
    assert_int_equal(ft_anim_format_from_path(""), FT_ANIM_UNKNOWN);
    assert_int_equal(ft_anim_format_from_path(NULL), FT_ANIM_UNKNOWN);
    assert_int_equal(ft_anim_format_from_name("GIF"), FT_ANIM_GIF);
    assert_int_equal(ft_anim_format_from_name("webm"), FT_ANIM_WEBM);
    assert_int_equal(ft_anim_format_from_name("png"), FT_ANIM_PNG_FRAMES);
    assert_int_equal(ft_anim_format_from_name("frames"), FT_ANIM_PNG_FRAMES);
    assert_int_equal(ft_anim_format_from_name("avi"), FT_ANIM_UNKNOWN);
    assert_int_equal(ft_anim_format_from_name(NULL), FT_ANIM_UNKNOWN);
    assert_string_equal(ft_anim_format_name(FT_ANIM_WEBP), "webp");
    assert_string_equal(ft_anim_format_extension(FT_ANIM_MP4), ".mp4");
    assert_string_equal(ft_anim_format_extension(FT_ANIM_PNG_FRAMES), "");
    assert_true(ft_anim_format_supports_stdout(FT_ANIM_GIF));
    assert_true(ft_anim_format_supports_stdout(FT_ANIM_MP4));
    assert_false(ft_anim_format_supports_stdout(FT_ANIM_PNG_FRAMES));
}

static void test_single_frame_and_tiny(void **state)
{
    char path[512];
    gif_info gi;
    av_info ai;
    (void)state;
    ft_test_tmp_path(path, sizeof path, "one.gif");
    assert_int_equal(write_anim(FT_ANIM_GIF, path, 80, 0, 0, W, H, 3, 1, NULL,
                                1000), FT_OK);
    gif_decode(path, &gi);
    assert_int_equal(gi.n, 1);
    assert_int_equal(gi.delay[0], 100);
    assert_false(gi.has_loop); /* a still: no loop block */
    gif_free(&gi);
    ft_test_tmp_path(path, sizeof path, "one.mp4");
    assert_int_equal(write_anim(FT_ANIM_MP4, path, 80, 0, 0, W, H, 3, 1, NULL,
                                1000), FT_OK);
    av_decode(path, W, H, &ai);
    assert_int_equal(ai.n, 1);
    assert_int_equal(ai.last_end_ms, 1000);
    ft_test_tmp_path(path, sizeof path, "tiny.webm");
    assert_int_equal(write_anim(FT_ANIM_WEBM, path, 80, 0, 0, 3, 3, 3, 2, NULL,
                                0), FT_OK);
    ft_test_tmp_path(path, sizeof path, "tiny.gif");
    assert_int_equal(write_anim(FT_ANIM_GIF, path, 80, 0, 0, 1, 1, 3, 3, NULL,
                                0), FT_OK);
    gif_decode(path, &gi);
    assert_true(gi.n >= 1);
    gif_free(&gi);
    ft_test_tmp_path(path, sizeof path, "one.webp");
    assert_int_equal(write_anim(FT_ANIM_WEBP, path, 80, 0, 0, W, H, 3, 1, NULL,
                                500), FT_OK);
}

static void test_alpha(void **state)
{
    /* RGBA: WebP keeps alpha; GIF (no alpha here) flattens onto white. */
    char path[512];
    ft_image *f = scene(W, H, 4, 0);
    ft_anim_opts o;
    ft_anim_writer *wr;
    gif_info gi;
    uint8_t *buf, *px;
    size_t len;
    WebPData data;
    WebPAnimDecoderOptions dopt;
    WebPAnimDecoder *dec;
    int x, y, ts;
    (void)state;
    for (y = 0; y < H; y++)
        for (x = 0; x < W / 2; x++)
            ft_image_px(f, x, y)[3] = 0; /* left half fully transparent */
    ft_anim_opts_init(&o);
    o.format = FT_ANIM_GIF;
    assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, f, 0), FT_OK);
    ft_test_tmp_path(path, sizeof path, "alpha.gif");
    assert_int_equal(ft_anim_writer_finish(wr, path, 100), FT_OK);
    ft_anim_writer_destroy(wr);
    gif_decode(path, &gi);
    for (y = 0; y < H; y += 7) {
        const uint8_t *p = ft_image_px(gi.frame[0], 3, y);
        assert_true(p[0] > 240 && p[1] > 240 && p[2] > 240);
    }
    gif_free(&gi);
    o.format = FT_ANIM_WEBP;
    o.quality = 100;
    assert_int_equal(ft_anim_writer_create(W, H, &o, &wr), FT_OK);
    assert_int_equal(ft_anim_writer_add(wr, f, 0), FT_OK);
    ft_test_tmp_path(path, sizeof path, "alpha.webp");
    assert_int_equal(ft_anim_writer_finish(wr, path, 100), FT_OK);
    ft_anim_writer_destroy(wr);
    assert_int_equal(ft_read_file(path, 1 << 24, &buf, &len), FT_OK);
    data.bytes = buf;
    data.size = len;
    assert_true(WebPAnimDecoderOptionsInit(&dopt));
    dopt.color_mode = MODE_RGBA;
    dec = WebPAnimDecoderNew(&data, &dopt);
    assert_non_null(dec);
    assert_true(WebPAnimDecoderGetNext(dec, &px, &ts));
    assert_int_equal(px[3], 0);                       /* (0, 0) transparent */
    assert_int_equal(px[4 * (W - 1) + 3], 255);       /* (W-1, 0) opaque */
    assert_int_equal(px[4 * (W - 1)], ft_image_px(f, W - 1, 0)[0]);
    WebPAnimDecoderDelete(dec);
    ft_free(buf);
    ft_image_destroy(f);
}

/* ---- stdout ------------------------------------------------------------ */

static void to_stdout(ft_anim_format f, const char *name)
{
    char path[512];
    int fd, saved;
    fflush(stdout);
    ft_test_tmp_path(path, sizeof path, name);
    fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    assert_true(fd >= 0);
    saved = dup(STDOUT_FILENO);
    dup2(fd, STDOUT_FILENO);
    close(fd);
    assert_int_equal(write_anim(f, "-", 80, 0, 0, W, H, 3, NF, NULL, 0), FT_OK);
    fflush(stdout);
    dup2(saved, STDOUT_FILENO);
    close(saved);
}

static void test_stdout(void **state)
{
    char path[512];
    gif_info gi;
    av_info ai;
    (void)state;
    to_stdout(FT_ANIM_GIF, "out_gif");
    ft_test_tmp_path(path, sizeof path, "out_gif");
    gif_decode(path, &gi);
    assert_int_equal(gi.n, NF);
    gif_free(&gi);
    to_stdout(FT_ANIM_MP4, "out_mp4");
    ft_test_tmp_path(path, sizeof path, "out_mp4");
    av_decode(path, W, H, &ai);
    assert_int_equal(ai.n, NF);
    assert_int_equal(ai.last_end_ms, NF * 40);
}

int main(void)
{
    /* Start from an empty temporary folder. */
    ft_test_clear_tmpdir();
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_formats),
        cmocka_unit_test(test_invalid),
        cmocka_unit_test(test_gif_roundtrip),
        cmocka_unit_test(test_gif_delays_exact),
        cmocka_unit_test(test_gif_fast_clips),
        cmocka_unit_test(test_gif_merge_and_once),
        cmocka_unit_test(test_gif_palettes),
        cmocka_unit_test(test_mp4),
        cmocka_unit_test(test_webm),
        cmocka_unit_test(test_webp),
        cmocka_unit_test(test_png_frames),
        cmocka_unit_test(test_failed_write_names_destination),
        cmocka_unit_test(test_failed_encode_leaves_nothing),
        cmocka_unit_test(test_single_frame_and_tiny),
        cmocka_unit_test(test_alpha),
        cmocka_unit_test(test_stdout),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
