/* The cascade XML reader lives in the module facetoon-xml.so
 * (src/ext/cascade_xml.c, found as core/module.h says; FT_XML_MODULE names
 * it) with libxml2, which with ICU costs ~1.8 ms of every process start:
 * libfacetoon loads it only for a cascade without a compiled form
 * (cascade_bin.c) or given in memory. Its table: */
#ifndef FT_DETECT_CASCADE_XML_API_H
#define FT_DETECT_CASCADE_XML_API_H

#include <stddef.h>

#include "core/module.h"
#include "detect/detect_internal.h"

#define FT__XML_ABI 1u

typedef struct ft__xml_api {
    ft__ext_head head;
    /* ft__cascade_parse of detect_internal.h */
    ft_status (*parse)(const char *xml, size_t len, ft__cascade *c,
                       char *detail, size_t cap);
} ft__xml_api;

#endif
