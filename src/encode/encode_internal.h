/* Private interface of the animation writers (src/encode). */
#ifndef FT_ENCODE_INTERNAL_H
#define FT_ENCODE_INTERNAL_H

#include "facetoon/encode.h"
#include "../av/av_audio.h"
#include "facetoon/output.h"

#define FT__ENC_DETAIL 256

typedef struct ft__enc_backend ft__enc_backend;

struct ft_anim_writer {
    int width, height;
    ft_anim_opts opts;
    const ft__enc_backend *be;
    void *state;          /* backend state */
    int *ts;              /* timestamps of the frames added so far (ms) */
    int nframes, cap;
    int failed;           /* sticky: an add or finish failed */
    int finished;
    ft__pcm audio;        /* ft_anim_writer_set_audio (MP4/WebM) */
    ft_output *out;       /* the destination: set by start (streaming) or
                             by finish; NULL before */
    char *path;           /* the destination's name (for messages) */
    int streaming;        /* start() was called: write frames as they come */
    char detail[FT__ENC_DETAIL];
};

/* One output format. Frames reach add() validated: the writer's size,
 * 3 or 4 channels (grey is converted before); w->ts[0..w->nframes-1] are
 * the earlier frames' absolute timestamps (ts of add is relative to
 * w->ts[0]). start() (may be NULL) runs once w->out is open in streaming
 * mode, before any frame; add() may then write to w->out. finish() writes
 * everything still held to w->out (open by then): ts[] holds the n
 * timestamps relative to the first (ts[0] == 0) and end the end of the
 * last frame on the same scale. sample() (may be NULL) sees a frame that
 * is not shown (GIF palette hint). Backends report detail in w->detail;
 * encode.c commits or aborts w->out. */
struct ft__enc_backend {
    ft_status (*create)(ft_anim_writer *w, void **state);
    ft_status (*start)(ft_anim_writer *w, void *state);
    ft_status (*add)(ft_anim_writer *w, void *state, const ft_image *frame,
                     int ts);
    ft_status (*sample)(ft_anim_writer *w, void *state, const ft_image *frame);
    ft_status (*finish)(ft_anim_writer *w, void *state, const int *ts, int n,
                        int end);
    void (*destroy)(void *state);
};

/* Write to w->out, with "cannot write <path>: <reason>" in w->detail on
 * failure. */
ft_status ft__enc_write(ft_anim_writer *w, const void *buf, size_t len);
/* The output as messages name it: its path, "standard output" for "-". */
const char *ft__enc_out_name(const ft_anim_writer *w);

extern const ft__enc_backend ft__enc_gif;
extern const ft__enc_backend ft__enc_webp;
extern const ft__enc_backend ft__enc_png;
extern const ft__enc_backend ft__enc_mp4;
extern const ft__enc_backend ft__enc_webm;

/* Copy a 3- or 4-channel frame into packed RGB (3) or RGBA (4) with alpha
 * flattened onto white when `dst_channels` is 3; dst has dst_w x dst_h
 * pixels (>= the frame's), the extra columns/rows repeat the last ones. */
void ft__enc_pack(const ft_image *src, uint8_t *dst, int dst_channels,
                  int dst_w, int dst_h);

/* PNG frames: 1 when path is absent, or a folder holding nothing but
 * frame_NNNNN.png files (else detail in w->detail). */
int ft__enc_png_folder_ok(ft_anim_writer *w, const char *path);

/* Animated WebP: frames per chunk (0 = from a 4 MB compressed budget;
 * tests set a small count to get several chunks fast). */
extern int ft__webp_chunk_frames;

/* Number of worker threads for opts->threads (0 = online CPUs, max 16). */
int ft__enc_threads(int requested);

#endif
