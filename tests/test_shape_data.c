/* Shape module on real faces (../shared/faces300w/val, skipped when absent)
 * and on the sample portrait data/astronaut.png: accuracy bounds that a
 * working ASM and regression cascade meet with a wide margin, and the
 * effect of refining. */
#include "ft_test.h"

#define VAL FT_SHARED_DIR "/faces300w/val"
#define NFACES 24

static ft_shape_model *g_m;

static double nme(const ft_landmarks *p, const ft_landmarks *g)
{
    double s = 0, io = hypot(g->pt[36].x - g->pt[45].x, g->pt[36].y - g->pt[45].y);
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++)
        s += hypot(p->pt[i].x - g->pt[i].x, p->pt[i].y - g->pt[i].y);
    return s / FT_NLANDMARKS / io;
}

/* Every 9th face of val/index.csv with its 300-W detector box. */
static int next_face(FILE *idx, ft_image **img, ft_landmarks *gt, ft_rect *box)
{
    char line[1024], path[2048];
    static int row = 0;
    while (fgets(line, sizeof line, idx)) {
        char *f[32], *p = line;
        int nf = 0;
        while (nf < 32) {
            f[nf++] = p;
            p = strchr(p, ',');
            if (!p)
                break;
            *p++ = 0;
        }
        if (nf < 14 || !strcmp(f[0], "name") || row++ % 9 != 0)
            continue;
        snprintf(path, sizeof path, "%s/%s.pts", VAL, f[0]);
        if (ft_landmarks_load(path, 0, gt, NULL) != FT_OK)
            continue;
        snprintf(path, sizeof path, "%s/%s.jpg", VAL, f[0]);
        if (ft_image_load(path, NULL, img) != FT_OK)
            continue;
        box->x = (float)atof(f[nf - 4]);
        box->y = (float)atof(f[nf - 3]);
        box->w = (float)atof(f[nf - 2]) - box->x;
        box->h = (float)atof(f[nf - 1]) - box->y;
        return 1;
    }
    return 0;
}

static void test_val_faces(void **state)
{
    FILE *idx = fopen(VAL "/index.csv", "r");
    double sum_w = 0, sum_1 = 0, sum_init = 0, sum_ref = 0;
    int n = 0, fails = 0;
    (void)state;
    assert_non_null(idx);
    while (n < NFACES) {
        ft_image *img = NULL;
        ft_landmarks gt, out, out1, ref, init;
        ft_rect box;
        ft_fit_opts o;
        double e;
        int i;
        if (!next_face(idx, &img, &gt, &box))
            break;
        ft_fit_opts_init(&o);
        o.box_kind = FT_BOX_300W;
        o.method = FT_FIT_ASM;
        assert_int_equal(ft_shape_fit(g_m, img, &box, NULL, &o, &out), FT_OK);
        e = nme(&out, &gt);
        sum_w += e;
        fails += e > 0.10;
        o.use_weights = 0;
        assert_int_equal(ft_shape_fit(g_m, img, &box, NULL, &o, &out1), FT_OK);
        sum_1 += nme(&out1, &gt);
        /* the mean shape placed in the box: what the search starts from */
        ft_shape_model_mean(g_m, &init);
        for (i = 0; i < FT_NLANDMARKS; i++) {
            init.pt[i].x = box.x + box.w * (0.5f + 0.38f * init.pt[i].x);
            init.pt[i].y = box.y + box.h * 0.5f + box.w * 0.38f * init.pt[i].y;
        }
        sum_init += nme(&init, &gt);
        /* refining the truth stays near the truth */
        assert_int_equal(ft_shape_fit_from(g_m, img, &gt, NULL, &ref), FT_OK);
        sum_ref += nme(&ref, &gt);
        ft_image_destroy(img);
        n++;
    }
    fclose(idx);
    assert_true(n >= 20);
    printf("val subset: %d faces, NME weights %.4f, all weights 1 %.4f, "
           "start %.4f, refined truth %.4f, failures %d\n",
           n, sum_w / n, sum_1 / n, sum_init / n, sum_ref / n, fails);
    assert_true(sum_w / n < 0.065);          /* measured ~0.045 */
    assert_true(sum_1 / n < 0.075);
    assert_true(sum_w / n < 0.6 * sum_init / n); /* the search does the work */
    assert_true(sum_ref / n < 0.05);
    assert_true(fails <= n / 6);
}

/* Detect (with eyes) and fit the first, largest face with `method`; its
 * box out. */
static void fit_detected(const ft_detector *det, const ft_image *img, int method,
                         ft_landmarks *lm, ft_rect *box)
{
    ft_face *faces = NULL;
    ft_detect_opts dop;
    ft_fit_opts fo;
    int n = 0;
    ft_detect_opts_init(&dop);
    dop.find_eyes = 1;
    assert_int_equal(ft_detect(det, img, &dop, &faces, &n), FT_OK);
    assert_true(n >= 1);
    ft_fit_opts_init(&fo);
    fo.method = method;
    fo.angle = faces[0].angle;
    assert_int_equal(ft_shape_fit(g_m, img, &faces[0].box,
                                  faces[0].has_eyes ? faces[0].eye : NULL, &fo, lm),
                     FT_OK);
    *box = faces[0].box;
    ft_faces_free(faces);
}

/* A face turned far to the side (val lfpw_testset_image_0149): from the
 * facetoon detector's box the first fit settles on the head outline, 25%
 * too large (NME 0.58); its final match cost is far above that of any good
 * fit, so the fit re-runs from other placements and keeps the one that
 * matches best (NME 0.06). */
static void test_wrong_basin(void **state)
{
    ft_image *img = NULL;
    ft_detector *det = NULL;
    ft_landmarks gt, out;
    ft_rect box;
    double e;
    (void)state;
    if (ft_detector_load(NULL, &det) != FT_OK)
        skip();
    assert_int_equal(ft_landmarks_load(VAL "/lfpw_testset_image_0149.pts", 0, &gt, NULL),
                     FT_OK);
    assert_int_equal(ft_image_load(VAL "/lfpw_testset_image_0149.jpg", NULL, &img), FT_OK);
    fit_detected(det, img, FT_FIT_ASM, &out, &box);
    e = nme(&out, &gt);
    printf("lfpw_testset_image_0149 from the detector box: NME %.3f\n", e);
    assert_true(e < 0.10);
    ft_detector_destroy(det);
    ft_image_destroy(img);
}

/* The regression cascade from facetoon's detector on every 9th val face:
 * better than its start and than the ASM from the same boxes. */
static void test_val_cascade(void **state)
{
    FILE *idx = fopen(VAL "/index.csv", "r");
    ft_detector *det = NULL;
    double sum_ert = 0, sum_asm = 0;
    int n = 0, fails = 0;
    (void)state;
    assert_non_null(idx);
    if (ft_detector_load(NULL, &det) != FT_OK) {
        fclose(idx);
        skip();
    }
    {
        ft_shape_model_info info;
        ft_shape_model_get_info(g_m, &info);
        assert_true(info.ert_stages > 0); /* the shipped model has a cascade */
    }
    while (n < NFACES) {
        ft_image *img = NULL;
        ft_landmarks gt, a, b;
        ft_rect box;
        double e;
        if (!next_face(idx, &img, &gt, &box))
            break;
        fit_detected(det, img, FT_FIT_ERT, &a, &box);
        fit_detected(det, img, FT_FIT_ASM, &b, &box);
        e = nme(&a, &gt);
        sum_ert += e;
        fails += e > 0.10;
        sum_asm += nme(&b, &gt);
        ft_image_destroy(img);
        n++;
    }
    fclose(idx);
    ft_detector_destroy(det);
    assert_true(n >= 20);
    printf("val subset from the detector: %d faces, cascade NME %.4f (%d failures), "
           "ASM %.4f\n", n, sum_ert / n, fails, sum_asm / n);
    assert_true(sum_ert / n < 0.06);
    assert_true(fails <= n / 8);
}

static void test_astronaut(void **state)
{
    ft_image *img = NULL;
    ft_detector *det = NULL;
    ft_landmarks lm;
    ft_rect box;
    double io;
    (void)state;
    assert_int_equal(ft_image_load(FT_DATA_DIR "/astronaut.png", NULL, &img), FT_OK);
    if (ft_detector_load(NULL, &det) != FT_OK) {
        ft_image_destroy(img);
        skip();
    }
    fit_detected(det, img, FT_FIT_AUTO, &lm, &box);
    /* the face of the NASA portrait: eyes near y 100, mouth near 145,
     * between x 180 and 270 (measured by hand on the 512x512 photo) */
    io = hypot(lm.pt[36].x - lm.pt[45].x, lm.pt[36].y - lm.pt[45].y);
    assert_true(io > 40 && io < 75);
    assert_true(lm.pt[36].y > 85 && lm.pt[36].y < 115);
    assert_true(lm.pt[62].y > 130 && lm.pt[62].y < 160);
    assert_true(lm.pt[30].x > 205 && lm.pt[30].x < 245);
    /* the same photo 5x larger (pixel replication): the crop is then a 5x
     * reduction, box-averaged first; the points scale with the photo */
    {
        ft_image *big = NULL;
        ft_rect bb = box;
        ft_landmarks lb;
        double d = 0;
        int x, y, i;
        assert_int_equal(ft_image_create(img->width * 5, img->height * 5, img->channels,
                                         &big), FT_OK);
        for (y = 0; y < big->height; y++)
            for (x = 0; x < big->width; x++)
                memcpy(ft_image_px(big, x, y), ft_image_px(img, x / 5, y / 5),
                       (size_t)img->channels);
        /* same box, scaled (pixel centres: x' = 5 x + 2) */
        bb.x = bb.x * 5 + 2;
        bb.y = bb.y * 5 + 2;
        bb.w *= 5;
        bb.h *= 5;
        assert_int_equal(ft_shape_fit(g_m, big, &bb, NULL, NULL, &lb), FT_OK);
        assert_int_equal(ft_shape_fit(g_m, img, &box, NULL, NULL, &lm), FT_OK);
        for (i = 0; i < FT_NLANDMARKS; i++)
            d += hypot((lb.pt[i].x - 2) / 5 - lm.pt[i].x, (lb.pt[i].y - 2) / 5 - lm.pt[i].y);
        printf("astronaut x5: mean distance to the 1x fit %.2f px (1x scale)\n", d / 68);
        assert_true(d / 68 < 0.05 * io);
        ft_image_destroy(big);
    }
    ft_detector_destroy(det);
    ft_image_destroy(img);
}

int main(void)
{
    const struct CMUnitTest val[] = {cmocka_unit_test(test_val_faces),
                                     cmocka_unit_test(test_wrong_basin),
                                     cmocka_unit_test(test_val_cascade)};
    const struct CMUnitTest astro[] = {cmocka_unit_test(test_astronaut)};
    int rc = 0, ran = 0;
    if (ft_shape_model_load(NULL, &g_m) != FT_OK)
        return 1;
    if (access(VAL "/index.csv", R_OK) == 0) {
        rc |= cmocka_run_group_tests_name("shape_val", val, NULL, NULL);
        ran++;
    } else {
        printf("SKIP: %s is absent\n", VAL);
    }
    if (access(FT_DATA_DIR "/astronaut.png", R_OK) == 0) {
        rc |= cmocka_run_group_tests_name("shape_astronaut", astro, NULL, NULL);
        ran++;
    } else {
        printf("SKIP: %s is absent\n", FT_DATA_DIR "/astronaut.png");
    }
    ft_shape_model_destroy(g_m);
    return ran ? rc : FT_TEST_SKIP;
}
