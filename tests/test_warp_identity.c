/* The remap primitive: the identity map returns the input exactly. */
#include "ft_test.h"

static void test_identity(void **state)
{
    int chs[3] = {1, 3, 4}, i;
    (void)state;
    for (i = 0; i < 3; i++) {
        ft_image *src = ft_test_gradient(33, 21, chs[i], 3), *dst = NULL;
        ft_map *m = NULL;
        ft_remap_opts ro;
        assert_int_equal(ft_map_create(33, 21, &m), FT_OK);
        assert_int_equal(ft_image_create(33, 21, chs[i], &dst), FT_OK);
        ft_remap_opts_init(&ro);
        /* identity inside an ROI too: every pixel goes through interpolation */
        ft_map_roi_add(m, 0, 0, 33, 21);
        memset(dst->data, 0xCD, (size_t)dst->stride * 21);
        assert_int_equal(ft_remap(src, m, &ro, dst), FT_OK);
        assert_int_equal(ft_test_diff_pixels(src, dst), 0);
        assert_int_equal(ft_remap(src, m, &ro, src), FT_ERR_INVALID_ARG);
        ft_map_destroy(m);
        ft_image_destroy(src);
        ft_image_destroy(dst);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_identity)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
