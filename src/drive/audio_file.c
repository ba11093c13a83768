/* Sound files through libsndfile. */
#include <string.h>
#include <sys/stat.h>

#include "../core/ft_internal.h"
#include "facetoon/driver.h"
#include "drive/audio_rate.h"
#include "drive/sndfile_api.h"

static ft_status ft__audio_load_d(const char *path, ft_audio *out, char *detail, size_t cap)
{
    SF_INFO info;
    SNDFILE *sf;
    struct stat sb;
    float *buf;
    sf_count_t got;
    size_t total;
    if (detail && cap)
        detail[0] = '\0';
    if (!path || !out)
        return FT_ERR_INVALID_ARG;
    memset(out, 0, sizeof *out);
    if (stat(path, &sb) != 0) {
        ft__set_detail(detail, cap, "cannot open the file");
        return FT_ERR_IO;
    }
    if (sb.st_size == 0) {
        ft__set_detail(detail, cap, "empty file");
        return FT_ERR_EMPTY;
    }
    if (ft__sndfile_load(detail, cap) != FT_OK)
        return FT_ERR_UNSUPPORTED;
    memset(&info, 0, sizeof info);
    sf = sf_open(path, SFM_READ, &info);
    if (!sf) {
        ft__set_detail(detail, cap, "not a sound file libsndfile reads (%s)",
                       sf_strerror(NULL));
        return FT_ERR_FORMAT;
    }
    if (info.frames <= 0 || info.channels < 1 || info.samplerate < 1) {
        sf_close(sf);
        ft__set_detail(detail, cap, "no samples");
        return FT_ERR_EMPTY;
    }
    if (info.frames > (sf_count_t)FT__AUDIO_MAX_S * info.samplerate) {
        sf_close(sf);
        ft__set_detail(detail, cap, "%.0f s long: at most %d s",
                       (double)info.frames / info.samplerate, FT__AUDIO_MAX_S);
        return FT_ERR_TOO_LARGE;
    }
    if (info.channels > 16) {
        sf_close(sf);
        ft__set_detail(detail, cap, "%d channels: at most 16", info.channels);
        return FT_ERR_TOO_LARGE;
    }
    if (ft__audio_rate_for(info.samplerate) != info.samplerate) {
        /* a rate the lip-sync or the video writers' audio cannot take; the
         * video module's reader resamples it (libswresample) */
        sf_close(sf);
        ft__set_detail(detail, cap, "sampled at %d Hz: %d..%d Hz are read here",
                       info.samplerate, FT__AUDIO_RATE_MIN, FT__AUDIO_RATE_MAX);
        return FT_ERR_UNSUPPORTED;
    }
    if (!ft__mul_size((size_t)info.frames, (size_t)info.channels, &total) ||
        !(buf = ft__alloc_array(total, sizeof(float)))) {
        sf_close(sf);
        return FT_ERR_NOMEM;
    }
    got = sf_readf_float(sf, buf, info.frames);
    sf_close(sf);
    if (got <= 0) {
        ft__free(buf);
        ft__set_detail(detail, cap, "no samples could be read");
        return FT_ERR_TRUNCATED;
    }
    out->samples = buf;
    out->frames = (size_t)got;
    out->channels = info.channels;
    out->sample_rate = info.samplerate;
    return FT_OK;
}

ft_status ft_audio_load(const char *path, ft_audio *out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__audio_load_d(path, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

void ft_audio_free(ft_audio *a)
{
    if (!a)
        return;
    ft__free(a->samples);
    memset(a, 0, sizeof *a);
}

static ft_status ft__audio_mono_impl(const ft_audio *a, float **mono)
{
    float *m;
    size_t i;
    int c;
    if (!a || !mono || !a->samples || a->channels < 1)
        return FT_ERR_INVALID_ARG;
    m = malloc(a->frames ? a->frames * sizeof *m : 1);
    if (!m)
        return FT_ERR_NOMEM;
    for (i = 0; i < a->frames; i++) {
        float s = 0.0f;
        for (c = 0; c < a->channels; c++)
            s += a->samples[i * (size_t)a->channels + (size_t)c];
        m[i] = s / (float)a->channels;
    }
    *mono = m;
    return FT_OK;
}

ft_status ft_audio_mono(const ft_audio *a, float **mono)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__audio_mono_impl(a, mono), seq);
}
