/* Animation writer figures: ms per frame for each format on 512x512 frames
 * (2 s at 25 fps: 50 frames of the sample portrait with an animated mouth
 * band, the kind of sequence facetoon makes), file sizes, and the PSNR of
 * the GIF palettes: one global palette, one per frame, AUTO, against
 * giflib's own quantiser (GifQuantizeBuffer) on the first frame.
 * Usage: bench_encode [IMAGE] [REPEATS] [THREADS]
 *        (default data/astronaut.png, 3, 1) */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <gif_lib.h>
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libimagequant.h>
#include <libswscale/swscale.h>
#include <webp/demux.h>

#include "bench_common.h"
#include "facetoon/facetoon.h"

#define NF 50
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define SIDE 512

static double psnr(const uint8_t *a, ptrdiff_t sa, const uint8_t *b,
                   ptrdiff_t sb, int w, int h, int ca, int cb)
{
    double se = 0;
    int x, y, c;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            for (c = 0; c < 3; c++) {
                double d = (double)a[y * sa + x * ca + c] -
                           (double)b[y * sb + x * cb + c];
                se += d * d;
            }
    se /= (double)w * h * 3;
    return se > 0 ? 10 * log10(255.0 * 255.0 / se) : 99.0;
}

/* Mean PSNR of a GIF's composited frames against the input frames. */
static double gif_psnr(const char *path, ft_image **frames, int nf, int *nimg)
{
    int err = 0, i, x, y, shown = 0;
    GifFileType *g = DGifOpenFileName(path, &err);
    uint8_t *canvas;
    double sum = 0;
    if (!g || DGifSlurp(g) != GIF_OK)
        return -1;
    canvas = calloc((size_t)g->SWidth * g->SHeight, 3);
    *nimg = g->ImageCount;
    for (i = 0; i < g->ImageCount && canvas; i++) {
        SavedImage *si = &g->SavedImages[i];
        GraphicsControlBlock gcb;
        ColorMapObject *cm = si->ImageDesc.ColorMap ? si->ImageDesc.ColorMap
                                                    : g->SColorMap;
        DGifSavedExtensionToGCB(g, i, &gcb);
        for (y = 0; y < si->ImageDesc.Height; y++)
            for (x = 0; x < si->ImageDesc.Width; x++) {
                int c = si->RasterBits[y * si->ImageDesc.Width + x];
                uint8_t *p;
                if (c == gcb.TransparentColor)
                    continue;
                p = canvas + ((size_t)(si->ImageDesc.Top + y) * g->SWidth +
                              si->ImageDesc.Left + x) * 3;
                p[0] = cm->Colors[c].Red;
                p[1] = cm->Colors[c].Green;
                p[2] = cm->Colors[c].Blue;
            }
        /* each GIF image stands for delay/4 input frames (4 cs at 25 fps) */
        for (x = 0; x < gcb.DelayTime / 4 && shown < nf; x++, shown++)
            sum += psnr(canvas, g->SWidth * 3, frames[shown]->data,
                        frames[shown]->stride, g->SWidth, g->SHeight, 3,
                        frames[shown]->channels);
    }
    free(canvas);
    DGifCloseFile(g, &err);
    return shown ? sum / shown : -1;
}

/* Mean PSNR of a video's decoded frames (BT.709 limited range back to
 * RGB) against the input frames; *nimg = frames decoded. */
static double video_psnr(const char *path, ft_image **frames, int nf, int *nimg)
{
    AVFormatContext *fc = NULL;
    AVCodecContext *dc = NULL;
    const AVCodec *codec = NULL;
    AVPacket *pkt = av_packet_alloc();
    AVFrame *fr = av_frame_alloc();
    struct SwsContext *sws = NULL;
    uint8_t *rgb = NULL;
    double sum = 0;
    int si, n = 0;
    *nimg = 0;
    if (avformat_open_input(&fc, path, NULL, NULL) < 0 ||
        avformat_find_stream_info(fc, NULL) < 0 ||
        (si = av_find_best_stream(fc, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0)) < 0 ||
        !(dc = avcodec_alloc_context3(codec)) ||
        avcodec_parameters_to_context(dc, fc->streams[si]->codecpar) < 0 ||
        avcodec_open2(dc, codec, NULL) < 0)
        return -1;
    rgb = malloc((size_t)dc->width * dc->height * 3);
    for (;;) {
        int eof = av_read_frame(fc, pkt) < 0;
        if (!eof && pkt->stream_index != si) {
            av_packet_unref(pkt);
            continue;
        }
        avcodec_send_packet(dc, eof ? NULL : pkt);
        av_packet_unref(pkt);
        while (avcodec_receive_frame(dc, fr) >= 0) {
            uint8_t *dst[4] = {rgb, NULL, NULL, NULL};
            int ls[4] = {fr->width * 3, 0, 0, 0};
            sws = sws_getCachedContext(sws, fr->width, fr->height, fr->format,
                                       fr->width, fr->height, AV_PIX_FMT_RGB24,
                                       SWS_BICUBIC | SWS_ACCURATE_RND |
                                           SWS_FULL_CHR_H_INT,
                                       NULL, NULL, NULL);
            sws_setColorspaceDetails(sws, sws_getCoefficients(SWS_CS_ITU709), 0,
                                     sws_getCoefficients(SWS_CS_DEFAULT), 1, 0,
                                     1 << 16, 1 << 16);
            sws_scale(sws, (const uint8_t *const *)fr->data, fr->linesize, 0,
                      fr->height, dst, ls);
            if (n < nf)
                sum += psnr(rgb, fr->width * 3, frames[n]->data,
                            frames[n]->stride, SIDE, SIDE, 3,
                            frames[n]->channels);
            n++;
        }
        if (eof)
            break;
    }
    *nimg = n;
    free(rgb);
    sws_freeContext(sws);
    av_frame_free(&fr);
    av_packet_free(&pkt);
    avcodec_free_context(&dc);
    avformat_close_input(&fc);
    return n ? sum / (n < nf ? n : nf) : -1;
}

static double webp_psnr(const char *path, ft_image **frames, int nf, int *nimg)
{
    uint8_t *buf;
    size_t len;
    WebPData data;
    WebPAnimDecoderOptions o;
    WebPAnimDecoder *dec;
    double sum = 0;
    int n = 0, shown = 0;
    *nimg = 0;
    if (ft_read_file(path, (size_t)1 << 30, &buf, &len) != FT_OK)
        return -1;
    data.bytes = buf;
    data.size = len;
    WebPAnimDecoderOptionsInit(&o);
    o.color_mode = MODE_RGBA;
    dec = WebPAnimDecoderNew(&data, &o);
    while (dec && WebPAnimDecoderHasMoreFrames(dec)) {
        uint8_t *px;
        int ts;
        if (!WebPAnimDecoderGetNext(dec, &px, &ts))
            break;
        /* a decoded frame ends at ts and stands for every input frame
         * before it (the encoder merges identical neighbours) */
        for (; shown < nf && shown * 40 < ts; shown++)
            sum += psnr(px, SIDE * 4, frames[shown]->data,
                        frames[shown]->stride, SIDE, SIDE, 4,
                        frames[shown]->channels);
        n++;
    }
    WebPAnimDecoderDelete(dec);
    ft_free(buf);
    *nimg = n;
    return shown ? sum / shown : -1;
}

static long file_size(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0 ? (long)sb.st_size : -1;
}

static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec * 1e3 + (double)ts.tv_nsec / 1e6;
}

/* Best wall time of reps runs; *cpu = the process CPU time of that run
 * (all threads), steadier than wall time on a loaded machine. */
static double run(ft_anim_format f, int palette, int quality, int threads,
                  const char *path, ft_image **frames, int reps, double *cpu)
{
    double best = 1e30;
    int r, i;
    for (r = 0; r < reps; r++) {
        ft_anim_opts o;
        ft_anim_writer *w;
        double c0 = cpu_ms(), t0 = ft_bench_now_ms(), t;
        ft_anim_opts_init(&o);
        o.format = f;
        o.gif_palette = palette;
        o.quality = quality;
        o.threads = threads;
        if (ft_anim_writer_create(SIDE, SIDE, &o, &w) != FT_OK)
            return -1;
        for (i = 0; i < NF; i++)
            if (ft_anim_writer_add(w, frames[i], i * 40) != FT_OK)
                return -1;
        if (ft_anim_writer_finish(w, path, NF * 40) != FT_OK) {
            fprintf(stderr, "%s: %s\n", path, ft_last_error());
            ft_anim_writer_destroy(w);
            return -1;
        }
        ft_anim_writer_destroy(w);
        t = ft_bench_now_ms() - t0;
        if (t < best) {
            best = t;
            *cpu = cpu_ms() - c0;
        }
    }
    return best;
}

/* Reference quantisers on one frame: giflib's median cut, libimagequant
 * without and with dithering. */
static void single_frame_quantisers(const ft_image *f)
{
    int n = SIDE * SIDE, i, cms = 256;
    GifByteType *r = malloc(n), *g = malloc(n), *b = malloc(n), *o = malloc(n);
    GifColorType map[256];
    uint8_t *rgb = malloc((size_t)n * 3), *rgba = malloc((size_t)n * 4);
    double t0, t;
    float dith;
    for (i = 0; i < n; i++) {
        const uint8_t *p = f->data + (i / SIDE) * f->stride + (i % SIDE) * f->channels;
        r[i] = p[0];
        g[i] = p[1];
        b[i] = p[2];
        memcpy(rgba + 4 * i, p, 3);
        rgba[4 * i + 3] = 255;
    }
    t0 = ft_bench_now_ms();
    if (GifQuantizeBuffer(SIDE, SIDE, &cms, r, g, b, o, map) == GIF_OK) {
        t = ft_bench_now_ms() - t0;
        for (i = 0; i < n; i++) {
            rgb[3 * i] = map[o[i]].Red;
            rgb[3 * i + 1] = map[o[i]].Green;
            rgb[3 * i + 2] = map[o[i]].Blue;
        }
        printf("  %-44s %6.2f dB  %7.1f ms\n",
               "giflib GifQuantizeBuffer (256, no dither)",
               psnr(rgb, SIDE * 3, f->data, f->stride, SIDE, SIDE, 3,
                    f->channels), t);
    }
    for (dith = 0; dith <= 1.0f; dith += 1.0f) {
        liq_attr *a = liq_attr_create();
        liq_image *im = liq_image_create_rgba(a, rgba, SIDE, SIDE, 0);
        liq_result *res = NULL;
        t0 = ft_bench_now_ms();
        if (liq_image_quantize(im, a, &res) == LIQ_OK) {
            const liq_palette *pal;
            liq_set_dithering_level(res, dith);
            liq_write_remapped_image(res, im, o, (size_t)n);
            t = ft_bench_now_ms() - t0;
            pal = liq_get_palette(res);
            for (i = 0; i < n; i++) {
                rgb[3 * i] = pal->entries[o[i]].r;
                rgb[3 * i + 1] = pal->entries[o[i]].g;
                rgb[3 * i + 2] = pal->entries[o[i]].b;
            }
            printf("  %-44s %6.2f dB  %7.1f ms\n",
                   dith > 0 ? "libimagequant 256, dithered"
                            : "libimagequant 256, no dither",
                   psnr(rgb, SIDE * 3, f->data, f->stride, SIDE, SIDE, 3,
                        f->channels), t);
            liq_result_destroy(res);
        }
        liq_image_destroy(im);
        liq_attr_destroy(a);
    }
    free(r);
    free(g);
    free(b);
    free(o);
    free(rgb);
    free(rgba);
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : FT_DATA_DIR "/astronaut.png";
    int reps = argc > 2 ? atoi(argv[2]) : 3;
    int threads = argc > 3 ? atoi(argv[3]) : 1;
    ft_image *src = NULL, *frames[NF];
    ft_map *map = NULL;
    ft_remap_opts ro;
    const char *dir = "/tmp/ft_bench_encode";
    char out[256];
    int i, x, y, nimg = 0;
    static const struct {
        ft_anim_format f;
        int palette;
        const char *label, *name;
    } cases[] = {
        {FT_ANIM_GIF, FT_GIF_PALETTE_AUTO, "GIF (auto palette)", "a.gif"},
        {FT_ANIM_GIF, FT_GIF_PALETTE_GLOBAL, "GIF (global palette)", "g.gif"},
        {FT_ANIM_GIF, FT_GIF_PALETTE_PER_FRAME, "GIF (palette per frame)", "p.gif"},
        {FT_ANIM_MP4, 0, "MP4 H.264 (crf 23, faster)", "a.mp4"},
        {FT_ANIM_WEBM, 0, "WebM VP9 (crf 31, realtime 7)", "a.webm"},
        {FT_ANIM_WEBP, 0, "WebP lossy q80", "a.webp"},
        {FT_ANIM_PNG_FRAMES, 0, "PNG frames", "frames/"},
    };

    if (reps < 1)
        reps = 1;
    if (ft_image_load(path, NULL, &src) != FT_OK || src->width < SIDE ||
        src->height < SIDE) {
        fprintf(stderr, "bench_encode: %s: cannot load a %dx%d image "
                        "(run scripts/setup.sh)\n", path, SIDE, SIDE);
        return 1;
    }
    if (src->channels != 3) {
        ft_image *c = NULL;
        if (ft_image_convert(src, 3, &c) != FT_OK)
            return 1;
        ft_image_destroy(src);
        src = c;
    }
    mkdir(dir, 0755);
    /* 50 frames: a band around the mouth squashes and stretches. */
    ft_remap_opts_init(&ro);
    if (ft_map_create(SIDE, SIDE, &map) != FT_OK)
        return 1;
    for (i = 0; i < NF; i++) {
        double k = 1.0 + 0.25 * sin(2 * M_PI * i / NF);
        ft_image v = ft_image_view(src, 0, 0, SIDE, SIDE);
        if (ft_image_create(SIDE, SIDE, 3, &frames[i]) != FT_OK)
            return 1;
        ft_map_set_identity(map);
        for (y = 150; y < 260; y++)
            for (x = 140; x < 330; x++) {
                /* squash about y = 205, fading to nothing at the band's
                 * edges so that the frames have no seams */
                double cy = 205, fall = sin(M_PI * (x - 140) / 190.0) *
                                        sin(M_PI * (y - 150) / 110.0);
                map->xy[2 * ((size_t)y * SIDE + x) + 1] =
                    (float)(y + (cy + (y - cy) / k - y) * fall);
            }
        ft_map_roi_add(map, 140, 150, 330, 260);
        if (ft_remap(&v, map, &ro, frames[i]) != FT_OK)
            return 1;
    }
    ft_map_destroy(map);
    printf("bench_encode: %d frames %dx%d RGB (2 s at 25 fps) from %s, "
           "threads %d, best of %d\n", NF, SIDE, SIDE, path, threads, reps);
    printf("  %-32s %9s %9s %9s %10s\n", "format", "total ms", "ms/frame",
           "cpu ms", "bytes");
    for (i = 0; i < (int)(sizeof cases / sizeof cases[0]); i++) {
        double t, cpu = 0;
        snprintf(out, sizeof out, "%s/%s", dir, cases[i].name);
        t = run(cases[i].f, cases[i].palette, 80, threads, out, frames, reps,
                &cpu);
        if (t < 0) {
            printf("  %-32s failed\n", cases[i].label);
            continue;
        }
        if (cases[i].f == FT_ANIM_PNG_FRAMES) {
            long sum = 0;
            for (x = 0; x < NF; x++) {
                char f[300];
                snprintf(f, sizeof f, "%s/frame_%05d.png", out, x);
                sum += file_size(f);
            }
            printf("  %-32s %9.1f %9.2f %9.1f %10ld\n", cases[i].label, t,
                   t / NF, cpu, sum);
        } else {
            printf("  %-32s %9.1f %9.2f %9.1f %10ld\n", cases[i].label, t,
                   t / NF, cpu, file_size(out));
        }
        if (cases[i].f == FT_ANIM_GIF) {
            double p = gif_psnr(out, frames, NF, &nimg);
            printf("  %-32s   mean PSNR %.2f dB over %d frames (%d GIF images)\n",
                   "", p, NF, nimg);
        } else if (cases[i].f == FT_ANIM_MP4 || cases[i].f == FT_ANIM_WEBM) {
            double p = video_psnr(out, frames, NF, &nimg);
            printf("  %-32s   mean PSNR %.2f dB (%d frames decoded)\n", "", p,
                   nimg);
        } else if (cases[i].f == FT_ANIM_WEBP) {
            double p = webp_psnr(out, frames, NF, &nimg);
            printf("  %-32s   mean PSNR %.2f dB (%d frames decoded)\n", "", p,
                   nimg);
        }
    }
    printf("single-frame quantisers on frame 0 (PSNR against the frame):\n");
    single_frame_quantisers(frames[0]);
    for (i = 0; i < NF; i++)
        ft_image_destroy(frames[i]);
    ft_image_destroy(src);
    return 0;
}
