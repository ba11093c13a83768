/* ft__cascade_parse: forwarded to the XML reader module (cascade_xml_api.h),
 * loaded on the first XML cascade. */
#include <string.h>

#include "core/ft_internal.h"
#include "detect/cascade_xml_api.h"

static ft__ext ft__xml_ext = FT__EXT_INIT(
    "facetoon-xml.so", "FT_XML_MODULE", "ft_xml_module_entry",
    "cascade XML module (libxml2)", FT__XML_ABI, sizeof(ft__xml_api));

ft_status ft__cascade_parse(const char *xml, size_t len, ft__cascade *c,
                            char *detail, size_t cap)
{
    const ft__xml_api *t = ft__ext_get(&ft__xml_ext, detail, cap);
    if (!t) {
        memset(c, 0, sizeof *c);
        return FT_ERR_UNSUPPORTED;
    }
    return t->parse(xml, len, c, detail, cap);
}
