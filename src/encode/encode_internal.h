/* Private interface of the animation writers (src/encode). */
#ifndef FT_ENCODE_INTERNAL_H
#define FT_ENCODE_INTERNAL_H

#include "facetoon/encode.h"
#include "../av/av_audio.h"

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
    char detail[FT__ENC_DETAIL];
};

/* One output format. Frames reach add() validated: the writer's size,
 * 3 or 4 channels (grey is converted before). ts[] of finish() holds the
 * n timestamps relative to the first (ts[0] == 0) and end the end of the
 * last frame on the same scale. Backends report detail in w->detail. */
struct ft__enc_backend {
    ft_status (*create)(ft_anim_writer *w, void **state);
    ft_status (*add)(ft_anim_writer *w, void *state, const ft_image *frame,
                     int ts);
    ft_status (*finish)(ft_anim_writer *w, void *state, const char *path,
                        const int *ts, int n, int end);
    void (*destroy)(void *state);
};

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

/* Number of worker threads for opts->threads (0 = online CPUs, max 16). */
int ft__enc_threads(int requested);

#endif
