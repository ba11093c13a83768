/*
 * facetoon/encode.h - animation writers: GIF, MP4 (H.264), WebM (VP9),
 * animated WebP, PNG frame folders. API shaped like libwebp's
 * WebPAnimEncoder; time in milliseconds; loop count 0 = forever.
 *
 * Usage:
 *     ft_anim_opts o;  ft_anim_opts_init(&o);
 *     o.format = ft_anim_format_from_path("out.gif");
 *     ft_anim_writer *w;
 *     if (ft_anim_writer_create(512, 512, &o, &w) != FT_OK) ...
 *     for (i = 0; i < n; i++)
 *         if (ft_anim_writer_add(w, frame[i], i * 40) != FT_OK) ...
 *     if (ft_anim_writer_finish(w, "out.gif", n * 40) != FT_OK)
 *         puts(ft_last_error());
 *     ft_anim_writer_destroy(w);
 *
 * Streaming (long clips): give the destination first and frames are
 * written as they come, in a temporary file next to it:
 *     if (ft_anim_writer_create(512, 512, &o, &w) != FT_OK) ...
 *     if (ft_anim_writer_start(w, "out.gif") != FT_OK) ...  // output opened now
 *     for (...) if (ft_anim_writer_add(w, frame[i], i * 40) != FT_OK) ...
 *     if (ft_anim_writer_close(w, n * 40) != FT_OK) ...     // renamed into place
 *     ft_anim_writer_destroy(w);
 *
 * Output is atomic: nothing appears at the path unless finish / close
 * succeeds. Files are written through facetoon/output.h: a temporary file
 * or folder next to the destination (".facetoon-<pid>-XXXXXX"), renamed
 * over `path` only when complete; a new file gets 0666 minus the umask, a
 * replaced one keeps its mode; an existing character device or FIFO is
 * written directly, never replaced; a destroyed writer that was not closed
 * leaves nothing.
 *
 * Formats and what they keep:
 *   GIF   giflib; libimagequant palettes (speed by quality); serpentine
 *         Floyd-Steinberg dithering at level 0.75;
 *         NETSCAPE2.0 loop; delays in centiseconds from the timestamps with
 *         exact cumulative rounding (a frame whose rounded delay is 0 is
 *         dropped; consecutive identical frames are merged into one longer
 *         frame); frames after the first store only the changed rectangle
 *         with unchanged pixels transparent. Alpha is flattened onto white.
 *   MP4   H.264 (libx264, tune animation), yuv420p BT.709 limited range,
 *         packet durations set so the last frame keeps its time, moov atom
 *         at the front (+faststart). quality -> crf = 55 - 0.4 q (80 -> 23).
 *   WebM  VP9 (libvpx-vp9, realtime, cpu-used 7), yuv420p,
 *         crf = 63 - 0.4 q (80 -> 31).
 *         Video has no loop flag and no alpha (flattened onto white); odd
 *         sizes are padded to even by repeating the last column/row.
 *   WebP  libwebp WebPAnimEncoder; quality 100 = lossless, else lossy at q;
 *         loop count and alpha kept.
 *   PNG frames: a folder of frame_00000.png ... (timestamps not kept).
 * path "-" (stdout): GIF, WebP, MP4 and WebM (the whole file is assembled
 * first, so even MP4 with its index at the front can be streamed; a WebP
 * longer than one chunk is spooled to a scratch file in $TMPDIR); not PNG
 * frames.
 *
 * Memory with finish(path): GIF keeps every frame's changed rectangle
 * (RGBA) until finish (one global palette needs them all); MP4/WebM keep
 * the compressed packets; WebP one chunk of compressed frames (see
 * below); PNG frames the encoded files. Streaming (start + close): PNG
 * frames, MP4 and WebM hold only the frames in flight; GIF holds the first
 * frames up to 48 MB of changed rectangles (a short clip is written
 * exactly as by finish), then fixes its global palette from them and from
 * the samples given with
 * ft_anim_writer_add_sample (AUTO still gives a frame the palette fits
 * badly its own), and writes every later frame as it comes; WebP encodes
 * in chunks of ~4 MB of compressed frames (each a WebPAnimEncoder whose
 * first frame is a key frame), appended to the file as each is full (a
 * clip that fits in one chunk is the encoder's file as is). finish() and
 * stdout WebP chunk the same way through a scratch file in $TMPDIR.
 *
 * Threading: a writer is used by one thread at a time; distinct writers are
 * independent. FFmpeg's log is process-global: if the application left it at
 * its default level (AV_LOG_INFO), the first video writer lowers it to
 * AV_LOG_QUIET so that the library never prints; any other level the
 * application set is respected.
 */
#ifndef FACETOON_ENCODE_H
#define FACETOON_ENCODE_H

#include "facetoon/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum ft_anim_format {
    FT_ANIM_UNKNOWN = 0,
    FT_ANIM_PNG_FRAMES,   /* a folder of frame_00000.png ... */
    FT_ANIM_GIF,
    FT_ANIM_MP4,
    FT_ANIM_WEBM,
    FT_ANIM_WEBP
} ft_anim_format;

/* From a path's extension (.gif .mp4 .m4v .webm .webp, any case; a
 * trailing '/' or an existing folder = PNG frames); FT_ANIM_UNKNOWN
 * otherwise, and for "-" (stdout has no extension: the caller picks). */
FT_API ft_anim_format ft_anim_format_from_path(const char *path);
/* From a name: "gif", "mp4", "webm", "webp", "png" (or "frames"),
 * case-insensitive. */
FT_API ft_anim_format ft_anim_format_from_name(const char *name);
/* Short name ("gif", "mp4", "webm", "webp", "png"); "unknown" otherwise. */
FT_API const char *ft_anim_format_name(ft_anim_format f);
/* File extension with its dot (".gif" ...); "" for PNG frames/unknown. */
FT_API const char *ft_anim_format_extension(ft_anim_format f);
/* 1 when finish accepts "-" (stdout) for this format. */
FT_API int ft_anim_format_supports_stdout(ft_anim_format f);

/* GIF palette choice. GLOBAL: one palette for the animation (from the
 * time-weighted colours of all frames). PER_FRAME: each frame's changed
 * rectangle gets its own local colour table (best PSNR, ~1.5x the time).
 * AUTO: global, and a frame the global palette renders below 33 dB PSNR
 * gets its own palette when that cuts its error by 30% (frames of unlike
 * colours; a face animation stays global). */
typedef enum ft_gif_palette {
    FT_GIF_PALETTE_AUTO = 0,
    FT_GIF_PALETTE_GLOBAL,
    FT_GIF_PALETTE_PER_FRAME
} ft_gif_palette;

typedef struct ft_anim_opts {
    ft_anim_format format;
    int loop_count;      /* 0 = forever */
    int quality;         /* 0..100, format-specific meaning; default 80 */
    int threads;         /* encoder threads (x264/VP9/WebP, GIF remap, PNG
                            frames); 0 = one per online CPU */
    ft_gif_palette gif_palette; /* default FT_GIF_PALETTE_AUTO */
    int reserved[7];
} ft_anim_opts;

FT_API void ft_anim_opts_init(ft_anim_opts *o);

typedef struct ft_anim_writer ft_anim_writer;

/* Whether this installation can write format f: FT_OK, or
 * FT_ERR_UNSUPPORTED with a one-line reason in ft_last_error(), e.g. "video support module not found: ..." for MP4 / WebM, whose
 * encoders live in a module loaded on first use (facetoon-av.so: the path in
 * the FT_AV_MODULE environment variable, else next to libfacetoon or the
 * program linked with it, else LIBDIR/facetoon). FT_ERR_INVALID_ARG for an
 * unknown format. ft_anim_writer_create fails with FT_ERR_UNSUPPORTED in
 * the same cases. */
FT_API FT_NODISCARD ft_status ft_anim_format_check(ft_anim_format f);

/* Create a writer for width x height frames (1..FT_MAX_DIM; video formats
 * need at least 2x2). opts->format must be known (not FT_ANIM_UNKNOWN).
 * Errors: FT_ERR_INVALID_ARG (size, format, quality outside 0..100, NULL),
 * FT_ERR_UNSUPPORTED (encoder missing from this FFmpeg build),
 * FT_ERR_NOMEM. *out is owned by the caller (ft_anim_writer_destroy); on
 * failure *out is NULL. */
FT_API FT_NODISCARD ft_status ft_anim_writer_create(int width, int height,
                                             const ft_anim_opts *opts,
                                             ft_anim_writer **out);
/* Add a frame (grey, RGB or RGBA, the writer's size; any stride) shown
 * from timestamp_ms. Timestamps start anywhere >= 0, must strictly
 * increase and stay <= 1e9 ms (FT_ERR_RANGE beyond). The frame is copied or encoded at once: the caller may reuse it.
 * Errors: FT_ERR_INVALID_ARG (size, channels, timestamp order),
 * FT_ERR_ENCODE, FT_ERR_NOMEM. A frame refused for its arguments (size,
 * channels, timestamp) is left out and the writer goes on; after an
 * encoder or output failure (FT_ERR_ENCODE, FT_ERR_NOMEM) it refuses
 * further frames and finish. */
FT_API FT_NODISCARD ft_status ft_anim_writer_add(ft_anim_writer *w,
                                          const ft_image *frame,
                                          int timestamp_ms);
/* Write everything to path ("-" = stdout where the format allows);
 * end_ms (> the last timestamp) is the end of the last frame. For PNG
 * frames, path is the folder: it must be absent, empty, or hold only an
 * earlier frame_NNNNN.png set (which is replaced). May be called once.
 * Errors: FT_ERR_INVALID_ARG (no frames, end_ms, stdout not allowed),
 * FT_ERR_IO (cannot write; no partial file is left), FT_ERR_ENCODE,
 * FT_ERR_RANGE (a GIF delay over 655.35 s), FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_anim_writer_finish(ft_anim_writer *w,
                                             const char *path, int end_ms);
/* Give an MP4 or WebM file an audio track (AAC / Opus): interleaved float
 * samples in [-1, 1], channels 1 or 2, starting with the first frame; the
 * track is cut (or padded with silence) to the video's end. Copied; call
 * before finish. Errors: FT_ERR_UNSUPPORTED (other formats),
 * FT_ERR_INVALID_ARG (no samples, channels, rate outside 8000..192000),
 * FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_anim_writer_set_audio(ft_anim_writer *w,
                                                const float *samples,
                                                size_t frames, int channels,
                                                int sample_rate);
/* Streaming: open path ("-" = stdout where the format allows; PNG frames:
 * as finish) now, before the first frame; frames are then written as they
 * come and ft_anim_writer_close ends the file. Errors: FT_ERR_INVALID_ARG
 * (after a frame, twice, stdout not allowed), FT_ERR_IO (cannot create the
 * file: the reason in ft_last_error()), FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_anim_writer_start(ft_anim_writer *w,
                                                   const char *path);
/* Streaming GIF: a frame that is not shown whose colours count for the
 * global palette (e.g. 16-64 frames spread over the clip, rendered before
 * the run); other formats ignore it. Before the first frame only. */
FT_API FT_NODISCARD ft_status ft_anim_writer_add_sample(ft_anim_writer *w,
                                                        const ft_image *frame);
/* End a started writer: end_ms as for finish; the file is renamed into
 * place. Errors: as finish. On failure nothing is left at path. */
FT_API FT_NODISCARD ft_status ft_anim_writer_close(ft_anim_writer *w, int end_ms);
FT_API void ft_anim_writer_destroy(ft_anim_writer *w);   /* NULL is a no-op */

#ifdef __cplusplus
}
#endif
#endif
