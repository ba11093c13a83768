/* libsndfile, which reads sound files (audio_file.c), lives in the module
 * facetoon-sndfile.so (src/ext/sndfile.c, found as core/module.h says;
 * FT_SNDFILE_MODULE names it), loaded on the first sound file read: a
 * program that reads none never maps libsndfile and its FLAC / Vorbis /
 * Opus / MP3 codecs. audio_file.c includes this header instead of
 * <sndfile.h>: its sf_* calls go through the module's table. */
#ifndef FT_DRIVE_SNDFILE_API_H
#define FT_DRIVE_SNDFILE_API_H

#include <sndfile.h>
#include <stdint.h>

#include "core/module.h"
#include "facetoon/core.h"

#define FT__SNDFILE_ABI 1u

/* every function of the library the code calls */
#define FT__SNDFILE_FNS(X) \
    X(sf_close) \
    X(sf_open) \
    X(sf_readf_float) \
    X(sf_strerror)

typedef struct ft__sndfile_api {
    ft__ext_head head;
#define FT__SNDFILE_FIELD(f) __typeof__(f) *f;
    FT__SNDFILE_FNS(FT__SNDFILE_FIELD)
#undef FT__SNDFILE_FIELD
} ft__sndfile_api;

#ifndef FT__SNDFILE_MODULE
extern ft__ext ft__sndfile_ext;
/* FT_OK once the module is loaded; FT_ERR_UNSUPPORTED with a one-line
 * reason in detail (may be NULL) when it cannot be. */
ft_status ft__sndfile_load(char *detail, size_t cap);
/* the loaded table: only after ft__sndfile_load returned FT_OK */
static inline const ft__sndfile_api *ft__sndfile(void)
{
    return (const ft__sndfile_api *)ft__sndfile_ext.table;
}
#define sf_close(...) (ft__sndfile()->sf_close(__VA_ARGS__))
#define sf_open(...) (ft__sndfile()->sf_open(__VA_ARGS__))
#define sf_readf_float(...) (ft__sndfile()->sf_readf_float(__VA_ARGS__))
#define sf_strerror(...) (ft__sndfile()->sf_strerror(__VA_ARGS__))
#endif

#endif
