/* Private: the audio stream of MP4 (AAC) and WebM (Opus) files, encoded
 * through libavcodec / libswresample from float PCM. Used by the video
 * writers (src/encode/enc_av.c); meant to join the dlopen'ed libav module. */
#ifndef FT_AV_AUDIO_H
#define FT_AV_AUDIO_H

#include <stddef.h>

#include "facetoon/core.h"

struct AVFormatContext;

typedef struct ft__pcm {
    float *samples;      /* interleaved */
    size_t frames;
    int channels;        /* 1 or 2 */
    int rate;
} ft__pcm;

typedef struct ft__av_audio ft__av_audio;

/* Add an audio stream to oc (before avformat_write_header): AAC for MP4,
 * Opus for WebM, holding the first end_ms milliseconds of pcm (padded with
 * silence when shorter). Errors: FT_ERR_UNSUPPORTED (no encoder),
 * FT_ERR_ENCODE, FT_ERR_NOMEM; detail says more. */
ft_status ft__av_audio_open(struct AVFormatContext *oc, int webm, const ft__pcm *pcm,
                            int end_ms, ft__av_audio **out, char *detail, size_t cap);
/* Encode everything and hand the packets to av_interleaved_write_frame
 * (after the header). */
ft_status ft__av_audio_write(ft__av_audio *a, struct AVFormatContext *oc, char *detail,
                             size_t cap);
void ft__av_audio_free(ft__av_audio *a);

#endif
