/* The default detector parses its fallback and eye cascades on first use:
 * a detection that finds a face with the first cascade and asks for no
 * eyes parses neither; asking for eyes loads the eye cascade (and finds the
 * astronaut's eyes), a faceless image loads the fallback cascade. */
#include "ft_test.h"

#include "detect/detect_internal.h"

#define SAMPLE FT_DATA_DIR "/astronaut.png"

static void test_cascades_loaded_on_first_use(void **state)
{
    ft_detector *d = NULL;
    ft_image *img = NULL, *flat = NULL;
    ft_detect_opts o;
    ft_face *f = NULL;
    int n = 0;
    (void)state;
    assert_int_equal(ft_image_load(SAMPLE, NULL, &img), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    assert_int_equal(d->second.nstages, 0);
    assert_int_equal(d->eye.nstages, 0);

    ft_detect_opts_init(&o);
    assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
    assert_true(n >= 1);
    assert_false(f[0].has_eyes);
    ft_faces_free(f);
    assert_false(d->second_tried);
    assert_false(d->eye_tried);
    assert_int_equal(d->second.nstages, 0);
    assert_int_equal(d->eye.nstages, 0);

    o.find_eyes = 1;
    assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
    assert_true(n >= 1);
    assert_true(d->eye_tried);
    assert_true(d->eye.nstages > 0);
    assert_true(f[0].has_eyes);
    /* both eyes inside the face box, left one first */
    assert_true(f[0].eye[0].x < f[0].eye[1].x);
    assert_true(f[0].eye[0].x > f[0].box.x && f[0].eye[1].x < f[0].box.x + f[0].box.w);
    ft_faces_free(f);
    assert_false(d->second_tried);

    /* nothing to find: the fallback runs and loads the second cascade */
    assert_int_equal(ft_image_create(200, 160, 3, &flat), FT_OK);
    memset(flat->data, 90, (size_t)flat->stride * 160);
    o.find_eyes = 0;
    assert_int_equal(ft_detect(d, flat, &o, &f, &n), FT_OK);
    assert_int_equal(n, 0);
    assert_true(d->second_tried);
    assert_true(d->second.nstages > 0);

    ft_image_destroy(flat);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cascades_loaded_on_first_use),
    };
    FT_TEST_REQUIRE_PATH(SAMPLE);
    FT_TEST_REQUIRE_PATH(FT_DETECT_DEFAULT_CASCADE);
    FT_TEST_REQUIRE_PATH(FT_DETECT_SECOND_CASCADE);
    FT_TEST_REQUIRE_PATH(FT_DETECT_DEFAULT_EYE_CASCADE);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
