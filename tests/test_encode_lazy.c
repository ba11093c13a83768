/* The video encoders live in a module loaded on first use: writing a GIF
 * maps no FFmpeg library, writing an MP4 loads facetoon-av.so (and
 * libavcodec with it), and a missing module is FT_ERR_UNSUPPORTED with a
 * reason, not a crash. Linked against ft_mod_encode, which links no libav*.
 * Every step depends on the previous one (the module stays loaded), so it
 * is one test. */
#define _POSIX_C_SOURCE 200809L
#include "ft_test.h"

static ft_status write_one(ft_anim_format fmt, const char *name)
{
    char path[1024];
    ft_anim_opts o;
    ft_anim_writer *w = NULL;
    ft_image *im = ft_test_gradient(32, 24, 3, 4);
    ft_status st;
    assert_non_null(im);
    mkdir(FT_TMP_DIR, 0755);
    snprintf(path, sizeof path, "%s/%s", FT_TMP_DIR, name);
    ft_anim_opts_init(&o);
    o.format = fmt;
    st = ft_anim_writer_create(32, 24, &o, &w);
    if (st == FT_OK) {
        assert_int_equal(ft_anim_writer_add(w, im, 0), FT_OK);
        st = ft_anim_writer_finish(w, path, 100);
        assert_int_equal(access(path, F_OK) == 0, st == FT_OK);
    }
    ft_anim_writer_destroy(w);
    ft_image_destroy(im);
    return st;
}

static void test_video_module_loaded_on_demand(void **state)
{
    (void)state;
    assert_false(ft_test_mapped("libavcodec"));
    assert_int_equal(write_one(FT_ANIM_GIF, "a.gif"), FT_OK);
    assert_int_equal(ft_anim_format_check(FT_ANIM_GIF), FT_OK);
    assert_false(ft_test_mapped("libavcodec"));
    assert_false(ft_test_mapped("facetoon-av"));

    /* a module path that does not exist: refused with the reason */
    setenv("FT_AV_MODULE", FT_TMP_DIR "/no-such-module.so", 1);
    assert_int_equal(ft_anim_format_check(FT_ANIM_MP4),
                     FT_ERR_UNSUPPORTED);
    assert_non_null(strstr(ft_last_error(), "video support module not found"));
    assert_non_null(strstr(ft_last_error(), "no-such-module.so"));
    assert_int_equal(write_one(FT_ANIM_WEBM, "a.webm"), FT_ERR_UNSUPPORTED);
    assert_false(ft_test_mapped("libavcodec"));

    /* the default search (next to the program, the build tree) finds it */
    unsetenv("FT_AV_MODULE");
    assert_int_equal(ft_anim_format_check(FT_ANIM_MP4), FT_OK);
    assert_true(ft_test_mapped("facetoon-av.so"));
    assert_true(ft_test_mapped("libavcodec"));
    assert_int_equal(write_one(FT_ANIM_MP4, "a.mp4"), FT_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_video_module_loaded_on_demand),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
