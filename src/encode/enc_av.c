/* MP4 (H.264, libx264) and WebM (VP9, libvpx-vp9) through libavcodec /
 * libavformat / libswscale (FFmpeg 5.1).
 *
 * Frames are converted to yuv420p (BT.709, limited range) and encoded as
 * they arrive; the compressed packets are kept in memory. finish() muxes
 * them into a temporary file next to the destination (so the MP4 muxer can
 * seek back and move its index to the front) with every packet's duration
 * set from the timestamps (without it the MP4 muxer gives the last frame no
 * time and players drop it), then renames it into place; for "-" the
 * temporary file lives in $TMPDIR and is copied to stdout. */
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

#include "../core/ft_internal.h"
#include "encode_internal.h"

typedef struct {
    int webm;
    const AVCodec *codec;
    AVCodecContext *cc;
    struct SwsContext *sws;
    AVFrame *yuv;
    uint8_t *rgb;          /* padded packed RGB scratch */
    int ew, eh;            /* even encoded size */
    AVPacket **pkt;
    int npkt, cap;
} ft__av_state;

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

static void ft__av_destroy(void *state)
{
    ft__av_state *s = state;
    int i;
    if (!s)
        return;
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
    threads = ft__enc_threads(w->opts.threads);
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
    err = avcodec_open2(s->cc, s->codec, NULL);
    if (err < 0) {
        ft__av_err(w, "cannot open the video encoder", err);
        ft__av_destroy(s);
        return FT_ERR_ENCODE;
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
        err = avcodec_receive_packet(s->cc, p);
        if (err == AVERROR(EAGAIN) || err == AVERROR_EOF) {
            av_packet_free(&p);
            return FT_OK;
        }
        if (err < 0) {
            av_packet_free(&p);
            ft__av_err(w, "video encoding", err);
            return FT_ERR_ENCODE;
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

    ft__enc_pack(frame, s->rgb, 3, s->ew, s->eh);
    if (av_frame_make_writable(s->yuv) < 0)
        return FT_ERR_NOMEM;
    sws_scale(s->sws, src, srcstride, 0, s->eh, s->yuv->data,
              s->yuv->linesize);
    s->yuv->pts = ts;
    err = avcodec_send_frame(s->cc, s->yuv);
    if (err < 0) {
        ft__av_err(w, "video encoding", err);
        return FT_ERR_ENCODE;
    }
    return ft__av_drain(w, s);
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

static ft_status ft__copy_to_stdout(const char *tmp)
{
    uint8_t *buf;
    size_t len;
    ft_status st = ft_read_file(tmp, (size_t)1 << 34, &buf, &len);
    if (st != FT_OK)
        return st;
    st = ft_write_file_atomic("-", buf, len);
    ft__free(buf);
    return st;
}

static ft_status ft__av_finish(ft_anim_writer *w, void *state,
                               const char *path, const int *ts, int n,
                               int end)
{
    ft__av_state *s = state;
    AVFormatContext *oc = NULL;
    AVStream *st_;
    AVDictionary *mopts = NULL;
    ft__av_audio *aud = NULL;
    char *tmp = NULL, *url = NULL;
    const char *ext = s->webm ? ".webm" : ".mp4";
    int to_stdout = strcmp(path, "-") == 0, fd = -1, err, i, made = 0;
    ft_status st;
    size_t pl;

    /* Flush the encoder. */
    err = avcodec_send_frame(s->cc, NULL);
    if (err < 0) {
        ft__av_err(w, "video encoding", err);
        return FT_ERR_ENCODE;
    }
    st = ft__av_drain(w, s);
    if (st != FT_OK)
        return st;
    if (s->npkt == 0) {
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

    if (to_stdout) {
        const char *td = getenv("TMPDIR");
        if (!td || !*td)
            td = "/tmp";
        pl = strlen(td) + 32;
        tmp = ft__malloc(pl);
        if (!tmp)
            return FT_ERR_NOMEM;
        snprintf(tmp, pl, "%s/facetoon-XXXXXX%s", td, ext);
    } else {
        pl = strlen(path) + 32;
        tmp = ft__malloc(pl);
        if (!tmp)
            return FT_ERR_NOMEM;
        snprintf(tmp, pl, "%s.facetoon-XXXXXX%s", path, ext);
    }
    fd = mkstemps(tmp, (int)strlen(ext));
    if (fd < 0) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "cannot create a file next to %s: %s",
                       to_stdout ? "the temporary folder" : path,
                       strerror(errno));
        ft__free(tmp);
        return FT_ERR_IO;
    }
    close(fd);
    made = 1;
    url = ft__malloc(strlen(tmp) + 6);
    if (!url) {
        st = FT_ERR_NOMEM;
        goto out;
    }
    sprintf(url, "file:%s", tmp);

    err = avformat_alloc_output_context2(&oc, NULL, s->webm ? "webm" : "mp4",
                                         url);
    if (err < 0 || !oc) {
        ft__av_err(w, "cannot create the muxer", err);
        st = FT_ERR_ENCODE;
        goto out;
    }
    st_ = avformat_new_stream(oc, NULL);
    if (!st_) {
        st = FT_ERR_NOMEM;
        goto out;
    }
    err = avcodec_parameters_from_context(st_->codecpar, s->cc);
    if (err < 0) {
        ft__av_err(w, "muxer parameters", err);
        st = FT_ERR_ENCODE;
        goto out;
    }
    st_->time_base = s->cc->time_base;
    st_->avg_frame_rate = av_d2q(n > 1 ? 1000.0 * (n - 1) / ts[n - 1] : 25.0,
                                 100000);
    if (w->audio.frames) {
        st = ft__av_audio_open(oc, s->webm, &w->audio, end, &aud, w->detail,
                               sizeof w->detail);
        if (st != FT_OK)
            goto out;
        oc->max_interleave_delta = 0; /* interleave every packet by time */
    }
    err = avio_open(&oc->pb, url, AVIO_FLAG_WRITE);
    if (err < 0) {
        ft__av_err(w, "cannot write the temporary file", err);
        st = FT_ERR_IO;
        goto out;
    }
    if (!s->webm)
        av_dict_set(&mopts, "movflags", "+faststart", 0);
    err = avformat_write_header(oc, &mopts);
    av_dict_free(&mopts);
    if (err < 0) {
        ft__av_err(w, "cannot write the header", err);
        st = FT_ERR_ENCODE;
        goto out;
    }
    for (i = 0; i < s->npkt; i++) {
        AVPacket *p = s->pkt[i];
        p->stream_index = st_->index;
        av_packet_rescale_ts(p, s->cc->time_base, st_->time_base);
        err = av_interleaved_write_frame(oc, p); /* takes the reference */
        if (err < 0) {
            ft__av_err(w, "cannot write a packet", err);
            st = FT_ERR_IO;
            goto out;
        }
    }
    if (aud) {
        st = ft__av_audio_write(aud, oc, w->detail, sizeof w->detail);
        if (st != FT_OK)
            goto out;
    }
    err = av_write_trailer(oc);
    if (err < 0) {
        ft__av_err(w, "cannot finish the file", err);
        st = FT_ERR_IO;
        goto out;
    }
    err = avio_closep(&oc->pb);
    if (err < 0) {
        ft__av_err(w, "cannot finish the file", err);
        st = FT_ERR_IO;
        goto out;
    }
    if (to_stdout) {
        st = ft__copy_to_stdout(tmp);
        if (st != FT_OK)
            ft__set_detail(w->detail, sizeof w->detail,
                           "cannot write to stdout");
        goto out;
    }
    fd = open(tmp, O_RDONLY);
    if (fd < 0 || fsync(fd) != 0 || fchmod(fd, 0644) != 0) {
        ft__set_detail(w->detail, sizeof w->detail, "cannot sync %s: %s", tmp,
                       strerror(errno));
        if (fd >= 0)
            close(fd);
        st = FT_ERR_IO;
        goto out;
    }
    close(fd);
    if (rename(tmp, path) != 0) {
        ft__set_detail(w->detail, sizeof w->detail, "cannot rename to %s: %s",
                       path, strerror(errno));
        st = FT_ERR_IO;
        goto out;
    }
    made = 0;
    st = FT_OK;
out:
    ft__av_audio_free(aud);
    if (oc) {
        if (oc->pb)
            avio_closep(&oc->pb);
        avformat_free_context(oc);
    }
    if (made)
        unlink(tmp);
    ft__free(tmp);
    ft__free(url);
    return st;
}

const ft__enc_backend ft__enc_mp4 = {ft__mp4_create, ft__av_add, ft__av_finish,
                                     ft__av_destroy};
const ft__enc_backend ft__enc_webm = {ft__webm_create, ft__av_add,
                                      ft__av_finish, ft__av_destroy};
