/* ft_last_error(): the one way to read error detail. Set by every failing
 * public function on the calling thread, kept by successes, "" on a thread
 * where nothing failed, never NULL; work done on other threads (the
 * pipeline's remap workers, the encoder, the video module) reports on the
 * caller's thread. */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "facetoon/facetoon.h"
#include "ft_test.h"
#include "ft_test_face.h"

static void *fresh_thread(void *arg)
{
    const char *e = ft_last_error();
    (void)arg;
    return (void *)(e && e[0] == '\0' ? "ok" : NULL);
}

static void test_fresh_thread_is_empty(void **state)
{
    pthread_t th;
    void *res = NULL;
    (void)state;
    assert_non_null(ft_last_error());
    assert_int_equal(pthread_create(&th, NULL, fresh_thread, NULL), 0);
    assert_int_equal(pthread_join(th, &res), 0);
    assert_non_null(res);
}

static void test_failures_set_detail(void **state)
{
    ft_image *im = NULL, *frame;
    ft_expr_mix mix;
    ft_anim_opts ao;
    ft_anim_writer *w = NULL;
    ft_output *o = NULL;
    (void)state;

    /* a function with its own message */
    assert_int_equal(ft_expr_mix_parse("happiness=0.5,hapiness=1", &mix), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "hapiness"));
    assert_null(strchr(ft_last_error(), '\n'));
    /* a file name with a line break still gives a one-line detail */
    assert_int_equal(ft_image_load("/nonexistent/a\nb.png", NULL, &im), FT_ERR_IO);
    assert_null(strchr(ft_last_error(), '\n'));
    assert_non_null(strstr(ft_last_error(), "/nonexistent/a b.png"));

    /* a function that has nothing to add: the status's text */
    assert_int_equal(ft_image_create(0, 5, 3, &im), FT_ERR_INVALID_ARG);
    assert_null(im);
    assert_string_equal(ft_last_error(), ft_strerror(FT_ERR_INVALID_ARG));

    /* a success keeps the last failure's detail */
    assert_int_equal(ft_expr_mix_parse("nosuchexpr", &mix), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "nosuchexpr"));
    assert_int_equal(ft_image_create(4, 4, 3, &im), FT_OK);
    assert_non_null(strstr(ft_last_error(), "nosuchexpr"));
    ft_image_destroy(im);

    /* output safety: the reason names the path */
    assert_int_equal(ft_output_open("/nonexistent-dir/x.gif", FT_OUTPUT_FILE, &o), FT_ERR_IO);
    assert_null(o);
    assert_non_null(strstr(ft_last_error(), "/nonexistent-dir"));

    /* the animation writer (formerly ft_anim_writer_last_error) */
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_GIF;
    assert_int_equal(ft_anim_writer_create(8, 8, &ao, &w), FT_OK);
    frame = ft_test_gradient(9, 8, 3, 2);
    assert_int_equal(ft_anim_writer_add(w, frame, 0), FT_ERR_INVALID_ARG);
    assert_string_equal(ft_last_error(), "frame must be 8x8 grey, RGB or RGBA");
    assert_int_equal(ft_anim_writer_finish(w, FT_TMP_DIR "/never.gif", 40), FT_ERR_INVALID_ARG);
    assert_string_equal(ft_last_error(), "no frames were added");
    ft_anim_writer_destroy(w);
    ft_image_destroy(frame);

    /* a failure deeper down keeps its detail through the outer call */
    assert_int_equal(ft_shape_model_load("/nonexistent/model.ftsm", NULL), FT_ERR_INVALID_ARG);
    {
        ft_shape_model *m = NULL;
        assert_int_not_equal(ft_shape_model_load("/nonexistent/model.ftsm", &m), FT_OK);
        assert_null(m);
        assert_non_null(strstr(ft_last_error(), "/nonexistent/model.ftsm"));
    }
}

/* Two threads fail over and over with their own messages while the main
 * thread's detail stays what it was. */
struct racer {
    const char *name;
    int bad;
};

static void *race(void *arg)
{
    struct racer *r = arg;
    char expr[64];
    ft_expr_mix mix;
    int i;
    for (i = 0; i < 2000; i++) {
        snprintf(expr, sizeof expr, "%s%d", r->name, i);
        if (ft_expr_mix_parse(expr, &mix) != FT_ERR_INVALID_ARG ||
            !strstr(ft_last_error(), expr))
            r->bad++;
        if (ft_image_create(4, 4, 3, NULL) != FT_ERR_INVALID_ARG ||
            strcmp(ft_last_error(), ft_strerror(FT_ERR_INVALID_ARG)) != 0)
            r->bad++;
    }
    return NULL;
}

static void test_per_thread(void **state)
{
    struct racer a = {"alpha", 0}, b = {"beta", 0};
    pthread_t ta, tb;
    ft_expr_mix mix;
    (void)state;
    assert_int_equal(ft_expr_mix_parse("mainthread", &mix), FT_ERR_INVALID_ARG);
    assert_int_equal(pthread_create(&ta, NULL, race, &a), 0);
    assert_int_equal(pthread_create(&tb, NULL, race, &b), 0);
    assert_int_equal(pthread_join(ta, NULL), 0);
    assert_int_equal(pthread_join(tb, NULL), 0);
    assert_int_equal(a.bad, 0);
    assert_int_equal(b.bad, 0);
    assert_non_null(strstr(ft_last_error(), "mainthread"));
}

/* The video module (dlopen'ed) reports on the calling thread. */
static void *av_in_thread(void *arg)
{
    ft_anim_opts ao;
    ft_anim_writer *w = NULL;
    static char copy[512];
    (void)arg;
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_MP4;
    if (ft_anim_writer_create(16, 16, &ao, &w) != FT_ERR_UNSUPPORTED || w)
        return NULL;
    snprintf(copy, sizeof copy, "%s", ft_last_error());
    return copy;
}

static void test_av_module_detail(void **state)
{
    pthread_t th;
    void *res = NULL;
    ft_expr_mix mix;
    (void)state;
    setenv("FT_AV_MODULE", FT_TMP_DIR "/no-such-module.so", 1);
    assert_int_equal(ft_expr_mix_parse("mainthread", &mix), FT_ERR_INVALID_ARG);
    assert_int_equal(pthread_create(&th, NULL, av_in_thread, NULL), 0);
    assert_int_equal(pthread_join(th, &res), 0);
    unsetenv("FT_AV_MODULE");
    assert_non_null(res);
    assert_non_null(strstr(res, "video support module not found"));
    assert_non_null(strstr(ft_last_error(), "mainthread"));
}

/* A pipeline run on two remap threads: the writer's failure is reported
 * on the thread that called ft_pipeline_run. */
static void test_pipeline_threads(void **state)
{
    ft_test_face_params fp;
    ft_landmarks lm;
    ft_image *im = ft_test_gradient(240, 200, 3, 7);
    ft_pipeline_opts po;
    ft_pipeline *pl = NULL;
    ft_timeline *tl = NULL;
    ft_expr_mix mix;
    ft_anim_opts ao;
    (void)state;
    ft_test_face_default(&fp, 120.0f, 95.0f, 120.0f);
    ft_test_face(&fp, &lm);
    ft_pipeline_opts_init(&po);
    po.landmarks = &lm;
    po.threads = 2;
    po.style = "photo";
    assert_int_equal(ft_pipeline_create(im, &po, &pl), FT_OK);
    ft_expr_mix_zero(&mix);
    assert_int_equal(ft_timeline_create_default(&mix, 0.2f, 10, 1, 0, &tl), FT_OK);
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_GIF;
    assert_int_equal(ft_pipeline_run(pl, tl, &ao, "/nonexistent-dir/out.gif", NULL, NULL),
                     FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "/nonexistent-dir"));
    ft_timeline_destroy(tl);
    ft_pipeline_destroy(pl);
    ft_image_destroy(im);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fresh_thread_is_empty),
        cmocka_unit_test(test_failures_set_detail),
        cmocka_unit_test(test_per_thread),
        cmocka_unit_test(test_av_module_detail),
        cmocka_unit_test(test_pipeline_threads),
    };
    ft_test_tmpdir();
    return cmocka_run_group_tests(tests, NULL, NULL);
}
