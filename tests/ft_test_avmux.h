/* Driver-video fixtures written with libavformat in the test (no ffmpeg
 * CLI): the H.264 stream of a clip the library's own MP4 writer made,
 * copied into a new file with what phones and cameras put around it: a
 * display matrix on the video stream, a PCM audio stream that starts
 * before or after the video, has a hole in its timestamps, or runs longer
 * than the video. The test links libavformat (PkgConfig::AV). */
#ifndef FT_TEST_AVMUX_H
#define FT_TEST_AVMUX_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/display.h>

#include "facetoon/encode.h"
#include "facetoon/image.h"

typedef struct {
    const int32_t *matrix;    /* the video stream's display matrix, or NULL */
    double video_start;       /* seconds added to the video's timestamps */
    /* audio: pcm_s16le mono at rate Hz, n samples, the first at
     * audio_start seconds; 0 < gap_len: the samples from gap_at seconds
     * (of the audio's own time) on are left out for gap_len seconds, the
     * timestamps after the hole keep their time (Matroska keeps them; MOV
     * has no holes) */
    const int16_t *pcm;
    size_t n;
    int rate;
    double audio_start, gap_at, gap_len;
} ft_test_mux;

/* n samples of a freq Hz sine at amplitude amp (of 32767), rate Hz, for
 * ft_test_mux.pcm (malloc'd; free it). Asserts on no memory. */
static inline int16_t *ft_test_tone16(size_t n, double amp, double freq, int rate)
{
    int16_t *pcm = malloc(n * sizeof *pcm);
    size_t i;
    assert_non_null(pcm);
    for (i = 0; i < n; i++)
        pcm[i] = (int16_t)lrint(amp * sin(2 * M_PI * freq * (double)i / rate));
    return pcm;
}

/* Write frames (RGB, all w x h) as an MP4 with the library's writer, one
 * every 1/fps s. Returns 0 on success. */
static inline int ft_test_write_mp4(const char *path, ft_image *const *frames, int n, int fps)
{
    ft_anim_writer *w = NULL;
    ft_anim_opts ao;
    int i;
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_MP4;
    ao.quality = 95;
    if (ft_anim_writer_create(frames[0]->width, frames[0]->height, &ao, &w) != FT_OK)
        return -1;
    for (i = 0; i < n; i++)
        if (ft_anim_writer_add(w, frames[i], i * 1000 / fps) != FT_OK) {
            ft_anim_writer_destroy(w);
            return -1;
        }
    i = ft_anim_writer_finish(w, path, n * 1000 / fps) == FT_OK ? 0 : -1;
    ft_anim_writer_destroy(w);
    return i;
}

/* Copy src's video stream into dst (libavformat's format name fmt: "mp4",
 * "mov", "matroska") as m says. Returns 0 on success. */
static inline int ft_test_remux(const char *src, const char *dst, const char *fmt,
                                const ft_test_mux *m)
{
    AVFormatContext *in = NULL, *out = NULL;
    AVStream *vo = NULL, *ao = NULL;
    AVPacket *p = av_packet_alloc();
    int vi = -1, rc = -1;
    unsigned i;
    if (!p || avformat_open_input(&in, src, NULL, NULL) < 0)
        goto done;
    if (avformat_find_stream_info(in, NULL) < 0)
        goto done;
    for (i = 0; i < in->nb_streams; i++)
        if (in->streams[i]->codecpar->codec_type == AVMEDIA_TYPE_VIDEO && vi < 0)
            vi = (int)i;
    if (vi < 0 || avformat_alloc_output_context2(&out, NULL, fmt, dst) < 0)
        goto done;
    vo = avformat_new_stream(out, NULL);
    if (!vo || avcodec_parameters_copy(vo->codecpar, in->streams[vi]->codecpar) < 0)
        goto done;
    vo->codecpar->codec_tag = 0;
    vo->time_base = in->streams[vi]->time_base;
    if (m->matrix) {
        uint8_t *sd = av_stream_new_side_data(vo, AV_PKT_DATA_DISPLAYMATRIX, 9 * sizeof(int32_t));
        if (!sd)
            goto done;
        memcpy(sd, m->matrix, 9 * sizeof(int32_t));
    }
    if (m->pcm) {
        ao = avformat_new_stream(out, NULL);
        if (!ao)
            goto done;
        ao->codecpar->codec_type = AVMEDIA_TYPE_AUDIO;
        ao->codecpar->codec_id = AV_CODEC_ID_PCM_S16LE;
        ao->codecpar->sample_rate = m->rate;
        av_channel_layout_default(&ao->codecpar->ch_layout, 1);
        ao->codecpar->format = AV_SAMPLE_FMT_S16;
        ao->codecpar->bits_per_coded_sample = 16;
        ao->codecpar->block_align = 2;
        ao->codecpar->bit_rate = 16LL * m->rate;
        ao->time_base = (AVRational){1, m->rate};
    }
    if (avio_open(&out->pb, dst, AVIO_FLAG_WRITE) < 0)
        goto done;
    if (avformat_write_header(out, NULL) < 0)
        goto done;
    {
        /* video packets, then the audio's in 1024-sample packets: the
         * interleaving queue orders them */
        int64_t vshift = llround(m->video_start / av_q2d(vo->time_base));
        while (av_read_frame(in, p) >= 0) {
            if (p->stream_index != vi) {
                av_packet_unref(p);
                continue;
            }
            av_packet_rescale_ts(p, in->streams[vi]->time_base, vo->time_base);
            if (p->pts != AV_NOPTS_VALUE)
                p->pts += vshift;
            if (p->dts != AV_NOPTS_VALUE)
                p->dts += vshift;
            p->stream_index = vo->index;
            p->pos = -1;
            if (av_interleaved_write_frame(out, p) < 0)
                goto done;
        }
    }
    if (ao) {
        size_t k;
        int64_t t0 = llround(m->audio_start * m->rate);
        for (k = 0; k < m->n; k += 1024) {
            size_t len = m->n - k < 1024 ? m->n - k : 1024;
            double at = (double)k / m->rate;
            AVRational tb = {1, m->rate};
            if (m->gap_len > 0 && at >= m->gap_at && at < m->gap_at + m->gap_len)
                continue;
            if (av_new_packet(p, (int)(len * 2)) < 0)
                goto done;
            memcpy(p->data, m->pcm + k, len * 2);
            p->pts = p->dts = t0 + (int64_t)k;
            p->duration = (int64_t)len;
            av_packet_rescale_ts(p, tb, ao->time_base);
            p->stream_index = ao->index;
            p->flags |= AV_PKT_FLAG_KEY;
            if (av_interleaved_write_frame(out, p) < 0)
                goto done;
        }
    }
    if (av_write_trailer(out) < 0)
        goto done;
    rc = 0;
done:
    av_packet_free(&p);
    if (in)
        avformat_close_input(&in);
    if (out) {
        if (out->pb)
            avio_closep(&out->pb);
        avformat_free_context(out);
    }
    return rc;
}

/* The file offsets and sizes of src's packets in file order (at most cap
 * kept); returns how many there are, -1 when it cannot be read. */
static inline int ft_test_packet_spans(const char *path, int64_t *pos, int *size, int cap)
{
    AVFormatContext *fc = NULL;
    AVPacket *p = av_packet_alloc();
    int n = 0;
    if (!p || avformat_open_input(&fc, path, NULL, NULL) < 0 ||
        avformat_find_stream_info(fc, NULL) < 0) {
        av_packet_free(&p);
        if (fc)
            avformat_close_input(&fc);
        return -1;
    }
    while (av_read_frame(fc, p) >= 0) {
        if (n < cap) {
            pos[n] = p->pos;
            size[n] = p->size;
        }
        n++;
        av_packet_unref(p);
    }
    av_packet_free(&p);
    avformat_close_input(&fc);
    return n;
}

/* The first len bytes of src (all of it when shorter) as dst: a file cut
 * short. Returns 0 on success. */
static inline int ft_test_copy_prefix(const char *src, const char *dst, long len)
{
    FILE *in = fopen(src, "rb"), *out = fopen(dst, "wb");
    char buf[4096];
    int rc = in && out ? 0 : -1;
    while (rc == 0 && len > 0) {
        size_t k = fread(buf, 1, len < (long)sizeof buf ? (size_t)len : sizeof buf, in);
        if (k == 0)
            break;
        if (fwrite(buf, 1, k, out) != k)
            rc = -1;
        len -= (long)k;
    }
    if (in)
        fclose(in);
    if (out && fclose(out) != 0)
        rc = -1;
    return rc;
}

#endif
