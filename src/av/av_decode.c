/* Driver video, folder-of-frames and V4L2 camera input; audio tracks. */
#define _DEFAULT_SOURCE
#include <dirent.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>

#include <libavcodec/avcodec.h>
#include <libavdevice/avdevice.h>
#include <libavformat/avformat.h>
#include <libavutil/channel_layout.h>
#include <libavutil/display.h>
#include <libavutil/log.h>
#include <libavutil/pixdesc.h>
#include <libswresample/swresample.h>
#include <libswscale/swscale.h>

#include "../core/ft_internal.h"
#include "av_module.h"
#include "drive/audio_rate.h"

struct ft_video_reader {
    /* media */
    AVFormatContext *fc;
    AVCodecContext *cc;
    AVPacket *pkt;
    AVFrame *fr;
    struct SwsContext *sws;
    int vs;                   /* stream index */
    int64_t pts0;             /* first frame's timestamp */
    int have_pts0;
    double t_shift;           /* seconds added after timestamps jumped back
                                 (files joined end to end: a second MPEG-TS
                                 segment starts over at its own zero) */
    int eof_sent;
    double t_last;
    long nread;
    long nsent;               /* packets the decoder took */
    int bad;                  /* a file's decode error after good data (an
                                 AVERROR): the end of the video if no video
                                 packet follows it, else the reason it fails */
    int drain_errors;         /* decode errors while draining the end */
    /* the stream's display matrix, a multiple of 90 degrees: the stored
     * frame's (x, y) is shown at (X, Y), X = y or x (transpose), flipped
     * (W - 1 - X) with xneg, Y likewise with yneg */
    int transpose, xneg, yneg;
    /* camera */
    int camera;
    long skipped;             /* damaged frames left out */
    int (*stop)(void *);
    void *stop_arg;
    /* folder */
    char **files;
    int nfiles, next;
    double fps;
    ft_image *img;            /* the current RGB frame, as stored */
    ft_image *shown;          /* img turned upright (display matrix) */
    ft_image *loaded;
};

static pthread_once_t ft__dec_once = PTHREAD_ONCE_INIT;

static void ft__dec_init(void)
{
    if (av_log_get_level() == AV_LOG_INFO)
        av_log_set_level(AV_LOG_QUIET);
    avdevice_register_all();
}

static void ft__av_detail(char *detail, size_t cap, const char *what, int err)
{
    char msg[AV_ERROR_MAX_STRING_SIZE] = {0};
    av_strerror(err, msg, sizeof msg);
    ft__set_detail(detail, cap, "%s: %s", what, msg);
}

static int ft__is_frame_name(const char *n)
{
    const char *dot = strrchr(n, '.');
    return n[0] != '.' && dot &&
           (!strcasecmp(dot, ".png") || !strcasecmp(dot, ".jpg") || !strcasecmp(dot, ".jpeg"));
}

static int ft__strcmp_p(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static ft_status ft__open_folder(ft_video_reader *r, const char *path, char *detail,
                                 size_t cap)
{
    DIR *dir = opendir(path);
    struct dirent *de;
    int capn = 0;
    if (!dir) {
        ft__set_detail(detail, cap, "cannot open the folder");
        return FT_ERR_IO;
    }
    while ((de = readdir(dir)) != NULL) {
        size_t len;
        char *p;
        if (!ft__is_frame_name(de->d_name))
            continue;
        if (r->nfiles == capn) {
            int nc = capn ? capn * 2 : 64;
            char **nf = ft__realloc(r->files, (size_t)nc * sizeof *nf);
            if (!nf) {
                closedir(dir);
                return FT_ERR_NOMEM;
            }
            r->files = nf;
            capn = nc;
        }
        len = strlen(path) + strlen(de->d_name) + 2;
        p = ft__malloc(len);
        if (!p) {
            closedir(dir);
            return FT_ERR_NOMEM;
        }
        snprintf(p, len, "%s/%s", path, de->d_name);
        r->files[r->nfiles++] = p;
    }
    closedir(dir);
    if (r->nfiles == 0) {
        ft__set_detail(detail, cap, "no .png or .jpg frames in the folder");
        return FT_ERR_EMPTY;
    }
    qsort(r->files, (size_t)r->nfiles, sizeof *r->files, ft__strcmp_p);
    return FT_OK;
}

/* The turn and flip of the stream's display matrix (libavutil/display.h:
 * the stored pixel (p, q) is shown at p' = a p + c q, q' = b p + d q, with
 * a = m[0], b = m[1], c = m[3], d = m[4]) when it is a multiple of 90
 * degrees, which is what phones write (rotate=90: a = d = 0, b = 1,
 * c = -1, shown turned a quarter clockwise) and how FFmpeg's own tools
 * show it. Another angle (a skewed or scaled matrix) leaves the frames as
 * stored. */
static void ft__display_orient(ft_video_reader *r, const AVStream *st)
{
    size_t size = 0;
    const int32_t *m = (const int32_t *)av_stream_get_side_data(
        st, AV_PKT_DATA_DISPLAYMATRIX, &size);
    double a, b, c, d, big, tol;
    if (!m || size < 9 * sizeof(int32_t))
        return;
    a = m[0] / 65536.0;
    b = m[1] / 65536.0;
    c = m[3] / 65536.0;
    d = m[4] / 65536.0;
    big = fmax(fmax(fabs(a), fabs(b)), fmax(fabs(c), fabs(d)));
    if (!(big > 0.0))
        return;
    tol = 1e-3 * big;
    if (fabs(b) <= tol && fabs(c) <= tol && fabs(a) > tol && fabs(d) > tol) {
        r->xneg = a < 0.0;
        r->yneg = d < 0.0;
    } else if (fabs(a) <= tol && fabs(d) <= tol && fabs(b) > tol && fabs(c) > tol) {
        r->transpose = 1;
        r->xneg = c < 0.0;  /* X = c q: the stored row */
        r->yneg = b < 0.0;  /* Y = b p: the stored column */
    }
}

ft_status ft__avm_video_open(const char *path, ft_video_source src, double fps,
                        ft_video_reader **out, char *detail, size_t cap)
{
    ft_video_reader *r;
    const AVInputFormat *ifmt = NULL;
    const AVCodec *codec = NULL;
    struct stat sb;
    int err;
    ft_status st;

    if (detail && cap)
        detail[0] = '\0';
    if (!path || !out || !(fps > 0.0))
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    pthread_once(&ft__dec_once, ft__dec_init);
    r = ft__calloc(1, sizeof *r);
    if (!r)
        return FT_ERR_NOMEM;
    r->fps = fps;
    r->vs = -1;
    if (src == FT_VIDEO_FILE && stat(path, &sb) == 0 && S_ISDIR(sb.st_mode)) {
        st = ft__open_folder(r, path, detail, cap);
        if (st != FT_OK)
            goto fail;
        *out = r;
        return FT_OK;
    }
    if (src == FT_VIDEO_CAMERA) {
        ifmt = av_find_input_format("v4l2");
        if (!ifmt) {
            ft__set_detail(detail, cap, "this FFmpeg has no v4l2 input");
            st = FT_ERR_UNSUPPORTED;
            goto fail;
        }
        if (stat(path, &sb) != 0) {
            ft__set_detail(detail, cap, "no such camera device");
            st = FT_ERR_IO;
            goto fail;
        }
    } else {
        if (stat(path, &sb) != 0) {
            ft__set_detail(detail, cap, "cannot open the file");
            st = FT_ERR_IO;
            goto fail;
        }
        if (S_ISREG(sb.st_mode) && sb.st_size == 0) {
            ft__set_detail(detail, cap, "empty file");
            st = FT_ERR_EMPTY;
            goto fail;
        }
    }
    if (src == FT_VIDEO_CAMERA) {
        /* non-blocking: libavdevice retries a capture wait a signal
         * interrupts, so a camera that sends nothing could not be left */
        r->camera = 1;
        r->fc = avformat_alloc_context();
        if (!r->fc) {
            st = FT_ERR_NOMEM;
            goto fail;
        }
        r->fc->flags |= AVFMT_FLAG_NONBLOCK;
    }
    err = avformat_open_input(&r->fc, path, ifmt, NULL);
    if (err < 0) {
        ft__av_detail(detail, cap, src == FT_VIDEO_CAMERA ? "cannot open the camera"
                                                          : "not a video libavformat reads",
                      err);
        st = src == FT_VIDEO_CAMERA ? FT_ERR_IO : FT_ERR_FORMAT;
        goto fail;
    }
    /* the v4l2 input knows its stream from the device (codec, size, rate);
     * probing it would wait for frames */
    err = r->camera ? 0 : avformat_find_stream_info(r->fc, NULL);
    if (err < 0) {
        ft__av_detail(detail, cap, "cannot read the stream information", err);
        st = FT_ERR_FORMAT;
        goto fail;
    }
    r->vs = av_find_best_stream(r->fc, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (r->vs < 0 || !codec) {
        ft__set_detail(detail, cap, r->vs == AVERROR_DECODER_NOT_FOUND
                                        ? "no decoder for its video stream"
                                        : "no video stream");
        st = r->vs == AVERROR_DECODER_NOT_FOUND ? FT_ERR_UNSUPPORTED : FT_ERR_FORMAT;
        goto fail;
    }
    r->cc = avcodec_alloc_context3(codec);
    r->pkt = av_packet_alloc();
    r->fr = av_frame_alloc();
    if (!r->cc || !r->pkt || !r->fr) {
        st = FT_ERR_NOMEM;
        goto fail;
    }
    avcodec_parameters_to_context(r->cc, r->fc->streams[r->vs]->codecpar);
    r->cc->thread_count = 1;
    err = avcodec_open2(r->cc, codec, NULL);
    if (err < 0) {
        ft__av_detail(detail, cap, "cannot open the video decoder", err);
        st = FT_ERR_UNSUPPORTED;
        goto fail;
    }
    {
        AVRational fr = av_guess_frame_rate(r->fc, r->fc->streams[r->vs], NULL);
        if (fr.num > 0 && fr.den > 0)
            r->fps = av_q2d(fr);
    }
    if (!r->camera)
        ft__display_orient(r, r->fc->streams[r->vs]);
    *out = r;
    return FT_OK;
fail:
    ft__avm_video_close(r);
    return st;
}

double ft__avm_video_fps(const ft_video_reader *r)
{
    return r ? r->fps : 0.0;
}

long ft__avm_video_frame_count(const ft_video_reader *r)
{
    if (!r)
        return 0;
    if (r->files)
        return r->nfiles;
    if (r->fc && r->vs >= 0) {
        AVStream *s = r->fc->streams[r->vs];
        if (s->nb_frames > 0)
            return (long)s->nb_frames;
        if (r->fc->duration > 0)
            return (long)llround(r->fc->duration / (double)AV_TIME_BASE * r->fps);
    }
    return 0;
}

double ft__avm_video_duration(const ft_video_reader *r)
{
    if (!r)
        return 0.0;
    if (r->files)
        return r->nfiles / r->fps;
    if (r->fc && r->vs >= 0) {
        /* the video stream's own length: the file's may be its audio's */
        const AVStream *s = r->fc->streams[r->vs];
        if (s->duration > 0 && s->duration != AV_NOPTS_VALUE)
            return s->duration * av_q2d(s->time_base);
    }
    if (r->fc && r->fc->duration > 0)
        return r->fc->duration / (double)AV_TIME_BASE;
    return 0.0;
}

void ft__avm_video_set_stop(ft_video_reader *r, int (*stop)(void *), void *arg)
{
    if (r) {
        r->stop = stop;
        r->stop_arg = arg;
    }
}

long ft__avm_video_skipped(const ft_video_reader *r)
{
    return r ? r->skipped : 0;
}

void ft__avm_video_close(ft_video_reader *r)
{
    int i;
    if (!r)
        return;
    for (i = 0; i < r->nfiles; i++)
        ft__free(r->files[i]);
    ft__free(r->files);
    sws_freeContext(r->sws);
    av_frame_free(&r->fr);
    av_packet_free(&r->pkt);
    avcodec_free_context(&r->cc);
    if (r->fc)
        avformat_close_input(&r->fc);
    ft_image_destroy(r->img);
    ft_image_destroy(r->shown);
    ft_image_destroy(r->loaded);
    ft__free(r);
}

/* Convert the decoded frame to r->img (RGB), detail set on failure. */
static ft_status ft__to_rgb(ft_video_reader *r, char *detail, size_t cap)
{
    AVFrame *f = r->fr;
    uint8_t *dst[4];
    int ds[4] = {0};
    ft_status st;
    if (f->width < 1 || f->height < 1 || f->width > FT_MAX_DIM || f->height > FT_MAX_DIM - 2) {
        ft__set_detail(detail, cap, "a %d x %d frame (at most %d x %d)", f->width, f->height,
                       FT_MAX_DIM, FT_MAX_DIM - 2);
        return FT_ERR_CORRUPT;
    }
    if (!r->img || r->img->width != f->width || r->img->height != f->height) {
        ft_image_destroy(r->img);
        r->img = NULL;
        /* swscale's SIMD stores run up to 32 bytes past the last pixel:
         * two spare rows (not part of the image) take them. */
        st = ft_image_create(f->width, f->height + 2, 3, &r->img);
        if (st != FT_OK) {
            ft__set_detail(detail, cap, st == FT_ERR_NOMEM
                                            ? "out of memory for a %d x %d frame"
                                            : "cannot hold a %d x %d frame",
                           f->width, f->height);
            return st;
        }
        r->img->height = f->height;
    }
    r->sws = sws_getCachedContext(r->sws, f->width, f->height, (enum AVPixelFormat)f->format,
                                  f->width, f->height, AV_PIX_FMT_RGB24, SWS_BILINEAR, NULL,
                                  NULL, NULL);
    if (!r->sws) {
        /* sws_getContext fails for a pixel format it has no conversion
         * of, or for the memory of its tables */
        const char *fmt = av_get_pix_fmt_name((enum AVPixelFormat)f->format);
        ft__set_detail(detail, cap, "cannot convert %s frames to RGB (or out of memory)",
                       fmt ? fmt : "its");
        return FT_ERR_UNSUPPORTED;
    }
    dst[0] = r->img->data;
    dst[1] = dst[2] = dst[3] = NULL;
    ds[0] = (int)r->img->stride;
    sws_scale(r->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, dst, ds);
    return FT_OK;
}

/* r->img turned upright into r->shown (the display matrix's turn and flip,
 * ft__display_orient). */
static ft_status ft__orient(ft_video_reader *r, char *detail, size_t cap)
{
    const ft_image *s = r->img;
    int w = r->transpose ? s->height : s->width, h = r->transpose ? s->width : s->height;
    int x, y;
    if (!r->shown || r->shown->width != w || r->shown->height != h) {
        ft_status st;
        ft_image_destroy(r->shown);
        r->shown = NULL;
        st = ft_image_create(w, h, 3, &r->shown);
        if (st != FT_OK) {
            ft__set_detail(detail, cap, st == FT_ERR_NOMEM
                                            ? "out of memory for a %d x %d frame"
                                            : "cannot hold a %d x %d frame",
                           w, h);
            return st;
        }
    }
    for (y = 0; y < s->height; y++) {
        const uint8_t *src = s->data + (size_t)y * s->stride;
        for (x = 0; x < s->width; x++, src += 3) {
            int X = r->transpose ? y : x, Y = r->transpose ? x : y;
            uint8_t *d;
            if (r->xneg)
                X = w - 1 - X;
            if (r->yneg)
                Y = h - 1 - Y;
            d = r->shown->data + (size_t)Y * r->shown->stride + (size_t)X * 3;
            d[0] = src[0];
            d[1] = src[1];
            d[2] = src[2];
        }
    }
    return FT_OK;
}

/* The decoder refused a packet or a frame (err, not EAGAIN): a camera's
 * damaged frame is left out and counted (FT_OK); so, for now, is a file's
 * once the decoder took a packet before it (r->bad keeps the first error:
 * the end of a truncated file when no video packet follows, else
 * ft__avm_video_read fails with it); before that the file is corrupt
 * (FT_ERR_CORRUPT, detail set). */
static ft_status ft__decode_error(ft_video_reader *r, int err, char *detail, size_t cap)
{
    if (r->camera) {
        r->skipped++;
        return FT_OK;
    }
    if (r->nread > 0 || r->nsent > 0) {
        if (!r->bad)
            r->bad = err;
        return FT_OK;
    }
    ft__av_detail(detail, cap, "cannot decode the video", err);
    return FT_ERR_CORRUPT;
}

/* The end of a file's frames: FT_OK (no frame), unless a decode error
 * came before any frame did. */
static ft_status ft__video_end(ft_video_reader *r, char *detail, size_t cap)
{
    if (r->bad && r->nread == 0) {
        ft__av_detail(detail, cap, "cannot decode the video", r->bad);
        return FT_ERR_CORRUPT;
    }
    return FT_OK;
}

ft_status ft__avm_video_read(ft_video_reader *r, const ft_image **frame, double *t,
                        char *detail, size_t cap)
{
    int err;
    if (!r || !frame || !t)
        return FT_ERR_INVALID_ARG;
    *frame = NULL;
    if (r->files) {
        ft_status st;
        ft_image *rgb = NULL;
        if (r->next >= r->nfiles)
            return FT_OK;
        ft_image_destroy(r->loaded);
        r->loaded = NULL;
        st = ft_image_load(r->files[r->next], NULL, &r->loaded);
        if (st == FT_OK && r->loaded->channels != 3)
            st = ft_image_convert(r->loaded, 3, &rgb);
        if (st != FT_OK) {
            const char *slash = strrchr(r->files[r->next], '/');
            ft__set_detail(detail, cap, "%s: %s", slash ? slash + 1 : r->files[r->next],
                           ft_strerror(st));
            return st;
        }
        if (rgb) {
            ft_image_destroy(r->loaded);
            r->loaded = rgb;
        }
        *frame = r->loaded;
        *t = r->next / r->fps;
        r->next++;
        return FT_OK;
    }
    for (;;) {
        err = avcodec_receive_frame(r->cc, r->fr);
        if (err == 0) {
            int64_t pts = r->fr->best_effort_timestamp;
            AVRational tb = r->fc->streams[r->vs]->time_base;
            double tt;
            ft_status st;
            if (pts == AV_NOPTS_VALUE) {
                tt = r->nread / r->fps;
            } else {
                if (!r->have_pts0) {
                    r->pts0 = pts;
                    r->have_pts0 = 1;
                }
                tt = (double)(pts - r->pts0) * av_q2d(tb) + r->t_shift;
            }
            if (r->nread > 0 && tt < r->t_last - fmax(2.0 / r->fps, 0.1)) {
                /* a jump back by more than two frames (and 0.1 s) is a new
                 * segment, not jitter: it goes on one frame after the last
                 * one (half-frame steps from there played it fast) */
                r->t_shift += r->t_last + 1.0 / r->fps - tt;
                tt = r->t_last + 1.0 / r->fps;
            } else if (r->nread > 0 && !(tt > r->t_last)) {
                tt = r->t_last + 0.5 / r->fps;  /* keep the order */
            }
            st = ft__to_rgb(r, detail, cap);
            av_frame_unref(r->fr);
            if (st == FT_OK && (r->transpose || r->xneg || r->yneg))
                st = ft__orient(r, detail, cap);
            if (st != FT_OK)
                return st;
            r->t_last = tt;
            r->nread++;
            *frame = r->transpose || r->xneg || r->yneg ? r->shown : r->img;
            *t = tt;
            return FT_OK;
        }
        if (err == AVERROR_EOF)
            return ft__video_end(r, detail, cap);
        if (err != AVERROR(EAGAIN)) {
            if (ft__decode_error(r, err, detail, cap) != FT_OK)
                return FT_ERR_CORRUPT;
            /* draining after the end: the frames still in the decoder */
            if (r->eof_sent && ++r->drain_errors < 64)
                continue;
        }
        if (r->eof_sent)
            return ft__video_end(r, detail, cap);
        err = av_read_frame(r->fc, r->pkt);
        if (r->camera && err == AVERROR(EAGAIN)) {
            /* no frame yet: wait a few ms (a camera sends one every 8-200) */
            struct timespec ts = {0, 4000000L};
            if (r->stop && r->stop(r->stop_arg)) {
                ft__set_detail(detail, cap, "interrupted");
                return FT_ERR_CANCELLED;
            }
            nanosleep(&ts, NULL);
            continue;
        }
        if (r->camera && err < 0 && err != AVERROR_EOF) {
            ft__av_detail(detail, cap,
                          r->nread > 0 ? "the camera stopped" : "cannot read the camera", err);
            return FT_ERR_IO;
        }
        /* a read error after data: the end of a truncated file */
        if (err == AVERROR_EOF ||
            (err < 0 && (r->nread > 0 || r->nsent > 0) && err != AVERROR(EAGAIN))) {
            r->eof_sent = 1;
            avcodec_send_packet(r->cc, NULL);
            continue;
        }
        if (err == AVERROR(EAGAIN))
            continue;
        if (err < 0) {
            ft__av_detail(detail, cap, "cannot read the video", err);
            return FT_ERR_IO;
        }
        if (r->pkt->stream_index == r->vs && r->camera && r->pkt->size == 0) {
            /* a damaged capture (V4L2_BUF_FLAG_ERROR, or not the size the
             * format wants): libavdevice hands it on empty */
            av_packet_unref(r->pkt);
            r->skipped++;
        } else if (r->pkt->stream_index == r->vs) {
            if (r->bad) {
                /* the damage was not the file's end */
                av_packet_unref(r->pkt);
                ft__av_detail(detail, cap, "cannot decode the video", r->bad);
                return FT_ERR_CORRUPT;
            }
            err = avcodec_send_packet(r->cc, r->pkt);
            av_packet_unref(r->pkt);
            if (err == 0)
                r->nsent++;
            else if (err != AVERROR(EAGAIN) && ft__decode_error(r, err, detail, cap) != FT_OK)
                return FT_ERR_CORRUPT;
        } else {
            av_packet_unref(r->pkt);
        }
    }
}

/* ------------------------------------------------------------------ */
/* Audio track                                                          */
/* ------------------------------------------------------------------ */

/* The audio collected so far, on the video's timeline: frame 0 is the
 * video's first frame (or, without a video stream, the audio's own first
 * sample). */
typedef struct {
    ft_audio *a;
    size_t capf;              /* frames allocated */
    size_t lim;               /* frames kept at most */
    int cut;                  /* reaching lim ends the audio (a maximum was
                                 asked for); without, it is too long */
    int full;                 /* lim reached (cut) */
    int64_t tl;               /* timeline frame of the next sample given */
} ft__abuf;

/* Room for a->frames + n frames (n <= lim - frames). */
static ft_status ft__ab_room(ft__abuf *b, size_t n)
{
    ft_audio *a = b->a;
    size_t need = a->frames + n;
    if (need > b->capf) {
        size_t nc = b->capf ? b->capf * 2 : 65536, bytes;
        float *p;
        while (nc < need)
            nc *= 2;
        if (nc > b->lim)
            nc = b->lim;
        if (!ft__mul_size(nc, (size_t)a->channels * sizeof *p, &bytes) ||
            !(p = ft__realloc(a->samples, bytes)))
            return FT_ERR_NOMEM;
        a->samples = p;
        b->capf = nc;
    }
    return FT_OK;
}

/* Append n frames (src NULL: silence) at the timeline's b->tl: the part
 * before frame 0 is dropped, a gap after the last frame is filled with
 * silence. */
static ft_status ft__ab_put(ft__abuf *b, const float *src, size_t n)
{
    ft_audio *a = b->a;
    size_t ch = (size_t)a->channels;
    ft_status st;
    if (b->full)
        return FT_OK;
    if (b->tl < 0) {
        size_t drop = (uint64_t)-b->tl < n ? (size_t)-b->tl : n;
        b->tl += (int64_t)drop;
        n -= drop;
        if (src)
            src += drop * ch;
    }
    while (n > 0 || b->tl > (int64_t)a->frames) {
        /* the gap first, then the samples */
        int gap = b->tl > (int64_t)a->frames;
        size_t m = gap ? (size_t)(b->tl - (int64_t)a->frames) : n;
        if (m > b->lim - a->frames) {
            if (!b->cut)
                return FT_ERR_TOO_LARGE;
            m = b->lim - a->frames;
            b->full = 1;
        }
        st = ft__ab_room(b, m);
        if (st != FT_OK)
            return st;
        if (gap || !src)
            memset(a->samples + a->frames * ch, 0, m * ch * sizeof *a->samples);
        else
            memcpy(a->samples + a->frames * ch, src, m * ch * sizeof *src);
        a->frames += m;
        if (!gap) {
            b->tl += (int64_t)m;
            n -= m;
            if (src)
                src += m * ch;
        }
        if (b->full)
            return FT_OK;
    }
    return FT_OK;
}

/* A gap in the audio's timestamps is filled with silence from this long
 * on (shorter ones are the rounding of timestamps, e.g. to milliseconds
 * in Matroska): the samples stay within it of their time. */
#define FT__AUDIO_GAP_S 0.02

static ft_status ft__read_audio(const char *path, double max_s, ft_audio *out, char *detail,
                                size_t cap)
{
    AVFormatContext *fc = NULL;
    AVCodecContext *cc = NULL;
    const AVCodec *codec = NULL;
    SwrContext *swr = NULL;
    AVPacket *pkt = NULL;
    AVFrame *fr = NULL;
    AVChannelLayout outl;
    AVRational atb;
    float *tmp = NULL;
    int tmpcap = 0, as, vs, err, eof = 0, och, rate, started = 0, have_ref = 0, bad = 0;
    long ngood = 0;
    double ref = 0.0, keep_s;
    ft__abuf b;
    ft_status st = FT_OK;

    if (detail && cap)
        detail[0] = '\0';
    if (!path || !out || !(max_s >= 0.0))
        return FT_ERR_INVALID_ARG;
    memset(out, 0, sizeof *out);
    memset(&b, 0, sizeof b);
    b.a = out;
    pthread_once(&ft__dec_once, ft__dec_init);
    err = avformat_open_input(&fc, path, NULL, NULL);
    if (err < 0) {
        ft__av_detail(detail, cap, "not a media file libavformat reads", err);
        return FT_ERR_FORMAT;
    }
    if (avformat_find_stream_info(fc, NULL) < 0) {
        ft__set_detail(detail, cap, "cannot read the stream information");
        st = FT_ERR_FORMAT;
        goto done;
    }
    as = av_find_best_stream(fc, AVMEDIA_TYPE_AUDIO, -1, -1, &codec, 0);
    if (as < 0 || !codec)
        goto done; /* no audio: out->frames 0 */
    atb = fc->streams[as]->time_base;
    /* the video's first frame is the timeline's 0 (ft__avm_video_read
     * times frames from it); the stream the video reader picks, not a
     * cover picture */
    vs = av_find_best_stream(fc, AVMEDIA_TYPE_VIDEO, -1, -1, NULL, 0);
    if (vs >= 0 && !(fc->streams[vs]->disposition & AV_DISPOSITION_ATTACHED_PIC) &&
        fc->streams[vs]->start_time != AV_NOPTS_VALUE) {
        ref = fc->streams[vs]->start_time * av_q2d(fc->streams[vs]->time_base);
        have_ref = 1;
    }
    cc = avcodec_alloc_context3(codec);
    pkt = av_packet_alloc();
    fr = av_frame_alloc();
    if (!cc || !pkt || !fr) {
        st = FT_ERR_NOMEM;
        goto done;
    }
    avcodec_parameters_to_context(cc, fc->streams[as]->codecpar);
    if (avcodec_open2(cc, codec, NULL) < 0) {
        ft__set_detail(detail, cap, "cannot open the audio decoder");
        st = FT_ERR_UNSUPPORTED;
        goto done;
    }
    if (cc->sample_rate < 1) {
        ft__set_detail(detail, cap, "the audio stream has no sample rate");
        st = FT_ERR_FORMAT;
        goto done;
    }
    och = cc->ch_layout.nb_channels >= 2 ? 2 : 1;
    rate = ft__audio_rate_for(cc->sample_rate);
    av_channel_layout_default(&outl, och);
    if (cc->ch_layout.order == AV_CHANNEL_ORDER_UNSPEC)
        av_channel_layout_default(&cc->ch_layout, cc->ch_layout.nb_channels);
    if (swr_alloc_set_opts2(&swr, &outl, AV_SAMPLE_FMT_FLT, rate, &cc->ch_layout,
                            cc->sample_fmt, cc->sample_rate, 0, NULL) < 0 ||
        swr_init(swr) < 0) {
        ft__set_detail(detail, cap, "cannot convert the audio samples");
        st = FT_ERR_UNSUPPORTED;
        goto done;
    }
    out->channels = och;
    out->sample_rate = rate;
    keep_s = max_s > 0.0 && max_s < FT__AUDIO_MAX_S ? max_s : FT__AUDIO_MAX_S;
    b.lim = (size_t)ceil(keep_s * rate);
    b.cut = max_s > 0.0;
    while (st == FT_OK && !b.full) {
        err = avcodec_receive_frame(cc, fr);
        if (err == 0) {
            int64_t pts = fr->best_effort_timestamp;
            int n = swr_get_out_samples(swr, fr->nb_samples);
            ngood++;
            if (pts != AV_NOPTS_VALUE) {
                /* where this frame's first sample belongs on the timeline,
                 * against where it would come out (after the resampler's
                 * delay) */
                double ts = pts * av_q2d(atb);
                int64_t delay = swr_get_delay(swr, rate), want;
                if (!have_ref) {
                    ref = ts - (started ? (double)(b.tl + delay) / rate : 0.0);
                    have_ref = 1;
                }
                want = llround((ts - ref) * rate);
                if (!started)
                    b.tl = want;
                else if (want - (b.tl + delay) > llround(FT__AUDIO_GAP_S * rate))
                    b.tl = want - delay;
            }
            started = 1;
            if (n > tmpcap) {
                float *p = ft__realloc(tmp, (size_t)n * (size_t)och * sizeof *p);
                if (!p) {
                    st = FT_ERR_NOMEM;
                    break;
                }
                tmp = p;
                tmpcap = n;
            }
            {
                uint8_t *o[1] = {(uint8_t *)tmp};
                n = swr_convert(swr, o, tmpcap, (const uint8_t **)fr->extended_data,
                                fr->nb_samples);
            }
            av_frame_unref(fr);
            if (n > 0)
                st = ft__ab_put(&b, tmp, (size_t)n);
            continue;
        }
        if (err == AVERROR_EOF)
            break;
        if (err != AVERROR(EAGAIN)) {
            /* after good data: the end of a truncated file, unless another
             * audio packet follows */
            if (ngood == 0) {
                ft__av_detail(detail, cap, "cannot decode the audio", err);
                st = FT_ERR_CORRUPT;
                break;
            }
            if (!bad)
                bad = err;
        }
        if (eof)
            break;
        err = av_read_frame(fc, pkt);
        if (err < 0) {
            eof = 1;
            avcodec_send_packet(cc, NULL);
            continue;
        }
        if (pkt->stream_index == as) {
            if (bad) {
                av_packet_unref(pkt);
                ft__av_detail(detail, cap, "cannot decode the audio", bad);
                st = FT_ERR_CORRUPT;
                break;
            }
            err = avcodec_send_packet(cc, pkt);
            if (err < 0 && err != AVERROR(EAGAIN)) {
                if (ngood == 0) {
                    av_packet_unref(pkt);
                    ft__av_detail(detail, cap, "cannot decode the audio", err);
                    st = FT_ERR_CORRUPT;
                    break;
                }
                bad = err;
            }
        }
        av_packet_unref(pkt);
    }
    /* what the resampler still holds */
    while (st == FT_OK && !b.full && tmp) {
        uint8_t *o[1] = {(uint8_t *)tmp};
        int n = swr_convert(swr, o, tmpcap, NULL, 0);
        if (n <= 0)
            break;
        st = ft__ab_put(&b, tmp, (size_t)n);
    }
    if (st == FT_ERR_TOO_LARGE)
        ft__set_detail(detail, cap, "audio longer than %d s", FT__AUDIO_MAX_S);
    else if (st == FT_ERR_NOMEM)
        ft__set_detail(detail, cap, "out of memory for the audio track");
done:
    ft__free(tmp);
    swr_free(&swr);
    av_frame_free(&fr);
    av_packet_free(&pkt);
    avcodec_free_context(&cc);
    if (fc)
        avformat_close_input(&fc);
    if (st != FT_OK)
        ft_audio_free(out);
    return st;
}

ft_status ft__avm_read_audio(const char *path, ft_audio *out, char *detail, size_t cap)
{
    return ft__read_audio(path, 0.0, out, detail, cap);
}

ft_status ft__avm_read_audio_max(const char *path, double max_s, ft_audio *out, char *detail,
                                 size_t cap)
{
    return ft__read_audio(path, max_s, out, detail, cap);
}
