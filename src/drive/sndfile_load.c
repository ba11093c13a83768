/* Loading facetoon-sndfile.so on first use: see sndfile_api.h. */
#include "sndfile_api.h"

ft__ext ft__sndfile_ext = FT__EXT_INIT("facetoon-sndfile.so", "FT_SNDFILE_MODULE", "ft_sndfile_module_entry",
                                "sound file module (libsndfile)", FT__SNDFILE_ABI, sizeof(ft__sndfile_api));

ft_status ft__sndfile_load(char *detail, size_t cap)
{
    return ft__ext_get(&ft__sndfile_ext, detail, cap) ? FT_OK : FT_ERR_UNSUPPORTED;
}
