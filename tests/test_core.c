/* Core: status codes, image create/destroy/view/convert, the data
 * folder's file search, the large-table allocation. */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include "ft_test.h"

#include "core/ft_internal.h"

static void test_strerror(void **state)
{
    int i, j;
    (void)state;
    for (i = 0; i < FT_STATUS_COUNT; i++) {
        const char *m = ft_strerror((ft_status)i);
        assert_non_null(m);
        assert_true(strlen(m) > 3);
        for (j = 0; j < i; j++)
            assert_string_not_equal(m, ft_strerror((ft_status)j));
    }
    assert_string_equal(ft_strerror(FT_OK), "success");
    assert_string_equal(ft_strerror((ft_status)9999), "unknown error");
    assert_string_equal(ft_strerror((ft_status)-1), "unknown error");
    assert_string_equal(ft_version(), FT_VERSION_STRING);
}

static void test_create_limits(void **state)
{
    ft_image *im = (ft_image *)0x1;
    (void)state;
    assert_int_equal(ft_image_create(0, 10, 3, &im), FT_ERR_INVALID_ARG);
    assert_null(im);
    assert_int_equal(ft_image_create(10, -1, 3, &im), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_image_create(10, 10, 2, &im), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_image_create(FT_MAX_DIM + 1, 1, 1, &im), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_image_create(10, 10, 3, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_image_create(7, 5, 3, &im), FT_OK);
    assert_int_equal(im->width, 7);
    assert_int_equal(im->height, 5);
    assert_int_equal(im->stride, 21);
    assert_int_equal(im->owns, 1);
    assert_int_equal(ft_image_px(im, 6, 4)[2], 0); /* zeroed */
    ft_image_destroy(im);
    ft_image_destroy(NULL);
}

static void test_view(void **state)
{
    ft_image *im = ft_test_gradient(32, 24, 3, 4);
    ft_image v, clipped;
    (void)state;
    assert_non_null(im);
    v = ft_image_view(im, 4, 5, 10, 6);
    assert_int_equal(v.width, 10);
    assert_int_equal(v.height, 6);
    assert_int_equal(v.owns, 0);
    assert_int_equal(v.stride, im->stride);
    assert_ptr_equal(v.data, ft_image_px(im, 4, 5));
    ft_image_px(&v, 1, 1)[0] = 77;  /* writes through: no copy */
    assert_int_equal(ft_image_px(im, 5, 6)[0], 77);
    ft_image_destroy(&v);            /* a view is never freed */
    clipped = ft_image_view(im, 28, 20, 10, 10);
    assert_int_equal(clipped.width, 4);
    assert_int_equal(clipped.height, 4);
    clipped = ft_image_view(im, 40, 40, 5, 5);
    assert_int_equal(clipped.width, 0);
    assert_null(clipped.data);
    ft_image_destroy(im);
}

static void test_convert(void **state)
{
    ft_image *rgb = ft_test_gradient(16, 8, 3, 2), *g = NULL, *rgba = NULL, *back = NULL;
    (void)state;
    assert_int_equal(ft_image_convert(rgb, 1, &g), FT_OK);
    assert_int_equal(g->channels, 1);
    {
        const uint8_t *p = ft_image_px(rgb, 5, 3);
        int expect = (77 * p[0] + 150 * p[1] + 29 * p[2] + 128) >> 8;
        assert_int_equal(ft_image_px(g, 5, 3)[0], expect);
    }
    assert_int_equal(ft_image_convert(rgb, 4, &rgba), FT_OK);
    assert_int_equal(ft_image_px(rgba, 3, 3)[3], 255);
    assert_int_equal(ft_image_convert(rgba, 3, &back), FT_OK);
    assert_int_equal(ft_test_diff_pixels(rgb, back), 0);
    assert_int_equal(ft_image_copy_pixels(rgb, g), FT_ERR_INVALID_ARG);
    {   /* an ft_image filled in by hand is checked: sides, channels, stride */
        ft_image bad = *rgb, *o = rgb;
        bad.width = -4;
        assert_int_equal(ft_image_convert(&bad, 1, &o), FT_ERR_INVALID_ARG);
        assert_null(o);
        assert_non_null(strstr(ft_last_error(), "not a valid image: -4 x 8"));
        bad = *rgb;
        bad.stride = 5;
        assert_int_equal(ft_image_copy_pixels(&bad, rgb), FT_ERR_INVALID_ARG);
        bad = *rgb;
        bad.channels = 2;
        assert_int_equal(ft_image_convert(&bad, 3, &o), FT_ERR_INVALID_ARG);
        /* a view past INT_MAX is clipped, not overflowed */
        bad = ft_image_view(rgb, INT_MAX, INT_MAX, INT_MAX, INT_MAX);
        assert_int_equal(bad.width, 0);
    }
    {   /* RGBA to RGB or grey: composited onto white, as a viewer shows it */
        ft_image *flat = NULL, *grey = NULL;
        uint8_t *p = ft_image_px(rgba, 1, 1), *q = ft_image_px(rgba, 2, 1);
        p[0] = 0, p[1] = 0, p[2] = 0, p[3] = 0;          /* transparent black */
        q[0] = 200, q[1] = 100, q[2] = 0, q[3] = 128;    /* half-covering orange */
        assert_int_equal(ft_image_convert(rgba, 3, &flat), FT_OK);
        assert_memory_equal(ft_image_px(flat, 1, 1), "\xff\xff\xff", 3);
        assert_int_equal(ft_image_px(flat, 2, 1)[0], (200 * 128 + 255 * 127 + 127) / 255);
        assert_int_equal(ft_image_px(flat, 2, 1)[1], (100 * 128 + 255 * 127 + 127) / 255);
        assert_int_equal(ft_image_px(flat, 2, 1)[2], (255 * 127 + 127) / 255);
        assert_int_equal(ft_image_px(flat, 5, 3)[0], ft_image_px(rgb, 5, 3)[0]); /* opaque */
        assert_int_equal(ft_image_convert(rgba, 1, &grey), FT_OK);
        assert_int_equal(ft_image_px(grey, 1, 1)[0], 255);
        ft_image_destroy(flat);
        ft_image_destroy(grey);
    }
    ft_image_destroy(rgb);
    ft_image_destroy(g);
    ft_image_destroy(rgba);
    ft_image_destroy(back);
}

/* FACETOON_DATA_DIR is the only place looked in when set; a path that
 * does not fit the caller's buffer is no file, even where its cut prefix
 * names a readable folder (it used to be taken for the file). */
static void test_data_file(void **state)
{
    char env[400], out[256], path[600];
    size_t n;
    FILE *f;
    (void)state;
    ft_test_tmp_path(path, sizeof path, "model.bin");
    f = fopen(path, "wb");
    assert_non_null(f);
    fclose(f);
    setenv("FACETOON_DATA_DIR", ft_test_tmpdir(), 1);
    assert_int_equal(ft__data_file("/model.bin", out, sizeof out), 1);
    assert_string_equal(out, path);
    assert_int_equal(ft__data_file("/absent.bin", out, sizeof out), 0);
    /* <tmp>/./././... longer than out: its first 255 bytes are a folder */
    n = (size_t)snprintf(env, sizeof env, "%s", ft_test_tmpdir());
    while (n + 2 < sizeof env - 1)
        n += (size_t)snprintf(env + n, sizeof env - n, "/.");
    assert_true(n > sizeof out);
    setenv("FACETOON_DATA_DIR", env, 1);
    assert_int_equal(ft__data_file("/model.bin", out, sizeof out), 0);
    unsetenv("FACETOON_DATA_DIR");
    remove(path);
}

/* ft__calloc_big: zeroed, a 2 MB boundary from FT__HUGE_PAGE bytes on,
 * the whole size writable, released through *block; an impossible size is
 * NULL with no block. */
static void test_calloc_big(void **state)
{
    const size_t sizes[] = {1, 4096, FT__HUGE_PAGE - 1, FT__HUGE_PAGE,
                            3 * FT__HUGE_PAGE + 12345};
    size_t i, k;
    void *block = &block;
    (void)state;
    for (i = 0; i < sizeof sizes / sizeof sizes[0]; i++) {
        unsigned char *p = ft__calloc_big(sizes[i], &block), acc = 0;
        assert_non_null(p);
        assert_non_null(block);
        if (sizes[i] >= FT__HUGE_PAGE)
            assert_int_equal((uintptr_t)p % FT__HUGE_PAGE, 0);
        else
            assert_ptr_equal(p, block);
        for (k = 0; k < sizes[i]; k += 999)
            acc |= p[k];
        acc |= p[sizes[i] - 1];
        assert_int_equal(acc, 0);
        memset(p, 0xab, sizes[i]);
        ft__free(block);
    }
    assert_null(ft__calloc_big(SIZE_MAX - 100, &block));
    assert_null(block);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_strerror),
        cmocka_unit_test(test_create_limits),
        cmocka_unit_test(test_view),
        cmocka_unit_test(test_convert),
        cmocka_unit_test(test_data_file),
        cmocka_unit_test(test_calloc_big),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
