/* Loading facetoon-http.so on first use: see mhd_api.h. */
#include "mhd_api.h"

ft__ext ft__mhd_ext = FT__EXT_INIT("facetoon-http.so", "FT_HTTP_MODULE", "ft_http_module_entry",
                                "web server module (libmicrohttpd)", FT__MHD_ABI, sizeof(ft__mhd_api));

ft_status ft__mhd_load(char *detail, size_t cap)
{
    return ft__ext_get(&ft__mhd_ext, detail, cap) ? FT_OK : FT_ERR_UNSUPPORTED;
}
