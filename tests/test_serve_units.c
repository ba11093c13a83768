/* facetoon serve, the parts without a network: sessions (limit, LRU
 * eviction, removal while in use), query validation (the CLI's names and
 * ranges) and route matching. */
#define _GNU_SOURCE
#include <pthread.h>

#include "ft_test.h"
#include "params.h"
#include "router.h"
#include "sessions.h"

static int ft__destroyed;
static void ft__count_destroy(void *p)
{
    (void)p;
    ft__destroyed++;
}

static int ft__data[8];

static void test_sessions_lru(void **state)
{
    ft_srv_store *st = ft_srv_store_create(2, ft__count_destroy);
    char a[FT_SRV_ID_LEN + 1], b[FT_SRV_ID_LEN + 1], c[FT_SRV_ID_LEN + 1];
    ft_srv_session *s;
    int ev = -1;
    (void)state;
    ft__destroyed = 0;
    assert_non_null(st);
    assert_int_equal(ft_srv_store_add(st, &ft__data[0], a, &ev, NULL), FT_SRV_ADD_OK);
    assert_int_equal(ev, 0);
    assert_int_equal(strlen(a), FT_SRV_ID_LEN);
    assert_int_equal(ft_srv_store_add(st, &ft__data[1], b, &ev, NULL), FT_SRV_ADD_OK);
    assert_string_not_equal(a, b);
    /* a is used after b: b is the least recently used. */
    s = ft_srv_store_acquire(st, a);
    assert_non_null(s);
    assert_ptr_equal(ft_srv_session_data(s), &ft__data[0]);
    ft_srv_store_release(st, s);
    assert_int_equal(ft_srv_store_add(st, &ft__data[2], c, &ev, NULL), FT_SRV_ADD_OK);
    assert_int_equal(ev, 1);
    assert_int_equal(ft__destroyed, 1);
    assert_null(ft_srv_store_acquire(st, b));
    s = ft_srv_store_acquire(st, a);
    assert_non_null(s);
    ft_srv_store_release(st, s);
    assert_int_equal(ft_srv_store_count(st), 2);
    assert_null(ft_srv_store_acquire(st, "nope"));
    assert_null(ft_srv_store_acquire(st, "0123456789abcdef0123456789abcdef"));
    ft_srv_store_destroy(st);
    assert_int_equal(ft__destroyed, 3);
}

static void test_sessions_busy_and_remove(void **state)
{
    ft_srv_store *st = ft_srv_store_create(1, ft__count_destroy);
    char a[FT_SRV_ID_LEN + 1], b[FT_SRV_ID_LEN + 1];
    ft_srv_session *s;
    (void)state;
    ft__destroyed = 0;
    assert_int_equal(ft_srv_store_add(st, &ft__data[0], a, NULL, NULL), FT_SRV_ADD_OK);
    s = ft_srv_store_acquire(st, a);
    assert_non_null(s);
    /* The only session is in use: nothing can be evicted. */
    assert_int_equal(ft_srv_store_add(st, &ft__data[1], b, NULL, NULL), FT_SRV_ADD_BUSY);
    assert_int_equal(ft__destroyed, 0);
    /* Removed while held: unreachable and cancelled at once, destroyed on
     * the last release. */
    assert_int_equal(ft_srv_session_cancelled(s), 0);
    assert_int_equal(ft_srv_store_remove(st, a), 0);
    assert_int_equal(ft_srv_session_cancelled(s), 1);
    assert_null(ft_srv_store_acquire(st, a));
    assert_int_equal(ft_srv_store_remove(st, a), -1);
    assert_int_equal(ft__destroyed, 0);
    ft_srv_store_release(st, s);
    assert_int_equal(ft__destroyed, 1);
    assert_int_equal(ft_srv_store_count(st), 0);
    ft_srv_store_destroy(st);
}

static void test_sessions_add_held(void **state)
{
    ft_srv_store *st = ft_srv_store_create(1, ft__count_destroy);
    char a[FT_SRV_ID_LEN + 1], b[FT_SRV_ID_LEN + 1];
    ft_srv_session *held = NULL;
    int ev = 0;
    (void)state;
    ft__destroyed = 0;
    assert_int_equal(ft_srv_store_add(st, &ft__data[0], a, NULL, &held), FT_SRV_ADD_OK);
    assert_non_null(held);
    /* Held by its uploader: a second upload cannot evict it yet. */
    assert_int_equal(ft_srv_store_add(st, &ft__data[1], b, &ev, NULL), FT_SRV_ADD_BUSY);
    ft_srv_store_release(st, held);
    assert_int_equal(ft_srv_store_add(st, &ft__data[1], b, &ev, NULL), FT_SRV_ADD_OK);
    assert_int_equal(ev, 1);
    assert_int_equal(ft__destroyed, 1);
    ft_srv_store_destroy(st);
    assert_int_equal(ft__destroyed, 2);
}

static void *ft__hold(void *arg)
{
    ft_srv_session *s = arg;
    if (ft_srv_session_lock(s, 1000) == 0) {
        usleep(300 * 1000);
        ft_srv_session_unlock(s);
    }
    return NULL;
}

static void test_sessions_lock_timeout(void **state)
{
    ft_srv_store *st = ft_srv_store_create(4, NULL);
    char a[FT_SRV_ID_LEN + 1];
    ft_srv_session *s;
    pthread_t th;
    (void)state;
    assert_int_equal(ft_srv_store_add(st, &ft__data[0], a, NULL, NULL), FT_SRV_ADD_OK);
    s = ft_srv_store_acquire(st, a);
    assert_int_equal(pthread_create(&th, NULL, ft__hold, s), 0);
    usleep(50 * 1000);
    assert_int_equal(ft_srv_session_lock(s, 20), -1);   /* held by the thread */
    pthread_join(th, NULL);
    assert_int_equal(ft_srv_session_lock(s, 20), 0);
    ft_srv_session_unlock(s);
    ft_srv_store_release(st, s);
    ft_srv_store_destroy(st);
}

/* Parse "k=v&k2=v2" (modified in place) into q. */
static void ft__query(char *text, ft_srv_query *q)
{
    char *save = NULL, *kv;
    ft_srv_query_init(q);
    for (kv = strtok_r(text, "&", &save); kv; kv = strtok_r(NULL, "&", &save)) {
        char *eq = strchr(kv, '=');
        if (eq)
            *eq++ = '\0';
        ft_srv_query_add(q, kv, eq);
    }
}

static int ft__frame(const char *s, ft_srv_look *l, char *err)
{
    char buf[512];
    ft_srv_query q;
    snprintf(buf, sizeof buf, "%s", s);
    ft__query(buf, &q);
    return ft_srv_parse_frame(&q, l, err, 256);
}

static void test_params_frame(void **state)
{
    ft_srv_look l;
    char err[256];
    (void)state;
    assert_int_equal(ft__frame("", &l, err), 0);
    assert_float_equal(l.eyes, 1.0f, 0);
    assert_float_equal(l.caricature.exaggerate, 1.0f, 0);
    assert_string_equal(l.style, "toon");
    assert_int_equal(l.has_t, 0);
    assert_int_equal(ft__frame("happiness=0.8&surprise=2&eyes=0&mouth=-0.5&brows=1&"
                               "exaggerate=2.5&trapezoid=inverted-shrink:0.4&style=comic&t=1.5",
                               &l, err), 0);
    assert_float_equal(l.mix.w[FT_EXPR_HAPPINESS], 0.8f, 1e-6);
    assert_float_equal(l.mix.w[FT_EXPR_SURPRISE], 2.0f, 1e-6);
    assert_float_equal(l.eyes, 0.0f, 0);
    assert_float_equal(l.mouth, -0.5f, 1e-6);
    assert_float_equal(l.brows, 1.0f, 0);
    assert_float_equal(l.caricature.exaggerate, 2.5f, 1e-6);
    assert_int_equal(l.caricature.trapezoid, FT_TRAPEZOID_INVERTED);
    assert_int_equal(l.caricature.trapezoid_shrink, 1);
    assert_float_equal(l.caricature.trapezoid_amount, 0.4f, 1e-6);
    assert_string_equal(l.style, "comic");
    assert_int_equal(l.has_t, 1);
    assert_float_equal(l.t, 1.5f, 1e-6);
    assert_int_equal(ft__frame("expr=happy=0.5,fear=0.25", &l, err), 0);
    assert_float_equal(l.mix.w[FT_EXPR_HAPPINESS], 0.5f, 1e-6);
    assert_float_equal(l.mix.w[FT_EXPR_FEAR], 0.25f, 1e-6);
    assert_int_equal(ft__frame("style=photo", &l, err), 0);
    assert_string_equal(l.style, "photo");
}

static void test_params_frame_errors(void **state)
{
    static const struct {
        const char *q, *name;
    } bad[] = {
        {"happiness=2.01", "'happiness'"}, {"sadness=-0.1", "'sadness'"},
        {"fear=abc", "'fear'"},            {"anger=", "'anger'"},
        {"disgust=nan", "'disgust'"},      {"surprise=inf", "'surprise'"},
        {"eyes=2.5", "'eyes'"},            {"mouth=0.9", "'mouth'"},
        {"mouth=-0.6", "'mouth'"},         {"brows=1.5", "'brows'"},
        {"exaggerate=3.5", "'exaggerate'"}, {"exaggerate=1x", "'exaggerate'"},
        {"trapezoid=sideways", "'trapezoid'"}, {"trapezoid=upright:2", "'trapezoid'"},
        {"style=oil", "'style'"},          {"t=-1", "'t'"},
        {"duration=0", "'duration'"},      {"expr=glee=1", "'expr'"},
        {"duration=1e-50", "'duration'"},  {"expr=fear,fear=1", "'expr'"},
        {"bogus=1", "'bogus'"},            {"eyes=1&eyes=0.5", "'eyes'"},
        {"fps=10", "'fps'"},               {"happiness", "'happiness'"},
    };
    ft_srv_look l;
    char err[256];
    size_t i;
    (void)state;
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        err[0] = 0;
        if (ft__frame(bad[i].q, &l, err) != -1)
            fail_msg("%s was accepted", bad[i].q);
        assert_int_equal(ft__frame(bad[i].q, &l, err), -1);
        if (!strstr(err, bad[i].name))
            fail_msg("%s: '%s' does not name %s", bad[i].q, err, bad[i].name);
        assert_non_null(strstr(err, "bad parameter"));
    }
}

static void test_params_export(void **state)
{
    char buf[256];
    ft_srv_query q;
    ft_srv_export e;
    char err[256];
    (void)state;
    snprintf(buf, sizeof buf, "duration=2.5&fps=12&expr=surprise=1&loop=1&blink=0&seed=7&style=soft");
    ft__query(buf, &q);
    assert_int_equal(ft_srv_parse_export(&q, &e, err, sizeof err), 0);
    assert_float_equal(e.duration, 2.5f, 1e-6);
    assert_int_equal(e.fps, 12);
    assert_int_equal(e.loop, 1);
    assert_int_equal(e.blink, 0);
    assert_int_equal(e.seed, 7);
    assert_float_equal(e.look.mix.w[FT_EXPR_SURPRISE], 1.0f, 1e-6);
    assert_string_equal(e.look.style, "soft");
    {
        static const char *const bad[] = {"duration=0", "duration=601", "duration=1e-50",
                                          "fps=0", "fps=121",
                                          "fps=2.5", "loop=2", "seed=-1", "t=1", "x=1"};
        size_t i;
        for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
            snprintf(buf, sizeof buf, "%s", bad[i]);
            ft__query(buf, &q);
            assert_int_equal(ft_srv_parse_export(&q, &e, err, sizeof err), -1);
            assert_non_null(strstr(err, "bad parameter"));
        }
    }
    /* The timeline: neutral at 0, the mix held from 0.3 to 0.7 of it. */
    {
        ft_timeline *tl = NULL;
        ft_rig_params p0, pm, ref;
        ft_srv_look l;
        ft_srv_look_init(&l);
        l.mix.w[FT_EXPR_HAPPINESS] = 1.0f;
        assert_int_equal(ft_srv_look_timeline(&l, 2.0f, 25, 1, 0, 1, &tl), FT_OK);
        assert_int_equal(ft_timeline_frames(tl), 50);
        ft_timeline_eval(tl, 0.0f, &p0);
        ft_timeline_eval(tl, 1.0f, &pm);
        ft_expr_to_params(&l.mix, &ref);
        ft_rig_params_apply_controls(&ref, 1.0f, 0.0f, 0.0f);
        assert_memory_not_equal(&p0, &pm, sizeof p0);
        assert_memory_equal(&pm, &ref, sizeof pm);
        ft_timeline_destroy(tl);
    }
}

static void test_params_overflow(void **state)
{
    ft_srv_query q;
    ft_srv_look l;
    char err[256];
    int i;
    (void)state;
    ft_srv_query_init(&q);
    for (i = 0; i < FT_SRV_MAX_PARAMS + 3; i++)
        ft_srv_query_add(&q, "eyes", "1");
    assert_int_equal(q.n, FT_SRV_MAX_PARAMS);
    assert_int_equal(ft_srv_parse_frame(&q, &l, err, sizeof err), -1);
    assert_non_null(strstr(err, "too many"));
}

static void test_router(void **state)
{
    static const char id[] = "0123456789abcdef0123456789abcdef";
    char path[128];
    ft_srv_route r;
    (void)state;
    ft_srv_route_match("GET", "/", &r);
    assert_int_equal(r.kind, FT_ROUTE_ASSET);
    assert_int_equal(r.method_ok, 1);
    ft_srv_route_match("POST", "/", &r);
    assert_int_equal(r.method_ok, 0);
    ft_srv_route_match("POST", "/api/faces", &r);
    assert_int_equal(r.kind, FT_ROUTE_FACES);
    assert_int_equal(r.method_ok, 1);
    ft_srv_route_match("GET", "/api/faces", &r);
    assert_int_equal(r.method_ok, 0);
    assert_string_equal(r.allow, "POST");
    snprintf(path, sizeof path, "/api/faces/%s", id);
    ft_srv_route_match("DELETE", path, &r);
    assert_int_equal(r.kind, FT_ROUTE_FACE);
    assert_int_equal(r.method_ok, 1);
    assert_string_equal(r.id, id);
    snprintf(path, sizeof path, "/api/faces/%s/frame.jpg", id);
    ft_srv_route_match("GET", path, &r);
    assert_int_equal(r.kind, FT_ROUTE_FRAME);
    ft_srv_route_match("PUT", path, &r);
    assert_int_equal(r.method_ok, 0);
    snprintf(path, sizeof path, "/api/faces/%s/landmarks", id);
    ft_srv_route_match("PUT", path, &r);
    assert_int_equal(r.kind, FT_ROUTE_LANDMARKS);
    assert_int_equal(r.method_ok, 1);
    {
        static const char *const ext[] = {"gif", "mp4", "webm", "webp"};
        static const ft_anim_format fmt[] = {FT_ANIM_GIF, FT_ANIM_MP4, FT_ANIM_WEBM,
                                             FT_ANIM_WEBP};
        int i;
        for (i = 0; i < 4; i++) {
            snprintf(path, sizeof path, "/api/faces/%s/export.%s", id, ext[i]);
            ft_srv_route_match("GET", path, &r);
            assert_int_equal(r.kind, FT_ROUTE_EXPORT);
            assert_int_equal(r.format, fmt[i]);
        }
    }
    snprintf(path, sizeof path, "/api/faces/%s/export.png", id);
    ft_srv_route_match("GET", path, &r);
    assert_int_equal(r.kind, FT_ROUTE_NONE);
    snprintf(path, sizeof path, "/api/faces/%s/../../etc/passwd", id);
    ft_srv_route_match("GET", path, &r);
    assert_int_equal(r.kind, FT_ROUTE_NONE);
    ft_srv_route_match("GET", "/api/faces/0123456789ABCDEF0123456789ABCDEF", &r);
    assert_int_equal(r.kind, FT_ROUTE_NONE);  /* ids are lowercase */
    ft_srv_route_match("GET", "/api/faces/abc/frame.jpg", &r);
    assert_int_equal(r.kind, FT_ROUTE_NONE);
    ft_srv_route_match("GET", "/api/other", &r);
    assert_int_equal(r.kind, FT_ROUTE_NONE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sessions_lru),
        cmocka_unit_test(test_sessions_busy_and_remove),
        cmocka_unit_test(test_sessions_add_held),
        cmocka_unit_test(test_sessions_lock_timeout),
        cmocka_unit_test(test_params_frame),
        cmocka_unit_test(test_params_frame_errors),
        cmocka_unit_test(test_params_export),
        cmocka_unit_test(test_params_overflow),
        cmocka_unit_test(test_router),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
