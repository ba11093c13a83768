/* Test helpers for `facetoon serve`: start the real server on a free
 * loopback port (--port 0, the URL it prints), talk to it with libcurl,
 * stop it with SIGTERM. */
#ifndef FT_TEST_SERVE_H
#define FT_TEST_SERVE_H

#ifndef _GNU_SOURCE
#define _GNU_SOURCE
#endif
#include <curl/curl.h>
#include <fcntl.h>
#include <poll.h>
#include <strings.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>

#include "ft_test.h"

typedef struct ft_test_server {
    pid_t pid;
    char url[128];       /* "http://127.0.0.1:PORT/" */
    char errlog[512];    /* its stderr */
} ft_test_server;

/* Start FT_CLI serve with extra arguments (NULL-terminated list). Returns
 * 0 when it printed its URL within 20 s. */
static inline int ft_test_server_start(ft_test_server *s, const char *const *extra)
{
    const char *argv[24];
    int out[2], n = 0, i, errfd;
    char buf[512];
    size_t len = 0;
    struct timespec t0, t;
    memset(s, 0, sizeof *s);
    mkdir(FT_TMP_DIR, 0755);
    {
        static int count;
        snprintf(s->errlog, sizeof s->errlog, "%s/server-%d-%d.err", FT_TMP_DIR,
                 (int)getpid(), count++);
    }
    argv[n++] = FT_CLI;
    argv[n++] = "serve";
    argv[n++] = "--port";
    argv[n++] = "0";
    argv[n++] = "--host";
    argv[n++] = "127.0.0.1";
    for (i = 0; extra && extra[i] && n < 22; i++)
        argv[n++] = extra[i];
    argv[n] = NULL;
    if (pipe(out) != 0)
        return -1;
    s->pid = fork();
    if (s->pid < 0)
        return -1;
    if (s->pid == 0) {
        prctl(PR_SET_PDEATHSIG, SIGTERM); /* never outlives the test */
        errfd = open(s->errlog, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(out[1], 1);
        if (errfd >= 0)
            dup2(errfd, 2);
        close(out[0]);
        execv(FT_CLI, (char *const *)argv);
        _exit(127);
    }
    close(out[1]);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (;;) {
        struct pollfd pf = {out[0], POLLIN, 0};
        char *u, *e;
        ssize_t r;
        clock_gettime(CLOCK_MONOTONIC, &t);
        if (t.tv_sec - t0.tv_sec > 20 || len + 1 >= sizeof buf)
            break;
        if (poll(&pf, 1, 500) <= 0)
            continue;
        r = read(out[0], buf + len, sizeof buf - 1 - len);
        if (r <= 0)
            break;
        len += (size_t)r;
        buf[len] = '\0';
        u = strstr(buf, "http://");
        e = u ? strchr(u, ' ') : NULL;
        if (u && e && (size_t)(e - u) < sizeof s->url) {
            memcpy(s->url, u, (size_t)(e - u));
            s->url[e - u] = '\0';
            close(out[0]);
            return 0;
        }
    }
    close(out[0]);
    kill(s->pid, SIGKILL);
    waitpid(s->pid, NULL, 0);
    s->pid = 0;
    return -1;
}

/* sig and wait: returns the exit status (0 = clean stop), 128 + the
 * signal for a death by one. */
static inline int ft_test_server_stop_by(ft_test_server *s, int sig)
{
    int status = -1;
    if (s->pid <= 0)
        return -1;
    kill(s->pid, sig);
    if (waitpid(s->pid, &status, 0) != s->pid)
        return -1;
    s->pid = 0;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

/* SIGTERM and wait (ft_test_server_stop_by). */
static inline int ft_test_server_stop(ft_test_server *s)
{
    return ft_test_server_stop_by(s, SIGTERM);
}

/* The server's stderr so far (static buffer). */
static inline const char *ft_test_server_log(const ft_test_server *s)
{
    static char text[4096];
    FILE *f = fopen(s->errlog, "rb");
    size_t n = 0;
    text[0] = '\0';
    if (f) {
        n = fread(text, 1, sizeof text - 1, f);
        fclose(f);
    }
    text[n] = '\0';
    return text;
}

typedef struct ft_test_http {
    long status;
    char type[128];
    char disposition[160];
    char allow[64];
    uint8_t *body;
    size_t len;
} ft_test_http;

static inline size_t ft__http_write(char *p, size_t sz, size_t n, void *user)
{
    ft_test_http *h = user;
    uint8_t *nb = realloc(h->body, h->len + sz * n + 1);
    if (!nb)
        return 0;
    h->body = nb;
    memcpy(h->body + h->len, p, sz * n);
    h->len += sz * n;
    h->body[h->len] = 0;
    return sz * n;
}

static inline size_t ft__http_header(char *p, size_t sz, size_t n, void *user)
{
    ft_test_http *h = user;
    size_t len = sz * n;
    static const char cd[] = "Content-Disposition: ", al[] = "Allow: ";
    if (len > sizeof cd && strncasecmp(p, cd, sizeof cd - 1) == 0)
        snprintf(h->disposition, sizeof h->disposition, "%.*s", (int)(len - sizeof cd + 1),
                 p + sizeof cd - 1);
    if (len > sizeof al && strncasecmp(p, al, sizeof al - 1) == 0)
        snprintf(h->allow, sizeof h->allow, "%.*s", (int)(len - sizeof al + 1),
                 p + sizeof al - 1);
    {   /* strip the CRLF */
        char *e = h->disposition + strlen(h->disposition);
        while (e > h->disposition && (e[-1] == '\r' || e[-1] == '\n'))
            *--e = '\0';
        e = h->allow + strlen(h->allow);
        while (e > h->allow && (e[-1] == '\r' || e[-1] == '\n'))
            *--e = '\0';
    }
    return len;
}

/* method on server + path (path starts without '/'), optional body, on
 * the easy handle `reuse` (keep-alive, like a browser) or a new one (NULL).
 * Returns 0 when an HTTP answer came (status in h->status). */
static inline int ft_test_http_do_on(CURL *reuse, const ft_test_server *s,
                                     const char *method, const char *path,
                                     const void *body, size_t len, ft_test_http *h)
{
    CURL *c = reuse ? reuse : curl_easy_init();
    char url[1024];
    char *ct = NULL;
    CURLcode rc;
    struct curl_slist *hdr = NULL;
    memset(h, 0, sizeof *h);
    if (!c)
        return -1;
    snprintf(url, sizeof url, "%s%s", s->url, path);
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, ft__http_write);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, h);
    curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, ft__http_header);
    curl_easy_setopt(c, CURLOPT_HEADERDATA, h);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, 60L);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    hdr = curl_slist_append(hdr, "Expect:");
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, hdr);
    if (body) {
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, body);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)len);
    }
    if (strcmp(method, "HEAD") == 0)
        curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
    rc = curl_easy_perform(c);
    if (rc == CURLE_OK) {
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &h->status);
        curl_easy_getinfo(c, CURLINFO_CONTENT_TYPE, &ct);
        if (ct)
            snprintf(h->type, sizeof h->type, "%s", ct);
    }
    curl_slist_free_all(hdr);
    if (reuse)
        curl_easy_reset(c);  /* keeps the connection for the next request */
    else
        curl_easy_cleanup(c);
    return rc == CURLE_OK ? 0 : -1;
}

/* One request on a new connection. */
static inline int ft_test_http_do(const ft_test_server *s, const char *method,
                                  const char *path, const void *body, size_t len,
                                  ft_test_http *h)
{
    return ft_test_http_do_on(NULL, s, method, path, body, len, h);
}

static inline void ft_test_http_free(ft_test_http *h)
{
    free(h->body);
    h->body = NULL;
}

#endif
