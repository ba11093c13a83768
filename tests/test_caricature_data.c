/* Caricature on real faces (../shared/faces300w/val, research-only data read
 * in place) with the shipped shape model: the landmarks fitted AGAIN by the
 * ASM on the caricatured photo move away from the model's mean linearly in
 * k (R^2 >= 0.98 over k in 1..2), and so do the caricatured point positions
 * themselves. Skips when the data or the model is absent. */
#define _DEFAULT_SOURCE
#include <dirent.h>

#include "ft_test.h"

#include "facetoon/caricature.h"

#define NFACES 24
#define NK 5

static const ft_shape_model *g_model;
static char g_names[NFACES][512];
static int g_n;

static int cmp_str(const void *a, const void *b)
{
    return strcmp((const char *)a, (const char *)b);
}

static double r_squared(const double *x, const double *y, int n)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0, num, den;
    int i;
    for (i = 0; i < n; i++) {
        sx += x[i];
        sy += y[i];
        sxx += x[i] * x[i];
        sxy += x[i] * y[i];
        syy += y[i] * y[i];
    }
    num = (n * sxy - sx * sy) * (n * sxy - sx * sy);
    den = (n * sxx - sx * sx) * (n * syy - sy * sy);
    return den > 0 ? num / den : 0.0;
}

/* Smallest signed area of the image of a pixel cell (the quad of its four
 * corners' sources, by its diagonals) inside the map's ROI: > 0 means no
 * fold. (A one-sided difference stencil can go negative across the kink
 * between two strongly different triangles of a piecewise affine map that
 * is nevertheless injective.) */
static double min_jacobian(const ft_map *m)
{
    double mn = 1e30;
    int x, y;
    for (y = m->roi_y0; y + 1 < m->roi_y1; y++)
        for (x = m->roi_x0; x + 1 < m->roi_x1; x++) {
            const float *p = m->xy + ((size_t)y * m->width + x) * 2;
            const float *px = p + 2, *py = p + 2 * (size_t)m->width, *pxy = py + 2;
            double j = 0.5 * ((pxy[0] - p[0]) * (py[1] - px[1]) -
                              (pxy[1] - p[1]) * (py[0] - px[0]));
            mn = j < mn ? j : mn;
        }
    return mn;
}

/* Mean distance of the points from the mean shape, in units of the
 * inter-ocular distance of the face. */
static double dist_from_mean(const ft_landmarks *p, const ft_landmarks *mean,
                             double io)
{
    double d = 0;
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++)
        d += hypot(p->pt[i].x - mean->pt[i].x, p->pt[i].y - mean->pt[i].y);
    return d / FT_NLANDMARKS / io;
}

static void test_linear_in_k(void **state)
{
    double ks[NK] = {1.0, 1.25, 1.5, 1.75, 2.0};
    double fit_sum[NK] = {0}, pts_sum[NK] = {0}, r2_fit, r2_pts, slope_fit;
    double per_face_r2[NFACES];
    int f, j, used = 0, good = 0;
    (void)state;
    for (f = 0; f < g_n; f++) {
        char path[600];
        ft_image *img = NULL, *out = NULL;
        ft_landmarks gt, mean;
        ft_map *map = NULL;
        double io, dfit[NK];
        snprintf(path, sizeof path, "%s.pts", g_names[f]);
        assert_int_equal(ft_landmarks_load(path, 0, &gt, NULL), FT_OK);
        snprintf(path, sizeof path, "%s.jpg", g_names[f]);
        assert_int_equal(ft_image_load(path, NULL, &img), FT_OK);
        assert_int_equal(ft_image_create(img->width, img->height, img->channels, &out),
                         FT_OK);
        assert_int_equal(ft_map_create(img->width, img->height, &map), FT_OK);
        ft_shape_align_mean(g_model, &gt, &mean);
        io = hypot(gt.pt[36].x - gt.pt[45].x, gt.pt[36].y - gt.pt[45].y);
        for (j = 0; j < NK; j++) {
            ft_caricature_opts o;
            ft_landmarks moved, fitted;
            ft_fit_opts fo;
            ft_caricature_opts_init(&o);
            o.exaggerate = (float)ks[j];
            assert_int_equal(ft_caricature_build(&gt, &mean, &o, map, &moved), FT_OK);
            assert_int_equal(ft_remap(img, map, NULL, out), FT_OK);
            assert_true(min_jacobian(map) > 0.0);
            /* fit again on the caricature, starting from the photo's points
             * (neutral: the start does not know k) */
            ft_fit_opts_init(&fo);
            assert_int_equal(ft_shape_fit_from(g_model, out, &gt, &fo, &fitted), FT_OK);
            dfit[j] = dist_from_mean(&fitted, &mean, io);
            fit_sum[j] += dfit[j];
            pts_sum[j] += dist_from_mean(&moved, &mean, io);
        }
        per_face_r2[used] = r_squared(ks, dfit, NK);
        good += per_face_r2[used] >= 0.9;
        used++;
        ft_map_destroy(map);
        ft_image_destroy(img);
        ft_image_destroy(out);
    }
    assert_true(used >= 4);
    for (j = 0; j < NK; j++) {
        fit_sum[j] /= used;
        pts_sum[j] /= used;
    }
    r2_fit = r_squared(ks, fit_sum, NK);
    r2_pts = r_squared(ks, pts_sum, NK);
    slope_fit = (fit_sum[NK - 1] - fit_sum[0]) / (ks[NK - 1] - ks[0]);
    printf("faces %d; mean distance from the mean face / inter-ocular:\n", used);
    for (j = 0; j < NK; j++)
        printf("  k %.2f  refitted %.4f  caricatured points %.4f\n", ks[j], fit_sum[j],
               pts_sum[j]);
    printf("R^2 refitted %.4f (faces with R^2 >= 0.9: %d/%d), points %.4f; "
           "refitted slope %.4f per unit k\n", r2_fit, good, used, r2_pts, slope_fit);
    assert_true(r2_pts >= 0.98);
    assert_true(r2_fit >= 0.98);
    assert_true(slope_fit > 0.0); /* it does move away from the mean */
}

int main(void)
{
    const char *dir = FT_SHARED_DIR "/faces300w/val";
    ft_shape_model *m = NULL;
    char all[2048][512];
    int n = 0, i, step, rc;
    DIR *d;
    struct dirent *e;
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_in_k),
    };
    FT_TEST_REQUIRE_PATH(dir);
    if (!ft_shape_default_model_path()) {
        printf("SKIP: no shape model\n");
        return FT_TEST_SKIP;
    }
    if (ft_shape_model_load(NULL, &m) != FT_OK) {
        printf("FAIL: the shape model does not load\n");
        return 1;
    }
    d = opendir(dir);
    if (!d)
        return FT_TEST_SKIP;
    while ((e = readdir(d)) != NULL && n < 2048) {
        size_t len = strlen(e->d_name);
        if (len > 4 && strcmp(e->d_name + len - 4, ".pts") == 0) {
            snprintf(all[n], sizeof all[n], "%s/%.*s", dir, (int)(len - 4), e->d_name);
            n++;
        }
    }
    closedir(d);
    if (n == 0) {
        printf("SKIP: no .pts in %s\n", dir);
        ft_shape_model_destroy(m);
        return FT_TEST_SKIP;
    }
    qsort(all, (size_t)n, sizeof all[0], cmp_str);
    step = n / NFACES > 0 ? n / NFACES : 1;
    for (i = 0; i < n && g_n < NFACES; i += step)
        memcpy(g_names[g_n++], all[i], sizeof all[i]);
    g_model = m;
    rc = cmocka_run_group_tests(tests, NULL, NULL);
    ft_shape_model_destroy(m);
    return rc;
}
