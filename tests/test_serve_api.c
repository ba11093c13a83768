/* facetoon serve, end to end over HTTP (libcurl): every route of the JSON
 * API (doc/api.md) and every error status, against the real server on a
 * free loopback port. Uses the sample photo (skips without it). */
#define _GNU_SOURCE
#include <cjson/cJSON.h>
#include <dirent.h>
#include <errno.h>
#include <gif_lib.h>
#include <pthread.h>
#include <signal.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>

#include "ft_test_serve.h"

static ft_test_server g_srv;       /* default options */
static uint8_t *g_png;             /* the sample photo's bytes */
static size_t g_png_len;

static int ft__setup(void **state)
{
    (void)state;
    if (ft_read_file(FT_DATA_DIR "/astronaut.png", 64u << 20, &g_png, &g_png_len) != FT_OK)
        return -1;
    return ft_test_server_start(&g_srv, NULL);
}

static int ft__teardown(void **state)
{
    (void)state;
    free(g_png);
    return ft_test_server_stop(&g_srv) == 0 ? 0 : -1;
}

/* {"error": "..."} with a message containing `needle` (may be NULL). */
static void ft__assert_error(const ft_test_http *h, long status, const char *needle)
{
    cJSON *o, *e;
    if (h->status != status)
        fail_msg("status %ld, wanted %ld (%s)", h->status, status,
                 h->body ? (const char *)h->body : "");
    assert_string_equal(h->type, "application/json");
    o = cJSON_ParseWithLength((const char *)h->body, h->len);
    assert_non_null(o);
    e = cJSON_GetObjectItemCaseSensitive(o, "error");
    assert_true(cJSON_IsString(e));
    if (needle && !strstr(e->valuestring, needle))
        fail_msg("error '%s' does not mention '%s'", e->valuestring, needle);
    cJSON_Delete(o);
}

/* Upload the sample: its id (caller frees) and the parsed answer. */
static char *ft__upload(const ft_test_server *s, cJSON **json)
{
    ft_test_http h;
    cJSON *o, *id;
    char *out;
    assert_int_equal(ft_test_http_do(s, "POST", "api/faces", g_png, g_png_len, &h), 0);
    if (h.status != 201)
        fail_msg("upload: %ld %s", h.status, h.body ? (const char *)h.body : "");
    assert_string_equal(h.type, "application/json");
    o = cJSON_ParseWithLength((const char *)h.body, h.len);
    assert_non_null(o);
    id = cJSON_GetObjectItemCaseSensitive(o, "id");
    assert_true(cJSON_IsString(id));
    out = strdup(id->valuestring);
    ft_test_http_free(&h);
    if (json)
        *json = o;
    else
        cJSON_Delete(o);
    return out;
}

static ft_image *ft__get_frame(const ft_test_server *s, const char *id, const char *query)
{
    ft_test_http h;
    ft_image *img = NULL;
    char path[512];
    snprintf(path, sizeof path, "api/faces/%s/frame.jpg%s%s", id, query ? "?" : "",
             query ? query : "");
    assert_int_equal(ft_test_http_do(s, "GET", path, NULL, 0, &h), 0);
    if (h.status != 200)
        fail_msg("%s: %ld %s", path, h.status, h.body ? (const char *)h.body : "");
    assert_string_equal(h.type, "image/jpeg");
    assert_true(h.len > 2 && h.body[0] == 0xFF && h.body[1] == 0xD8);
    assert_int_equal(ft_image_load_mem(h.body, h.len, NULL, &img), FT_OK);
    ft_test_http_free(&h);
    return img;
}

static void test_page(void **state)
{
    ft_test_http h;
    (void)state;
    assert_int_equal(ft_test_http_do(&g_srv, "GET", "", NULL, 0, &h), 0);
    assert_int_equal(h.status, 200);
    assert_string_equal(h.type, "text/html; charset=utf-8");
    assert_non_null(strstr((const char *)h.body, "<title>facetoon studio</title>"));
    /* The page pulls nothing from outside. */
    assert_null(strstr((const char *)h.body, "http://"));
    assert_null(strstr((const char *)h.body, "https://"));
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "GET", "studio.js", NULL, 0, &h), 0);
    assert_int_equal(h.status, 200);
    assert_string_equal(h.type, "text/javascript; charset=utf-8");
    assert_non_null(strstr((const char *)h.body, "/api/faces"));
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "GET", "studio.css", NULL, 0, &h), 0);
    assert_int_equal(h.status, 200);
    ft_test_http_free(&h);
    /* No path reaches the file system. */
    assert_int_equal(ft_test_http_do(&g_srv, "GET", "../../../../etc/passwd", NULL, 0, &h), 0);
    ft__assert_error(&h, 404, "not found");
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "GET", "CMakeLists.txt", NULL, 0, &h), 0);
    ft__assert_error(&h, 404, "not found");
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "POST", "", "x", 1, &h), 0);
    ft__assert_error(&h, 405, "not allowed");
    ft_test_http_free(&h);
    /* an unknown path is a 404 with any method */
    assert_int_equal(ft_test_http_do(&g_srv, "POST", "nonexistent", "x", 1, &h), 0);
    ft__assert_error(&h, 404, "not found");
    ft_test_http_free(&h);
    {   /* a body on a route that reads none gets the route's answer, not 413 */
        size_t n = 200 * 1024;
        char *big = calloc(1, n);
        assert_int_equal(ft_test_http_do(&g_srv, "POST", "", big, n, &h), 0);
        ft__assert_error(&h, 405, "not allowed");
        ft_test_http_free(&h);
        assert_int_equal(ft_test_http_do(&g_srv, "PUT", "api/faces", big, n, &h), 0);
        ft__assert_error(&h, 405, "not allowed");
        ft_test_http_free(&h);
        assert_int_equal(ft_test_http_do(&g_srv, "DELETE", "nothing/here", big, n, &h), 0);
        ft__assert_error(&h, 404, "not found");
        ft_test_http_free(&h);
        free(big);
    }
}

static void test_upload(void **state)
{
    cJSON *o, *box, *lm, *p;
    char *id;
    int i, w, hgt;
    (void)state;
    id = ft__upload(&g_srv, &o);
    assert_int_equal(strlen(id), 32);
    for (i = 0; i < 32; i++)
        assert_non_null(strchr("0123456789abcdef", id[i]));
    w = cJSON_GetObjectItemCaseSensitive(o, "width")->valueint;
    hgt = cJSON_GetObjectItemCaseSensitive(o, "height")->valueint;
    assert_int_equal(w, 512);
    assert_int_equal(hgt, 512);
    box = cJSON_GetObjectItemCaseSensitive(o, "box");
    assert_int_equal(cJSON_GetArraySize(box), 4);
    assert_true(cJSON_GetArrayItem(box, 2)->valuedouble > 20);
    assert_true(cJSON_GetArrayItem(box, 3)->valuedouble > 20);
    lm = cJSON_GetObjectItemCaseSensitive(o, "landmarks");
    assert_int_equal(cJSON_GetArraySize(lm), 68);
    for (i = 0; i < 68; i++) {
        p = cJSON_GetArrayItem(lm, i);
        assert_int_equal(cJSON_GetArraySize(p), 2);
        assert_true(cJSON_GetArrayItem(p, 0)->valuedouble >= 0 &&
                    cJSON_GetArrayItem(p, 0)->valuedouble < w);
        assert_true(cJSON_GetArrayItem(p, 1)->valuedouble >= 0 &&
                    cJSON_GetArrayItem(p, 1)->valuedouble < hgt);
    }
    /* The face is in the photo's upper middle (the sample's face). */
    p = cJSON_GetArrayItem(lm, 30); /* nose tip */
    assert_true(cJSON_GetArrayItem(p, 0)->valuedouble > 150 &&
                cJSON_GetArrayItem(p, 0)->valuedouble < 300);
    assert_true(cJSON_GetArrayItem(p, 1)->valuedouble > 60 &&
                cJSON_GetArrayItem(p, 1)->valuedouble < 200);
    cJSON_Delete(o);
    free(id);
}

static void test_upload_errors(void **state)
{
    ft_test_http h;
    ft_image *grey = NULL;
    uint8_t *png = NULL;
    size_t len = 0;
    int x, y;
    (void)state;
    /* 415: not an image, empty, truncated. */
    assert_int_equal(ft_test_http_do(&g_srv, "POST", "api/faces", "hello, world", 12, &h), 0);
    ft__assert_error(&h, 415, "not an image");
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "POST", "api/faces", "", 0, &h), 0);
    ft__assert_error(&h, 415, "empty");
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "POST", "api/faces", g_png, 2000, &h), 0);
    ft__assert_error(&h, 415, "decode");
    ft_test_http_free(&h);
    /* 422: an image without a face (a smooth grey ramp made here). */
    assert_int_equal(ft_image_create(200, 160, 3, &grey), FT_OK);
    for (y = 0; y < 160; y++)
        for (x = 0; x < 200; x++)
            memset(ft_image_px(grey, x, y), 60 + x / 2, 3);
    assert_int_equal(ft_image_encode_png(grey, &png, &len), FT_OK);
    ft_image_destroy(grey);
    assert_int_equal(ft_test_http_do(&g_srv, "POST", "api/faces", png, len, &h), 0);
    ft__assert_error(&h, 422, "no face");
    ft_test_http_free(&h);
    free(png);
    /* Upload route's methods. */
    assert_int_equal(ft_test_http_do(&g_srv, "GET", "api/faces", NULL, 0, &h), 0);
    ft__assert_error(&h, 405, "not allowed");
    assert_string_equal(h.allow, "POST");
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "POST", "api/faces?x=1", g_png, g_png_len, &h), 0);
    ft__assert_error(&h, 400, "'x'");
    ft_test_http_free(&h);
}

static void test_upload_too_large(void **state)
{
    static const char *const opts[] = {"--max-upload", "1", NULL};
    ft_test_server s;
    ft_test_http h;
    uint8_t *big;
    (void)state;
    assert_int_equal(ft_test_server_start(&s, opts), 0);
    big = calloc(1, (1u << 20) + 4096);
    assert_non_null(big);
    memcpy(big, g_png, 64); /* a PNG header, then too many bytes */
    assert_int_equal(ft_test_http_do(&s, "POST", "api/faces", big, (1u << 20) + 4096, &h), 0);
    ft__assert_error(&h, 413, "limit");
    ft_test_http_free(&h);
    free(big);
    /* Under the limit the same server takes the sample. */
    free(ft__upload(&s, NULL));
    assert_int_equal(ft_test_server_stop(&s), 0);
}

/* An endless request body (zeros), given up to cap bytes. */
typedef struct ft__endless {
    size_t given, cap;
} ft__endless;

static size_t ft__endless_read(char *buf, size_t sz, size_t n, void *user)
{
    ft__endless *e = user;
    size_t k = sz * n;
    if (!e->cap)
        e->cap = (size_t)64 << 20;
    if (k > e->cap - e->given)
        k = e->cap - e->given;
    memset(buf, 0, k);
    e->given += k;
    return k;
}

/* A body declared at more than FT__DRAIN_FACTOR (4) x the limit is refused
 * before it is read. A client that announces it (Expect: 100-continue, as
 * curl does for large bodies) gets the 413 instead of the go-ahead and never
 * sends the body; one that sends at once may see only the connection's reset.
 * Either way nothing is stored and the server goes on serving. */
static void test_upload_far_too_large(void **state)
{
    static const char *const opts[] = {"--max-upload", "1", NULL};
    const size_t n = (size_t)9 << 20; /* 9 MiB against a 1 MiB limit */
    ft_test_server s;
    ft_test_http h;
    uint8_t *big;
    (void)state;
    assert_int_equal(ft_test_server_start(&s, opts), 0);
    big = calloc(1, n);
    assert_non_null(big);
    memcpy(big, g_png, 64);
    {   /* announced: the 413 comes before any of the body */
        CURL *c = curl_easy_init();
        struct curl_slist *hdr = curl_slist_append(NULL, "Expect: 100-continue");
        char url[1024];
        curl_off_t sent = -1;
        assert_non_null(c);
        memset(&h, 0, sizeof h);
        snprintf(url, sizeof url, "%sapi/faces", s.url);
        curl_easy_setopt(c, CURLOPT_URL, url);
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, big);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)n);
        curl_easy_setopt(c, CURLOPT_HTTPHEADER, hdr);
        curl_easy_setopt(c, CURLOPT_EXPECT_100_TIMEOUT_MS, 10000L);
        curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, ft__http_write);
        curl_easy_setopt(c, CURLOPT_WRITEDATA, &h);
        curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, ft__http_header);
        curl_easy_setopt(c, CURLOPT_HEADERDATA, &h);
        curl_easy_setopt(c, CURLOPT_TIMEOUT, 60L);
        curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
        assert_int_equal(curl_easy_perform(c), CURLE_OK);
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &h.status);
        {
            char *ct = NULL;
            curl_easy_getinfo(c, CURLINFO_CONTENT_TYPE, &ct);
            if (ct)
                snprintf(h.type, sizeof h.type, "%s", ct);
        }
        curl_easy_getinfo(c, CURLINFO_SIZE_UPLOAD_T, &sent);
        ft__assert_error(&h, 413, "limit");
        /* refused before the body: far less than the limit went out */
        if (sent < 0 || sent > (curl_off_t)(1u << 20))
            fail_msg("%lld body bytes sent before the 413", (long long)sent);
        ft_test_http_free(&h);
        curl_slist_free_all(hdr);
        curl_easy_cleanup(c);
    }
    /* sent at once: a 413 or a reset, never an accepted upload */
    if (ft_test_http_do(&s, "POST", "api/faces", big, n, &h) == 0)
        ft__assert_error(&h, 413, "limit");
    ft_test_http_free(&h);
    free(big);
    {   /* without a length (chunked), an endless body: read up to 4x the
         * limit, then the connection is closed */
        CURL *c = curl_easy_init();
        struct curl_slist *hdr = curl_slist_append(NULL, "Transfer-Encoding: chunked");
        char url[1024];
        ft__endless src = {0};
        CURLcode rc;
        hdr = curl_slist_append(hdr, "Expect:");
        snprintf(url, sizeof url, "%sapi/faces", s.url);
        memset(&h, 0, sizeof h);
        curl_easy_setopt(c, CURLOPT_URL, url);
        curl_easy_setopt(c, CURLOPT_POST, 1L);
        curl_easy_setopt(c, CURLOPT_READFUNCTION, ft__endless_read);
        curl_easy_setopt(c, CURLOPT_READDATA, &src);
        curl_easy_setopt(c, CURLOPT_HTTPHEADER, hdr);
        curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, ft__http_write);
        curl_easy_setopt(c, CURLOPT_WRITEDATA, &h);
        curl_easy_setopt(c, CURLOPT_TIMEOUT, 60L);
        curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
        rc = curl_easy_perform(c);
        printf("# chunked: %s after %zu MB given\n", curl_easy_strerror(rc), src.given >> 20);
        assert_true(src.given < src.cap);  /* the server stopped reading first */
        ft_test_http_free(&h);
        curl_slist_free_all(hdr);
        curl_easy_cleanup(c);
    }
    /* The same server still takes the sample. */
    free(ft__upload(&s, NULL));
    assert_int_equal(ft_test_server_stop(&s), 0);
}

static void test_frames(void **state)
{
    char *id;
    ft_image *neutral, *happy, *again, *styled, *anim;
    (void)state;
    id = ft__upload(&g_srv, NULL);
    neutral = ft__get_frame(&g_srv, id, NULL);
    assert_int_equal(neutral->width, 512);
    assert_int_equal(neutral->height, 512);
    happy = ft__get_frame(&g_srv, id, "happiness=1");
    again = ft__get_frame(&g_srv, id, NULL);
    /* A smile changes a region of pixels; asking again for neutral gives
     * neutral back (requests carry no state). */
    assert_true(ft_test_diff_pixels(neutral, happy) > 500);
    assert_true(ft_test_psnr(neutral, again) > 45.0);
    styled = ft__get_frame(&g_srv, id,
                           "happiness=0.8&surprise=0.2&eyes=1.2&mouth=0.1&brows=0.3&"
                           "exaggerate=1.8&trapezoid=inverted-shrink:0.4&style=comic");
    assert_true(ft_test_psnr(neutral, styled) < 30.0);
    anim = ft__get_frame(&g_srv, id, "t=1.5&duration=3&happiness=1");
    assert_true(ft_test_psnr(happy, anim) > 30.0); /* mid-hold = the full mix */
    ft_image_destroy(neutral);
    ft_image_destroy(happy);
    ft_image_destroy(again);
    ft_image_destroy(styled);
    ft_image_destroy(anim);
    free(id);
}

static void test_frame_errors(void **state)
{
    static const struct {
        const char *query, *needle;
    } bad[] = {
        {"happiness=3", "'happiness'"}, {"sadness=-1", "'sadness'"}, {"fear=x", "'fear'"},
        {"anger=9", "'anger'"},        {"disgust=-0.5", "'disgust'"}, {"surprise=2.5", "'surprise'"},
        {"eyes=3", "'eyes'"},          {"mouth=1", "'mouth'"},     {"brows=-2", "'brows'"},
        {"exaggerate=4", "'exaggerate'"}, {"trapezoid=round", "'trapezoid'"},
        {"style=oil", "'style'"},      {"t=-1", "'t'"},           {"nope=1", "'nope'"},
        {"eyes=1&eyes=1", "'eyes'"},
    };
    ft_test_http h;
    char path[256];
    char *id;
    size_t i;
    (void)state;
    id = ft__upload(&g_srv, NULL);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(path, sizeof path, "api/faces/%s/frame.jpg?%s", id, bad[i].query);
        assert_int_equal(ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h), 0);
        ft__assert_error(&h, 400, bad[i].needle);
        ft_test_http_free(&h);
    }
    snprintf(path, sizeof path, "api/faces/%s/frame.jpg", id);
    assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, "{}", 2, &h), 0);
    assert_int_equal(h.status, 405);
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "GET",
                                     "api/faces/00000000000000000000000000000000/frame.jpg",
                                     NULL, 0, &h), 0);
    ft__assert_error(&h, 404, "no such face");
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "GET", "api/faces/xyz/frame.jpg", NULL, 0, &h), 0);
    ft__assert_error(&h, 404, NULL);
    ft_test_http_free(&h);
    free(id);
}

/* The body {"landmarks": ...} of the face's points with point k moved. */
static char *ft__landmarks_body(cJSON *face, int k, double dx, double dy)
{
    cJSON *o = cJSON_CreateObject(), *lm = cJSON_Duplicate(
        cJSON_GetObjectItemCaseSensitive(face, "landmarks"), 1), *p;
    char *text;
    p = cJSON_GetArrayItem(lm, k);
    cJSON_SetNumberValue(cJSON_GetArrayItem(p, 0), cJSON_GetArrayItem(p, 0)->valuedouble + dx);
    cJSON_SetNumberValue(cJSON_GetArrayItem(p, 1), cJSON_GetArrayItem(p, 1)->valuedouble + dy);
    cJSON_AddItemToObject(o, "landmarks", lm);
    text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    return text;
}

static void test_landmarks(void **state)
{
    ft_test_http h;
    cJSON *face, *o, *p;
    ft_image *before, *after;
    char path[256], *id, *body;
    (void)state;
    id = ft__upload(&g_srv, &face);
    before = ft__get_frame(&g_srv, id, "happiness=1");
    /* Move the chin (point 8) 15 px down: the answer has it, the rig follows. */
    body = ft__landmarks_body(face, 8, 0.0, 15.0);
    snprintf(path, sizeof path, "api/faces/%s/landmarks", id);
    assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, body, strlen(body), &h), 0);
    if (h.status != 200)
        fail_msg("PUT: %ld %s", h.status, (const char *)h.body);
    o = cJSON_ParseWithLength((const char *)h.body, h.len);
    p = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(o, "landmarks"), 8);
    assert_float_equal(cJSON_GetArrayItem(p, 1)->valuedouble,
                       cJSON_GetArrayItem(cJSON_GetArrayItem(
                           cJSON_GetObjectItemCaseSensitive(face, "landmarks"), 8), 1)
                               ->valuedouble + 15.0, 0.02);
    cJSON_Delete(o);
    ft_test_http_free(&h);
    free(body);
    after = ft__get_frame(&g_srv, id, "happiness=1");
    assert_true(ft_test_diff_pixels(before, after) > 100);
    /* GET /api/faces/{id} describes the face with its new points. */
    snprintf(path, sizeof path, "api/faces/%s", id);
    assert_int_equal(ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h), 0);
    assert_int_equal(h.status, 200);
    assert_non_null(strstr((const char *)h.body, id));
    ft_test_http_free(&h);

    /* Errors, all 400 naming 'landmarks'; the face keeps its points. */
    snprintf(path, sizeof path, "api/faces/%s/landmarks", id);
    {
        static const char *const bad[] = {
            "not json", "{}", "{\"landmarks\": 5}", "{\"landmarks\": [[1, 2]]}",
            "{\"landmarks\": [[1, 2, 3]]}", "[]"};
        size_t i;
        for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, bad[i], strlen(bad[i]), &h), 0);
            ft__assert_error(&h, 400, "'landmarks'");
            ft_test_http_free(&h);
        }
    }
    {   /* JSON with something after it is not JSON; whitespace is */
        char *good = ft__landmarks_body(face, 0, 0.0, 0.0);
        size_t n = strlen(good);
        char *tail = malloc(n + 8);
        memcpy(tail, good, n);
        memcpy(tail + n, "\r\n", 3);
        assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, tail, n + 2, &h), 0);
        assert_int_equal(h.status, 200);
        ft_test_http_free(&h);
        memcpy(tail + n, "garbage", 8);
        assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, tail, n + 7, &h), 0);
        ft__assert_error(&h, 400, "not JSON");
        ft_test_http_free(&h);
        free(tail);
        free(good);
    }
    {   /* 68 points on one spot: 400 whatever the last frame's caricature
         * was (the points are rebuilt with it) */
        char one[68 * 12 + 32];
        size_t n = (size_t)snprintf(one, sizeof one, "{\"landmarks\": [");
        int k;
        for (k = 0; k < 68; k++)
            n += (size_t)snprintf(one + n, sizeof one - n, "%s[100,100]", k ? "," : "");
        snprintf(one + n, sizeof one - n, "]}");
        ft_image_destroy(ft__get_frame(&g_srv, id, "exaggerate=2"));
        assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, one, strlen(one), &h), 0);
        ft__assert_error(&h, 400, "'landmarks'");
        ft_test_http_free(&h);
        ft_image_destroy(ft__get_frame(&g_srv, id, "exaggerate=1"));
        assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, one, strlen(one), &h), 0);
        ft__assert_error(&h, 400, "'landmarks'");
        ft_test_http_free(&h);
    }
    body = ft__landmarks_body(face, 3, -5000.0, 0.0);
    assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, body, strlen(body), &h), 0);
    ft__assert_error(&h, 400, "outside");
    ft_test_http_free(&h);
    free(body);
    {   /* a body over the route's limit */
        size_t n = 200 * 1024;
        char *big = malloc(n);
        memset(big, ' ', n);
        assert_int_equal(ft_test_http_do(&g_srv, "PUT", path, big, n, &h), 0);
        ft__assert_error(&h, 413, "limit");
        ft_test_http_free(&h);
        free(big);
    }
    after = (ft_image_destroy(after), ft__get_frame(&g_srv, id, "happiness=1"));
    assert_true(ft_test_psnr(after, before) < 200); /* still renders */
    assert_int_equal(ft_test_http_do(&g_srv, "POST", path, "{}", 2, &h), 0);
    ft__assert_error(&h, 405, NULL);
    ft_test_http_free(&h);
    ft_image_destroy(before);
    ft_image_destroy(after);
    cJSON_Delete(face);
    free(id);
}

typedef struct ft__memsrc {
    const uint8_t *p;
    size_t len, pos;
} ft__memsrc;

static int ft__gif_mem(GifFileType *g, GifByteType *buf, int n)
{
    ft__memsrc *m = g->UserData;
    size_t k = (size_t)n;
    if (k > m->len - m->pos)
        k = m->len - m->pos;
    memcpy(buf, m->p + m->pos, k);
    m->pos += k;
    return (int)k;
}

static void test_exports(void **state)
{
    static const struct {
        const char *ext, *type;
    } fmts[] = {{"gif", "image/gif"}, {"mp4", "video/mp4"}, {"webm", "video/webm"},
                {"webp", "image/webp"}};
    ft_test_http h;
    char path[512], *id;
    size_t i;
    (void)state;
    id = ft__upload(&g_srv, NULL);
    for (i = 0; i < 4; i++) {
        snprintf(path, sizeof path,
                 "api/faces/%s/export.%s?duration=0.6&fps=10&expr=happiness%%3D1&loop=1&style=soft",
                 id, fmts[i].ext);
        assert_int_equal(ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h), 0);
        if (h.status != 200)
            fail_msg("%s: %ld %s", fmts[i].ext, h.status, (const char *)h.body);
        assert_string_equal(h.type, fmts[i].type);
        assert_non_null(strstr(h.disposition, "attachment"));
        assert_non_null(strstr(h.disposition, fmts[i].ext));
        assert_true(h.len > 100);
        if (i == 0) {   /* decode the GIF: 512x512, several frames */
            ft__memsrc m = {h.body, h.len, 0};
            int err = 0;
            GifFileType *g = DGifOpen(&m, ft__gif_mem, &err);
            assert_non_null(g);
            assert_int_equal(DGifSlurp(g), GIF_OK);
            assert_int_equal(g->SWidth, 512);
            assert_int_equal(g->SHeight, 512);
            assert_true(g->ImageCount >= 2);
            DGifCloseFile(g, &err);
        } else if (i == 1) {
            assert_memory_equal(h.body + 4, "ftyp", 4);
        } else if (i == 2) {
            static const uint8_t ebml[4] = {0x1A, 0x45, 0xDF, 0xA3};
            assert_memory_equal(h.body, ebml, 4);
        } else {
            assert_memory_equal(h.body, "RIFF", 4);
            assert_memory_equal(h.body + 8, "WEBP", 4);
        }
        ft_test_http_free(&h);
    }
    {
        static const char *const bad[] = {"duration=0", "duration=601", "fps=0", "fps=500",
                                          "loop=maybe", "expr=glee%3D1", "t=1", "style=x"};
        for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            snprintf(path, sizeof path, "api/faces/%s/export.gif?%s", id, bad[i]);
            assert_int_equal(ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h), 0);
            ft__assert_error(&h, 400, "bad parameter");
            ft_test_http_free(&h);
        }
    }
    snprintf(path, sizeof path, "api/faces/%s/export.bmp", id);
    assert_int_equal(ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h), 0);
    ft__assert_error(&h, 404, NULL);
    ft_test_http_free(&h);
    free(id);
}

static void test_delete(void **state)
{
    ft_test_http h;
    char path[256], *id;
    (void)state;
    id = ft__upload(&g_srv, NULL);
    snprintf(path, sizeof path, "api/faces/%s", id);
    assert_int_equal(ft_test_http_do(&g_srv, "DELETE", path, NULL, 0, &h), 0);
    assert_int_equal(h.status, 204);
    assert_int_equal(h.len, 0);
    ft_test_http_free(&h);
    assert_int_equal(ft_test_http_do(&g_srv, "DELETE", path, NULL, 0, &h), 0);
    ft__assert_error(&h, 404, "no such face");
    ft_test_http_free(&h);
    snprintf(path, sizeof path, "api/faces/%s/frame.jpg", id);
    assert_int_equal(ft_test_http_do(&g_srv, "GET", path, NULL, 0, &h), 0);
    ft__assert_error(&h, 404, "no such face");
    ft_test_http_free(&h);
    free(id);
}

static void test_lru_eviction(void **state)
{
    static const char *const opts[] = {"--max-sessions", "2", NULL};
    ft_test_server s;
    ft_test_http h;
    char path[256], *a, *b, *c;
    ft_image *f;
    (void)state;
    assert_int_equal(ft_test_server_start(&s, opts), 0);
    a = ft__upload(&s, NULL);
    b = ft__upload(&s, NULL);
    f = ft__get_frame(&s, a, NULL); /* a used after b */
    ft_image_destroy(f);
    c = ft__upload(&s, NULL);       /* evicts b */
    snprintf(path, sizeof path, "api/faces/%s/frame.jpg", b);
    assert_int_equal(ft_test_http_do(&s, "GET", path, NULL, 0, &h), 0);
    ft__assert_error(&h, 404, "no such face");
    ft_test_http_free(&h);
    ft_image_destroy(ft__get_frame(&s, a, NULL));
    ft_image_destroy(ft__get_frame(&s, c, NULL));
    free(a);
    free(b);
    free(c);
    assert_int_equal(ft_test_server_stop(&s), 0);
}

typedef struct ft__bg {
    const ft_test_server *s;
    char path[256];
    ft_test_http h;
    int rc;
} ft__bg;

static void *ft__bg_get(void *arg)
{
    ft__bg *b = arg;
    b->rc = ft_test_http_do(b->s, "GET", b->path, NULL, 0, &b->h);
    return NULL;
}

/* 503 when the export slots are taken; deleting the face cancels its
 * running export (404); the export time limit (503). */
static void test_busy_and_limits(void **state)
{
    static const char *const opts[] = {"--max-exports", "1", NULL};
    static const char *const opts2[] = {"--export-timeout", "0.2", NULL};
    ft_test_server s;
    ft_test_http h;
    ft__bg bg;
    pthread_t th;
    char path[256], *id;
    int i, got503 = 0;
    (void)state;
    assert_int_equal(ft_test_server_start(&s, opts), 0);
    id = ft__upload(&s, NULL);
    memset(&bg, 0, sizeof bg);
    bg.s = &s;
    snprintf(bg.path, sizeof bg.path, "api/faces/%s/export.gif?duration=600&fps=25", id);
    assert_int_equal(pthread_create(&th, NULL, ft__bg_get, &bg), 0);
    snprintf(path, sizeof path, "api/faces/%s/export.gif?duration=0.2&fps=5", id);
    for (i = 0; i < 100 && !got503; i++) {   /* at most ~5 s */
        usleep(50 * 1000);
        assert_int_equal(ft_test_http_do(&s, "GET", path, NULL, 0, &h), 0);
        if (h.status == 503) {
            ft__assert_error(&h, 503, "busy");
            got503 = 1;
        }
        ft_test_http_free(&h);
    }
    assert_true(got503);
    /* Frames go on while the export runs. */
    ft_image_destroy(ft__get_frame(&s, id, "happiness=0.5"));
    snprintf(path, sizeof path, "api/faces/%s", id);
    assert_int_equal(ft_test_http_do(&s, "DELETE", path, NULL, 0, &h), 0);
    assert_int_equal(h.status, 204);
    ft_test_http_free(&h);
    pthread_join(th, NULL);
    assert_int_equal(bg.rc, 0);
    ft__assert_error(&bg.h, 404, "deleted");
    ft_test_http_free(&bg.h);
    free(id);
    assert_int_equal(ft_test_server_stop(&s), 0);

    assert_int_equal(ft_test_server_start(&s, opts2), 0);
    id = ft__upload(&s, NULL);
    snprintf(path, sizeof path, "api/faces/%s/export.webp?duration=60&fps=25", id);
    assert_int_equal(ft_test_http_do(&s, "GET", path, NULL, 0, &h), 0);
    ft__assert_error(&h, 503, "limit");
    ft_test_http_free(&h);
    free(id);
    assert_int_equal(ft_test_server_stop(&s), 0);
}

/* Sends "GET path" on a raw connection, waits ms, and closes it: a client
 * that gives up (a closed browser tab). */
static void ft__get_and_leave(const ft_test_server *s, const char *path, int ms)
{
    struct sockaddr_in a;
    char req[512];
    int fd = socket(AF_INET, SOCK_STREAM, 0), port = 0, n;
    assert_true(fd >= 0);
    assert_int_equal(sscanf(s->url, "http://127.0.0.1:%d/", &port), 1);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    assert_int_equal(connect(fd, (struct sockaddr *)&a, sizeof a), 0);
    n = snprintf(req, sizeof req, "GET /%s HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", path);
    assert_int_equal(write(fd, req, (size_t)n), n);
    usleep((useconds_t)ms * 1000);
    close(fd);
}

static double ft__now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* An export nobody waits for any more ends: its client left (the slot is
 * free again for the next export), or the server is stopping (SIGTERM
 * does not wait for a long export to finish). */
static void test_export_ends_early(void **state)
{
    static const char *const opts[] = {"--max-exports", "1", "--export-timeout", "3600", NULL};
    ft_test_server s;
    ft_test_http h;
    ft__bg bg;
    pthread_t th;
    char path[256], *id;
    double t0;
    int i, got200 = 0;
    (void)state;
    assert_int_equal(ft_test_server_start(&s, opts), 0);
    id = ft__upload(&s, NULL);
    /* a 10-minute export, abandoned after half a second */
    snprintf(path, sizeof path, "api/faces/%s/export.gif?duration=600&fps=60", id);
    ft__get_and_leave(&s, path, 500);
    snprintf(path, sizeof path, "api/faces/%s/export.gif?duration=0.2&fps=5", id);
    for (i = 0; i < 100 && !got200; i++) {   /* at most ~10 s */
        assert_int_equal(ft_test_http_do(&s, "GET", path, NULL, 0, &h), 0);
        if (h.status == 200)
            got200 = 1;
        else
            ft__assert_error(&h, 503, "busy");
        ft_test_http_free(&h);
        if (!got200)
            usleep(100 * 1000);
    }
    printf("# the next export ran after %d busy answers\n", i - 1);
    assert_true(got200);

    /* SIGTERM during a 10-minute export: the server stops at its next frame */
    memset(&bg, 0, sizeof bg);
    bg.s = &s;
    snprintf(bg.path, sizeof bg.path, "api/faces/%s/export.mp4?duration=600&fps=60", id);
    assert_int_equal(pthread_create(&th, NULL, ft__bg_get, &bg), 0);
    usleep(500 * 1000);
    t0 = ft__now();
    assert_int_equal(ft_test_server_stop(&s), 0);
    printf("# stopped %.2f s after SIGTERM\n", ft__now() - t0);
    assert_true(ft__now() - t0 < 30.0);   /* the export alone would take minutes */
    pthread_join(th, NULL);
    /* ... and the export's client is told so (the connection was closed
     * with no answer) */
    assert_int_equal(bg.rc, 0);
    ft__assert_error(&bg.h, 503, "the server is stopping");
    ft_test_http_free(&bg.h);
    free(id);
}

static void test_command_line(void **state)
{
    static const char *const bad[] = {
        FT_CLI " serve --port 70000", FT_CLI " serve --max-sessions 0",
        FT_CLI " serve --max-upload 0", FT_CLI " serve --host ''", FT_CLI " serve extra",
        FT_CLI " serve --bogus"};
    char cmd[512];
    size_t i;
    int rc;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(cmd, sizeof cmd, "%s >/dev/null 2>&1", bad[i]);
        rc = system(cmd);
        assert_true(WIFEXITED(rc));
        if (WEXITSTATUS(rc) != 2)
            fail_msg("'%s' exited %d, wanted 2", bad[i], WEXITSTATUS(rc));
    }
    /* No private folder can be made: one line with the folder and why
     * (it named the template mkdtemp had tried, and no reason). */
    {
        char file[512], err[1024] = "", want[700], line[1200];
        FILE *f;
        size_t n;
        snprintf(file, sizeof file, "%s/tmpdir-is-a-file", ft_test_tmpdir());
        ft_test_write_text(file, "x");
        snprintf(line, sizeof line, "TMPDIR='%s' %s serve --port 0 2>&1 >/dev/null", file,
                 FT_CLI);
        f = popen(line, "r");
        assert_non_null(f);
        n = fread(err, 1, sizeof err - 1, f);
        err[n] = '\0';
        rc = pclose(f);
        assert_true(WIFEXITED(rc));
        assert_int_equal(WEXITSTATUS(rc), 1);
        snprintf(want, sizeof want,
                 "facetoon: serve: cannot create a temporary folder in %s: %s\n", file,
                 strerror(ENOTDIR));
        assert_string_equal(err, want);
        unlink(file);
    }
    /* The default server is on loopback: no warning on its stderr. */
    assert_null(strstr(ft_test_server_log(&g_srv), "warning"));
}

/* A GIF export of face id that fails with 500 saying `says`, naming
 * neither the server's private folder nor `hidden` (may be NULL). */
static void ft__export_500(const ft_test_server *s, const char *id, const char *query,
                           const char *says, const char *hidden)
{
    ft_test_http h;
    char path[300];
    snprintf(path, sizeof path, "api/faces/%s/export.gif?%s", id, query);
    assert_int_equal(ft_test_http_do(s, "GET", path, NULL, 0, &h), 0);
    printf("# %ld %.*s\n", h.status, (int)h.len, h.body ? (const char *)h.body : "");
    ft__assert_error(&h, 500, says);
    assert_null(strstr((const char *)h.body, "facetoon-serve-"));
    if (hidden)
        assert_null(strstr((const char *)h.body, hidden));
    ft_test_http_free(&h);
}

/* An export the server cannot write (its file size limit, as a full disk
 * would be): 500 with the reason, and the server's private folder not
 * named. The limit is set for the server alone (inherited at its start). */
static void test_export_write_failure(void **state)
{
    ft_test_server s;
    ft_test_http h;
    struct rlimit old, rl;
    char path[300], *id;
    void (*prev)(int);
    (void)state;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    rl = old;
    rl.rlim_cur = 4096;
    prev = signal(SIGXFSZ, SIG_IGN); /* a write past the limit fails: EFBIG */
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &rl), 0);
    assert_int_equal(ft_test_server_start(&s, NULL), 0);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
    signal(SIGXFSZ, prev);
    id = ft__upload(&s, NULL);
    ft__export_500(&s, id, "duration=1&fps=10", "cannot write the export file: File too large",
                   NULL);
    /* the server goes on serving */
    snprintf(path, sizeof path, "api/faces/%s/frame.jpg?t=0.1", id);
    assert_int_equal(ft_test_http_do(&s, "GET", path, NULL, 0, &h), 0);
    assert_int_equal(h.status, 200);
    ft_test_http_free(&h);
    free(id);
    assert_int_equal(ft_test_server_stop(&s), 0);
}

/* Start a server (opts) whose private folder is made in tmp (made here):
 * TMPDIR names tmp for the server only, the test's own is put back. */
static void ft__start_in(ft_test_server *s, const char *const *opts, const char *tmp)
{
    const char *old = getenv("TMPDIR");
    char *keep = old ? strdup(old) : NULL;
    mkdir(tmp, 0755);
    setenv("TMPDIR", tmp, 1);
    assert_int_equal(ft_test_server_start(s, opts), 0);
    if (keep)
        setenv("TMPDIR", keep, 1);
    else
        unsetenv("TMPDIR");
    free(keep);
}

/* The server's private folder gone (removed from under it): the export
 * fails with 500 and the folder is not named. */
static void test_export_folder_gone(void **state)
{
    static const char *const opts[] = {NULL};
    char tmp[300], dir[600], moved[620], *id;
    ft_test_server s;
    DIR *d;
    struct dirent *e;
    (void)state;
    snprintf(tmp, sizeof tmp, "%s/serve-tmp-%d", ft_test_tmpdir(), (int)getpid());
    ft__start_in(&s, opts, tmp);
    dir[0] = '\0';
    d = opendir(tmp);
    assert_non_null(d);
    while ((e = readdir(d)) != NULL)
        if (strncmp(e->d_name, "facetoon-serve-", 15) == 0)
            snprintf(dir, sizeof dir, "%s/%s", tmp, e->d_name);
    closedir(d);
    assert_true(dir[0] != '\0');
    snprintf(moved, sizeof moved, "%s.moved", dir);
    assert_int_equal(rename(dir, moved), 0);
    id = ft__upload(&s, NULL);
    ft__export_500(&s, id, "duration=0.2&fps=5", "the server's temporary folder", tmp);
    assert_int_equal(rename(moved, dir), 0);
    free(id);
    assert_int_equal(ft_test_server_stop(&s), 0);
    assert_int_equal(rmdir(tmp), 0);   /* the server removed its folder */
}

/* Every termination signal stops the server the way SIGTERM does: its
 * private folder goes (a death by SIGHUP or SIGXCPU left it), SIGXCPU (a
 * CPU time limit) with status 1. */
static void test_stop_signals(void **state)
{
    static const char *const opts[] = {NULL};
    static const int sigs[] = {SIGINT, SIGHUP, SIGXCPU};
    static const int want[] = {0, 0, 1};
    char tmp[300];
    unsigned k;
    (void)state;
    for (k = 0; k < sizeof sigs / sizeof sigs[0]; k++) {
        ft_test_server s;
        snprintf(tmp, sizeof tmp, "%s/serve-sig-%d-%u", ft_test_tmpdir(), (int)getpid(), k);
        ft__start_in(&s, opts, tmp);
        if (ft_test_server_stop_by(&s, sigs[k]) != want[k])
            fail_msg("signal %d: not the exit status %d", sigs[k], want[k]);
        if (rmdir(tmp) != 0)   /* the server removed its folder */
            fail_msg("signal %d: the server's folder is left in %s", sigs[k], tmp);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_page),
        cmocka_unit_test(test_upload),
        cmocka_unit_test(test_upload_errors),
        cmocka_unit_test(test_upload_too_large),
        cmocka_unit_test(test_upload_far_too_large),
        cmocka_unit_test(test_frames),
        cmocka_unit_test(test_frame_errors),
        cmocka_unit_test(test_landmarks),
        cmocka_unit_test(test_exports),
        cmocka_unit_test(test_export_write_failure),
        cmocka_unit_test(test_export_folder_gone),
        cmocka_unit_test(test_delete),
        cmocka_unit_test(test_lru_eviction),
        cmocka_unit_test(test_busy_and_limits),
        cmocka_unit_test(test_export_ends_early),
        cmocka_unit_test(test_command_line),
        cmocka_unit_test(test_stop_signals),
    };
    FT_TEST_REQUIRE_PATH(FT_DATA_DIR "/astronaut.png");
    curl_global_init(CURL_GLOBAL_DEFAULT);
    {
        int rc = cmocka_run_group_tests(tests, ft__setup, ft__teardown);
        curl_global_cleanup();
        return rc;
    }
}
