/* Private: the length and sample rates of the loaded audio. The lip-sync takes
 * 4000..192000 Hz (ft_lipsync_create) and the video writers' audio track
 * 8000..192000 Hz (ft_anim_writer_set_audio): the sound loaders
 * (ft_audio_load here, through ft__audio_resample; the video module's
 * ft_av_read_audio, through libswresample) resample a rate outside
 * FT__AUDIO_RATE_MIN..FT__AUDIO_RATE_MAX to ft__audio_rate_for()'s, so
 * whatever they return both take. */
#ifndef FT_DRIVE_AUDIO_RATE_H
#define FT_DRIVE_AUDIO_RATE_H

#include <stddef.h>

#include "facetoon/core.h"

/* the longest sound the loaders read, seconds */
#define FT__AUDIO_MAX_S 600

#define FT__AUDIO_RATE_MIN 8000
#define FT__AUDIO_RATE_MAX 192000
/* the rate a rate above FT__AUDIO_RATE_MAX becomes: the common one (the
 * speech band needs far less, and 192 kHz would take four times the
 * memory for nothing) */
#define FT__AUDIO_RATE_HIGH 48000

/* The rate to keep a sound of `rate` Hz at: rate itself when it is in
 * range, FT__AUDIO_RATE_MIN below, FT__AUDIO_RATE_HIGH above. */
static inline int ft__audio_rate_for(int rate)
{
    if (rate < FT__AUDIO_RATE_MIN)
        return FT__AUDIO_RATE_MIN;
    if (rate > FT__AUDIO_RATE_MAX)
        return FT__AUDIO_RATE_HIGH;
    return rate;
}

/* Resample frames x channels interleaved floats from in_rate to out_rate
 * Hz (both > 0) into *out (ft__malloc'ed, *out_frames =
 * round(frames * out_rate / in_rate)): a Kaiser-windowed sinc (beta 8, 16
 * zero crossings each side at the lower of the two rates, cut off at 0.45
 * of it), so a rate going down loses what the new rate cannot hold
 * instead of folding it back. Errors: FT_ERR_INVALID_ARG, FT_ERR_NOMEM. */
ft_status ft__audio_resample(const float *in, size_t frames, int channels, int in_rate,
                             int out_rate, float **out, size_t *out_frames);

#endif
