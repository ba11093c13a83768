/* facetoon-http.so: the thin module over libmicrohttpd (see serve/mhd_api.h): its one
 * export returns the table of the library's functions libfacetoon calls. */
#define FT__MHD_MODULE
#include "mhd_api.h"

#define FT__MHD_INIT(f) f,
static const ft__mhd_api ft__mhd_table = {
    {FT__MHD_ABI, sizeof(ft__mhd_api)},
    FT__MHD_FNS(FT__MHD_INIT)
};

__attribute__((visibility("default"))) const void *ft_http_module_entry(uint32_t abi);
const void *ft_http_module_entry(uint32_t abi)
{
    return abi == FT__MHD_ABI ? &ft__mhd_table : NULL;
}
