/* Private: the length and sample rates of the loaded audio. The lip-sync takes
 * 4000..192000 Hz (ft_lipsync_create) and the video writers' audio track
 * 8000..192000 Hz (ft_anim_writer_set_audio): the video module's
 * ft_av_read_audio resamples a rate outside FT__AUDIO_RATE_MIN..
 * FT__AUDIO_RATE_MAX to ft__audio_rate_for()'s (libswresample), so
 * whatever it returns both take; ft_audio_load (libsndfile) refuses such
 * a rate (FT_ERR_UNSUPPORTED), and its callers read the file through the
 * video module instead. */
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

#endif
