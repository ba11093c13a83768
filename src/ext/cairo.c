/* facetoon-cairo.so: the thin module over Cairo (see toon/cairo_api.h): its one
 * export returns the table of the library's functions libfacetoon calls. */
#define FT__CAIRO_MODULE
#include "toon/cairo_api.h"

#define FT__CAIRO_INIT(f) f,
static const ft__cairo_api ft__cairo_table = {
    {FT__CAIRO_ABI, sizeof(ft__cairo_api)},
    FT__CAIRO_FNS(FT__CAIRO_INIT)
};

__attribute__((visibility("default"))) const void *ft_cairo_module_entry(uint32_t abi);
const void *ft_cairo_module_entry(uint32_t abi)
{
    return abi == FT__CAIRO_ABI ? &ft__cairo_table : NULL;
}
