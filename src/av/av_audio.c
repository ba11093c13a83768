/* The audio stream of MP4 (AAC, FFmpeg's native encoder) and WebM (Opus,
 * libopus) files. */
#include <string.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/opt.h>
#include <libswresample/swresample.h>

#include "../core/ft_internal.h"
#include "av_audio.h"

struct ft__av_audio {
    AVCodecContext *cc;
    SwrContext *swr;
    AVStream *st;
    const ft__pcm *pcm;
    size_t in_frames;        /* input frames to encode (end_ms at pcm->rate) */
};

static void ft__aerr(char *detail, size_t cap, const char *what, int err)
{
    char msg[AV_ERROR_MAX_STRING_SIZE] = {0};
    av_strerror(err, msg, sizeof msg);
    ft__set_detail(detail, cap, "%s: %s", what, msg);
}

void ft__av_audio_free(ft__av_audio *a)
{
    if (!a)
        return;
    swr_free(&a->swr);
    avcodec_free_context(&a->cc);
    ft__free(a);
}

ft_status ft__av_audio_open(AVFormatContext *oc, int webm, const ft__pcm *pcm, int end_ms,
                            ft__av_audio **out, char *detail, size_t cap)
{
    ft__av_audio *a;
    const AVCodec *codec;
    AVChannelLayout inl;
    int err, rate;
    *out = NULL;
    codec = webm ? avcodec_find_encoder_by_name("libopus") : avcodec_find_encoder(AV_CODEC_ID_AAC);
    if (!codec) {
        ft__set_detail(detail, cap, "this FFmpeg has no %s encoder", webm ? "libopus" : "aac");
        return FT_ERR_UNSUPPORTED;
    }
    a = ft__calloc(1, sizeof *a);
    if (!a)
        return FT_ERR_NOMEM;
    a->pcm = pcm;
    a->in_frames = (size_t)((int64_t)end_ms * pcm->rate / 1000);
    a->cc = avcodec_alloc_context3(codec);
    if (!a->cc) {
        ft__free(a);
        return FT_ERR_NOMEM;
    }
    /* Opus runs at 48 kHz; AAC keeps the input rate when it can. */
    rate = pcm->rate;
    if (webm) {
        rate = 48000;
    } else if (codec->supported_samplerates) {
        const int *r = codec->supported_samplerates;
        int ok = 0;
        for (; *r; r++)
            ok |= *r == rate;
        if (!ok)
            rate = 48000;
    }
    a->cc->sample_rate = rate;
    a->cc->sample_fmt = codec->sample_fmts ? codec->sample_fmts[0] : AV_SAMPLE_FMT_FLTP;
    av_channel_layout_default(&a->cc->ch_layout, pcm->channels);
    a->cc->bit_rate = pcm->channels > 1 ? 128000 : 64000;
    a->cc->time_base = (AVRational){1, rate};
    if (oc->oformat->flags & AVFMT_GLOBALHEADER)
        a->cc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    err = avcodec_open2(a->cc, codec, NULL);
    if (err < 0) {
        ft__aerr(detail, cap, "cannot open the audio encoder", err);
        ft__av_audio_free(a);
        return FT_ERR_ENCODE;
    }
    av_channel_layout_default(&inl, pcm->channels);
    if (swr_alloc_set_opts2(&a->swr, &a->cc->ch_layout, a->cc->sample_fmt, rate, &inl,
                            AV_SAMPLE_FMT_FLT, pcm->rate, 0, NULL) < 0 ||
        swr_init(a->swr) < 0) {
        ft__set_detail(detail, cap, "cannot convert the audio samples");
        ft__av_audio_free(a);
        return FT_ERR_ENCODE;
    }
    a->st = avformat_new_stream(oc, NULL);
    if (!a->st) {
        ft__av_audio_free(a);
        return FT_ERR_NOMEM;
    }
    err = avcodec_parameters_from_context(a->st->codecpar, a->cc);
    if (err < 0) {
        ft__aerr(detail, cap, "audio muxer parameters", err);
        ft__av_audio_free(a);
        return FT_ERR_ENCODE;
    }
    a->st->time_base = a->cc->time_base;
    *out = a;
    return FT_OK;
}

static ft_status ft__drain(ft__av_audio *a, AVFormatContext *oc, char *detail, size_t cap)
{
    AVPacket *p = av_packet_alloc();
    int err;
    if (!p)
        return FT_ERR_NOMEM;
    for (;;) {
        err = avcodec_receive_packet(a->cc, p);
        if (err == AVERROR(EAGAIN) || err == AVERROR_EOF)
            break;
        if (err < 0) {
            ft__aerr(detail, cap, "audio encoding", err);
            av_packet_free(&p);
            return FT_ERR_ENCODE;
        }
        p->stream_index = a->st->index;
        av_packet_rescale_ts(p, a->cc->time_base, a->st->time_base);
        err = av_interleaved_write_frame(oc, p);
        if (err < 0) {
            ft__aerr(detail, cap, "cannot write an audio packet", err);
            av_packet_free(&p);
            return FT_ERR_IO;
        }
    }
    av_packet_free(&p);
    return FT_OK;
}

ft_status ft__av_audio_write(ft__av_audio *a, AVFormatContext *oc, char *detail, size_t cap)
{
    const ft__pcm *pcm = a->pcm;
    int fs = a->cc->frame_size > 0 ? a->cc->frame_size : 1024, err;
    int64_t out_total = av_rescale_rnd((int64_t)a->in_frames, a->cc->sample_rate, pcm->rate,
                                       AV_ROUND_NEAR_INF);
    int64_t pts = 0;
    size_t pos = 0;
    float *zeros = NULL;
    size_t chunk = 4096;
    AVFrame *fr = av_frame_alloc();
    ft_status st = FT_OK;
    if (!fr)
        return FT_ERR_NOMEM;
    zeros = ft__calloc(chunk * (size_t)pcm->channels, sizeof *zeros);
    if (!zeros) {
        av_frame_free(&fr);
        return FT_ERR_NOMEM;
    }
    /* Feed the resampler; pull encoder-sized frames out of its FIFO. */
    while (st == FT_OK && pts < out_total) {
        int want = (int)((out_total - pts) < fs ? (out_total - pts) : fs), got;
        fr->nb_samples = fs;
        fr->format = a->cc->sample_fmt;
        av_channel_layout_copy(&fr->ch_layout, &a->cc->ch_layout);
        fr->sample_rate = a->cc->sample_rate;
        if (av_frame_get_buffer(fr, 0) < 0) {
            st = FT_ERR_NOMEM;
            break;
        }
        while (swr_get_out_samples(a->swr, 0) < want && pos < a->in_frames + chunk * 4) {
            size_t n = chunk;
            const float *src;
            if (pos < a->in_frames) {
                if (n > a->in_frames - pos)
                    n = a->in_frames - pos;
                src = pos < pcm->frames ? pcm->samples + pos * (size_t)pcm->channels : zeros;
                if (pos < pcm->frames && n > pcm->frames - pos)
                    n = pcm->frames - pos;
            } else {
                src = zeros; /* flush the resampler's delay with silence */
            }
            {
                const uint8_t *in[1] = {(const uint8_t *)src};
                if (swr_convert(a->swr, NULL, 0, in, (int)n) < 0) {
                    st = FT_ERR_ENCODE;
                    break;
                }
            }
            pos += n;
        }
        if (st != FT_OK)
            break;
        got = swr_convert(a->swr, fr->data, want, NULL, 0);
        if (got <= 0)
            break;
        fr->nb_samples = got;
        fr->pts = pts;
        pts += got;
        err = avcodec_send_frame(a->cc, fr);
        av_frame_unref(fr);
        if (err < 0) {
            ft__aerr(detail, cap, "audio encoding", err);
            st = FT_ERR_ENCODE;
            break;
        }
        st = ft__drain(a, oc, detail, cap);
    }
    if (st == FT_OK) {
        avcodec_send_frame(a->cc, NULL);
        st = ft__drain(a, oc, detail, cap);
    }
    av_frame_free(&fr);
    ft__free(zeros);
    return st;
}
