/* facetoon serve: the HTTP layer on libmicrohttpd. It binds the address,
 * reads each request (refusing bodies over their route's limit with 413),
 * hands it to the application (api.h) and sends the response with
 * no-store caching and a same-origin Content-Security-Policy. One thread
 * per connection; connections idle for `timeout_s` are closed. */
#ifndef FT_SERVE_HTTP_H
#define FT_SERVE_HTTP_H

#include <stddef.h>

#include "api.h"

typedef struct ft_srv_http ft_srv_http;

typedef struct ft_srv_http_opts {
    const char *host;        /* numeric address or name, e.g. "127.0.0.1" */
    int port;                /* 0 = any free port */
    size_t max_upload;       /* bytes */
    int timeout_s;           /* idle connection timeout */
    int max_connections;
} ft_srv_http_opts;

/* Start serving app. Returns NULL with a message in err on failure
 * (address not resolvable, port in use, ...). */
ft_srv_http *ft_srv_http_start(ft_srv_app *app, const ft_srv_http_opts *o,
                               char *err, size_t cap);
/* The bound port and whether the address is a loopback one. */
int ft_srv_http_port(const ft_srv_http *h);
int ft_srv_http_is_loopback(const ft_srv_http *h);
/* The address as text ("127.0.0.1", "[::1]") for the URL. */
const char *ft_srv_http_host(const ft_srv_http *h);
/* Stop: waits (at most 5 s) for the requests under way to be answered,
 * then closes every connection. NULL is a no-op. */
void ft_srv_http_stop(ft_srv_http *h);

#endif
