/* facetoon-sndfile.so: the thin module over libsndfile (see drive/sndfile_api.h): its one
 * export returns the table of the library's functions libfacetoon calls. */
#define FT__SNDFILE_MODULE
#include "drive/sndfile_api.h"

#define FT__SNDFILE_INIT(f) f,
static const ft__sndfile_api ft__sndfile_table = {
    {FT__SNDFILE_ABI, sizeof(ft__sndfile_api)},
    FT__SNDFILE_FNS(FT__SNDFILE_INIT)
};

__attribute__((visibility("default"))) const void *ft_sndfile_module_entry(uint32_t abi);
const void *ft_sndfile_module_entry(uint32_t abi)
{
    return abi == FT__SNDFILE_ABI ? &ft__sndfile_table : NULL;
}
