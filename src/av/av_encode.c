/* Part of the video support module (see av_module.h).
 * MP4 (H.264, libx264) and WebM (VP9, libvpx-vp9) through libavcodec /
 * libavformat / libswscale (FFmpeg 5.1).
 *
 * Frames are converted to yuv420p (BT.709, limited range) and encoded as
 * they arrive; the compressed packets are kept in memory. finish() muxes
 * them into a temporary file next to the destination (so the MP4 muxer can
 * seek back and move its index to the front) with every packet's duration
 * set from the timestamps (without it the MP4 muxer gives the last frame no
 * time and players drop it), then renames it into place; for "-", a device
 * or a FIFO the file is a scratch file in $TMPDIR copied out at the end.
 * Streaming (ft_anim_writer_start): the muxer is opened at once and every
 * packet is muxed as soon as the next frame's time gives its duration, so
 * only the encoder's delay is held in memory. */
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <string.h>
#include <unistd.h>

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>

#include "av/av_module.h"
#include "core/ft_internal.h"

typedef struct {
    int webm;
    const AVCodec *codec;
    AVCodecContext *cc;
    struct SwsContext *sws;
    AVFrame *yuv;
    uint8_t *rgb;          /* padded packed RGB scratch */
    int ew, eh;            /* even encoded size */
    AVPacket **pkt;        /* packets not yet muxed, in decode order */
    int npkt, cap;
    AVFormatContext *oc;   /* the muxer, once open */
    AVStream *vst;
    ft_output *scratch;    /* seekable file when the output is a pipe */
    ft__av_audio *aud;     /* the audio track (ft_anim_writer_set_audio) */
} ft__av_state;

static ft_status ft__av_stream_ready(ft_anim_writer *w, ft__av_state *s,
                                     int cur);

static pthread_once_t ft__av_log_once = PTHREAD_ONCE_INIT;

static void ft__av_quiet(void)
{
    /* The library never prints: silence FFmpeg unless the application chose
     * a log level itself (see encode.h). */
    if (av_log_get_level() == AV_LOG_INFO)
        av_log_set_level(AV_LOG_QUIET);
}

static void ft__av_err(ft_anim_writer *w, const char *what, int err)
{
    char msg[AV_ERROR_MAX_STRING_SIZE] = {0};
    av_strerror(err, msg, sizeof msg);
    ft__set_detail(w->detail, sizeof w->detail, "%s: %s", what, msg);
}

/* An encoder call that failed with err, errno cleared before it. Out of
 * memory is AVERROR(ENOMEM), or a failed allocation inside the codec
 * library that FFmpeg reports as something else (libvpx's "memory
 * allocation failed" comes back as AVERROR_INVALIDDATA): the failed
 * malloc left errno at ENOMEM. */
static ft_status ft__av_enc_fail(ft_anim_writer *w, int err)
{
    if (err == AVERROR(ENOMEM) || errno == ENOMEM) {
        w->detail[0] = '\0'; /* "out of memory" */
        return FT_ERR_NOMEM;
    }
    ft__av_err(w, "video encoding", err);
    return FT_ERR_ENCODE;
}

/* A write to the scratch file (the output is stdout, a device or a FIFO)
 * that failed: "WHAT (the scratch file in DIR): WHY", since the output
 * named in front of it is not the file that is full. */
static void ft__av_scratch_note(ft_anim_writer *w, const ft__av_state *s)
{
    char buf[sizeof w->detail];
    const char *t, *slash, *colon;
    if (!s->scratch)
        return;
    t = ft_output_temp_path(s->scratch);
    slash = t ? strrchr(t, '/') : NULL;
    colon = strstr(w->detail, ": ");
    if (!slash || !colon)
        return;
    snprintf(buf, sizeof buf, "%.*s (the scratch file in %.*s)%s",
             (int)(colon - w->detail), w->detail,
             slash == t ? 1 : (int)(slash - t), t, colon);
    memcpy(w->detail, buf, sizeof buf);
}

/* ft__av_err for a write to the muxer's file. */
static void ft__av_io_err(ft_anim_writer *w, const ft__av_state *s, const char *what,
                          int err)
{
    ft__av_err(w, what, err);
    ft__av_scratch_note(w, s);
}

static void ft__av_destroy(void *state)
{
    ft__av_state *s = state;
    int i;
    if (!s)
        return;
    if (s->oc) {
        if (s->oc->pb)
            avio_closep(&s->oc->pb);
        avformat_free_context(s->oc);
    }
    ft_output_abort(s->scratch);
    ft__av_audio_free(s->aud);
    for (i = 0; i < s->npkt; i++)
        av_packet_free(&s->pkt[i]);
    ft__free(s->pkt);
    av_frame_free(&s->yuv);
    sws_freeContext(s->sws);
    avcodec_free_context(&s->cc);
    ft__free(s->rgb);
    ft__free(s);
}

static ft_status ft__av_create(ft_anim_writer *w, void **state, int webm)
{
    ft__av_state *s;
    const AVOutputFormat *of;
    char buf[32];
    int q = w->opts.quality, err, threads;
    size_t rgbsz;

    pthread_once(&ft__av_log_once, ft__av_quiet);
    s = ft__calloc(1, sizeof *s);
    if (!s)
        return FT_ERR_NOMEM;
    s->webm = webm;
    s->ew = (w->width + 1) & ~1;
    s->eh = (w->height + 1) & ~1;
    s->codec = avcodec_find_encoder_by_name(webm ? "libvpx-vp9" : "libx264");
    if (!s->codec) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "this FFmpeg has no %s encoder",
                       webm ? "libvpx-vp9" : "libx264");
        ft__free(s);
        return FT_ERR_UNSUPPORTED;
    }
    of = av_guess_format(webm ? "webm" : "mp4", NULL, NULL);
    if (!of) {
        ft__set_detail(w->detail, sizeof w->detail, "this FFmpeg has no %s muxer",
                       webm ? "webm" : "mp4");
        ft__free(s);
        return FT_ERR_UNSUPPORTED;
    }
    s->cc = avcodec_alloc_context3(s->codec);
    if (!s->cc) {
        ft__free(s);
        return FT_ERR_NOMEM;
    }
    s->cc->width = s->ew;
    s->cc->height = s->eh;
    s->cc->pix_fmt = AV_PIX_FMT_YUV420P;
    s->cc->time_base = (AVRational){1, 1000};
    s->cc->framerate = (AVRational){25, 1}; /* nominal; pts carry the truth */
    s->cc->sample_aspect_ratio = (AVRational){1, 1};
    s->cc->color_range = AVCOL_RANGE_MPEG;
    s->cc->colorspace = AVCOL_SPC_BT709;
    s->cc->color_primaries = AVCOL_PRI_BT709;
    s->cc->color_trc = AVCOL_TRC_IEC61966_2_1;
    s->cc->gop_size = 250;
    threads = ft__av_host->enc_threads(w->opts.threads);
    s->cc->thread_count = threads;
    if (of->flags & AVFMT_GLOBALHEADER)
        s->cc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (webm) {
        int crf = ft__clampi(63 - (int)(0.4 * q + 0.5), 4, 63);
        s->cc->bit_rate = 0;
        snprintf(buf, sizeof buf, "%d", crf);
        av_opt_set(s->cc->priv_data, "crf", buf, 0);
        /* realtime/cpu-used 7 measured 10x faster than good/cpu-used 5 on
         * 512x512 (5 against 51 ms a frame) for a 16% larger file at the
         * same crf (doc/bench-encode.md). */
        av_opt_set(s->cc->priv_data, "deadline", "realtime", 0);
        av_opt_set(s->cc->priv_data, "cpu-used", "7", 0);
        av_opt_set(s->cc->priv_data, "row-mt", "1", 0);
        av_opt_set(s->cc->priv_data, "lag-in-frames", "16", 0);
    } else {
        int crf = ft__clampi(55 - (int)(0.4 * q + 0.5), 0, 51);
        snprintf(buf, sizeof buf, "%d", crf);
        av_opt_set(s->cc->priv_data, "crf", buf, 0);
        av_opt_set(s->cc->priv_data, "preset", "faster", 0);
        av_opt_set(s->cc->priv_data, "tune", "animation", 0);
        av_opt_set(s->cc->priv_data, "profile", "high", 0);
    }
    errno = 0;
    err = avcodec_open2(s->cc, s->codec, NULL);
    if (err < 0) {
        /* libx264 and libvpx out of memory come back as AVERROR_EXTERNAL
         * and AVERROR(EINVAL) */
        ft_status st = FT_ERR_ENCODE;
        if (err == AVERROR(ENOMEM) || errno == ENOMEM) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "cannot open the video encoder: out of memory");
            st = FT_ERR_NOMEM;
        } else
            ft__av_err(w, "cannot open the video encoder", err);
        ft__av_destroy(s);
        return st;
    }
    s->yuv = av_frame_alloc();
    if (!s->yuv) {
        ft__av_destroy(s);
        return FT_ERR_NOMEM;
    }
    s->yuv->format = AV_PIX_FMT_YUV420P;
    s->yuv->width = s->ew;
    s->yuv->height = s->eh;
    s->yuv->color_range = AVCOL_RANGE_MPEG;
    s->yuv->colorspace = AVCOL_SPC_BT709;
    if (av_frame_get_buffer(s->yuv, 0) < 0 ||
        !ft__mul_size((size_t)s->ew * 3, (size_t)s->eh, &rgbsz) ||
        !(s->rgb = ft__malloc(rgbsz + 64))) { /* swscale reads past the end */
        ft__av_destroy(s);
        return FT_ERR_NOMEM;
    }
    s->sws = sws_getContext(s->ew, s->eh, AV_PIX_FMT_RGB24, s->ew, s->eh,
                            AV_PIX_FMT_YUV420P,
                            SWS_BICUBIC | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INP,
                            NULL, NULL, NULL);
    if (!s->sws) {
        ft__av_destroy(s);
        return FT_ERR_NOMEM;
    }
    sws_setColorspaceDetails(s->sws, sws_getCoefficients(SWS_CS_DEFAULT), 1,
                             sws_getCoefficients(SWS_CS_ITU709), 0, 0,
                             1 << 16, 1 << 16);
    *state = s;
    return FT_OK;
}

static ft_status ft__mp4_create(ft_anim_writer *w, void **state)
{
    return ft__av_create(w, state, 0);
}

static ft_status ft__webm_create(ft_anim_writer *w, void **state)
{
    return ft__av_create(w, state, 1);
}

/* Move every packet the encoder has ready into s->pkt. */
static ft_status ft__av_drain(ft_anim_writer *w, ft__av_state *s)
{
    for (;;) {
        AVPacket *p = av_packet_alloc();
        int err;
        if (!p)
            return FT_ERR_NOMEM;
        errno = 0;
        err = avcodec_receive_packet(s->cc, p);
        if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) {
            av_packet_free(&p);
            return FT_OK;
        }
        if (err < 0) {
            av_packet_free(&p);
            return ft__av_enc_fail(w, err);
        }
        if (s->npkt == s->cap) {
            int ncap = s->cap ? s->cap * 2 : 64;
            AVPacket **np = ft__realloc(s->pkt, (size_t)ncap * sizeof *np);
            if (!np) {
                av_packet_free(&p);
                return FT_ERR_NOMEM;
            }
            s->pkt = np;
            s->cap = ncap;
        }
        s->pkt[s->npkt++] = p;
    }
}

static ft_status ft__av_add(ft_anim_writer *w, void *state,
                            const ft_image *frame, int ts)
{
    ft__av_state *s = state;
    const uint8_t *src[4] = {s->rgb, NULL, NULL, NULL};
    int srcstride[4] = {s->ew * 3, 0, 0, 0};
    int err;

    ft__av_host->enc_pack(frame, s->rgb, 3, s->ew, s->eh);
    if (av_frame_make_writable(s->yuv) < 0)
        return FT_ERR_NOMEM;
    sws_scale(s->sws, src, srcstride, 0, s->eh, s->yuv->data,
              s->yuv->linesize);
    s->yuv->pts = ts;
    errno = 0;
    err = avcodec_send_frame(s->cc, s->yuv);
    if (err < 0)
        return ft__av_enc_fail(w, err);
    {
        ft_status st = ft__av_drain(w, s);
        if (st != FT_OK || !w->streaming || w->audio.frames)
            return st; /* with audio the packets wait for finish */
        return ft__av_stream_ready(w, s, ts);
    }
}

/* Open the muxer on the output's temporary file (or on a scratch file in
 * $TMPDIR when the output is stdout, a device or a FIFO: the MP4 muxer
 * seeks) and write the header. avg_rate: the nominal frame rate. */
static ft_status ft__av_mux_open(ft_anim_writer *w, ft__av_state *s,
                                 AVRational avg_rate, int end)
{
    AVDictionary *mopts = NULL;
    const char *file;
    char *url;
    char d[FT__ENC_DETAIL];
    int err;
    ft_status st;

    if (ft_output_is_direct(w->out)) {
        st = ft__avh_output_open_scratch(&s->scratch, d, sizeof d);
        if (st != FT_OK) {
            ft__set_detail(w->detail, sizeof w->detail, "%s",
                           d[0] ? d : ft_strerror(st));
            return st;
        }
        file = ft_output_temp_path(s->scratch);
    } else {
        file = ft_output_temp_path(w->out);
    }
    url = ft__malloc(strlen(file) + 6);
    if (!url)
        return FT_ERR_NOMEM;
    sprintf(url, "file:%s", file);
    err = avformat_alloc_output_context2(&s->oc, NULL, s->webm ? "webm" : "mp4",
                                         url);
    if (err < 0 || !s->oc) {
        ft__free(url);
        ft__av_err(w, "cannot create the muxer", err);
        return FT_ERR_ENCODE;
    }
    s->vst = avformat_new_stream(s->oc, NULL);
    if (!s->vst) {
        ft__free(url);
        return FT_ERR_NOMEM;
    }
    err = avcodec_parameters_from_context(s->vst->codecpar, s->cc);
    if (err < 0) {
        ft__free(url);
        ft__av_err(w, "muxer parameters", err);
        return FT_ERR_ENCODE;
    }
    s->vst->time_base = s->cc->time_base;
    s->vst->avg_frame_rate = avg_rate;
    if (w->audio.frames && end >= 0) {
        st = ft__av_audio_open(s->oc, s->webm, &w->audio, end, &s->aud,
                               w->detail, sizeof w->detail);
        if (st != FT_OK) {
            ft__free(url);
            return st;
        }
        s->oc->max_interleave_delta = 0; /* interleave every packet by time */
    }
    /* The file is there (the temporary, made at the open), but the muxer
     * opens it by name with O_CREAT: not once ft_output_stop removed it. */
    ft__avh_output_create_begin();
    err = avio_open(&s->oc->pb, url, AVIO_FLAG_WRITE);
    ft__avh_output_create_end();
    ft__free(url);
    if (err < 0) {
        ft__av_io_err(w, s, "cannot write the temporary file", err);
        return FT_ERR_IO;
    }
    if (!s->webm)
        av_dict_set(&mopts, "movflags", "+faststart", 0);
    err = avformat_write_header(s->oc, &mopts);
    av_dict_free(&mopts);
    if (err < 0) {
        ft__av_io_err(w, s, "cannot write the header", err);
        return FT_ERR_ENCODE;
    }
    return FT_OK;
}

static ft_status ft__av_start(ft_anim_writer *w, void *state)
{
    /* The muxer opens with the first packet ready (an audio track given
     * before the first frame keeps the packets until finish instead: its
     * length is cut to the video's end, known only then). */
    (void)w;
    (void)state;
    return FT_OK;
}

/* Mux the first k queued packets (durations set). */
static ft_status ft__av_mux(ft_anim_writer *w, ft__av_state *s, int k)
{
    int i, err;
    for (i = 0; i < k; i++) {
        AVPacket *p = s->pkt[i];
        p->stream_index = s->vst->index;
        av_packet_rescale_ts(p, s->cc->time_base, s->vst->time_base);
        err = av_interleaved_write_frame(s->oc, p); /* takes the reference */
        av_packet_free(&s->pkt[i]);
        if (err < 0) {
            for (i++; i < k; i++)
                av_packet_free(&s->pkt[i]);
            memmove(s->pkt, s->pkt + k, (size_t)(s->npkt - k) * sizeof *s->pkt);
            s->npkt -= k;
            ft__av_io_err(w, s, "cannot write a packet", err);
            return FT_ERR_IO;
        }
    }
    memmove(s->pkt, s->pkt + k, (size_t)(s->npkt - k) * sizeof *s->pkt);
    s->npkt -= k;
    return FT_OK;
}

/* Streaming: a packet's duration is known once the frame after its own
 * has arrived; mux the queue's head as far as that goes. The queue holds
 * at most the encoder's delay. cur = the relative time of the frame being
 * added (the newest). */
static ft_status ft__av_stream_ready(ft_anim_writer *w, ft__av_state *s,
                                     int cur)
{
    int k = 0, base = w->nframes ? w->ts[0] : 0;
    while (k < s->npkt) {
        int64_t t = s->pkt[k]->pts;
        int lo = 0, hi = w->nframes - 1, f = -1, next;
        while (lo <= hi) {
            int mid = lo + (hi - lo) / 2, v = w->ts[mid] - base;
            if (v == t) {
                f = mid;
                break;
            }
            if (v < t)
                lo = mid + 1;
            else
                hi = mid - 1;
        }
        if (f < 0)
            break; /* the newest frame's packet: its end is not known */
        next = f + 1 < w->nframes ? w->ts[f + 1] - base : cur;
        s->pkt[k]->duration = next - t;
        k++;
    }
    if (k && !s->oc) {
        /* the frame rate is not known yet: 25 nominal (pts carry the truth) */
        ft_status st = ft__av_mux_open(w, s, (AVRational){25, 1}, -1);
        if (st != FT_OK)
            return st;
    }
    return k ? ft__av_mux(w, s, k) : FT_OK;
}

/* Index of the frame whose (relative) timestamp is t, -1 if none. */
static int ft__find_ts(const int *ts, int n, int64_t t)
{
    int lo = 0, hi = n - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (ts[mid] == t)
            return mid;
        if (ts[mid] < t)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* Copy the scratch file into the (direct) output, in chunks. */
static ft_status ft__av_copy_out(ft_anim_writer *w, ft__av_state *s)
{
    uint8_t *buf = ft__malloc(1 << 16);
    int fd = open(ft_output_temp_path(s->scratch), O_RDONLY | O_CLOEXEC);
    ft_status st = FT_OK;
    if (!buf || fd < 0) {
        ft__free(buf);
        if (fd >= 0)
            close(fd);
        if (!buf)
            return FT_ERR_NOMEM;
        ft__set_detail(w->detail, sizeof w->detail,
                       "cannot read the temporary file: %s", strerror(errno));
        return FT_ERR_IO;
    }
    for (;;) {
        ssize_t n = read(fd, buf, 1 << 16);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "cannot read the temporary file: %s",
                           strerror(errno));
            st = FT_ERR_IO;
            break;
        }
        if (n == 0)
            break;
        st = ft__enc_write(w, buf, (size_t)n);
        if (st != FT_OK)
            break;
    }
    close(fd);
    ft__free(buf);
    return st;
}

static ft_status ft__av_finish(ft_anim_writer *w, void *state, const int *ts,
                               int n, int end)
{
    ft__av_state *s = state;
    int err, i;
    ft_status st;

    /* Flush the encoder. */
    errno = 0;
    err = avcodec_send_frame(s->cc, NULL);
    if (err < 0)
        return ft__av_enc_fail(w, err);
    st = ft__av_drain(w, s);
    if (st != FT_OK)
        return st;
    if (!s->oc && s->npkt == 0) {
        ft__set_detail(w->detail, sizeof w->detail, "the encoder gave no data");
        return FT_ERR_ENCODE;
    }
    /* Durations from the timestamps: packets carry their frame's pts. */
    for (i = 0; i < s->npkt; i++) {
        int k = ft__find_ts(ts, n, s->pkt[i]->pts);
        if (k < 0) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "the encoder returned an unknown pts %lld",
                           (long long)s->pkt[i]->pts);
            return FT_ERR_ENCODE;
        }
        s->pkt[i]->duration = (k + 1 < n ? ts[k + 1] : end) - ts[k];
    }
    if (!s->oc) {
        st = ft__av_mux_open(
            w, s, av_d2q(n > 1 ? 1000.0 * (n - 1) / ts[n - 1] : 25.0, 100000),
            end);
        if (st != FT_OK)
            return st;
    }
    st = ft__av_mux(w, s, s->npkt);
    if (st != FT_OK)
        return st;
    if (s->aud) {
        st = ft__av_audio_write(s->aud, s->oc, w->detail, sizeof w->detail);
        if (st == FT_ERR_IO)
            ft__av_scratch_note(w, s);
        if (st != FT_OK)
            return st;
    }
    err = av_write_trailer(s->oc);
    if (err < 0) {
        ft__av_io_err(w, s, "cannot finish the file", err);
        return FT_ERR_IO;
    }
    err = avio_closep(&s->oc->pb);
    if (err < 0) {
        ft__av_io_err(w, s, "cannot finish the file", err);
        return FT_ERR_IO;
    }
    if (s->scratch) {
        st = ft__av_copy_out(w, s);
        ft_output_abort(s->scratch); /* removes the scratch file */
        s->scratch = NULL;
        return st;
    }
    return FT_OK;
}

const ft__enc_backend ft__av_enc_mp4 = {ft__mp4_create, ft__av_start,
                                        ft__av_add,     NULL,
                                        ft__av_finish,  ft__av_destroy};
const ft__enc_backend ft__av_enc_webm = {ft__webm_create, ft__av_start,
                                         ft__av_add,      NULL,
                                         ft__av_finish,   ft__av_destroy};
