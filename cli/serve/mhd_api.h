/* libmicrohttpd, the HTTP server of `facetoon serve` (http.c), lives in the
 * module facetoon-http.so (src/ext/http.c, found as core/module.h says;
 * FT_HTTP_MODULE names it), loaded when the server starts: the other
 * commands never map libmicrohttpd and GnuTLS. http.c includes this header
 * instead of <microhttpd.h>: its MHD_* calls go through the module's
 * table. */
#ifndef FT_SERVE_MHD_API_H
#define FT_SERVE_MHD_API_H

#include <microhttpd.h>
#include <stdint.h>

#include "core/module.h"
#include "facetoon/core.h"

#define FT__MHD_ABI 2u

/* every function of the library the code calls */
#define FT__MHD_FNS(X) \
    X(MHD_add_response_header) \
    X(MHD_create_response_from_buffer) \
    X(MHD_destroy_response) \
    X(MHD_get_connection_info) \
    X(MHD_get_connection_values) \
    X(MHD_get_daemon_info) \
    X(MHD_lookup_connection_value) \
    X(MHD_queue_response) \
    X(MHD_start_daemon) \
    X(MHD_stop_daemon)

typedef struct ft__mhd_api {
    ft__ext_head head;
#define FT__MHD_FIELD(f) __typeof__(f) *f;
    FT__MHD_FNS(FT__MHD_FIELD)
#undef FT__MHD_FIELD
} ft__mhd_api;

#ifndef FT__MHD_MODULE
extern ft__ext ft__mhd_ext;
/* FT_OK once the module is loaded; FT_ERR_UNSUPPORTED with a one-line
 * reason in detail (may be NULL) when it cannot be. */
ft_status ft__mhd_load(char *detail, size_t cap);
/* the loaded table: only after ft__mhd_load returned FT_OK */
static inline const ft__mhd_api *ft__mhd(void)
{
    return (const ft__mhd_api *)ft__mhd_ext.table;
}
#define MHD_add_response_header(...) (ft__mhd()->MHD_add_response_header(__VA_ARGS__))
#define MHD_create_response_from_buffer(...) (ft__mhd()->MHD_create_response_from_buffer(__VA_ARGS__))
#define MHD_destroy_response(...) (ft__mhd()->MHD_destroy_response(__VA_ARGS__))
#define MHD_get_connection_info(...) (ft__mhd()->MHD_get_connection_info(__VA_ARGS__))
#define MHD_get_connection_values(...) (ft__mhd()->MHD_get_connection_values(__VA_ARGS__))
#define MHD_get_daemon_info(...) (ft__mhd()->MHD_get_daemon_info(__VA_ARGS__))
#define MHD_lookup_connection_value(...) (ft__mhd()->MHD_lookup_connection_value(__VA_ARGS__))
#define MHD_queue_response(...) (ft__mhd()->MHD_queue_response(__VA_ARGS__))
#define MHD_start_daemon(...) (ft__mhd()->MHD_start_daemon(__VA_ARGS__))
#define MHD_stop_daemon(...) (ft__mhd()->MHD_stop_daemon(__VA_ARGS__))
#endif

#endif
