/* The default detector parses its fallback and eye cascades on first use:
 * a detection that finds a face with the first cascade and asks for no
 * eyes parses neither; asking for eyes loads the eye cascade (and finds the
 * astronaut's eyes), a faceless image loads the fallback cascade; one
 * detector shared by threads loads each of them once, under its lock. */
#include <pthread.h>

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

typedef struct lazy_job {
    const ft_detector *d;
    const ft_image *im;
    int find_eyes;
    ft_status st;
    int n, has_eyes;
} lazy_job;

static void *lazy_detect(void *arg)
{
    lazy_job *j = arg;
    ft_detect_opts o;
    ft_face *f = NULL;
    ft_detect_opts_init(&o);
    o.find_eyes = j->find_eyes;
    j->st = ft_detect(j->d, j->im, &o, &f, &j->n);
    j->has_eyes = j->n > 0 && f[0].has_eyes;
    ft_faces_free(f);
    return NULL;
}

/* A fresh default detector shared by four threads (the server's
 * connections share one): two ask for the astronaut's eyes, two detect in
 * a faceless image, so both lazy cascades are wanted by two threads at
 * once; every detection gets them (a ThreadSanitizer build checks the
 * loads for races). */
static void test_threads_share_lazy_cascades(void **state)
{
    ft_detector *d = NULL;
    ft_image *img = NULL, *flat = NULL;
    lazy_job jobs[4];
    pthread_t th[4];
    int i;
    (void)state;
    assert_int_equal(ft_image_load(SAMPLE, NULL, &img), FT_OK);
    assert_int_equal(ft_image_create(200, 160, 3, &flat), FT_OK);
    memset(flat->data, 90, (size_t)flat->stride * 160);
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    for (i = 0; i < 4; i++) {
        memset(&jobs[i], 0, sizeof jobs[i]);
        jobs[i].d = d;
        jobs[i].im = i < 2 ? img : flat;
        jobs[i].find_eyes = i < 2;
        assert_int_equal(pthread_create(&th[i], NULL, lazy_detect, &jobs[i]), 0);
    }
    for (i = 0; i < 4; i++)
        assert_int_equal(pthread_join(th[i], NULL), 0);
    for (i = 0; i < 4; i++) {
        assert_int_equal(jobs[i].st, FT_OK);
        if (i < 2) {
            assert_true(jobs[i].n >= 1);
            assert_true(jobs[i].has_eyes);
        } else {
            assert_int_equal(jobs[i].n, 0);
        }
    }
    assert_true(d->eye_tried && d->eye.nstages > 0);
    assert_true(d->second_tried && d->second.nstages > 0);
    ft_image_destroy(flat);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cascades_loaded_on_first_use),
        cmocka_unit_test(test_threads_share_lazy_cascades),
    };
    FT_TEST_REQUIRE_PATH(SAMPLE);
    FT_TEST_REQUIRE_PATH(FT_DETECT_DEFAULT_CASCADE);
    FT_TEST_REQUIRE_PATH(FT_DETECT_SECOND_CASCADE);
    FT_TEST_REQUIRE_PATH(FT_DETECT_DEFAULT_EYE_CASCADE);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
