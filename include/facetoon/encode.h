/*
 * facetoon/encode.h - animation writers: GIF, MP4 (H.264), WebM (VP9),
 * animated WebP, PNG frame folders. API shaped like libwebp's
 * WebPAnimEncoder; time in milliseconds; loop count 0 = forever.
 *
 * Usage:
 *     ft_anim_opts o;  ft_anim_opts_init(&o);
 *     o.format = ft_anim_format_from_path("out.gif");
 *     ft_anim_writer *w;
 *     ft_anim_writer_create(512, 512, &o, &w);
 *     for (i = 0; i < n; i++) ft_anim_writer_add(w, frame[i], i * 40);
 *     if (ft_anim_writer_finish(w, "out.gif", n * 40) != FT_OK)
 *         puts(ft_anim_writer_last_error(w));
 *     ft_anim_writer_destroy(w);
 *
 * Output is atomic: nothing appears at the path unless finish succeeds.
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

/* From a path's extension (.gif .mp4 .webm .webp; a trailing '/' or an
 * existing folder = PNG frames); FT_ANIM_UNKNOWN otherwise. */
ft_anim_format ft_anim_format_from_path(const char *path);
/* From a name: "gif", "mp4", "webm", "webp", "png". */
ft_anim_format ft_anim_format_from_name(const char *name);

typedef struct ft_anim_opts {
    ft_anim_format format;
    int loop_count;      /* 0 = forever */
    int quality;         /* 0..100, format-specific meaning; default 80 */
    int threads;         /* encoder threads; 0 = automatic */
    int reserved[8];
} ft_anim_opts;

void ft_anim_opts_init(ft_anim_opts *o);

typedef struct ft_anim_writer ft_anim_writer;

FT_NODISCARD ft_status ft_anim_writer_create(int width, int height,
                                             const ft_anim_opts *opts,
                                             ft_anim_writer **out);
/* Add a frame (RGB or RGBA, the writer's size) shown from timestamp_ms. */
FT_NODISCARD ft_status ft_anim_writer_add(ft_anim_writer *w,
                                          const ft_image *frame,
                                          int timestamp_ms);
/* Write everything to path ("-" = stdout where the format allows);
 * end_ms is the end of the last frame. */
FT_NODISCARD ft_status ft_anim_writer_finish(ft_anim_writer *w,
                                             const char *path, int end_ms);
/* Detail of the last failure; valid until the next call on w. */
const char *ft_anim_writer_last_error(const ft_anim_writer *w);
void ft_anim_writer_destroy(ft_anim_writer *w);   /* NULL is a no-op */

#ifdef __cplusplus
}
#endif
#endif
