/* Animated WebP through libwebp's WebPAnimEncoder (libwebpmux), streamed
 * in chunks.
 *
 * WebPAnimEncoder keeps every compressed frame until it assembles the
 * file, so a long clip is encoded in chunks: each chunk is its own
 * WebPAnimEncoder (its first frame a full keyframe), assembled when it
 * holds about FT__WEBP_CHUNK_BYTES of compressed frames; its frames are
 * read back with libwebpdemux (payload, offsets, duration, blend/dispose)
 * and appended as ANMF chunks to the file, which starts with a RIFF
 * header, VP8X and ANIM written at the first flush; the RIFF size and the
 * VP8X alpha flag are patched at the end (the output is a temporary file;
 * a direct output (stdout, FIFO) and finish() go through a scratch file
 * that is copied at the end). A clip that fits in one chunk is assembled
 * once and written as is (the bytes WebPAnimEncoderAssemble gives).
 * The last frame of a chunk is given its end by the next frame's
 * timestamp (the chunk is flushed when that frame arrives). libwebp does
 * all the encoding; only the RIFF framing is ours. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <unistd.h>

#include <webp/demux.h>
#include <webp/encode.h>
#include <webp/mux.h>

#include "../core/ft_internal.h"
#include "encode_internal.h"

/* Compressed bytes a chunk holds before it is flushed. */
#define FT__WEBP_CHUNK_BYTES (4u << 20)
#define FT__WEBP_MIN_FRAMES 16
#define FT__WEBP_MAX_FRAMES 2048
#define FT__WEBP_HEADER 44 /* RIFF(12) + VP8X(18) + ANIM(14) */
#define FT__WEBP_MAX_FILE 0xFFFFFFF0u

int ft__webp_chunk_frames = 0;

typedef struct {
    WebPAnimEncoderOptions eo;
    WebPConfig config;
    WebPAnimEncoder *enc; /* the current chunk */
    int chunk_t0;         /* its first frame's timestamp (clip-relative) */
    int chunk_n;          /* frames added to it */
    int chunk_max;        /* frames it takes before a flush */
    int nchunks;          /* chunks flushed */
    ft_output *spool;     /* scratch file (finish(), direct outputs) */
    ft_output *sink;      /* w->out or spool; NULL before the first flush */
    uint64_t size;        /* bytes written to sink */
    unsigned alpha;       /* some frame has alpha: VP8X flag */
    WebPData key;         /* a chunk's first frame as a still (alpha) */
    int nomem;            /* an allocation in libwebp failed (ft__webp_fail) */
} ft__webp_state;

/* libwebp failed. A failed allocation inside it comes back as a mux or
 * encoding error ("ERROR adding frame. WebPMuxError: -1.", often from a
 * later call than the one whose allocation failed: libwebp drops a
 * candidate encoding it could not store and trips over it when the frame
 * is pushed), or as the picture's VP8_ENC_ERROR_OUT_OF_MEMORY. The failed
 * malloc leaves errno at ENOMEM: s->nomem records it after every libwebp
 * call (errno cleared before each). That is out of memory; anything else
 * is "WebP: <libwebp's text>". */
static ft_status ft__webp_fail(ft_anim_writer *w, ft__webp_state *s, const char *what,
                               int pic_err)
{
    if (s->nomem || errno == ENOMEM || pic_err == VP8_ENC_ERROR_OUT_OF_MEMORY) {
        w->detail[0] = '\0'; /* "out of memory" */
        return FT_ERR_NOMEM;
    }
    ft__set_detail(w->detail, sizeof w->detail, "WebP: %s", what);
    return FT_ERR_ENCODE;
}


static ft_status ft__webp_new_encoder(ft_anim_writer *w, ft__webp_state *s)
{
    s->enc = WebPAnimEncoderNew(w->width, w->height, &s->eo);
    return s->enc ? FT_OK : FT_ERR_NOMEM;
}

static int ft__webp_limit(double bytes_per_frame)
{
    double n;
    if (ft__webp_chunk_frames > 0)
        return ft__webp_chunk_frames;
    if (bytes_per_frame < 1)
        bytes_per_frame = 1;
    n = FT__WEBP_CHUNK_BYTES / bytes_per_frame;
    if (n < FT__WEBP_MIN_FRAMES)
        n = FT__WEBP_MIN_FRAMES;
    if (n > FT__WEBP_MAX_FRAMES)
        n = FT__WEBP_MAX_FRAMES;
    return (int)n;
}

static ft_status ft__webp_create(ft_anim_writer *w, void **state)
{
    ft__webp_state *s;
    int q = w->opts.quality;
    ft_status st;

    s = ft__calloc(1, sizeof *s);
    if (!s)
        return FT_ERR_NOMEM;
    WebPDataInit(&s->key);
    if (!WebPAnimEncoderOptionsInit(&s->eo) || !WebPConfigInit(&s->config)) {
        ft__free(s);
        return FT_ERR_INTERNAL;
    }
    s->eo.anim_params.loop_count = w->opts.loop_count;
    s->eo.anim_params.bgcolor = 0xFFFFFFFFu;
    s->eo.allow_mixed = 0;
    if (q >= 100) {
        /* Lossless at a moderate effort. */
        WebPConfigLosslessPreset(&s->config, 4);
    } else {
        if (!WebPConfigPreset(&s->config, WEBP_PRESET_DRAWING, (float)q)) {
            ft__free(s);
            return FT_ERR_INTERNAL;
        }
        s->config.method = 4;
    }
    s->config.thread_level = ft__enc_threads(w->opts.threads) > 1;
    if (!WebPValidateConfig(&s->config)) {
        ft__free(s);
        return FT_ERR_INTERNAL;
    }
    /* first guess: 1/16 byte per pixel and frame (a face clip at 512 px
     * takes ~4 KB a frame; later chunks use the measured rate) */
    s->chunk_max = ft__webp_limit((double)w->width * w->height / 16.0 + 256);
    st = ft__webp_new_encoder(w, s);
    if (st != FT_OK) {
        ft__free(s);
        return st;
    }
    *state = s;
    return FT_OK;
}

static void ft__le(uint8_t *p, uint32_t v, int n)
{
    int i;
    for (i = 0; i < n; i++)
        p[i] = (uint8_t)(v >> (8 * i));
}

static ft_status ft__webp_put(ft_anim_writer *w, ft__webp_state *s,
                              const void *buf, size_t len)
{
    ft_status st;
    if (s->size + len > FT__WEBP_MAX_FILE) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "WebP: the file would exceed 4 GB");
        return FT_ERR_RANGE;
    }
    st = ft_output_write(s->sink, buf, len);
    if (st != FT_OK)
        ft__set_detail(w->detail, sizeof w->detail, "cannot write %s: %s",
                       s->sink == w->out ? ft__enc_out_name(w)
                                         : "a scratch file",
                       strerror(errno));
    else
        s->size += len;
    return st;
}

/* The sink and the file's header (RIFF size and alpha flag patched at
 * the end). */
static ft_status ft__webp_open_sink(ft_anim_writer *w, ft__webp_state *s)
{
    uint8_t h[FT__WEBP_HEADER];
    ft_status st;

    if (w->out && !ft_output_is_direct(w->out)) {
        s->sink = w->out;
    } else {
        st = ft_output_open_scratch(&s->spool);
        if (st != FT_OK) {
            ft__set_detail(w->detail, sizeof w->detail, "%s", ft_last_error());
            return st;
        }
        s->sink = s->spool;
    }
    memcpy(h, "RIFF", 4);
    ft__le(h + 4, 0, 4);
    memcpy(h + 8, "WEBPVP8X", 8);
    ft__le(h + 16, 10, 4);
    ft__le(h + 20, ANIMATION_FLAG, 4);
    ft__le(h + 24, (uint32_t)(w->width - 1), 3);
    ft__le(h + 27, (uint32_t)(w->height - 1), 3);
    memcpy(h + 30, "ANIM", 4);
    ft__le(h + 34, 6, 4);
    ft__le(h + 38, s->eo.anim_params.bgcolor, 4);
    ft__le(h + 42, (uint32_t)s->eo.anim_params.loop_count, 2);
    return ft__webp_put(w, s, h, sizeof h);
}

/* One ANMF chunk. */
static ft_status ft__webp_put_frame(ft_anim_writer *w, ft__webp_state *s,
                                    const WebPIterator *it,
                                    const WebPData *payload, int x, int y,
                                    int fw, int fh, int duration, int blend)
{
    uint8_t h[24];
    static const uint8_t pad = 0;
    size_t len = payload->size + (payload->size & 1);
    ft_status st;

    if (duration < 0 || duration > 0xFFFFFF) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "WebP: a frame lasts over %d ms", 0xFFFFFF);
        return FT_ERR_RANGE;
    }
    if (len > FT__WEBP_MAX_FILE) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "WebP: the file would exceed 4 GB");
        return FT_ERR_RANGE;
    }
    memcpy(h, "ANMF", 4);
    ft__le(h + 4, (uint32_t)(16 + len), 4);
    ft__le(h + 8, (uint32_t)(x / 2), 3);
    ft__le(h + 11, (uint32_t)(y / 2), 3);
    ft__le(h + 14, (uint32_t)(fw - 1), 3);
    ft__le(h + 17, (uint32_t)(fh - 1), 3);
    ft__le(h + 20, (uint32_t)duration, 3);
    h[23] = (uint8_t)((blend ? 0 : 2) |
                      (it->dispose_method == WEBP_MUX_DISPOSE_BACKGROUND ? 1
                                                                         : 0));
    st = ft__webp_put(w, s, h, sizeof h);
    if (st == FT_OK)
        st = ft__webp_put(w, s, payload->bytes, payload->size);
    if (st == FT_OK && (payload->size & 1))
        st = ft__webp_put(w, s, &pad, 1);
    return st;
}

/* Assemble the current chunk (its last frame ends at `end`, relative to
 * the chunk's start) and append its frames to the sink. */
static ft_status ft__webp_flush(ft_anim_writer *w, ft__webp_state *s, int end)
{
    WebPData data;
    WebPDemuxer *dmx = NULL, *kdmx = NULL;
    WebPIterator it, kit;
    ft_status st = FT_OK;
    uint32_t flags;
    int first = 1, have_it = 0, have_kit = 0;

    WebPDataInit(&data);
    memset(&it, 0, sizeof it);
    memset(&kit, 0, sizeof kit);
    errno = 0;
    if (!WebPAnimEncoderAdd(s->enc, NULL, end, NULL) ||
        !WebPAnimEncoderAssemble(s->enc, &data)) {
        WebPDataClear(&data);
        return ft__webp_fail(w, s, WebPAnimEncoderGetError(s->enc), 0);
    }
    WebPAnimEncoderDelete(s->enc);
    s->enc = NULL;
    if (!s->sink)
        st = ft__webp_open_sink(w, s);
    if (st == FT_OK && (!(dmx = WebPDemux(&data)) ||
                        !(have_it = WebPDemuxGetFrame(dmx, 1, &it)))) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "WebP: cannot read back an assembled chunk");
        st = FT_ERR_ENCODE;
    }
    if (st == FT_OK) {
        flags = WebPDemuxGetI(dmx, WEBP_FF_FORMAT_FLAGS);
        if (flags & ALPHA_FLAG)
            s->alpha = 1;
        do {
            WebPData pl = it.fragment;
            int x = it.x_offset, y = it.y_offset, fw = it.width,
                fh = it.height;
            int dur = (flags & ANIMATION_FLAG) ? it.duration : end;
            if (it.has_alpha)
                s->alpha = 1;
            /* A chunk's first frame was encoded over a transparent canvas:
             * after earlier chunks it must cover the canvas. It is smaller
             * only when the rest is transparent; then use the frame's
             * full-canvas still. */
            if (first && s->nchunks > 0 &&
                (x || y || fw != w->width || fh != w->height)) {
                if (!s->key.size || !(kdmx = WebPDemux(&s->key)) ||
                    !(have_kit = WebPDemuxGetFrame(kdmx, 1, &kit)) ||
                    kit.width != w->width || kit.height != w->height) {
                    ft__set_detail(w->detail, sizeof w->detail,
                                   "WebP: a chunk's first frame is partial");
                    st = FT_ERR_ENCODE;
                    break;
                }
                pl = kit.fragment;
                x = y = 0;
                fw = w->width;
                fh = w->height;
            }
            /* ... and replace the canvas (it was encoded over a
             * transparent one), whatever blending the encoder chose */
            st = ft__webp_put_frame(w, s, &it, &pl, x, y, fw, fh, dur,
                                    it.blend_method == WEBP_MUX_BLEND &&
                                        !(first && s->nchunks > 0));
            first = 0;
        } while (st == FT_OK && WebPDemuxNextFrame(&it));
    }
    if (st == FT_OK) {
        s->chunk_max = ft__webp_limit((double)data.size / s->chunk_n);
        s->nchunks++;
    }
    if (have_kit)
        WebPDemuxReleaseIterator(&kit);
    WebPDemuxDelete(kdmx);
    if (have_it)
        WebPDemuxReleaseIterator(&it);
    WebPDemuxDelete(dmx);
    WebPDataClear(&data);
    WebPDataClear(&s->key);
    return st;
}

static int ft__webp_has_alpha(const ft_image *f)
{
    int x, y;
    if (f->channels != 4)
        return 0;
    for (y = 0; y < f->height; y++) {
        const uint8_t *p = f->data + (ptrdiff_t)y * f->stride;
        for (x = 0; x < f->width; x++)
            if (p[4 * x + 3] != 255)
                return 1;
    }
    return 0;
}

static ft_status ft__webp_add(ft_anim_writer *w, void *state,
                              const ft_image *frame, int ts)
{
    ft__webp_state *s = state;
    WebPPicture pic;
    int ok;
    ft_status st;

    if (frame->stride > (ptrdiff_t)0x7fffffff)
        return FT_ERR_TOO_LARGE;
    if (s->chunk_n >= s->chunk_max) {
        st = ft__webp_flush(w, s, ts - s->chunk_t0);
        if (st == FT_OK)
            st = ft__webp_new_encoder(w, s);
        if (st != FT_OK)
            return st;
        s->chunk_t0 = ts;
        s->chunk_n = 0;
    }
    if (!WebPPictureInit(&pic))
        return FT_ERR_INTERNAL;
    pic.width = frame->width;
    pic.height = frame->height;
    pic.use_argb = 1;
    ok = frame->channels == 4
             ? WebPPictureImportRGBA(&pic, frame->data, (int)frame->stride)
             : WebPPictureImportRGB(&pic, frame->data, (int)frame->stride);
    if (!ok) {
        WebPPictureFree(&pic);
        return FT_ERR_NOMEM;
    }
    if (s->chunk_n == 0 && s->nchunks > 0 && ft__webp_has_alpha(frame)) {
        /* see ft__webp_flush: a full-canvas still of this frame */
        WebPMemoryWriter mw;
        WebPMemoryWriterInit(&mw);
        pic.writer = WebPMemoryWrite;
        pic.custom_ptr = &mw;
        errno = 0;
        ok = WebPEncode(&s->config, &pic);
        s->nomem |= errno == ENOMEM;
        pic.writer = NULL;
        pic.custom_ptr = NULL;
        if (!ok) {
            int pic_err = (int)pic.error_code;
            WebPMemoryWriterClear(&mw);
            WebPPictureFree(&pic);
            return ft__webp_fail(w, s, "cannot encode a key frame", pic_err);
        }
        WebPDataClear(&s->key);
        s->key.bytes = mw.mem;
        s->key.size = mw.size;
    }
    errno = 0;
    ok = WebPAnimEncoderAdd(s->enc, &pic, ts - s->chunk_t0, &s->config);
    s->nomem |= errno == ENOMEM;
    {
        int pic_err = (int)pic.error_code;
        WebPPictureFree(&pic);
        if (!ok)
            return ft__webp_fail(w, s, WebPAnimEncoderGetError(s->enc), pic_err);
    }
    s->chunk_n++;
    return FT_OK;
}

/* Patch the RIFF size and the VP8X flags; copy a spool to w->out. */
static ft_status ft__webp_end_file(ft_anim_writer *w, ft__webp_state *s)
{
    uint8_t b[4], *buf;
    int fd = ft_output_fd(s->sink);
    uint64_t left = s->size;
    off_t off = 0;
    ft_status st = FT_OK;
    size_t cap = (size_t)1 << 16;

    ft__le(b, (uint32_t)(s->size - 8), 4);
    if (pwrite(fd, b, 4, 4) != 4)
        st = FT_ERR_IO;
    ft__le(b, ANIMATION_FLAG | (s->alpha ? ALPHA_FLAG : 0), 4);
    if (st == FT_OK && pwrite(fd, b, 4, 20) != 4)
        st = FT_ERR_IO;
    if (st != FT_OK) {
        ft__set_detail(w->detail, sizeof w->detail, "cannot write %s: %s",
                       s->sink == w->out ? ft__enc_out_name(w)
                                         : "a scratch file",
                       strerror(errno));
        return st;
    }
    if (s->sink != s->spool)
        return FT_OK;
    /* the scratch file is open write-only: read it by its name */
    fd = open(ft_output_temp_path(s->spool), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "cannot read a scratch file: %s", strerror(errno));
        return FT_ERR_IO;
    }
    buf = ft__malloc(cap);
    if (!buf) {
        close(fd);
        return FT_ERR_NOMEM;
    }
    while (st == FT_OK && left > 0) {
        size_t k = left < cap ? (size_t)left : cap;
        ssize_t r = pread(fd, buf, k, off);
        if (r <= 0) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "cannot read a scratch file: %s",
                           r < 0 ? strerror(errno) : "truncated");
            st = FT_ERR_IO;
            break;
        }
        st = ft__enc_write(w, buf, (size_t)r);
        left -= (uint64_t)r;
        off += r;
    }
    ft__free(buf);
    close(fd);
    return st;
}

static ft_status ft__webp_finish(ft_anim_writer *w, void *state,
                                 const int *ts, int n, int end)
{
    ft__webp_state *s = state;
    WebPData data;
    ft_status st;
    (void)ts;
    (void)n;

    if (s->sink) { /* chunks were written: the last one, then the header */
        st = ft__webp_flush(w, s, end - s->chunk_t0);
        return st == FT_OK ? ft__webp_end_file(w, s) : st;
    }
    WebPDataInit(&data);
    errno = 0;
    if (!WebPAnimEncoderAdd(s->enc, NULL, end, NULL) ||
        !WebPAnimEncoderAssemble(s->enc, &data)) {
        WebPDataClear(&data);
        return ft__webp_fail(w, s, WebPAnimEncoderGetError(s->enc), 0);
    }
    st = ft__enc_write(w, data.bytes, data.size);
    WebPDataClear(&data);
    return st;
}

static void ft__webp_destroy(void *state)
{
    ft__webp_state *s = state;
    WebPAnimEncoderDelete(s->enc);
    ft_output_abort(s->spool);
    WebPDataClear(&s->key);
    ft__free(s);
}

const ft__enc_backend ft__enc_webp = {ft__webp_create, NULL, ft__webp_add,
                                      NULL, ft__webp_finish, ft__webp_destroy};
