/* Detector on real data: the Debian opencv-data cascades and the sample
 * portrait data/astronaut.png (skips visibly when either is absent). */
#include "ft_test.h"

#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

static void test_all_face_cascades_load(void **state)
{
    static const char *files[] = {
        "/haarcascades/haarcascade_frontalface_default.xml",
        "/haarcascades/haarcascade_frontalface_alt.xml",
        "/haarcascades/haarcascade_frontalface_alt2.xml",
        "/haarcascades/haarcascade_frontalface_alt_tree.xml",
        "/haarcascades/haarcascade_eye_tree_eyeglasses.xml", /* tilted */
        "/haarcascades/haarcascade_eye.xml",
        "/lbpcascades/lbpcascade_frontalface.xml",
        "/lbpcascades/lbpcascade_frontalface_improved.xml",
        "/lbpcascades/lbpcascade_profileface.xml",
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[512];
        ft_detector *d = NULL;
        ft_status st;
        int w = 0, h = 0;
        snprintf(path, sizeof path, "%s%s", FT_DETECT_OPENCV_DATA, files[i]);
        if (access(path, R_OK) != 0)
            continue;
        st = ft_detector_load(path, &d);
        if (st != FT_OK)
            print_message("%s: %s\n", path, ft_last_error());
        assert_int_equal(st, FT_OK);
        ft_detector_window(d, &w, &h);
        assert_true(w >= 12 && w <= 64 && h >= 12 && h <= 64);
        ft_detector_destroy(d);
    }
    /* the one old-format file of the package is refused, cleanly */
    {
        const char *old = FT_DETECT_OPENCV_DATA
            "/haarcascades/haarcascade_licence_plate_rus_16stages.xml";
        ft_detector *d = NULL;
        if (access(old, R_OK) == 0) {
            assert_int_equal(ft_detector_load(old, &d),
                             FT_ERR_UNSUPPORTED);
            assert_null(d);
            assert_true(ft_last_error()[0] != '\0');
        }
    }
}

static void test_astronaut_default(void **state)
{
    ft_detector *d = NULL;
    ft_image *img = NULL;
    ft_detect_opts o;
    ft_face *f = NULL;
    int n = 0;
    (void)state;
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &img), FT_OK);
    ft_detect_opts_init(&o);
    o.find_eyes = 1;
    assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
    /* exactly one face, on the real one (roughly x 150-330, y 60-250;
     * its 68 landmarks span x 179-269, y 89-178) */
    assert_int_equal(n, 1);
    assert_true(f[0].box.x >= 150 && f[0].box.x + f[0].box.w <= 330);
    assert_true(f[0].box.y >= 60 && f[0].box.y + f[0].box.h <= 250);
    assert_true(fabsf(f[0].box.x + f[0].box.w / 2 - 224) < 20);
    assert_true(fabsf(f[0].box.y + f[0].box.h / 2 - 133) < 35);
    assert_true(f[0].box.w > 60 && f[0].box.w < 130);
    assert_true(f[0].score >= 3);
    if (f[0].has_eyes) {
        /* left eye on the image's left, both in the upper half of the box */
        assert_true(f[0].eye[0].x < f[0].eye[1].x);
        assert_true(f[0].eye[0].y > f[0].box.y &&
                    f[0].eye[0].y < f[0].box.y + f[0].box.h * 0.6f);
        assert_true(f[0].eye[1].y > f[0].box.y &&
                    f[0].eye[1].y < f[0].box.y + f[0].box.h * 0.6f);
        assert_true(fabsf(f[0].eye[0].x - 200) < 15 && fabsf(f[0].eye[1].x - 246) < 15);
    }
    ft_faces_free(f);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

/* A large face and a small one (ft_test_two_faces). The automatic search reports the large one only
 * (a portrait's background faces are left out); from an explicit min_size
 * both come back, the small one although far fewer windows support it
 * than rel_support x the large one's (it has FT_DETECT_KEEP_SUPPORT or
 * more). */
static void test_large_and_small_face(void **state)
{
    ft_detector *d = NULL;
    ft_image *img = NULL, *canvas = NULL;
    ft_detect_opts o;
    ft_face *f = NULL;
    int n = 0, big = -1, small = -1, i;
    (void)state;
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &img), FT_OK);
    assert_int_equal(img->channels, 3);
    assert_int_equal(ft_test_two_faces(img, &canvas), FT_OK);
    ft_detect_opts_init(&o);
    assert_int_equal(ft_detect(d, canvas, &o, &f, &n), FT_OK);
    assert_int_equal(n, 1);
    assert_true(f[0].box.x < 450 && f[0].box.w > 120);
    ft_faces_free(f);
    f = NULL;
    o.min_size = 24;
    assert_int_equal(ft_detect(d, canvas, &o, &f, &n), FT_OK);
    assert_int_equal(n, 2);
    for (i = 0; i < n; i++) {
        float cx = f[i].box.x + f[i].box.w / 2, cy = f[i].box.y + f[i].box.h / 2;
        if (cx < 450)
            big = i;
        else if (fabsf(cx - 735) < 20 && fabsf(cy - 284) < 25 &&
                 f[i].box.w > 45 && f[i].box.w < 90)
            small = i;
    }
    assert_true(big >= 0 && small >= 0);
    print_message("windows: large face %d, small face %d\n", f[big].neighbors,
                  f[small].neighbors);
    assert_true(f[small].neighbors < o.rel_support * f[big].neighbors);
    assert_true(f[small].neighbors >= FT_DETECT_KEEP_SUPPORT);
    ft_faces_free(f);
    ft_image_destroy(canvas);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

/* The astronaut turned by 25 degrees (clockwise on screen): the plain scan
 * misses the tilted head, the rotated fallback finds it, at the rotated
 * face centre, with angle +20; without fallback nothing is reported on it. */
static void test_astronaut_tilted(void **state)
{
    ft_detector *d = NULL;
    ft_image *img = NULL, *rot = NULL;
    ft_detect_opts o;
    ft_face *f = NULL;
    int n = 0, x, y, k, hit = 0;
    const double th = 25 * 3.14159265358979 / 180, c = 255.5;
    const double fx = c + cos(th) * (224 - c) - sin(th) * (122 - c);
    const double fy = c + sin(th) * (224 - c) + cos(th) * (122 - c);
    (void)state;
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &img), FT_OK);
    assert_int_equal(ft_image_create(img->width, img->height, 3, &rot), FT_OK);
    for (y = 0; y < rot->height; y++)
        for (x = 0; x < rot->width; x++) {
            double dx = x - c, dy = y - c;
            int sx = (int)lrint(c + cos(th) * dx + sin(th) * dy);
            int sy = (int)lrint(c - sin(th) * dx + cos(th) * dy);
            sx = sx < 0 ? 0 : (sx >= img->width ? img->width - 1 : sx);
            sy = sy < 0 ? 0 : (sy >= img->height ? img->height - 1 : sy);
            memcpy(ft_image_px(rot, x, y), ft_image_px(img, sx, sy), 3);
        }
    ft_detect_opts_init(&o);
    assert_int_equal(ft_detect(d, rot, &o, &f, &n), FT_OK);
    for (k = 0; k < n; k++)
        if (fabs(f[k].box.x + f[k].box.w / 2 - fx) < 25 &&
            fabs(f[k].box.y + f[k].box.h / 2 - fy) < 30 && f[k].angle == 20)
            hit = 1;
    if (!hit)
        for (k = 0; k < n; k++)
            print_message("face %g %g %g %g angle %g (want centre %g %g)\n",
                          f[k].box.x, f[k].box.y, f[k].box.w, f[k].box.h,
                          f[k].angle, fx, fy);
    assert_true(hit);
    ft_faces_free(f);
    o.fallback = 0;
    assert_int_equal(ft_detect(d, rot, &o, &f, &n), FT_OK);
    for (k = 0; k < n; k++)
        assert_true(f[k].angle == 0);
    ft_faces_free(f);
    ft_image_destroy(rot);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

/* opts.every_pass: the passes the default skips once one has found a face
 * run too, each listing what it finds: on the astronaut the default
 * search's box comes back (within 3 px: the scan starts at another size),
 * with more boxes on the same face from the other passes (rotated, the
 * second cascade, the locally equalised padded copy; ft_shape_fit_face
 * tries them where its fit is unsure),
 * and nothing smaller than min_size (here 0.7 x the face, as
 * ft_shape_fit_face asks: the face is smaller than the automatic search's
 * large-face bound). */
static void test_every_pass(void **state)
{
    ft_detector *d = NULL;
    ft_image *img = NULL;
    ft_detect_opts o;
    ft_face *f = NULL, *e = NULL;
    int n = 0, ne = 0, j, same = 0, on_face = 0, turned = 0;
    float fx, fy;
    (void)state;
    assert_int_equal(ft_detector_load(NULL, &d), FT_OK);
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &img), FT_OK);
    ft_detect_opts_init(&o);
    assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
    assert_int_equal(n, 1);
    fx = f[0].box.x + f[0].box.w / 2;
    fy = f[0].box.y + f[0].box.h / 2;
    o.every_pass = 1;
    o.min_size = (int)(0.7f * f[0].box.w);
    assert_int_equal(ft_detect(d, img, &o, &e, &ne), FT_OK);
    for (j = 0; j < ne; j++) {
        float cx = e[j].box.x + e[j].box.w / 2, cy = e[j].box.y + e[j].box.h / 2;
        print_message("every pass: %g %g %g %g angle %g, %d windows\n", e[j].box.x,
                      e[j].box.y, e[j].box.w, e[j].box.h, e[j].angle, e[j].neighbors);
        assert_true(e[j].box.w >= o.min_size - 1);
        same += e[j].angle == 0 && fabsf(e[j].box.x - f[0].box.x) <= 3 &&
                fabsf(e[j].box.y - f[0].box.y) <= 3 && fabsf(e[j].box.w - f[0].box.w) <= 3;
        if (fabsf(cx - fx) < 0.3f * f[0].box.w && fabsf(cy - fy) < 0.3f * f[0].box.w) {
            on_face++;
            turned += e[j].angle != 0;
        }
    }
    assert_true(same >= 1);
    assert_true(on_face >= 3);
    assert_true(turned >= 1);
    ft_faces_free(e);
    e = NULL;
    {
        /* the astronaut 4x as large: the passes run on a 4 x 4 average (the
         * face spans more than two windows); its boxes map back onto the
         * face (the best-supported upright one within 5% of the default
         * box, scaled) */
        ft_image *big = NULL;
        int best = -1;
        assert_int_equal(ft_image_create(img->width * 4, img->height * 4, 3, &big), FT_OK);
        for (j = 0; j < big->height; j++) {
            int x;
            for (x = 0; x < big->width; x++)
                memcpy(ft_image_px(big, x, j), ft_image_px(img, x / 4, j / 4), 3);
        }
        o.min_size = (int)(0.7f * 4 * f[0].box.w);
        assert_int_equal(ft_detect(d, big, &o, &e, &ne), FT_OK);
        for (j = 0; j < ne; j++)
            if (e[j].angle == 0 && (best < 0 || e[j].neighbors > e[best].neighbors))
                best = j;
        assert_true(best >= 0);
        print_message("4x: %g %g %g (default box x4: %g %g %g)\n", e[best].box.x,
                      e[best].box.y, e[best].box.w, 4 * f[0].box.x, 4 * f[0].box.y,
                      4 * f[0].box.w);
        assert_true(fabsf(e[best].box.x + e[best].box.w / 2 - 4 * fx) < 0.05f * 4 * f[0].box.w);
        assert_true(fabsf(e[best].box.y + e[best].box.h / 2 - 4 * fy) < 0.05f * 4 * f[0].box.w);
        assert_true(fabsf(e[best].box.w - 4 * f[0].box.w) < 0.1f * 4 * f[0].box.w);
        ft_faces_free(e);
        ft_image_destroy(big);
    }
    ft_faces_free(f);
    ft_image_destroy(img);
    ft_detector_destroy(d);
}

/* Every shipped frontal cascade finds the astronaut's face with OpenCV's
 * plain parameters (scale 1.1, minNeighbors 3, min 30 px). */
static void test_astronaut_each_cascade(void **state)
{
    static const char *files[] = {
        "/haarcascades/haarcascade_frontalface_default.xml",
        "/haarcascades/haarcascade_frontalface_alt2.xml",
        "/lbpcascades/lbpcascade_frontalface_improved.xml",
    };
    ft_image *img = NULL;
    size_t i;
    (void)state;
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &img), FT_OK);
    for (i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[512];
        ft_detector *d = NULL;
        ft_detect_opts o;
        ft_face *f = NULL;
        int n = 0, k, hit = 0;
        snprintf(path, sizeof path, "%s%s", FT_DETECT_OPENCV_DATA, files[i]);
        if (access(path, R_OK) != 0)
            continue;
        assert_int_equal(ft_detector_load(path, &d), FT_OK);
        ft_detect_opts_init(&o);
        o.fallback = 0;
        o.rel_support = 0;
        o.min_neighbors = 3;
        o.min_size = 30;
        assert_int_equal(ft_detect(d, img, &o, &f, &n), FT_OK);
        for (k = 0; k < n; k++)
            if (fabsf(f[k].box.x + f[k].box.w / 2 - 224) < 25 &&
                fabsf(f[k].box.y + f[k].box.h / 2 - 125) < 40)
                hit = 1;
        if (!hit)
            print_message("%s: no box on the face\n", path);
        assert_true(hit);
        for (k = 1; k < n; k++) /* largest first */
            assert_true(f[k].box.w * f[k].box.h <= f[k - 1].box.w * f[k - 1].box.h);
        ft_faces_free(f);
        ft_detector_destroy(d);
    }
    ft_image_destroy(img);
}

/* Deterministic mutations of a real cascade (digit and byte changes):
 * every load either fails cleanly with a one-line detail or gives a
 * detector that runs. */
static void test_mutated_cascades(void **state)
{
    const char *path = FT_DETECT_OPENCV_DATA "/lbpcascades/lbpcascade_frontalface.xml";
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_image *im = ft_test_gradient(64, 48, 1, 5);
    uint32_t seed = 12345;
    int k, ok = 0;
    (void)state;
    if (ft_read_file(path, (size_t)64 << 20, &buf, &len) != FT_OK) {
        ft_image_destroy(im);
        skip();
    }
    for (k = 0; k < 150; k++) {
        char *m = malloc(len);
        ft_detector *d = NULL;
        int j;
        memcpy(m, buf, len);
        for (j = 0; j < 1 + k % 4; j++) {
            size_t at;
            seed = seed * 1103515245u + 12345u;
            at = (seed >> 8) % len;
            seed = seed * 1103515245u + 12345u;
            if (m[at] >= '0' && m[at] <= '9')
                m[at] = (char)("0123456789-.e9"[(seed >> 8) % 14]);
            else
                m[at] = (char)((seed >> 8) & 0xff);
        }
        if (ft_detector_load_mem(m, len, &d) == FT_OK) {
            ft_face *f = NULL;
            int n = 0;
            ok++;
            assert_int_equal(ft_detect(d, im, NULL, &f, &n), FT_OK);
            ft_faces_free(f);
            ft_detector_destroy(d);
        } else {
            assert_null(d);
            assert_true(ft_last_error()[0] != '\0');
            assert_null(strchr(ft_last_error(), '\n'));
        }
        free(m);
    }
    print_message("%d of 150 mutated cascades still load\n", ok);
    ft_free(buf);
    ft_image_destroy(im);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_all_face_cascades_load),
        cmocka_unit_test(test_astronaut_default),
        cmocka_unit_test(test_astronaut_each_cascade),
        cmocka_unit_test(test_astronaut_tilted),
        cmocka_unit_test(test_every_pass),
        cmocka_unit_test(test_large_and_small_face),
        cmocka_unit_test(test_mutated_cascades),
    };
    FT_TEST_REQUIRE_PATH(FT_DETECT_DEFAULT_CASCADE);
    FT_TEST_REQUIRE_PATH(ASTRONAUT);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
