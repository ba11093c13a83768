/* facetoon serve: HTTP on libmicrohttpd. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/socket.h>

#include "http.h"
#include "mhd_api.h"

/* Bodies declared over the upload limit, up to this many times it, are
 * drained before the 413 (see ft__access). */
#define FT__DRAIN_FACTOR 4ull

struct ft_srv_http {
    struct MHD_Daemon *d;
    ft_srv_app *app;
    atomic_int requests;   /* begun and not yet answered in full */
    size_t max_upload;
    int port;
    int loopback;
    char host[INET6_ADDRSTRLEN + 2];
};

/* One request being read. */
typedef struct ft__conn {
    uint8_t *body;
    size_t len, cap, limit;
    size_t dropped;     /* bytes read and dropped once over the limit */
    int too_large;
    int body_read;      /* the answer depends on the body (ft_srv_body_read) */
} ft__conn;

static enum MHD_Result ft__collect(void *cls, enum MHD_ValueKind kind,
                                   const char *key, const char *value)
{
    (void)kind;
    ft_srv_query_add(cls, key, value);
    return MHD_YES;
}

/* The client has closed its end (or the connection broke): a request still
 * being worked on is for nobody. Called on the connection's own thread. */
static int ft__client_gone(void *ctx)
{
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(ctx, MHD_CONNECTION_INFO_CONNECTION_FD);
    struct pollfd p;
    if (!ci)
        return 0;
    p.fd = ci->connect_fd;
    p.events = POLLRDHUP;
    p.revents = 0;
    return poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0;
}

static enum MHD_Result ft__send(struct MHD_Connection *c, ft_srv_response *res)
{
    struct MHD_Response *r;
    enum MHD_Result ok;
    if (res->body_static || !res->body)
        r = MHD_create_response_from_buffer(res->len, res->body, MHD_RESPMEM_PERSISTENT);
    else {
        r = MHD_create_response_from_buffer(res->len, res->body, MHD_RESPMEM_MUST_FREE);
        if (r)
            res->body = NULL; /* MHD frees it */
    }
    if (!r) {
        ft_srv_response_free(res);
        return MHD_NO;
    }
    if (res->content_type)
        MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, res->content_type);
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    MHD_add_response_header(r, "Content-Security-Policy",
                            "default-src 'self'; img-src 'self' blob: data:; "
                            "media-src 'self' blob:; connect-src 'self'; "
                            "frame-ancestors 'none'");
    if (res->allow)
        MHD_add_response_header(r, MHD_HTTP_HEADER_ALLOW, res->allow);
    if (res->disposition[0])
        MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_DISPOSITION, res->disposition);
    ok = MHD_queue_response(c, (unsigned)res->status, r);
    MHD_destroy_response(r);
    ft_srv_response_free(res);
    return ok;
}

static enum MHD_Result ft__error(struct MHD_Connection *c, int status, const char *msg)
{
    ft_srv_response res;
    memset(&res, 0, sizeof res);
    ft_srv_error(&res, status, msg);
    return ft__send(c, &res);
}

/* The request answered by the application, with its body (or none). */
static enum MHD_Result ft__answer(ft_srv_http *h, struct MHD_Connection *c, const char *url,
                                  const char *method, const uint8_t *body, size_t len)
{
    ft_srv_request req;
    ft_srv_response res;
    ft_srv_query q;
    ft_srv_query_init(&q);
    MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND, ft__collect, &q);
    req.method = method;
    req.path = url;
    req.query = &q;
    req.body = body;
    req.body_len = len;
    req.client_gone = ft__client_gone;
    req.client_ctx = c;
    ft_srv_handle(h->app, &req, &res);
    return ft__send(c, &res);
}

/* A body over the limit: 413 where the answer depends on it; elsewhere
 * (404, 405, a GET) the answer it would have had without it. */
static enum MHD_Result ft__over_limit(ft_srv_http *h, struct MHD_Connection *c,
                                      const ft__conn *cc, const char *url, const char *method)
{
    char msg[128];
    if (!cc->body_read)
        return ft__answer(h, c, url, method, NULL, 0);
    snprintf(msg, sizeof msg, "the body is over the %zu byte limit", cc->limit);
    return ft__error(c, 413, msg);
}

static enum MHD_Result ft__access(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version,
                                  const char *upload_data, size_t *upload_size,
                                  void **con_cls)
{
    ft_srv_http *h = cls;
    ft__conn *cc = *con_cls;
    (void)version;

    if (!cc) {
        const char *cl;
        cc = calloc(1, sizeof *cc);
        if (!cc)
            return MHD_NO;
        *con_cls = cc;
        atomic_fetch_add(&h->requests, 1);
        cc->limit = ft_srv_body_limit(method, url, h->max_upload);
        cc->body_read = ft_srv_body_read(method, url);
        cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND,
                                         MHD_HTTP_HEADER_CONTENT_LENGTH);
        if (cl && cc->limit > 0 && strtoull(cl, NULL, 10) > cc->limit) {
            cc->too_large = 1;
            /* A body up to FT__DRAIN_FACTOR x the limit is read and dropped,
             * and the 413 answered after it: an answer sent while the
             * client is still sending makes the close reset the connection,
             * and the client may never read the 413. Larger bodies are
             * refused before they are read (and the client may see only
             * the reset). */
            if (strtoull(cl, NULL, 10) / FT__DRAIN_FACTOR <= cc->limit)
                return MHD_YES;
            return ft__over_limit(h, c, cc, url, method);
        }
        return MHD_YES;
    }
    if (*upload_size) {
        size_t n = *upload_size;
        *upload_size = 0;
        if (cc->too_large) {
            /* a body without a length (chunked) is drained as far as one
             * declared over the limit would be; past that the connection
             * is closed (as one declared that large is refused unread) */
            cc->dropped += n;
            return cc->dropped / FT__DRAIN_FACTOR <= cc->limit ? MHD_YES : MHD_NO;
        }
        if (n > cc->limit - cc->len || cc->len + n > cc->limit) {
            cc->too_large = 1;
            free(cc->body);
            cc->body = NULL;
            cc->len = cc->cap = 0;
            return MHD_YES;
        }
        if (cc->len + n > cc->cap) {
            size_t cap = cc->cap ? cc->cap : 65536;
            uint8_t *nb;
            while (cap < cc->len + n)
                cap *= 2;
            if (cap > cc->limit)
                cap = cc->limit;
            nb = realloc(cc->body, cap);
            if (!nb) {
                cc->too_large = 1;
                free(cc->body);
                cc->body = NULL;
                cc->len = cc->cap = 0;
                return MHD_YES;
            }
            cc->body = nb;
            cc->cap = cap;
        }
        memcpy(cc->body + cc->len, upload_data, n);
        cc->len += n;
        return MHD_YES;
    }
    if (cc->too_large)
        return ft__over_limit(h, c, cc, url, method);
    return ft__answer(h, c, url, method, cc->body, cc->len);
}

static void ft__completed(void *cls, struct MHD_Connection *c, void **con_cls,
                          enum MHD_RequestTerminationCode toe)
{
    ft_srv_http *h = cls;
    ft__conn *cc = *con_cls;
    (void)c;
    (void)toe;
    if (cc) {
        free(cc->body);
        free(cc);
        *con_cls = NULL;
        atomic_fetch_sub(&h->requests, 1);
    }
}

static int ft__sa_loopback(const struct sockaddr *sa)
{
    if (sa->sa_family == AF_INET)
        return (ntohl(((const struct sockaddr_in *)sa)->sin_addr.s_addr) >> 24) == 127;
    if (sa->sa_family == AF_INET6) {
        const struct in6_addr *a = &((const struct sockaddr_in6 *)sa)->sin6_addr;
        if (IN6_IS_ADDR_LOOPBACK(a))
            return 1;
        if (IN6_IS_ADDR_V4MAPPED(a))
            return a->s6_addr[12] == 127;
    }
    return 0;
}

ft_srv_http *ft_srv_http_start(ft_srv_app *app, const ft_srv_http_opts *o, char *err,
                               size_t cap)
{
    struct addrinfo hints, *ai = NULL;
    ft_srv_http *h;
    const union MHD_DaemonInfo *info;
    char port[16];
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_THREAD_PER_CONNECTION;
    int rc;

    if (ft__mhd_load(err, cap) != FT_OK)
        return NULL;
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_PASSIVE;
    snprintf(port, sizeof port, "%d", o->port);
    rc = getaddrinfo(o->host, port, &hints, &ai);
    if (rc != 0 || !ai) {
        snprintf(err, cap, "cannot resolve host '%s': %s", o->host, gai_strerror(rc));
        return NULL;
    }
    h = calloc(1, sizeof *h);
    if (!h) {
        freeaddrinfo(ai);
        snprintf(err, cap, "out of memory");
        return NULL;
    }
    h->app = app;
    h->max_upload = o->max_upload;
    h->loopback = ft__sa_loopback(ai->ai_addr);
    if (ai->ai_family == AF_INET6) {
        char a[INET6_ADDRSTRLEN];
        flags |= MHD_USE_IPv6;
        inet_ntop(AF_INET6, &((struct sockaddr_in6 *)ai->ai_addr)->sin6_addr, a, sizeof a);
        snprintf(h->host, sizeof h->host, "[%s]", a);
    } else {
        inet_ntop(AF_INET, &((struct sockaddr_in *)ai->ai_addr)->sin_addr, h->host,
                  sizeof h->host);
    }
    h->d = MHD_start_daemon(flags, (uint16_t)o->port, NULL, NULL, ft__access, h,
                            MHD_OPTION_SOCK_ADDR, ai->ai_addr,
                            MHD_OPTION_NOTIFY_COMPLETED, ft__completed, h,
                            MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)o->timeout_s,
                            MHD_OPTION_CONNECTION_LIMIT, (unsigned)o->max_connections,
                            MHD_OPTION_END);
    freeaddrinfo(ai);
    if (!h->d) {
        snprintf(err, cap, "cannot listen on %s port %d (in use, or not this machine's "
                 "address?)", o->host, o->port);
        free(h);
        return NULL;
    }
    info = MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_BIND_PORT);
    h->port = info ? info->port : o->port;
    return h;
}

int ft_srv_http_port(const ft_srv_http *h)
{
    return h->port;
}

int ft_srv_http_is_loopback(const ft_srv_http *h)
{
    return h->loopback;
}

const char *ft_srv_http_host(const ft_srv_http *h)
{
    return h->host;
}

/* how long a stop waits for the requests under way to be answered (an
 * export ends at its next frame with 503 "the server is stopping") */
#define FT__STOP_DRAIN_MS 5000

void ft_srv_http_stop(ft_srv_http *h)
{
    int waited = 0;
    if (!h)
        return;
    /* MHD_stop_daemon closes every connection at once: an answer being
     * made (a stopped export's 503) never reached its client */
    while (atomic_load(&h->requests) > 0 && waited < FT__STOP_DRAIN_MS) {
        struct timespec ts = {0, 10 * 1000 * 1000};
        nanosleep(&ts, NULL);
        waited += 10;
    }
    MHD_stop_daemon(h->d);
    free(h);
}
