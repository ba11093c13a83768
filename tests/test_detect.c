/* Detector tests on fixtures made in code: tiny hand-written cascades
 * (Haar stumps, a Haar tree, tilted Haar, LBP), malformed documents, the
 * integral images, grouping, argument checks and concurrent use. */
#include <pthread.h>

#include "ft_test.h"
#include "detect/detect_internal.h"

#define HEAD(type, w, h, maxcat)                                              \
    "<?xml version=\"1.0\"?>\n<opencv_storage>\n"                             \
    "<cascade type_id=\"opencv-cascade-classifier\">"                         \
    "<stageType>BOOST</stageType><featureType>" type "</featureType>"         \
    "<height>" #h "</height><width>" #w "</width>"                            \
    "<stageParams><maxWeakCount>2</maxWeakCount></stageParams>"               \
    "<featureParams><maxCatCount>" #maxcat "</maxCatCount></featureParams>"

/* 6x6 Haar stump: centre 2x2 minus the inner 4x4 ring mean; positive when
 * the centre is brighter than its surround. */
static const char haar_stump_xml[] =
    HEAD("HAAR", 6, 6, 0)
    "<stageNum>1</stageNum><stages><_><maxWeakCount>1</maxWeakCount>"
    "<stageThreshold>0.</stageThreshold><weakClassifiers>"
    "<_><internalNodes>0 -1 0 0.01</internalNodes>"
    "<leafValues>-1. 1.</leafValues></_>"
    "</weakClassifiers></_></stages>"
    "<features><_><rects><_>1 1 4 4 -1.</_><_>2 2 2 2 4.</_></rects>"
    "<tilted>0</tilted></_></features></cascade></opencv_storage>\n";

/* The same test behind a tree root that always goes to node 1 (feature 1
 * is the whole inner window with weight 0: value 0 < 1e9, left = node 1). */
static const char haar_tree_xml[] =
    HEAD("HAAR", 6, 6, 0)
    "<stageNum>1</stageNum><stages><_><maxWeakCount>1</maxWeakCount>"
    "<stageThreshold>0.</stageThreshold><weakClassifiers>"
    "<_><internalNodes>1 0 1 1e9 -1 -2 0 0.01</internalNodes>"
    "<leafValues>-5. -1. 1.</leafValues></_>"
    "</weakClassifiers></_></stages>"
    "<features><_><rects><_>1 1 4 4 -1.</_><_>2 2 2 2 4.</_></rects></_>"
    "<_><rects><_>1 1 4 4 0.</_><_>1 1 1 1 0.</_></rects></_>"
    "</features></cascade></opencv_storage>\n";

/* LBP on a 3x3 window of 1x1 cells: accept code 0 (all eight neighbours
 * darker than the centre), i.e. an isolated bright pixel. */
static const char lbp_xml[] =
    HEAD("LBP", 3, 3, 256)
    "<stageNum>1</stageNum><stages><_><maxWeakCount>1</maxWeakCount>"
    "<stageThreshold>0.</stageThreshold><weakClassifiers>"
    "<_><internalNodes>0 -1 0 1 0 0 0 0 0 0 0</internalNodes>"
    "<leafValues>1. -1.</leafValues></_>"
    "</weakClassifiers></_></stages>"
    "<features><_><rect>0 0 1 1</rect></_></features>"
    "</cascade></opencv_storage>\n";

static ft_detector *load_str(const char *xml)
{
    ft_detector *d = NULL;
    ft_status st = ft_detector_load_mem(xml, strlen(xml), &d);
    if (st != FT_OK)
        print_message("load failed: %s (%s)\n", ft_strerror(st), ft_last_error());
    assert_int_equal(st, FT_OK);
    assert_non_null(d);
    return d;
}

static ft_image *gray_image(int w, int h, uint8_t v)
{
    ft_image *im = NULL;
    int y;
    assert_int_equal(ft_image_create(w, h, 1, &im), FT_OK);
    for (y = 0; y < h; y++)
        memset(ft_image_px(im, 0, y), v, (size_t)w);
    return im;
}

static ft_detect_opts plain_opts(void)
{
    ft_detect_opts o;
    ft_detect_opts_init(&o);
    o.fallback = 0;
    o.rel_support = 0;
    o.min_neighbors = 0; /* raw windows, as OpenCV with minNeighbors 0 */
    return o;
}

static void test_lbp_exact_windows(void **state)
{
    ft_detector *d = load_str(lbp_xml);
    ft_image *im = gray_image(40, 30, 40);
    ft_detect_opts o = plain_opts();
    ft_face *f = NULL;
    int n = -1, i, w, h;
    (void)state;
    ft_detector_window(d, &w, &h);
    assert_int_equal(w, 3);
    assert_int_equal(h, 3);
    /* bright pixels at (9,11) and (25,7): windows at (8,10), (24,6) are on
     * the scan grid of scale 1 (step 2, and 4 after a first-stage reject) */
    ft_image_px(im, 9, 11)[0] = 250;
    ft_image_px(im, 25, 7)[0] = 250;
    o.min_size = 3;
    o.max_size = 3;
    assert_int_equal(ft_detect(d, im, &o, &f, &n), FT_OK);
    assert_int_equal(n, 2);
    for (i = 0; i < n; i++) {
        assert_true(f[i].box.w == 3 && f[i].box.h == 3);
        assert_true((f[i].box.x == 8 && f[i].box.y == 10) ||
                    (f[i].box.x == 24 && f[i].box.y == 6));
    }
    assert_true(f[0].box.x != f[1].box.x);
    ft_faces_free(f);
    ft_image_destroy(im);
    ft_detector_destroy(d);
}

/* Dark image with a bright square of side `s` centred at (cx, cy). */
static ft_image *square_image(int w, int h, int cx, int cy, int s)
{
    ft_image *im = gray_image(w, h, 20);
    int x, y;
    for (y = cy - s / 2; y < cy - s / 2 + s; y++)
        for (x = cx - s / 2; x < cx - s / 2 + s; x++)
            ft_image_px(im, x, y)[0] = 230;
    return im;
}

static void test_haar_stump_finds_square(void **state)
{
    ft_detector *d = load_str(haar_stump_xml);
    ft_image *im = square_image(64, 48, 30, 22, 8);
    ft_detect_opts o = plain_opts();
    ft_face *f = NULL;
    int n = 0;
    (void)state;
    o.min_neighbors = 2;
    assert_int_equal(ft_detect(d, im, &o, &f, &n), FT_OK);
    assert_true(n >= 1);
    /* the best-supported group is centred on the square */
    {
        int i, b = 0;
        for (i = 1; i < n; i++)
            if (f[i].neighbors > f[b].neighbors)
                b = i;
        assert_true(fabsf(f[b].box.x + f[b].box.w / 2 - 30) <= 3);
        assert_true(fabsf(f[b].box.y + f[b].box.h / 2 - 22) <= 3);
        assert_true(f[b].score > 0);
    }
    ft_faces_free(f);
    /* a flat image has no variance: no window passes */
    ft_image_destroy(im);
    im = gray_image(64, 48, 128);
    assert_int_equal(ft_detect(d, im, &o, &f, &n), FT_OK);
    assert_int_equal(n, 0);
    assert_null(f);
    ft_image_destroy(im);
    ft_detector_destroy(d);
}

static void same_faces(const ft_face *a, int na, const ft_face *b, int nb)
{
    int i;
    assert_int_equal(na, nb);
    for (i = 0; i < na; i++) {
        assert_true(a[i].box.x == b[i].box.x && a[i].box.y == b[i].box.y);
        assert_true(a[i].box.w == b[i].box.w && a[i].box.h == b[i].box.h);
        assert_int_equal(a[i].neighbors, b[i].neighbors);
    }
}

static void test_haar_tree_equals_stump(void **state)
{
    ft_detector *ds = load_str(haar_stump_xml), *dt = load_str(haar_tree_xml);
    ft_image *im = square_image(64, 48, 20, 30, 10);
    ft_detect_opts o = plain_opts();
    ft_face *fs = NULL, *ft = NULL;
    int ns = 0, nt = 0;
    (void)state;
    assert_int_equal(ft_detect(ds, im, &o, &fs, &ns), FT_OK);
    assert_int_equal(ft_detect(dt, im, &o, &ft, &nt), FT_OK);
    assert_true(ns > 0);
    same_faces(fs, ns, ft, nt);
    ft_faces_free(fs);
    ft_faces_free(ft);
    ft_image_destroy(im);
    ft_detector_destroy(ds);
    ft_detector_destroy(dt);
}

/* Brute-force tilted integral: T(X,Y) = sum_{y<Y, |x-X+1| <= Y-y-1} I. */
static void test_tilted_integral(void **state)
{
    enum { W = 13, H = 9 };
    uint8_t img[W * H];
    uint32_t t[(W + 1) * (H + 1)], scratch[2 * (W + 2)];
    int X, Y, x, y, i;
    (void)state;
    for (i = 0; i < W * H; i++)
        img[i] = (uint8_t)((i * 37 + 11) % 251);
    ft__tilted_integral(img, W, H, W, t, scratch);
    for (Y = 0; Y <= H; Y++)
        for (X = 0; X <= W; X++) {
            uint32_t s = 0;
            for (y = 0; y < Y; y++)
                for (x = 0; x < W; x++)
                    if (abs(x - X + 1) <= Y - y - 1)
                        s += img[y * W + x];
            assert_int_equal(t[Y * (W + 1) + X], s);
        }
}

/* One tilted Haar rectangle (3,1) 2x2 (a diamond below the window's top
 * corner (3,1)), weight 1, node threshold 0.1: on a black image with one
 * white pixel a window passes exactly when its diamond holds the pixel
 * (value 255 against 0.1 x the variance norm, at most 0.1 x 255 sqrt(35);
 * value 0 otherwise). */
static const char haar_tilted_dot_xml[] =
    HEAD("HAAR", 8, 8, 0)
    "<stageNum>1</stageNum><stages><_><maxWeakCount>1</maxWeakCount>"
    "<stageThreshold>0.</stageThreshold><weakClassifiers>"
    "<_><internalNodes>0 -1 0 0.1</internalNodes>"
    "<leafValues>-1. 1.</leafValues></_>"
    "</weakClassifiers></_></stages>"
    "<features><_><rects><_>3 1 2 2 1.</_></rects>"
    "<tilted>1</tilted></_></features></cascade></opencv_storage>\n";

/* Brute-force tilted integral of img at (X, Y), as in test_tilted_integral */
static uint32_t tilted_at(const uint8_t *img, int w, int X, int Y)
{
    uint32_t s = 0;
    int x, y;
    for (y = 0; y < Y; y++)
        for (x = 0; x < w; x++)
            if (abs(x - X + 1) <= Y - y - 1)
                s += img[y * w + x];
    return s;
}

static void test_tilted_cascade_finds_the_dot(void **state)
{
    enum { W = 40, H = 32, DX = 19, DY = 14 };
    ft_detector *d = load_str(haar_tilted_dot_xml);
    ft_image *im = gray_image(W, H, 0);
    ft_detect_opts o = plain_opts();
    ft_face *f1 = NULL, *f2 = NULL;
    int n1 = 0, n2 = 0, i;
    (void)state;
    ft_image_px(im, DX, DY)[0] = 255;
    o.min_size = 8;
    o.max_size = 8; /* the 8x8 window at scale 1 only */
    assert_int_equal(ft_detect(d, im, &o, &f1, &n1), FT_OK);
    assert_true(n1 >= 1);
    for (i = 0; i < n1; i++) {
        /* the diamond of this window, summed from the brute-force tilted
         * integral: the window holds the dot */
        int x = (int)f1[i].box.x + 3, y = (int)f1[i].box.y + 1, rw = 2, rh = 2;
        int64_t sum = (int64_t)tilted_at(im->data, W, x, y) -
                      tilted_at(im->data, W, x - rh, y + rh) -
                      tilted_at(im->data, W, x + rw, y + rw) +
                      tilted_at(im->data, W, x + rw - rh, y + rw + rh);
        assert_int_equal((int)f1[i].box.w, 8);
        assert_int_equal((int)f1[i].box.h, 8);
        assert_int_equal(sum, 255);
        /* so the window lies around the dot */
        assert_true(f1[i].box.x <= DX && DX < f1[i].box.x + 8);
        assert_true(f1[i].box.y <= DY && DY < f1[i].box.y + 8);
    }
    assert_int_equal(ft_detect(d, im, &o, &f2, &n2), FT_OK);
    same_faces(f1, n1, f2, n2); /* deterministic */
    ft_faces_free(f1);
    ft_faces_free(f2);
    ft_faces_free(NULL);

    /* no dot, no window */
    ft_image_px(im, DX, DY)[0] = 0;
    assert_int_equal(ft_detect(d, im, &o, &f1, &n1), FT_OK);
    assert_int_equal(n1, 0);
    ft_image_destroy(im);
    ft_detector_destroy(d);
}

static void test_group_rects(void **state)
{
    ft__rectvec r = {0};
    ft__irect in[] = {{10, 10, 20, 20}, {11, 10, 20, 20}, {10, 12, 22, 22},
                      {60, 60, 20, 20}, {12, 12, 8, 8},   {13, 12, 8, 8}};
    int *w = NULL;
    (void)state;
    r.v = malloc(sizeof in);
    memcpy(r.v, in, sizeof in);
    r.n = r.cap = 6;
    assert_int_equal(ft__group_rects(&r, 1, 0.2, &w), FT_OK);
    /* the 3 similar windows merge (avg 10.33 -> 10, 10.67 -> 11, 20.67 ->
     * 21); the lone one is dropped; the pair of small ones inside the big
     * group (n2 = 3 > max(3, 2) is false, but n1 = 2 < 3) is dropped */
    assert_int_equal((int)r.n, 1);
    assert_int_equal(w[0], 3);
    assert_int_equal(r.v[0].x, 10);
    assert_int_equal(r.v[0].y, 11);
    assert_int_equal(r.v[0].w, 21);
    assert_int_equal(r.v[0].h, 21);
    free(w);
    free(r.v);
}

static void test_small_image_zero_faces(void **state)
{
    ft_detector *d = load_str(haar_stump_xml);
    ft_image *im = gray_image(5, 40, 100);
    ft_face *f = (ft_face *)1;
    int n = -1;
    (void)state;
    assert_int_equal(ft_detect(d, im, NULL, &f, &n), FT_OK);
    assert_int_equal(n, 0);
    assert_null(f);
    ft_image_destroy(im);
    ft_detector_destroy(d);
}

static void test_bad_arguments(void **state)
{
    ft_detector *d = load_str(lbp_xml);
    ft_image *im = gray_image(20, 20, 10);
    ft_detect_opts o;
    ft_face *f = NULL;
    int n = 0;
    (void)state;
    assert_int_equal(ft_detect(NULL, im, NULL, &f, &n), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_detect(d, NULL, NULL, &f, &n), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_detect(d, im, NULL, NULL, &n), FT_ERR_INVALID_ARG);
    ft_detect_opts_init(&o);
    o.scale_factor = 1.0f;
    assert_int_equal(ft_detect(d, im, &o, &f, &n), FT_ERR_INVALID_ARG);
    ft_detect_opts_init(&o);
    o.min_neighbors = -1;
    assert_int_equal(ft_detect(d, im, &o, &f, &n), FT_ERR_INVALID_ARG);
    ft_detect_opts_init(&o);
    o.rel_support = 2.f;
    assert_int_equal(ft_detect(d, im, &o, &f, &n), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_detector_load_mem(lbp_xml, strlen(lbp_xml), NULL),
                     FT_ERR_INVALID_ARG);
    ft_detector_destroy(NULL);
    ft_faces_free(NULL);
    ft_image_destroy(im);
    ft_detector_destroy(d);
}

typedef struct bad_case {
    const char *name;
    const char *xml;
    ft_status want;
} bad_case;

static void test_malformed(void **state)
{
    static const bad_case cases[] = {
        {"empty", "", FT_ERR_CORRUPT},
        {"not xml", "hello world", FT_ERR_CORRUPT},
        {"unclosed", "<opencv_storage><cascade>", FT_ERR_CORRUPT},
        {"wrong root", "<?xml version=\"1.0\"?><svg/>", FT_ERR_CORRUPT},
        {"no cascade", "<opencv_storage></opencv_storage>", FT_ERR_CORRUPT},
        {"old format",
         "<opencv_storage><haar type_id=\"opencv-haar-classifier\"><size>20 20"
         "</size></haar></opencv_storage>", FT_ERR_UNSUPPORTED},
        {"no stages", HEAD("HAAR", 6, 6, 0) "<features/></cascade></opencv_storage>",
         FT_ERR_CORRUPT},
        {"bad type", HEAD("HOG", 6, 6, 0) "</cascade></opencv_storage>",
         FT_ERR_UNSUPPORTED},
        {"window 0", HEAD("HAAR", 0, 6, 0) "</cascade></opencv_storage>",
         FT_ERR_CORRUPT},
        {"leaf count",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 0.5</internalNodes>"
         "<leafValues>1.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>0 0 2 2 1.</_></rects></_></features>"
         "</cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"feature index",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 7 0.5</internalNodes>"
         "<leafValues>1. 2.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>0 0 2 2 1.</_></rects></_></features>"
         "</cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"child out of range",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>5 -1 0 0.5</internalNodes>"
         "<leafValues>1. 2.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>0 0 2 2 1.</_></rects></_></features>"
         "</cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"cycle",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>1 -1 0 0.5 -1 1 0 0.5</internalNodes>"
         "<leafValues>1. 2. 3.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>0 0 2 2 1.</_></rects></_></features>"
         "</cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"rect outside window",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 0.5</internalNodes>"
         "<leafValues>1. 2.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>4 4 5 2 1.</_></rects></_></features>"
         "</cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"tilted outside window",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 0.5</internalNodes>"
         "<leafValues>1. 2.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>1 0 2 2 1.</_></rects><tilted>1</tilted></_>"
         "</features></cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"four rects",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 0.5</internalNodes>"
         "<leafValues>1. 2.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>0 0 1 1 1.</_><_>0 0 1 1 1.</_><_>0 0 1 1 1.</_>"
         "<_>0 0 1 1 1.</_></rects></_></features></cascade></opencv_storage>",
         FT_ERR_CORRUPT},
        {"nan threshold",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>nan</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 0.5</internalNodes>"
         "<leafValues>1. 2.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>0 0 2 2 1.</_></rects></_></features>"
         "</cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"garbage number",
         HEAD("HAAR", 6, 6, 0) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 0.5x</internalNodes>"
         "<leafValues>1. 2.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rects><_>0 0 2 2 1.</_></rects></_></features>"
         "</cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"stageNum mismatch",
         HEAD("HAAR", 6, 6, 0) "<stageNum>3</stageNum><stages><_><stageThreshold>0"
         "</stageThreshold><weakClassifiers><_><internalNodes>0 -1 0 0.5"
         "</internalNodes><leafValues>1. 2.</leafValues></_></weakClassifiers>"
         "</_></stages><features><_><rects><_>0 0 2 2 1.</_></rects></_>"
         "</features></cascade></opencv_storage>", FT_ERR_CORRUPT},
        {"lbp without 256 categories", HEAD("LBP", 3, 3, 0) "</cascade></opencv_storage>",
         FT_ERR_UNSUPPORTED},
        {"lbp short subset",
         HEAD("LBP", 3, 3, 256) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 1 0 0</internalNodes>"
         "<leafValues>1. -1.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rect>0 0 1 1</rect></_></features></cascade></opencv_storage>",
         FT_ERR_CORRUPT},
        {"lbp grid outside",
         HEAD("LBP", 3, 3, 256) "<stages><_><stageThreshold>0</stageThreshold>"
         "<weakClassifiers><_><internalNodes>0 -1 0 1 0 0 0 0 0 0 0</internalNodes>"
         "<leafValues>1. -1.</leafValues></_></weakClassifiers></_></stages>"
         "<features><_><rect>1 0 1 1</rect></_></features></cascade></opencv_storage>",
         FT_ERR_CORRUPT},
        {"entity", "<?xml version=\"1.0\"?><!DOCTYPE x [<!ENTITY e SYSTEM "
                   "\"file:///etc/passwd\">]><opencv_storage>&e;</opencv_storage>",
         FT_ERR_CORRUPT},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        ft_detector *d = (ft_detector *)1;
        ft_status st = ft_detector_load_mem(cases[i].xml, strlen(cases[i].xml), &d);
        if (st != cases[i].want)
            print_message("case '%s': got %s (%s)\n", cases[i].name,
                          ft_strerror(st), ft_last_error());
        assert_int_equal(st, cases[i].want);
        assert_null(d);
        assert_true(ft_last_error()[0] != '\0');
        assert_null(strchr(ft_last_error(), '\n'));
    }
}

/* Every prefix of a valid cascade is rejected cleanly (or, if complete,
 * accepted); never a crash (ASan runs catch overreads). */
static void test_truncated_prefixes(void **state)
{
    size_t len = strlen(lbp_xml), k;
    (void)state;
    for (k = 0; k < len; k += 3) {
        ft_detector *d = NULL;
        ft_status st = ft_detector_load_mem(lbp_xml, k, &d);
        if (st == FT_OK)
            ft_detector_destroy(d);
        else
            assert_null(d);
    }
}

static void test_missing_file(void **state)
{
    ft_detector *d = NULL;
    (void)state;
    assert_int_equal(ft_detector_load("/nonexistent/cascade.xml", &d), FT_ERR_IO);
    assert_null(d);
    assert_non_null(strstr(ft_last_error(), "/nonexistent/cascade.xml"));
}

typedef struct job {
    const ft_detector *d;
    const ft_image *im;
    ft_face *f;
    int n;
    ft_status st;
} job;

static void *run_job(void *arg)
{
    job *j = arg;
    ft_detect_opts o = plain_opts();
    o.min_neighbors = 1;
    j->st = ft_detect(j->d, j->im, &o, &j->f, &j->n);
    return NULL;
}

static void test_threads_share_detector(void **state)
{
    ft_detector *d = load_str(haar_stump_xml);
    ft_image *im = square_image(120, 90, 50, 40, 12);
    job jobs[4];
    pthread_t th[4];
    int i;
    (void)state;
    for (i = 0; i < 4; i++) {
        jobs[i].d = d;
        jobs[i].im = im;
        jobs[i].f = NULL;
        assert_int_equal(pthread_create(&th[i], NULL, run_job, &jobs[i]), 0);
    }
    for (i = 0; i < 4; i++)
        pthread_join(th[i], NULL);
    for (i = 0; i < 4; i++) {
        assert_int_equal(jobs[i].st, FT_OK);
        assert_true(jobs[i].n > 0);
        same_faces(jobs[0].f, jobs[0].n, jobs[i].f, jobs[i].n);
    }
    for (i = 0; i < 4; i++)
        ft_faces_free(jobs[i].f);
    ft_image_destroy(im);
    ft_detector_destroy(d);
}

static void test_rgb_equals_gray(void **state)
{
    /* gray conversion of R = G = B is the identity */
    ft_detector *d = load_str(haar_stump_xml);
    ft_image *g = square_image(60, 50, 25, 25, 9), *rgb = NULL;
    ft_detect_opts o = plain_opts();
    ft_face *f1 = NULL, *f2 = NULL;
    int n1 = 0, n2 = 0;
    (void)state;
    assert_int_equal(ft_image_convert(g, 3, &rgb), FT_OK);
    assert_int_equal(ft_detect(d, g, &o, &f1, &n1), FT_OK);
    assert_int_equal(ft_detect(d, rgb, &o, &f2, &n2), FT_OK);
    assert_true(n1 > 0);
    same_faces(f1, n1, f2, n2);
    ft_faces_free(f1);
    ft_faces_free(f2);
    ft_image_destroy(g);
    ft_image_destroy(rgb);
    ft_detector_destroy(d);
}

/* Standard deviation of g over [x0,x1) x [y0,y1) (row stride w). */
static double region_std(const uint8_t *g, int w, int x0, int y0, int x1, int y1)
{
    double s = 0, s2 = 0, n = 0;
    int x, y;
    for (y = y0; y < y1; y++)
        for (x = x0; x < x1; x++) {
            s += g[y * w + x];
            s2 += (double)g[y * w + x] * g[y * w + x];
            n++;
        }
    return sqrt(s2 / n - (s / n) * (s / n));
}

/* ft__clahe: each half of an image (a dark texture, a bright one) is
 * stretched by its own tiles' maps, by no more than the clip limit allows
 * (a map's slope is at most about clip: 3 here), and a flat image stays
 * flat. */
static void test_clahe(void **state)
{
    enum { W = 128, H = 96 };
    static uint8_t g[W * H], out[W * H];
    int x, y;
    double dark_in, dark_out, bright_in, bright_out;
    uint32_t r = 7;
    (void)state;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            r = r * 1664525u + 1013904223u;
            /* left: 8..23 in a checker texture; right: 180..250 */
            g[y * W + x] = (uint8_t)(x < W / 2 ? 8 + ((x / 4 + y / 4) % 2) * 12 + (r >> 30)
                                               : 180 + ((x / 4 + y / 4) % 2) * 60 + (r >> 29));
        }
    assert_int_equal(ft__clahe(g, W, H, 8, 3.f, out), FT_OK);
    dark_in = region_std(g, W, 8, 8, W / 2 - 8, H - 8);
    dark_out = region_std(out, W, 8, 8, W / 2 - 8, H - 8);
    bright_in = region_std(g, W, W / 2 + 8, 8, W - 8, H - 8);
    bright_out = region_std(out, W, W / 2 + 8, 8, W - 8, H - 8);
    print_message("dark half std %.1f -> %.1f, bright half %.1f -> %.1f\n", dark_in,
                  dark_out, bright_in, bright_out);
    assert_true(dark_out > 1.5 * dark_in && dark_out < 3.2 * dark_in);
    assert_true(bright_out > 0.8 * bright_in && bright_out < 3.2 * bright_in);
    memset(g, 77, sizeof g);
    assert_int_equal(ft__clahe(g, W, H, 8, 3.f, out), FT_OK);
    assert_true(region_std(out, W, 0, 0, W, H) < 1e-9);
    assert_int_equal(ft__clahe(g, W, H, 0, 3.f, out), FT_ERR_INVALID_ARG);
    assert_int_equal(ft__clahe(g, 3, 2, 8, 3.f, out), FT_OK); /* more tiles than pixels */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lbp_exact_windows),
        cmocka_unit_test(test_haar_stump_finds_square),
        cmocka_unit_test(test_haar_tree_equals_stump),
        cmocka_unit_test(test_tilted_integral),
        cmocka_unit_test(test_tilted_cascade_finds_the_dot),
        cmocka_unit_test(test_group_rects),
        cmocka_unit_test(test_small_image_zero_faces),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_truncated_prefixes),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_threads_share_detector),
        cmocka_unit_test(test_rgb_equals_gray),
        cmocka_unit_test(test_clahe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
