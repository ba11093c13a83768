/* Animation writers: format choice, frame/timestamp validation, dispatch
 * to one backend per format (enc_gif.c, enc_av.c, enc_webp.c, enc_png.c). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../core/ft_internal.h"
#include "encode_internal.h"
#include "av/av_module.h"

/* Timestamps up to ~11.6 days: keeps every centisecond/pts sum in int. */
#define FT__ENC_MAX_MS 1000000000

static const struct {
    ft_anim_format f;
    const char *name, *ext;
    int stdout_ok;
} ft__formats[] = {
    {FT_ANIM_PNG_FRAMES, "png", "", 0},
    {FT_ANIM_GIF, "gif", ".gif", 1},
    {FT_ANIM_MP4, "mp4", ".mp4", 1},
    {FT_ANIM_WEBM, "webm", ".webm", 1},
    {FT_ANIM_WEBP, "webp", ".webp", 1},
};
#define FT__NFORMATS (sizeof ft__formats / sizeof ft__formats[0])

ft_anim_format ft_anim_format_from_path(const char *path)
{
    size_t n, i;
    const char *dot, *slash;
    struct stat sb;

    if (!path || !*path)
        return FT_ANIM_UNKNOWN;
    n = strlen(path);
    if (path[n - 1] == '/')
        return FT_ANIM_PNG_FRAMES;
    if (strcmp(path, "-") != 0 && stat(path, &sb) == 0 && S_ISDIR(sb.st_mode))
        return FT_ANIM_PNG_FRAMES;
    dot = strrchr(path, '.');
    slash = strrchr(path, '/');
    if (!dot || (slash && dot < slash))
        return FT_ANIM_UNKNOWN;
    for (i = 0; i < FT__NFORMATS; i++)
        if (ft__formats[i].ext[0] && strcasecmp(dot, ft__formats[i].ext) == 0)
            return ft__formats[i].f;
    if (strcasecmp(dot, ".m4v") == 0)
        return FT_ANIM_MP4;
    return FT_ANIM_UNKNOWN;
}

ft_anim_format ft_anim_format_from_name(const char *name)
{
    size_t i;
    if (!name)
        return FT_ANIM_UNKNOWN;
    if (*name == '.')
        name++;
    for (i = 0; i < FT__NFORMATS; i++)
        if (strcasecmp(name, ft__formats[i].name) == 0)
            return ft__formats[i].f;
    if (strcasecmp(name, "frames") == 0)
        return FT_ANIM_PNG_FRAMES;
    return FT_ANIM_UNKNOWN;
}

const char *ft_anim_format_name(ft_anim_format f)
{
    size_t i;
    for (i = 0; i < FT__NFORMATS; i++)
        if (ft__formats[i].f == f)
            return ft__formats[i].name;
    return "unknown";
}

const char *ft_anim_format_extension(ft_anim_format f)
{
    size_t i;
    for (i = 0; i < FT__NFORMATS; i++)
        if (ft__formats[i].f == f)
            return ft__formats[i].ext;
    return "";
}

int ft_anim_format_supports_stdout(ft_anim_format f)
{
    size_t i;
    for (i = 0; i < FT__NFORMATS; i++)
        if (ft__formats[i].f == f)
            return ft__formats[i].stdout_ok;
    return 0;
}

void ft_anim_opts_init(ft_anim_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->format = FT_ANIM_UNKNOWN;
    o->loop_count = 0;
    o->quality = 80;
    o->threads = 0;
    o->gif_palette = FT_GIF_PALETTE_AUTO;
}

int ft__enc_threads(int requested)
{
    long n;
    if (requested > 0)
        return requested > 16 ? 16 : requested;
    n = sysconf(_SC_NPROCESSORS_ONLN);
    if (n < 1)
        n = 1;
    return n > 16 ? 16 : (int)n;
}

void ft__enc_pack(const ft_image *src, uint8_t *dst, int dc, int dw, int dh)
{
    int x, y, sc = src->channels;
    size_t drow = (size_t)dw * (size_t)dc;
    for (y = 0; y < dh; y++) {
        const uint8_t *s =
            src->data + (ptrdiff_t)(y < src->height ? y : src->height - 1) *
                            src->stride;
        uint8_t *d = dst + (size_t)y * drow;
        if (sc == dc) {
            memcpy(d, s, (size_t)src->width * (size_t)sc);
        } else if (sc == 3) { /* RGB -> RGBA */
            for (x = 0; x < src->width; x++) {
                d[4 * x] = s[3 * x];
                d[4 * x + 1] = s[3 * x + 1];
                d[4 * x + 2] = s[3 * x + 2];
                d[4 * x + 3] = 255;
            }
        } else { /* RGBA -> RGB over white */
            for (x = 0; x < src->width; x++) {
                unsigned a = s[4 * x + 3], k;
                for (k = 0; k < 3; k++)
                    d[3 * x + k] = ft__over_white(s[4 * x + k], a);
            }
        }
        for (x = src->width; x < dw; x++)
            memcpy(d + (size_t)x * dc, d + (size_t)(src->width - 1) * dc,
                   (size_t)dc);
    }
}

static const ft__enc_backend *ft__backend(ft_anim_format f)
{
    switch (f) {
    case FT_ANIM_GIF:
        return &ft__enc_gif;
    case FT_ANIM_WEBP:
        return &ft__enc_webp;
    case FT_ANIM_PNG_FRAMES:
        return &ft__enc_png;
    case FT_ANIM_MP4:
        return &ft__enc_mp4;
    case FT_ANIM_WEBM:
        return &ft__enc_webm;
    default:
        return NULL;
    }
}

ft_status ft_anim_format_check(ft_anim_format f)
{
    char detail[FT__ERR_CAP] = "";
    if (!ft__backend(f))
        return ft__fail_status(FT_ERR_INVALID_ARG);
    if ((f == FT_ANIM_MP4 || f == FT_ANIM_WEBM) &&
        !ft__av_module_get(detail, sizeof detail))
        return ft__fail_detail(FT_ERR_UNSUPPORTED, detail);
    return FT_OK;
}

ft_status ft_anim_writer_create(int width, int height, const ft_anim_opts *opts,
                                ft_anim_writer **out)
{
    ft_anim_writer *w;
    ft_status st;

    if (!out)
        return ft__fail_status(FT_ERR_INVALID_ARG);
    *out = NULL;
    if (!opts || width < 1 || height < 1 || width > FT_MAX_DIM ||
        height > FT_MAX_DIM || opts->quality < 0 || opts->quality > 100 ||
        opts->loop_count < 0 || opts->threads < 0 ||
        (int)opts->gif_palette < (int)FT_GIF_PALETTE_AUTO ||
        (int)opts->gif_palette > (int)FT_GIF_PALETTE_PER_FRAME)
        return ft__fail_status(FT_ERR_INVALID_ARG);
    if (!ft__backend(opts->format))
        return ft__fail_status(FT_ERR_INVALID_ARG);
    if ((opts->format == FT_ANIM_MP4 || opts->format == FT_ANIM_WEBM) &&
        (width < 2 || height < 2))
        return ft__fail_status(FT_ERR_INVALID_ARG);
    if ((opts->format == FT_ANIM_WEBP && (width > 16383 || height > 16383)) ||
        (opts->format == FT_ANIM_MP4 && (width > 8192 || height > 8192)))
        return ft__fail_status(FT_ERR_INVALID_ARG);
    w = ft__calloc(1, sizeof *w);
    if (!w)
        return ft__fail_status(FT_ERR_NOMEM);
    w->width = width;
    w->height = height;
    w->opts = *opts;
    w->be = ft__backend(opts->format);
    st = w->be->create(w, &w->state);
    if (st != FT_OK) {
        ft__fail_detail(st, w->detail);
        ft__free(w);
        return st;
    }
    *out = w;
    return FT_OK;
}

/* 1 when frame is a grey, RGB or RGBA image of the writer's size; else 0
 * with the writer's detail set (frames and palette samples alike). */
static int ft__frame_fits(ft_anim_writer *w, const ft_image *frame)
{
    if (!frame || !frame->data || frame->width != w->width ||
        frame->height != w->height ||
        (frame->channels != 1 && frame->channels != 3 &&
         frame->channels != 4) ||
        frame->stride < (ptrdiff_t)frame->width * frame->channels) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "frame must be %dx%d grey, RGB or RGBA", w->width,
                       w->height);
        return 0;
    }
    return 1;
}

static ft_status ft__anim_writer_add_impl(ft_anim_writer *w, const ft_image *frame,
                             int timestamp_ms)
{
    ft_image *conv = NULL;
    ft_status st;

    if (!w)
        return FT_ERR_INVALID_ARG;
    if (w->failed || w->finished) {
        ft__set_detail(w->detail, sizeof w->detail, "%s",
                       w->finished ? "writer already finished"
                                   : "writer failed earlier");
        return FT_ERR_INVALID_ARG;
    }
    if (!ft__frame_fits(w, frame))
        return FT_ERR_INVALID_ARG;
    if (timestamp_ms > FT__ENC_MAX_MS) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "timestamp %d ms is over the %d ms limit", timestamp_ms,
                       FT__ENC_MAX_MS);
        return FT_ERR_RANGE;
    }
    if (timestamp_ms < 0 ||
        (w->nframes > 0 && timestamp_ms <= w->ts[w->nframes - 1])) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "timestamp %d ms does not follow %d ms", timestamp_ms,
                       w->nframes ? w->ts[w->nframes - 1] : 0);
        return FT_ERR_INVALID_ARG;
    }
    if (w->nframes == w->cap) {
        int ncap = w->cap ? w->cap * 2 : 64;
        int *nts;
        if (w->cap > (1 << 24)) {
            ft__set_detail(w->detail, sizeof w->detail, "too many frames");
            return FT_ERR_RANGE;
        }
        nts = ft__realloc(w->ts, (size_t)ncap * sizeof *nts);
        if (!nts)
            return FT_ERR_NOMEM;
        w->ts = nts;
        w->cap = ncap;
    }
    if (frame->channels == 1) {
        st = ft_image_convert(frame, 3, &conv);
        if (st != FT_OK)
            return st;
        frame = conv;
    }
    st = w->be->add(w, w->state, frame,
                    timestamp_ms - (w->nframes ? w->ts[0] : timestamp_ms));
    ft_image_destroy(conv);
    if (st != FT_OK) {
        w->failed = 1;
        return st;
    }
    w->ts[w->nframes++] = timestamp_ms;
    return FT_OK;
}

ft_status ft_anim_writer_add(ft_anim_writer *w, const ft_image *frame,
                             int timestamp_ms)
{
    if (w)
        w->detail[0] = '\0';
    ft_status st = ft__anim_writer_add_impl(w, frame, timestamp_ms);
    return ft__fail_detail(st, w ? w->detail : NULL);
}

ft_status ft__enc_write(ft_anim_writer *w, const void *buf, size_t len)
{
    ft_status st = ft_output_write(w->out, buf, len);
    if (st != FT_OK)
        ft__set_detail(w->detail, sizeof w->detail, "cannot write %s: %s",
                       ft__enc_out_name(w), strerror(errno));
    return st;
}

const char *ft__enc_out_name(const ft_anim_writer *w)
{
    if (!w->path)
        return "the output";
    return strcmp(w->path, "-") == 0 ? "standard output" : w->path;
}

/* Open the destination (both modes). */
static ft_status ft__enc_open_out(ft_anim_writer *w, const char *path)
{
    ft_status st;
    if (!path || !*path) {
        ft__set_detail(w->detail, sizeof w->detail, "no output path");
        return FT_ERR_INVALID_ARG;
    }
    if (strcmp(path, "-") == 0 &&
        !ft_anim_format_supports_stdout(w->opts.format)) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "%s output cannot go to stdout",
                       ft_anim_format_name(w->opts.format));
        return FT_ERR_INVALID_ARG;
    }
    if (w->opts.format == FT_ANIM_PNG_FRAMES &&
        !ft__enc_png_folder_ok(w, path))
        return FT_ERR_IO;
    ft__free(w->path);
    w->path = ft__strdup(path);
    if (!w->path)
        return FT_ERR_NOMEM;
    st = ft_output_open(path,
                        w->opts.format == FT_ANIM_PNG_FRAMES ? FT_OUTPUT_FOLDER
                                                             : FT_OUTPUT_FILE,
                        &w->out);
    if (st != FT_OK)
        ft__set_detail(w->detail, sizeof w->detail, "%s", ft_last_error());
    return st;
}

static ft_status ft__anim_writer_start_impl(ft_anim_writer *w, const char *path)
{
    ft_status st;
    if (!w)
        return FT_ERR_INVALID_ARG;
    if (w->failed || w->finished || w->out || w->nframes > 0) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "start must come before the first frame, once");
        return FT_ERR_INVALID_ARG;
    }
    st = ft__enc_open_out(w, path);
    if (st == FT_OK) {
        w->streaming = 1;
        if (w->be->start)
            st = w->be->start(w, w->state);
    }
    if (st != FT_OK) {
        w->failed = 1;
        ft_output_abort(w->out);
        w->out = NULL;
    }
    return st;
}

ft_status ft_anim_writer_start(ft_anim_writer *w, const char *path)
{
    if (w)
        w->detail[0] = '\0';
    ft_status st = ft__anim_writer_start_impl(w, path);
    return ft__fail_detail(st, w ? w->detail : NULL);
}

static ft_status ft__anim_writer_add_sample_impl(ft_anim_writer *w, const ft_image *frame)
{
    ft_image *conv = NULL;
    ft_status st;
    if (!w)
        return FT_ERR_INVALID_ARG;
    if (w->failed || w->finished || w->nframes > 0) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "samples must come before the first frame");
        return FT_ERR_INVALID_ARG;
    }
    if (!ft__frame_fits(w, frame))
        return FT_ERR_INVALID_ARG;
    if (!w->be->sample)
        return FT_OK;
    if (frame->channels == 1) {
        st = ft_image_convert(frame, 3, &conv);
        if (st != FT_OK)
            return st;
        frame = conv;
    }
    st = w->be->sample(w, w->state, frame);
    ft_image_destroy(conv);
    return st;
}

ft_status ft_anim_writer_add_sample(ft_anim_writer *w, const ft_image *frame)
{
    if (w)
        w->detail[0] = '\0';
    ft_status st = ft__anim_writer_add_sample_impl(w, frame);
    return ft__fail_detail(st, w ? w->detail : NULL);
}

/* The end of both modes: the backend writes what it holds, then the output
 * is committed (or dropped on failure). */
static ft_status ft__enc_end(ft_anim_writer *w, int end_ms)
{
    int *rel;
    int i;
    ft_status st;

    rel = ft__alloc_array((size_t)w->nframes, sizeof *rel);
    if (!rel)
        st = FT_ERR_NOMEM;
    else {
        for (i = 0; i < w->nframes; i++)
            rel[i] = w->ts[i] - w->ts[0];
        w->detail[0] = 0;
        st = w->be->finish(w, w->state, rel, w->nframes, end_ms - w->ts[0]);
        ft__free(rel);
    }
    w->finished = 1;
    if (st == FT_OK) {
        st = ft_output_commit(w->out);
        w->out = NULL;
        if (st != FT_OK)
            ft__set_detail(w->detail, sizeof w->detail, "%s", ft_last_error());
    } else {
        ft_output_abort(w->out);
        w->out = NULL;
    }
    if (st != FT_OK) {
        w->failed = 1;
        if (!w->detail[0])
            ft__set_detail(w->detail, sizeof w->detail, "%s", ft_strerror(st));
    }
    return st;
}

static ft_status ft__enc_check_end(ft_anim_writer *w, int end_ms)
{
    if (w->failed || w->finished) {
        ft__set_detail(w->detail, sizeof w->detail, "%s",
                       w->finished ? "writer already finished"
                                   : "writer failed earlier");
        return FT_ERR_INVALID_ARG;
    }
    if (w->nframes == 0) {
        ft__set_detail(w->detail, sizeof w->detail, "no frames were added");
        return FT_ERR_INVALID_ARG;
    }
    if (end_ms <= w->ts[w->nframes - 1] || end_ms > FT__ENC_MAX_MS + 1000) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "end %d ms is not after the last frame (%d ms)", end_ms,
                       w->ts[w->nframes - 1]);
        return FT_ERR_INVALID_ARG;
    }
    return FT_OK;
}

static ft_status ft__anim_writer_close_impl(ft_anim_writer *w, int end_ms)
{
    ft_status st;
    if (!w)
        return FT_ERR_INVALID_ARG;
    if (!w->streaming && !w->failed && !w->finished) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "close needs ft_anim_writer_start (else finish)");
        return FT_ERR_INVALID_ARG;
    }
    st = ft__enc_check_end(w, end_ms);
    if (st != FT_OK)
        return st;
    return ft__enc_end(w, end_ms);
}

ft_status ft_anim_writer_close(ft_anim_writer *w, int end_ms)
{
    if (w)
        w->detail[0] = '\0';
    ft_status st = ft__anim_writer_close_impl(w, end_ms);
    return ft__fail_detail(st, w ? w->detail : NULL);
}

static ft_status ft__anim_writer_finish_impl(ft_anim_writer *w, const char *path, int end_ms)
{
    ft_status st;

    if (!w)
        return FT_ERR_INVALID_ARG;
    if (w->streaming && !w->failed && !w->finished) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "the writer was started: use ft_anim_writer_close");
        return FT_ERR_INVALID_ARG;
    }
    st = ft__enc_check_end(w, end_ms);
    if (st != FT_OK)
        return st;
    st = ft__enc_open_out(w, path);
    if (st != FT_OK)
        return st;
    return ft__enc_end(w, end_ms);
}

ft_status ft_anim_writer_finish(ft_anim_writer *w, const char *path, int end_ms)
{
    if (w)
        w->detail[0] = '\0';
    ft_status st = ft__anim_writer_finish_impl(w, path, end_ms);
    return ft__fail_detail(st, w ? w->detail : NULL);
}

static ft_status ft__anim_writer_set_audio_impl(ft_anim_writer *w, const float *samples,
                                   size_t frames, int channels, int sample_rate)
{
    size_t n;
    float *copy;
    if (!w || !samples || frames == 0 || channels < 1 || channels > 2 ||
        sample_rate < 8000 || sample_rate > 192000)
        return FT_ERR_INVALID_ARG;
    if (w->opts.format != FT_ANIM_MP4 && w->opts.format != FT_ANIM_WEBM) {
        ft__set_detail(w->detail, sizeof w->detail, "%s files have no audio track",
                       ft_anim_format_name(w->opts.format));
        return FT_ERR_UNSUPPORTED;
    }
    if (w->streaming && w->nframes > 0 && !w->audio.frames) {
        /* packets may be in the file already, with no audio stream */
        ft__set_detail(w->detail, sizeof w->detail,
                       "a streamed writer takes its audio before the first frame");
        return FT_ERR_INVALID_ARG;
    }
    if (!ft__mul_size(frames, (size_t)channels, &n) ||
        !(copy = ft__alloc_array(n, sizeof *copy)))
        return FT_ERR_NOMEM;
    memcpy(copy, samples, n * sizeof *copy);
    ft__free(w->audio.samples);
    w->audio.samples = copy;
    w->audio.frames = frames;
    w->audio.channels = channels;
    w->audio.rate = sample_rate;
    return FT_OK;
}

ft_status ft_anim_writer_set_audio(ft_anim_writer *w, const float *samples,
                                   size_t frames, int channels, int sample_rate)
{
    if (w)
        w->detail[0] = '\0';
    ft_status st = ft__anim_writer_set_audio_impl(w, samples, frames, channels, sample_rate);
    return ft__fail_detail(st, w ? w->detail : NULL);
}

void ft_anim_writer_destroy(ft_anim_writer *w)
{
    if (!w)
        return;
    if (w->be && w->state)
        w->be->destroy(w->state);
    ft_output_abort(w->out); /* a writer never closed leaves nothing */
    ft__free(w->path);
    ft__free(w->ts);
    ft__free(w->audio.samples);
    ft__free(w);
}
