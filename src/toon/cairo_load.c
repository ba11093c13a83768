/* Loading facetoon-cairo.so on first use: see cairo_api.h. */
#include "cairo_api.h"

ft__ext ft__cairo_ext = FT__EXT_INIT("facetoon-cairo.so", "FT_CAIRO_MODULE", "ft_cairo_module_entry",
                                "face strokes module (Cairo)", FT__CAIRO_ABI, sizeof(ft__cairo_api));

ft_status ft__cairo_load(char *detail, size_t cap)
{
    return ft__ext_get(&ft__cairo_ext, detail, cap) ? FT_OK : FT_ERR_UNSUPPORTED;
}
