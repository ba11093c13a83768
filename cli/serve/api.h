/* facetoon serve: the application behind the HTTP layer: the JSON API
 * (doc/api.md) and the page's assets. Requests and responses are plain
 * structs, so this file knows nothing of libmicrohttpd. */
#ifndef FT_SERVE_API_H
#define FT_SERVE_API_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

#include "params.h"
#include "sessions.h"
#include "studio.h"

typedef struct ft_srv_app {
    ft_srv_store *store;
    ft_srv_env env;
    int max_exports;          /* exports running at once; more get 503 */
    atomic_int exports;
    int lock_wait_ms;         /* how long a request waits for a busy session */
    atomic_int stopping;      /* set when the server stops: exports end */
} ft_srv_app;

typedef struct ft_srv_request {
    const char *method;
    const char *path;               /* without the query */
    const ft_srv_query *query;
    const uint8_t *body;
    size_t body_len;
    /* nonzero once the client has closed its connection (may be NULL):
     * a long export stops then */
    int (*client_gone)(void *ctx);
    void *client_ctx;
} ft_srv_request;

typedef struct ft_srv_response {
    int status;
    const char *content_type;
    uint8_t *body;                  /* malloc'ed unless body_static */
    size_t len;
    int body_static;
    const char *allow;              /* Allow header (405) */
    char disposition[96];           /* Content-Disposition, "" for none */
} ft_srv_response;

/* Fill res for req (never fails: errors are JSON responses). */
void ft_srv_handle(ft_srv_app *app, const ft_srv_request *req,
                   ft_srv_response *res);
/* A JSON error response {"error": msg}. */
void ft_srv_error(ft_srv_response *res, int status, const char *msg);
void ft_srv_response_free(ft_srv_response *res);

/* Body limit of a route (bytes), given the upload limit. */
size_t ft_srv_body_limit(const char *method, const char *path, size_t max_upload);
/* 1 when the answer depends on the request's body (an upload, landmarks);
 * 0 when a body is ignored (a 404, a 405, a GET): one over the limit
 * then gets that answer instead of a 413. */
int ft_srv_body_read(const char *method, const char *path);

#endif
