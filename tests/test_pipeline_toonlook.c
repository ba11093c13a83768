/* The cartoon look through the pipeline on the sample portrait: the toon
 * style is flat and clean by toon_stats.py's measure where the photo is
 * not, a blink draws a lash curve (no white of the eye left), a smile
 * changes only pixels near the face, and frames are reproducible. */
#include "ft_test.h"
#include "../bench/toon_look_stats.h"

#include "facetoon/pipeline.h"

#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

static ft_image *g_sample; /* RGB sample, NULL when absent */
static ft_pipeline *g_pl;

static int setup(void **state)
{
    ft_image *im = NULL;
    ft_pipeline_opts po;
    (void)state;
    if (access(ASTRONAUT, R_OK) == 0 && ft_image_load(ASTRONAUT, NULL, &im) == FT_OK &&
        ft_image_convert(im, 3, &g_sample) != FT_OK)
        g_sample = NULL;
    ft_image_destroy(im);
    ft_pipeline_opts_init(&po);
    po.size = 1024; /* the eyes large enough to count their white */
    if (g_sample && ft_pipeline_create(g_sample, &po, &g_pl) != FT_OK)
        g_pl = NULL;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    ft_pipeline_destroy(g_pl);
    ft_image_destroy(g_sample);
    return 0;
}

#define NEED_SAMPLE()                                                              \
    do {                                                                           \
        if (!g_pl) {                                                               \
            printf("SKIP: %s is absent or has no face (run scripts/setup.sh)\n",   \
                   ASTRONAUT);                                                     \
            skip();                                                                \
        }                                                                          \
    } while (0)

static void measure(const ft_image *im, const ft_landmarks *lm, ft_look_stats *s)
{
    uint8_t *buf = malloc((size_t)im->width * im->height * 3);
    float px[FT_NLANDMARKS], py[FT_NLANDMARKS];
    int i, y;
    assert_non_null(buf);
    for (y = 0; y < im->height; y++)
        memcpy(buf + (size_t)y * im->width * 3, ft_image_px(im, 0, y), (size_t)im->width * 3);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        px[i] = lm->pt[i].x;
        py[i] = lm->pt[i].y;
    }
    assert_int_equal(ft_look_measure(buf, im->width, im->height, px, py, s), 0);
    free(buf);
}

static void test_flat_clean(void **state)
{
    ft_image *toon = NULL, *photo = NULL;
    ft_landmarks lm;
    ft_look_stats st, sp;
    (void)state;
    NEED_SAMPLE();
    assert_int_equal(ft_pipeline_set_style(g_pl, "toon"), FT_OK);
    assert_int_equal(ft_pipeline_render(g_pl, NULL, &toon, &lm), FT_OK);
    assert_int_equal(ft_pipeline_set_style(g_pl, "photo"), FT_OK);
    assert_int_equal(ft_pipeline_render(g_pl, NULL, &photo, NULL), FT_OK);
    measure(toon, &lm, &st);
    measure(photo, &lm, &sp);
    printf("astronaut: photo speckle %.0f flat %.2f colours %ld; toon %.0f %.2f %ld\n",
           sp.speckle, sp.flat, sp.colours, st.speckle, st.flat, st.colours);
    assert_true(st.flat >= 0.6 && st.flat > sp.flat + 0.3);
    assert_true(st.colours <= 1000 && st.colours * 5 < sp.colours);
    assert_true(st.speckle <= 60);
    ft_image_destroy(toon);
    ft_image_destroy(photo);
    assert_int_equal(ft_pipeline_set_style(g_pl, "toon"), FT_OK);
}

static int is_white(const uint8_t *p)
{
    return p[0] > 235 && p[1] > 235 && p[2] > 225;
}

static int is_ink(const uint8_t *p)
{
    return p[0] + p[1] + p[2] < 3 * 50;
}

/* Counts in the box of eye e (corners +- a third of the eye width). */
static void eye_counts(const ft_image *im, const ft_landmarks *lm, int e, int *white, int *ink)
{
    const ft_point *p = lm->pt + 36 + 6 * e;
    float w = p[3].x - p[0].x;
    int x, y, x0 = (int)(p[0].x - w / 6), x1 = (int)(p[3].x + w / 6);
    int y0 = (int)((p[1].y + p[2].y) / 2 - w / 3), y1 = (int)((p[4].y + p[5].y) / 2 + w / 3);
    *white = *ink = 0;
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++) {
            *white += is_white(ft_image_px(im, x, y));
            *ink += is_ink(ft_image_px(im, x, y));
        }
}

static void test_blink_smile_stable(void **state)
{
    ft_image *open_im = NULL, *blink = NULL, *blink2 = NULL, *smile = NULL;
    ft_landmarks lo, lb, ls;
    ft_rig_params p;
    int e, w_open, w_shut, ink_open, ink_shut, x, y, far = 0;
    float minx = 1e9f, maxx = -1e9f, miny = 1e9f, maxy = -1e9f;
    (void)state;
    NEED_SAMPLE();
    ft_rig_params_neutral(&p);
    assert_int_equal(ft_pipeline_render(g_pl, &p, &open_im, &lo), FT_OK);
    p.eye_open[0] = p.eye_open[1] = 0.0f;
    assert_int_equal(ft_pipeline_render(g_pl, &p, &blink, &lb), FT_OK);
    assert_int_equal(ft_pipeline_render(g_pl, &p, &blink2, NULL), FT_OK);
    /* the same frame twice (through the frame cache) is identical */
    assert_int_equal(ft_test_diff_pixels(blink, blink2), 0);
    for (e = 0; e < 2; e++) {
        eye_counts(open_im, &lo, e, &w_open, &ink_open);
        eye_counts(blink, &lo, e, &w_shut, &ink_shut);
        /* open: the white of the eye; closed: none of it, but a lash curve */
        printf("eye %d: open white %d ink %d; closed white %d ink %d\n", e, w_open, ink_open, w_shut, ink_shut);
        assert_true(w_open > 3);
        assert_int_equal(w_shut, 0);
        assert_true(ink_shut > 5);
    }
    /* a smile changes only pixels near the face */
    ft_rig_params_neutral(&p);
    p.corner_lift = 0.6f;
    assert_int_equal(ft_pipeline_render(g_pl, &p, &smile, &ls), FT_OK);
    assert_true(ft_test_diff_pixels(open_im, smile) > 50);
    for (e = 0; e < FT_NLANDMARKS; e++) {
        minx = lo.pt[e].x < minx ? lo.pt[e].x : minx;
        maxx = lo.pt[e].x > maxx ? lo.pt[e].x : maxx;
        miny = lo.pt[e].y < miny ? lo.pt[e].y : miny;
        maxy = lo.pt[e].y > maxy ? lo.pt[e].y : maxy;
    }
    for (y = 0; y < open_im->height; y++)
        for (x = 0; x < open_im->width; x++)
            if ((x < minx - 96 || x > maxx + 96 || y < miny - 96 || y > maxy + 96) &&
                memcmp(ft_image_px(open_im, x, y), ft_image_px(smile, x, y), 3) != 0)
                far++;
    assert_int_equal(far, 0);
    ft_image_destroy(open_im);
    ft_image_destroy(blink);
    ft_image_destroy(blink2);
    ft_image_destroy(smile);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flat_clean),
        cmocka_unit_test(test_blink_smile_stable),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
