/* ft_detect_eyes: the eye search of ft_detect's find_eyes on one given box.
 * On the sample portrait it finds, for the face ft_detect found without
 * eyes, exactly the eyes ft_detect finds for it with find_eyes; a box on
 * a blank image, a turned box, a box off the image and a detector without
 * an eye cascade give no eyes; bad arguments give FT_ERR_INVALID_ARG with
 * a message. ft_detector_load_eyes works until the detector has searched
 * for eyes, and is refused from then on, the cascade in use kept (also
 * while other threads search for eyes with it). */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>

#include "ft_test.h"

#include "facetoon/detect.h"

#define SAMPLE FT_DATA_DIR "/astronaut.png"

static void test_same_eyes_as_find_eyes(void **state)
{
    ft_detector *d = NULL;
    ft_image *img = NULL;
    ft_detect_opts o;
    ft_face *f = NULL, *fe = NULL, face;
    int n = 0, ne = 0, i, k, matched = 0;
    (void)state;
    assert_int_equal(ft_image_load(SAMPLE, NULL, &img), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    ft_detect_opts_init(&o);
    assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
    o.find_eyes = 1;
    assert_int_equal(ft_detect(d, img, &o, &fe, &ne), FT_OK);
    assert_true(n >= 1);
    assert_int_equal(n, ne);
    for (i = 0; i < n; i++) {
        assert_false(f[i].has_eyes);
        face = f[i];
        face.eye[0].x = 12345; /* overwritten */
        assert_int_equal(ft_detect_eyes(d, img, &face), FT_OK);
        for (k = 0; k < ne; k++)
            if (!memcmp(&fe[k].box, &f[i].box, sizeof f[i].box)) {
                assert_int_equal(face.has_eyes, fe[k].has_eyes);
                if (face.has_eyes)
                    assert_memory_equal(face.eye, fe[k].eye, sizeof face.eye);
                else
                    assert_true(face.eye[0].x == 0);
                matched++;
            }
    }
    assert_int_equal(matched, n);
    /* the astronaut's eyes: inside the box, the image's left one first */
    face = f[0];
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_OK);
    assert_true(face.has_eyes);
    assert_true(face.eye[0].x < face.eye[1].x);
    assert_true(face.eye[0].x > face.box.x && face.eye[1].x < face.box.x + face.box.w);
    assert_true(face.eye[0].y > face.box.y && face.eye[0].y < face.box.y + 0.6f * face.box.h);
    printf("astronaut: box %.0f %.0f %.0f, eyes (%.1f, %.1f) (%.1f, %.1f)\n", face.box.x,
           face.box.y, face.box.w, face.eye[0].x, face.eye[0].y, face.eye[1].x, face.eye[1].y);
    /* a turned box is not searched */
    face.angle = 25;
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_OK);
    assert_false(face.has_eyes);
    /* a box wholly off the image: nothing to search */
    face = f[0];
    face.box.x = -3.0f * face.box.w;
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_OK);
    assert_false(face.has_eyes);
    ft_faces_free(f);
    ft_faces_free(fe);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

/* A detector read from memory: it has no eye cascade. */
static ft_detector *detector_from_memory(void)
{
    ft_detector *d = NULL;
    FILE *fp = fopen(ft_detector_default_path(), "rb");
    char *xml;
    long len;
    assert_non_null(fp);
    assert_int_equal(fseek(fp, 0, SEEK_END), 0);
    len = ftell(fp);
    assert_true(len > 0);
    rewind(fp);
    xml = malloc((size_t)len);
    assert_non_null(xml);
    assert_int_equal(fread(xml, 1, (size_t)len, fp), (size_t)len);
    fclose(fp);
    assert_int_equal(ft_detector_load_mem(xml, (size_t)len, &d), FT_OK);
    free(xml);
    return d;
}

static void test_no_eyes(void **state)
{
    ft_detector *d = NULL, *dm = NULL;
    ft_image *flat = NULL, *img = NULL;
    ft_face face;
    (void)state;
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    assert_int_equal(ft_image_create(200, 160, 3, &flat), FT_OK);
    memset(flat->data, 90, (size_t)flat->stride * 160);
    memset(&face, 0, sizeof face);
    face.box.x = 40;
    face.box.y = 20;
    face.box.w = face.box.h = 120;
    assert_int_equal(ft_detect_eyes(d, flat, &face), FT_OK);
    assert_false(face.has_eyes);
    /* a detector read from memory has no eye cascade */
    dm = detector_from_memory();
    assert_int_equal(ft_image_load(SAMPLE, NULL, &img), FT_OK);
    {
        ft_face *f = NULL;
        int n = 0;
        ft_detect_opts o;
        ft_detect_opts_init(&o);
        assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
        assert_true(n >= 1);
        face = f[0];
        ft_faces_free(f);
    }
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_OK);
    assert_true(face.has_eyes);
    assert_int_equal(ft_detect_eyes(dm, img, &face), FT_OK);
    assert_false(face.has_eyes);
    /* bad arguments */
    assert_int_equal(ft_detect_eyes(NULL, img, &face), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_detect_eyes(d, NULL, &face), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_detect_eyes(d, img, NULL), FT_ERR_INVALID_ARG);
    face.box.w = 0;
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_ERR_INVALID_ARG);
    assert_true(strlen(ft_last_error()) > 0);
    face.box.w = NAN;
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_ERR_INVALID_ARG);
    face.box.w = 100;
    face.box.x = INFINITY;
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_ERR_INVALID_ARG);
    ft_image_destroy(img);
    ft_image_destroy(flat);
    ft_detector_destroy(dm);
    ft_detector_destroy(d);
}

typedef struct {
    const ft_detector *d;
    const ft_image *img;
    ft_face face;
    int found;          /* searches that found the eyes of face */
    atomic_int *running; /* threads not done yet */
} eye_job;

static void *search_eyes(void *arg)
{
    eye_job *j = arg;
    int i;
    for (i = 0; i < 20; i++) {
        ft_face f = j->face;
        if (ft_detect_eyes(j->d, j->img, &f) == FT_OK && f.has_eyes &&
            !memcmp(f.eye, j->face.eye, sizeof f.eye))
            j->found++;
    }
    atomic_fetch_sub(j->running, 1);
    return NULL;
}

static void test_load_eyes_before_use(void **state)
{
    ft_detector *d = NULL, *dm;
    ft_image *img = NULL;
    ft_detect_opts o;
    ft_face *f = NULL, face, again;
    eye_job jobs[2];
    pthread_t t[2];
    atomic_int running = 2;
    int n = 0, i, loads = 0, refused = 0;
    (void)state;
    assert_int_equal(ft_image_load(SAMPLE, NULL, &img), FT_OK);
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    ft_detect_opts_init(&o);
    assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
    assert_true(n >= 1);
    face = f[0];
    ft_faces_free(f);
    /* a detection without eyes does not fix the eye cascade: loads work,
     * several times */
    assert_int_equal(ft_detector_load_eyes(d, ft_detector_default_eye_path()), FT_OK);
    assert_int_equal(ft_detector_load_eyes(d, ft_detector_default_eye_path()), FT_OK);
    assert_int_equal(ft_detect_eyes(d, img, &face), FT_OK);
    assert_true(face.has_eyes);
    /* searched for eyes: refused, with its message, and the cascade kept */
    assert_int_equal(ft_detector_load_eyes(d, ft_detector_default_eye_path()),
                     FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "the eye cascade cannot be replaced once "
                                            "the detector has searched for eyes"));
    assert_null(strchr(ft_last_error(), '\n'));
    again = face;
    assert_int_equal(ft_detect_eyes(d, img, &again), FT_OK);
    assert_true(again.has_eyes);
    assert_memory_equal(again.eye, face.eye, sizeof face.eye);

    /* ft_detect with find_eyes counts as a search too; a detector read from
     * memory takes an eye cascade until then */
    dm = detector_from_memory();
    assert_int_equal(ft_detector_load_eyes(dm, ft_detector_default_eye_path()), FT_OK);
    o.find_eyes = 1;
    assert_int_equal(ft_detect(dm, img, &o, &f, &n), FT_OK);
    assert_true(n >= 1 && f[0].has_eyes);
    ft_faces_free(f);
    assert_int_equal(ft_detector_load_eyes(dm, ft_detector_default_eye_path()),
                     FT_ERR_INVALID_ARG);
    ft_detector_destroy(dm);
    /* ... even one that had no eye cascade to search with */
    dm = detector_from_memory();
    assert_int_equal(ft_detect(dm, img, &o, &f, &n), FT_OK);
    assert_true(n >= 1 && !f[0].has_eyes);
    ft_faces_free(f);
    assert_int_equal(ft_detector_load_eyes(dm, ft_detector_default_eye_path()),
                     FT_ERR_INVALID_ARG);
    ft_detector_destroy(dm);

    /* loads tried over and over while two threads search for eyes on a
     * fresh detector: each one is done before the first search or refused,
     * and none succeeds after one was refused (no cascade is freed under a
     * search: the ASan and TSan builds check); every search finds the same
     * eyes */
    dm = detector_from_memory();
    assert_int_equal(ft_detector_load_eyes(dm, ft_detector_default_eye_path()), FT_OK);
    for (i = 0; i < 2; i++) {
        jobs[i].d = dm;
        jobs[i].img = img;
        jobs[i].face = face;
        jobs[i].found = 0;
        jobs[i].running = &running;
        assert_int_equal(pthread_create(&t[i], NULL, search_eyes, &jobs[i]), 0);
    }
    while (atomic_load(&running) > 0) {
        ft_status st = ft_detector_load_eyes(dm, ft_detector_default_eye_path());
        assert_true(st == FT_OK || st == FT_ERR_INVALID_ARG);
        if (st == FT_OK)
            assert_int_equal(refused, 0);
        refused += st != FT_OK;
        loads++;
    }
    for (i = 0; i < 2; i++)
        assert_int_equal(pthread_join(t[i], NULL), 0);
    assert_int_equal(jobs[0].found, 20);
    assert_int_equal(jobs[1].found, 20);
    assert_true(refused > 0);
    printf("loads while searching: %d, %d of them refused\n", loads, refused);
    ft_detector_destroy(dm);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_same_eyes_as_find_eyes),
        cmocka_unit_test(test_no_eyes),
        cmocka_unit_test(test_load_eyes_before_use),
    };
    FT_TEST_REQUIRE_PATH(SAMPLE);
    FT_TEST_REQUIRE_PATH(ft_detector_default_path());
    FT_TEST_REQUIRE_PATH(ft_detector_default_eye_path());
    return cmocka_run_group_tests(tests, NULL, NULL);
}
