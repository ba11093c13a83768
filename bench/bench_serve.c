/* bench_serve: `facetoon serve` driven over HTTP on loopback.
 *
 *   bench_serve [--requests N]   slider latency: a 512 px photo, each
 *       request a new happiness value (a slider being dragged), by 1
 *       client and then 8 concurrent clients (one face each); p50 / p95 /
 *       max of the client-side time from request to the whole JPEG, and
 *       the same frame rendered + JPEG-encoded in-process through the
 *       pipeline API in the same run (the reference: what HTTP adds).
 *   bench_serve --load           the load test: 8 clients x 200 frame
 *       requests + 4 uploads + 2 exports at the same time; counts errors,
 *       the server's RSS after a warm-up round (the same with 10 frames per
 *       client), at the peak and after every session is deleted. Bounded:
 *       fixed counts and a 300 s alarm.
 *   bench_serve --big N          N uploads of a 40 MP photo at once (the
 *       sample grown to 6300 x 6300, JPEG): the server's peak RSS (VmHWM)
 *       before and after, the wall time, how many found the face.
 *   bench_serve --inproc N       only the in-process reference, 1 thread,
 *       N frames, no server: the driver for instruction counts, e.g.
 *       valgrind --tool=callgrind --toggle-collect=ft_pipeline_render
 *       --toggle-collect=ft_image_encode_jpeg bench_serve --inproc 41
 *       (minus the same with 11, / 30 = one slider frame, the first full
 *       toon render excluded).
 * Loopback only (the server is started on 127.0.0.1, port 0).
 * Exit 1 on any failed request or (--load) RSS over 110% of the warm-up. */
#define _GNU_SOURCE
#include <cjson/cJSON.h>
#include <pthread.h>
#include <stdatomic.h>

#include "bench_common.h"
#include "ft_test_serve.h"
#include "facetoon/pipeline.h"

static ft_test_server g_srv;
static uint8_t *g_png;
static size_t g_png_len;
static atomic_int g_errors;

/* A "Vm...:" line of the server's /proc status, KB (-1 when unread). */
static long ft__status_kb(pid_t pid, const char *field)
{
    char path[64], line[256];
    size_t n = strlen(field);
    long kb = -1;
    FILE *f;
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    f = fopen(path, "r");
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f))
        if (strncmp(line, field, n) == 0)
            kb = strtol(line + n, NULL, 10);
    fclose(f);
    return kb;
}

static long ft__rss_kb(pid_t pid)
{
    return ft__status_kb(pid, "VmRSS:");
}

static long ft__hwm_kb(pid_t pid)
{
    return ft__status_kb(pid, "VmHWM:");
}

/* CPU time (user + system) the server has used, ms. */
static double ft__cpu_ms(pid_t pid)
{
    char path[64], buf[1024], *p;
    unsigned long ut = 0, st = 0;
    FILE *f;
    size_t n;
    int i;
    snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
    f = fopen(path, "r");
    if (!f)
        return -1;
    n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    p = strrchr(buf, ')');   /* after the command name: field 3 on */
    if (!p)
        return -1;
    for (i = 3, p += 2; i < 14 && p; i++) {
        p = strchr(p, ' ');
        if (p)
            p++;
    }
    if (!p || sscanf(p, "%lu %lu", &ut, &st) != 2)
        return -1;
    return (double)(ut + st) * 1000.0 / (double)sysconf(_SC_CLK_TCK);
}

static char *ft__upload(void)
{
    ft_test_http h;
    cJSON *o;
    char *id = NULL;
    if (ft_test_http_do(&g_srv, "POST", "api/faces", g_png, g_png_len, &h) == 0 &&
        h.status == 201) {
        o = cJSON_ParseWithLength((const char *)h.body, h.len);
        if (o && cJSON_IsString(cJSON_GetObjectItemCaseSensitive(o, "id")))
            id = strdup(cJSON_GetObjectItemCaseSensitive(o, "id")->valuestring);
        cJSON_Delete(o);
    }
    if (!id) {
        fprintf(stderr, "upload failed: %ld %s\n", h.status, h.body ? (char *)h.body : "");
        atomic_fetch_add(&g_errors, 1);
    }
    ft_test_http_free(&h);
    return id;
}

static void ft__delete(const char *id)
{
    ft_test_http h;
    char path[128];
    snprintf(path, sizeof path, "api/faces/%s", id);
    if (ft_test_http_do(&g_srv, "DELETE", path, NULL, 0, &h) != 0 || h.status != 204)
        atomic_fetch_add(&g_errors, 1);
    ft_test_http_free(&h);
}

typedef struct ft__client {
    char *id;
    int n;
    double *ms;        /* per request */
} ft__client;

static void *ft__frames(void *arg)
{
    ft__client *c = arg;
    CURL *conn = curl_easy_init();   /* one keep-alive connection, as a browser */
    char path[256];
    int i;
    for (i = 0; i < c->n; i++) {
        ft_test_http h;
        double t0 = ft_bench_now_ms();
        snprintf(path, sizeof path, "api/faces/%s/frame.jpg?happiness=%.2f&eyes=1&style=toon",
                 c->id, (double)(i % 41) * 0.05);
        if (ft_test_http_do_on(conn, &g_srv, "GET", path, NULL, 0, &h) != 0 || h.status != 200 ||
            h.len < 1000) {
            fprintf(stderr, "frame failed: %ld\n", h.status);
            atomic_fetch_add(&g_errors, 1);
        }
        c->ms[i] = ft_bench_now_ms() - t0;
        ft_test_http_free(&h);
    }
    curl_easy_cleanup(conn);
    return NULL;
}

static int ft__cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double ft__pct(double *v, int n, double p)
{
    int k = (int)(p * (n - 1) + 0.5);
    return v[k < 0 ? 0 : k >= n ? n - 1 : k];
}

/* Run `clients` concurrent clients of n frames each; fills all (n*clients). */
static double g_cpu_per_frame;   /* server CPU ms per frame, last run */

static void ft__run_clients(int clients, int n, double *all, double *wall)
{
    ft__client c[8];
    pthread_t th[8];
    double t0, cpu0;
    int i;
    for (i = 0; i < clients; i++) {
        c[i].id = ft__upload();
        c[i].n = n;
        c[i].ms = all + (size_t)i * n;
    }
    t0 = ft_bench_now_ms();
    cpu0 = ft__cpu_ms(g_srv.pid);
    for (i = 0; i < clients; i++)
        pthread_create(&th[i], NULL, ft__frames, &c[i]);
    for (i = 0; i < clients; i++)
        pthread_join(th[i], NULL);
    *wall = ft_bench_now_ms() - t0;
    g_cpu_per_frame = (ft__cpu_ms(g_srv.pid) - cpu0) / (clients * n);
    for (i = 0; i < clients; i++) {
        if (c[i].id)
            ft__delete(c[i].id);
        free(c[i].id);
    }
}

/* FNV-1a of every pixel of the frames ft__ref_thread made (--inproc, 1
 * thread): equal hashes = the same frames, bit for bit. */
static uint64_t g_hash = 1469598103934665603ull;
static int g_hash_on;
static int g_jpeg_diff;   /* frames whose stream JPEG differs from a full encode */

static void ft__hash_frame(const ft_image *im)
{
    int x, y;
    for (y = 0; y < im->height; y++) {
        const uint8_t *r = im->data + (ptrdiff_t)y * im->stride;
        for (x = 0; x < im->width * im->channels; x++)
            g_hash = (g_hash ^ r[x]) * 1099511628211ull;
    }
}

/* The reference: the same frames rendered in-process through the
 * pipeline API (ft_pipeline_render_into one image + ft_jpeg_stream_encode,
 * no HTTP, as the server's frame route does) by `threads` threads, one
 * pipeline each, n frames each; fills ms (threads * n). */
typedef struct ft__ref {
    ft_pipeline *pl;
    int n;
    double *ms;
} ft__ref;

static void *ft__ref_thread(void *arg)
{
    ft__ref *r = arg;
    ft_image *frame = NULL;   /* kept over the frames, as the server does */
    ft_jpeg_stream *js = NULL;
    int i;
    if (ft_image_create(ft_pipeline_width(r->pl), ft_pipeline_height(r->pl), 3, &frame) !=
            FT_OK ||
        ft_jpeg_stream_create(85, &js) != FT_OK) {
        ft_image_destroy(frame);
        atomic_fetch_add(&g_errors, 1);
        return NULL;
    }
    for (i = 0; i < r->n; i++) {
        ft_expr_mix mix;
        ft_rig_params p;
        uint8_t *jpg = NULL;
        size_t len = 0;
        double t0 = ft_bench_now_ms();
        ft_expr_mix_zero(&mix);
        mix.w[FT_EXPR_HAPPINESS] = (float)(i % 41) * 0.05f;
        ft_expr_to_params(&mix, &p);
        ft_rig_params_apply_controls(&p, 1.0f, 0.0f, 0.0f);
        if (ft_pipeline_render_into(r->pl, &p, frame, NULL) != FT_OK ||
            ft_jpeg_stream_encode(js, frame, &jpg, &len) != FT_OK)
            atomic_fetch_add(&g_errors, 1);
        r->ms[i] = ft_bench_now_ms() - t0;
        if (g_hash_on) {   /* --inproc: the stream's bytes are a full encode's */
            uint8_t *full = NULL;
            size_t flen = 0;
            ft__hash_frame(frame);
            if (ft_image_encode_jpeg(frame, 85, &full, &flen) != FT_OK || flen != len ||
                memcmp(full, jpg, len) != 0)
                g_jpeg_diff++;
            free(full);
        }
        free(jpg);
    }
    ft_image_destroy(frame);
    ft_jpeg_stream_destroy(js);
    return NULL;
}

static int ft__reference(int threads, int n, double *ms, double *wall)
{
    ft_image *img = NULL;
    ft_pipeline_opts po;
    ft_shape_model *model = NULL;
    ft_detector *det = NULL;
    ft__ref r[8];
    pthread_t th[8];
    double t0;
    int i, ok = 1;
    if (ft_image_load_mem(g_png, g_png_len, NULL, &img) != FT_OK ||
        ft_shape_model_load(NULL, &model) != FT_OK ||
        ft_detector_load(NULL, &det) != FT_OK)
        ok = 0;
    ft_pipeline_opts_init(&po);
    po.style = "toon";
    po.model = model;
    po.detector = det;
    for (i = 0; i < threads; i++) {
        r[i].pl = NULL;
        r[i].n = n;
        r[i].ms = ms + (size_t)i * n;
        if (ok && ft_pipeline_create(img, &po, &r[i].pl) != FT_OK)
            ok = 0;
    }
    t0 = ft_bench_now_ms();
    for (i = 0; ok && i < threads; i++)
        pthread_create(&th[i], NULL, ft__ref_thread, &r[i]);
    for (i = 0; ok && i < threads; i++)
        pthread_join(th[i], NULL);
    *wall = ft_bench_now_ms() - t0;
    for (i = 0; i < threads; i++)
        ft_pipeline_destroy(r[i].pl);
    ft_detector_destroy(det);
    ft_shape_model_destroy(model);
    ft_image_destroy(img);
    return ok ? 0 : -1;
}

/* Sorts v; prints and returns its p95. ref > 0: the p95 of the reference
 * run it is compared with. */
static double ft__report(const char *what, double *v, int n, double wall, double ref)
{
    double p95;
    qsort(v, (size_t)n, sizeof *v, ft__cmp);
    p95 = ft__pct(v, n, 0.95);
    printf("%-34s %5d frames  p50 %6.2f ms  p95 %6.2f ms  max %6.1f ms  %6.1f frames/s",
           what, n, ft__pct(v, n, 0.5), p95, v[n - 1], n * 1000.0 / wall);
    if (ref > 0)
        printf("  p95 %.2fx the reference", p95 / ref);
    printf("\n");
    return p95;
}

typedef struct ft__job {
    int kind;              /* 0 upload+frame+delete, 1 export */
    char *id;
    const char *fmt;
} ft__job;

static void *ft__side_job(void *arg)
{
    ft__job *j = arg;
    ft_test_http h;
    char path[256];
    if (j->kind == 0) {
        char *id = ft__upload();
        if (id) {
            snprintf(path, sizeof path, "api/faces/%s/frame.jpg?surprise=1", id);
            if (ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h) != 0 || h.status != 200)
                atomic_fetch_add(&g_errors, 1);
            ft_test_http_free(&h);
            ft__delete(id);
            free(id);
        }
    } else {
        snprintf(path, sizeof path, "api/faces/%s/export.%s?duration=2&fps=25&expr=happiness%%3D1&loop=1",
                 j->id, j->fmt);
        if (ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h) != 0 || h.status != 200 ||
            h.len < 1000) {
            fprintf(stderr, "export %s failed: %ld\n", j->fmt, h.status);
            atomic_fetch_add(&g_errors, 1);
        }
        ft_test_http_free(&h);
    }
    return NULL;
}

/* One round of the load: 8 clients x `frames` frame requests, 4 uploads
 * (each: upload, one frame, delete) and 2 exports (GIF, MP4), at once;
 * every session deleted at the end. Fills all (8 x frames latencies),
 * *wall and the server's peak RSS seen while it ran. */
static void ft__load_round(int frames, double *all, double *wall, long *peak)
{
    enum { CLIENTS = 8 };
    ft__client c[CLIENTS];
    ft__job side[6];
    pthread_t th[CLIENTS], sth[6];
    double t0;
    int i, done = 0;

    for (i = 0; i < CLIENTS; i++) {
        c[i].id = ft__upload();
        c[i].n = frames;
        c[i].ms = all + (size_t)i * frames;
    }
    for (i = 0; i < 4; i++)
        side[i].kind = 0;
    for (i = 4; i < 6; i++) {
        side[i].kind = 1;
        side[i].id = ft__upload();
        side[i].fmt = i == 4 ? "gif" : "mp4";
    }
    t0 = ft_bench_now_ms();
    for (i = 0; i < CLIENTS; i++)
        if (c[i].id)
            pthread_create(&th[i], NULL, ft__frames, &c[i]);
    for (i = 0; i < 6; i++)
        if (i < 4 || side[i].id)
            pthread_create(&sth[i], NULL, ft__side_job, &side[i]);
    while (!done) {   /* sample the server's RSS while it runs */
        long r = ft__rss_kb(g_srv.pid);
        if (r > *peak)
            *peak = r;
        usleep(100 * 1000);
        done = !c[0].id || pthread_tryjoin_np(th[0], NULL) == 0;
    }
    for (i = 1; i < CLIENTS; i++)
        if (c[i].id)
            pthread_join(th[i], NULL);
    for (i = 0; i < 6; i++)
        if (i < 4 || side[i].id)
            pthread_join(sth[i], NULL);
    *wall = ft_bench_now_ms() - t0;
    for (i = 0; i < CLIENTS; i++) {
        if (c[i].id)
            ft__delete(c[i].id);
        free(c[i].id);
    }
    for (i = 4; i < 6; i++) {
        if (side[i].id)
            ft__delete(side[i].id);
        free(side[i].id);
    }
}

static int ft__load(void)
{
    enum { FRAMES = 200 };
    double *all = calloc(8 * FRAMES, sizeof *all), wall;
    long rss0, rss_peak = 0, rss1, warm_peak = 0;

    /* Warm-up: the same round with 10 frames per client, so the server's
     * threads, libraries, codecs and allocator arenas exist before the
     * baseline is read. */
    ft__load_round(10, all, &wall, &warm_peak);
    usleep(500 * 1000);
    rss0 = ft__rss_kb(g_srv.pid);
    ft__load_round(FRAMES, all, &wall, &rss_peak);
    usleep(500 * 1000);
    rss1 = ft__rss_kb(g_srv.pid);
    ft__report("load: frames, 8 clients", all, 8 * FRAMES, wall, 0);
    printf("load: %d errors; server RSS %ld KB after the warm-up round, peak %ld KB, %ld KB "
           "after deleting every session (%.1f%% of the warm-up)\n",
           atomic_load(&g_errors), rss0, rss_peak, rss1, 100.0 * rss1 / rss0);
    if (getenv("FT_BENCH_ROUNDS")) {   /* FT_BENCH_ROUNDS=N: N more rounds of 50 frames per client, to see
                                          whether the RSS keeps growing */
        int k, rounds = atoi(getenv("FT_BENCH_ROUNDS"));
        double *tmp = calloc(8 * FRAMES, sizeof *tmp), w2;
        long pk = 0;
        for (k = 0; k < rounds; k++) {
            ft__load_round(FRAMES / 4, tmp, &w2, &pk);
            usleep(500 * 1000);
            printf("load: after extra round %d: RSS %ld KB\n", k + 1, ft__rss_kb(g_srv.pid));
        }
        free(tmp);
    }
    free(all);
    return atomic_load(&g_errors) == 0 && rss1 <= rss0 * 11 / 10 ? 0 : 1;
}

typedef struct ft__big_up {
    const uint8_t *jpg;
    size_t len;
    long status;
    char id[64];
} ft__big_up;

static void *ft__big_one(void *arg)
{
    ft__big_up *u = arg;
    ft_test_http h;
    u->status = 0;
    if (ft_test_http_do(&g_srv, "POST", "api/faces", u->jpg, u->len, &h) == 0) {
        cJSON *o = cJSON_ParseWithLength((const char *)h.body, h.len);
        cJSON *id = o ? cJSON_GetObjectItemCaseSensitive(o, "id") : NULL;
        u->status = h.status;
        if (cJSON_IsString(id))
            snprintf(u->id, sizeof u->id, "%s", id->valuestring);
        cJSON_Delete(o);
    }
    ft_test_http_free(&h);
    return NULL;
}

/* n uploads of a 40 MP photo at once (each deleted after). */
static int ft__big(int n)
{
    ft_image *img = NULL, *big = NULL;
    uint8_t *jpg = NULL;
    size_t len = 0;
    ft__big_up *u = calloc((size_t)n, sizeof *u);
    pthread_t *th = calloc((size_t)n, sizeof *th);
    struct timespec t0, t1;
    long hwm0, hwm1;
    int i, found = 0;
    if (!u || !th || ft_image_load_mem(g_png, g_png_len, NULL, &img) != FT_OK ||
        ft_image_resize(img, 6300, &big, NULL) != FT_OK ||
        ft_image_encode_jpeg(big, 90, &jpg, &len) != FT_OK) {
        fprintf(stderr, "cannot make the 40 MP photo\n");
        return 1;
    }
    ft_image_destroy(img);
    ft_image_destroy(big);
    hwm0 = ft__hwm_kb(g_srv.pid);
    clock_gettime(CLOCK_MONOTONIC, &t0);
    for (i = 0; i < n; i++) {
        u[i].jpg = jpg;
        u[i].len = len;
        pthread_create(&th[i], NULL, ft__big_one, &u[i]);
    }
    for (i = 0; i < n; i++)
        pthread_join(th[i], NULL);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    hwm1 = ft__hwm_kb(g_srv.pid);
    for (i = 0; i < n; i++) {
        if (u[i].status == 201) {
            found++;
            ft__delete(u[i].id);
        } else {
            fprintf(stderr, "upload %d: status %ld\n", i, u[i].status);
            atomic_fetch_add(&g_errors, 1);
        }
    }
    printf("big: %d uploads of a 6300x6300 JPEG (%zu KB) at once: %d faces found, %.2f s "
           "wall; server peak RSS %ld KB before, %ld KB after (+%ld KB, %ld KB per upload)\n",
           n, len >> 10, found, (double)(t1.tv_sec - t0.tv_sec) +
           1e-9 * (double)(t1.tv_nsec - t0.tv_nsec), hwm0, hwm1, hwm1 - hwm0,
           (hwm1 - hwm0) / n);
    free(jpg);
    free(u);
    free(th);
    return atomic_load(&g_errors) == 0 ? 0 : 1;
}

int main(int argc, char **argv)
{
    int n = 200, load = 0, inproc = 0, big = 0, i, rc = 0;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--requests") == 0 && i + 1 < argc)
            n = atoi(argv[++i]);
        else if (strcmp(argv[i], "--load") == 0)
            load = 1;
        else if (strcmp(argv[i], "--inproc") == 0 && i + 1 < argc)
            inproc = atoi(argv[++i]);
        else if (strcmp(argv[i], "--big") == 0 && i + 1 < argc)
            big = atoi(argv[++i]);
        else {
            fprintf(stderr,
                    "usage: bench_serve [--requests N] [--load] [--big N] [--inproc N]\n");
            return 2;
        }
    }
    if (n < 8 || n > 100000)
        n = 200;
    if (ft_read_file(FT_DATA_DIR "/astronaut.png", 64u << 20, &g_png, &g_png_len) != FT_OK) {
        printf("SKIP: %s/astronaut.png is absent (scripts/setup.sh)\n", FT_DATA_DIR);
        return 77;
    }
    if (inproc > 0) {
        double *ms = calloc((size_t)inproc, sizeof *ms), wall;
        g_hash_on = 1;
        rc = ft__reference(1, inproc, ms, &wall);
        if (rc == 0) {
            ft__report("reference, in-process, 1 thread", ms, inproc, wall, 0);
            printf("FNV-1a of the %d frames' pixels: %016llx; JPEG bytes differing from "
                   "ft_image_encode_jpeg's: %d frames\n",
                   inproc, (unsigned long long)g_hash, g_jpeg_diff);
            if (g_jpeg_diff)
                rc = 1;
        }
        free(ms);
        free(g_png);
        return rc || atomic_load(&g_errors) ? 1 : 0;
    }
    alarm(300); /* bounded in time, whatever happens */
    curl_global_init(CURL_GLOBAL_DEFAULT);
    if (ft_test_server_start(&g_srv, NULL) != 0) {
        fprintf(stderr, "cannot start %s serve\n", FT_CLI);
        return 1;
    }
    printf("server %s (pid %d), photo 512x512, style toon\n", g_srv.url, (int)g_srv.pid);
    if (load) {
        rc = ft__load();
    } else if (big > 0) {
        rc = ft__big(big > 64 ? 64 : big);
    } else {
        double *all = calloc((size_t)n * 8, sizeof *all), wall, ref1 = 0, ref8 = 0;
        int k;
        for (k = 1; k <= 8; k += 7) {
            char what[64];
            if (ft__reference(k, n, all, &wall) != 0) {
                fprintf(stderr, "the in-process reference failed\n");
                return 1;
            }
            snprintf(what, sizeof what, "reference, in-process, %d thread%s", k, k > 1 ? "s" : "");
            if (k == 1)
                ref1 = ft__report(what, all, n, wall, 0);
            else
                ref8 = ft__report(what, all, 8 * n, wall, 0);
        }
        ft__run_clients(1, n, all, &wall);
        ft__report("HTTP, 1 client", all, n, wall, ref1);
        printf("  server CPU per frame: %.2f ms\n", g_cpu_per_frame);
        ft__run_clients(8, n, all, &wall);
        ft__report("HTTP, 8 concurrent clients", all, 8 * n, wall, ref8);
        printf("  server CPU per frame: %.2f ms; 8 clients sharing %ld idle cores would wait "
               "about 8 x %.2f / %ld = %.1f ms per frame\n",
               g_cpu_per_frame, sysconf(_SC_NPROCESSORS_ONLN), g_cpu_per_frame,
               sysconf(_SC_NPROCESSORS_ONLN),
               8.0 * g_cpu_per_frame / (double)sysconf(_SC_NPROCESSORS_ONLN));
        rc = atomic_load(&g_errors) ? 1 : 0;
        if (rc)
            printf("%d failed requests\n", atomic_load(&g_errors));
        free(all);
    }
    if (ft_test_server_stop(&g_srv) != 0)
        rc = 1;
    curl_global_cleanup();
    free(g_png);
    return rc;
}
