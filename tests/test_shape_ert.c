/* The regression cascade: training on a small synthetic face set made in
 * code (deterministic for a seed, better than its start), the model file's
 * cascade section (round trip, corrupt and truncated sections), the method
 * option and ft_shape_track. No ../shared data. */
#include <sys/stat.h>

#include "ft_test.h"
#include "ft_test_face.h"
#include "ft_test_model.h"
#include "shape/ert_internal.h"
#include "shape/fit_face.h"
#include "shape/ert_comp.h"
#include "shape/le.h"

#define NFACES 16
#define SIDE 160

static char g_dir[512];
static ft_landmarks g_gt[NFACES];
static ft_shape_model *g_m;   /* ASM + cascade, seed 7 */
static uint8_t *g_buf;        /* its encoding (version 7, an empty
                                 component section) */
static size_t g_len;
static uint8_t *g_cbuf;       /* g_m with luma-only component cascades
                                 (version 7) */
static size_t g_clen;

/* A face drawn on its points: light face disc on a mid background, dark
 * blobs on the landmarks (bigger on eyes and mouth). Grey (rgb 0): the
 * disc 180, the background 80. In colour (rgb 1) the lips differ from the
 * skin in chroma alone: skin (200, 170, 150) and lips (230, 150, 175) have
 * the same luma (176.7 and 176.8), R - G 30 against 80. */
static ft_image *draw_face_ex(const ft_landmarks *lm, int rgb)
{
    static const uint8_t skin[3] = {200, 170, 150}, lips[3] = {230, 150, 175};
    ft_image *im = NULL;
    int x, y, i, c, nc = rgb ? 3 : 1;
    float cx = 0, cy = 0;
    if (ft_image_create(SIDE, SIDE, nc, &im) != FT_OK)
        return NULL;
    for (i = 0; i < 68; i++) {
        cx += lm->pt[i].x / 68;
        cy += lm->pt[i].y / 68;
    }
    for (y = 0; y < SIDE; y++)
        for (x = 0; x < SIDE; x++) {
            float dx = (x - cx) / (lm->pt[16].x - lm->pt[0].x) * 2;
            float dy = (y - cy) / (lm->pt[8].y - lm->pt[19].y) * 2;
            int in = dx * dx + dy * dy < 1.1f, bi = 0;
            float best = 1e9f;
            uint8_t *p = ft_image_px(im, x, y);
            for (i = 0; i < 68; i++) {
                float ex = x - lm->pt[i].x, ey = y - lm->pt[i].y;
                float d = ex * ex + ey * ey;
                if (d < best) {
                    best = d;
                    bi = i;
                }
            }
            for (c = 0; c < nc; c++)
                p[c] = in ? (rgb ? skin[c] : 180) : 80;
            if (rgb && bi >= 48 && best < 9.0f) {
                for (c = 0; c < 3; c++)
                    p[c] = lips[c];
            } else if (best < ((bi >= 36 && bi < 48) || bi >= 48 ? 9.0f : 4.0f)) {
                for (c = 0; c < nc; c++)
                    p[c] = (uint8_t)(30 + 3 * (bi % 7));
            }
        }
    return im;
}

static ft_image *draw_face(const ft_landmarks *lm)
{
    return draw_face_ex(lm, 0);
}

static float rnd(uint32_t *rs)
{
    *rs = *rs * 1103515245u + 12345u;
    return (float)((*rs >> 8) & 0xffff) / 65536.0f;
}

static void train_opts(unsigned seed, int cascade, ft_shape_train_opts *po)
{
    ft_shape_train_opts o;
    ft_shape_train_opts_init(&o);
    o.use_detector = 0;
    o.n_levels = 2;
    o.cascade = cascade;
    o.seed = seed;
    o.ert_stages = 4;
    o.ert_trees = 25;
    o.ert_depth = 3;
    o.ert_oversample = 4;
    o.ert_restart = 1u << 2; /* the mean again in the found pose at stage 2 */
    o.threads = 2;
    o.components = 0; /* test_components trains them */
    o.pts_origin = 0; /* draw_face's points: the top-left pixel centre at 0 */
    *po = o;
}

static ft_status train(unsigned seed, int cascade, ft_shape_model **m)
{
    ft_shape_train_opts o;
    train_opts(seed, cascade, &o);
    return ft_shape_train(g_dir, &o, m);
}

/* The training folder's faces and the 2-thread model g_m (g_buf). */
static int setup_cascade(void **state)
{
    uint32_t rs = 12345;
    int f, i;
    (void)state;
    mkdir(FT_TMP_DIR, 0777);
    mkdir(g_dir, 0777);
    for (f = 0; f < NFACES; f++) {
        ft_test_face_params p;
        ft_image *im;
        char path[600], *text = NULL;
        FILE *fp;
        float c1 = rnd(&rs), c2 = rnd(&rs), c3 = rnd(&rs);
        ft_test_face_default(&p, 80 + 8 * (c1 - 0.5f), 78 + 8 * (c2 - 0.5f), 90 + 20 * c3);
        p.eye_h *= 0.6f + 0.8f * rnd(&rs);
        p.mouth_h *= 0.5f + 1.5f * rnd(&rs);
        p.mouth_w *= 0.8f + 0.4f * rnd(&rs);
        p.brow_y *= 0.9f + 0.2f * rnd(&rs);
        ft_test_face(&p, &g_gt[f]);
        for (i = 0; i < 68; i++) { /* a little roll */
            float a = 0.1f * (rnd(&rs) - 0.5f), x = g_gt[f].pt[i].x - 80,
                  y = g_gt[f].pt[i].y - 80;
            g_gt[f].pt[i].x = 80 + cosf(a) * x - sinf(a) * y;
            g_gt[f].pt[i].y = 80 + sinf(a) * x + cosf(a) * y;
        }
        im = draw_face(&g_gt[f]);
        if (!im)
            return -1;
        snprintf(path, sizeof path, "%s/f%02d.png", g_dir, f);
        if (ft_image_save_png(im, path) != FT_OK)
            return -1;
        ft_image_destroy(im);
        if (ft_landmarks_format_pts(&g_gt[f], &text) != FT_OK)
            return -1;
        snprintf(path, sizeof path, "%s/f%02d.pts", g_dir, f);
        fp = fopen(path, "w");
        if (!fp)
            return -1;
        fputs(text, fp);
        fclose(fp);
        free(text);
    }
    if (train(7, 1, &g_m) != FT_OK || !ft__model_ert(g_m))
        return -1;
    if (ft_shape_model_encode(g_m, &g_buf, &g_len) != FT_OK)
        return -1;
    return 0;
}

/* The faces, the 2-thread model g_m (g_buf), its components (g_cbuf). */
static int setup(void **state)
{
    if (setup_cascade(state) != 0)
        return -1;
    {
        ft_shape_model *mc = NULL;
        ft_shape_train_opts co;
        ft_shape_train_opts_init(&co);
        co.chroma = 0; /* luma-only components without second runs: a
                          version 7 file */
        co.second_pass = 0;
        if (ft_shape_train_components(g_dir, &co, g_m, &mc) != FT_OK)
            return -1;
        if (ft_shape_model_encode(mc, &g_cbuf, &g_clen) != FT_OK)
            return -1;
        ft_shape_model_destroy(mc);
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    ft_shape_model_destroy(g_m);
    free(g_buf);
    free(g_cbuf);
    g_m = NULL; /* the next group's setup may not make them all */
    g_buf = g_cbuf = NULL;
    return 0;
}

static void test_deterministic(void **state)
{
    ft_shape_model *a = NULL, *b = NULL;
    uint8_t *ba, *bb;
    size_t la, lb;
    (void)state;
    assert_int_equal(train(7, 1, &a), FT_OK);
    assert_int_equal(ft_shape_model_encode(a, &ba, &la), FT_OK);
    assert_int_equal(la, g_len);
    assert_memory_equal(ba, g_buf, la);    /* same seed: same bytes */
    assert_int_equal(train(8, 1, &b), FT_OK);
    assert_int_equal(ft_shape_model_encode(b, &bb, &lb), FT_OK);
    assert_true(lb != g_len || memcmp(bb, g_buf, lb) != 0); /* other seed */
    free(ba);
    free(bb);
    ft_shape_model_destroy(a);
    ft_shape_model_destroy(b);
}

/* The training's work on the threads (faces read and described, split
 * sums, nodes' sums, sides, leaves, residuals, basis, moves) adds in the
 * same order whatever the thread count: 1 and 3 threads give the 2-thread
 * bytes here (the split sums' parts could only move a split on a tie). */
static void test_deterministic_threads(void **state)
{
    static const int threads[] = {1, 3};
    size_t t;
    (void)state;
    for (t = 0; t < sizeof threads / sizeof threads[0]; t++) {
        ft_shape_train_opts o;
        ft_shape_model *a = NULL;
        uint8_t *ba;
        size_t la;
        train_opts(7, 1, &o);
        o.threads = threads[t];
        assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_OK);
        assert_int_equal(ft_shape_model_encode(a, &ba, &la), FT_OK);
        assert_int_equal(la, g_len);
        assert_memory_equal(ba, g_buf, la);
        free(ba);
        ft_shape_model_destroy(a);
    }
}

/* The feature sampling and the start shapes are wired: half of each
 * stage's points (the default ert_local) sit around landmark i mod 68
 * within the stage's radius (0.6 mean units on the first stage, shrinking
 * to 0.15 on the last); ert_local 0 and mean starts give other bytes; an
 * out-of-range percentage is refused; the face cascade's chroma points
 * (ert_chroma) come after its luma ones, laid out alike, and make the file
 * version 8. */
static void test_train_options(void **state)
{
    const ft__ert *e = ft__model_ert(g_m);
    ft_shape_model *a = NULL;
    ft_shape_train_opts o;
    uint8_t *ba;
    size_t la;
    int s, i, n_local = e->n_feat / 2, far_first = 0;
    (void)state;
    for (s = 0; s < e->n_stages; s++) {
        double lim = s == 0 ? 0.6 : s == e->n_stages - 1 ? 0.15 : 0.6;
        for (i = 0; i < n_local; i++) {
            double r = hypot(e->st[s].off[2 * i], e->st[s].off[2 * i + 1]);
            assert_int_equal(e->st[s].anchor[i], i % 68);
            assert_true(r <= lim + 1e-6);
        }
        /* the uniform rest reaches further than the last stage's disc */
        for (i = n_local; i < e->n_feat && s == e->n_stages - 1; i++)
            far_first += hypot(e->st[s].off[2 * i], e->st[s].off[2 * i + 1]) > 0.15;
    }
    assert_true(far_first > 0);
    ft_shape_train_opts_init(&o);
    assert_int_equal(o.ert_local, 50);
    assert_int_equal(o.ert_shape_starts, 1);
    o.use_detector = 0;
    o.n_levels = 2;
    o.seed = 7;
    o.ert_stages = 4;
    o.ert_trees = 25;
    o.ert_depth = 3;
    o.ert_oversample = 4;
    o.ert_restart = 1u << 2;
    o.ert_local = 0;
    o.ert_shape_starts = 0;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_OK);
    assert_int_equal(ft_shape_model_encode(a, &ba, &la), FT_OK);
    assert_true(la != g_len || memcmp(ba, g_buf, la) != 0);
    free(ba);
    ft_shape_model_destroy(a);
    a = NULL;
    o.ert_local = 101;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
    /* the points' origin is 0 or 1 (the cascade keeps it as one flag) */
    o.ert_local = 50;
    o.pts_origin = 2;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
    o.pts_origin = 1;
    /* chroma points of the face cascade: after its 400 luma ones, laid out
     * alike (the first half around the landmarks); a version 8 file; the
     * components' chroma switch is 0 or 1 */
    o.components = 0;
    o.ert_chroma = 20;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_OK);
    e = ft__model_ert(a);
    assert_int_equal(e->n_feat, 420);
    assert_int_equal(e->n_chroma, 20);
    for (i = 400; i < 410; i++)
        assert_int_equal(e->st[0].anchor[i], i - 400);
    assert_int_equal(ft_shape_model_encode(a, &ba, &la), FT_OK);
    assert_int_equal(ft_test_get_le32(ba + 4), 8);
    free(ba);
    ft_shape_model_destroy(a);
    a = NULL;
    o.ert_chroma = 1025;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "chroma"));
    o.ert_chroma = 0;
    o.chroma = 2;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
}

static double mean_err(const ft_landmarks *a, const ft_landmarks *g)
{
    double s = 0;
    int i;
    for (i = 0; i < 68; i++)
        s += hypot(a->pt[i].x - g->pt[i].x, a->pt[i].y - g->pt[i].y) / 68;
    return s;
}

static void test_fit_improves(void **state)
{
    double e_start = 0, e_fit = 0;
    int f, i;
    (void)state;
    for (f = 0; f < NFACES; f++) {
        char path[600];
        ft_image *im = NULL;
        ft_rect box = ft_landmarks_bbox(&g_gt[f]);
        ft_landmarks lm, st;
        /* a box off by a few pixels: the start is off too */
        box.x += (f & 1) ? 4 : -4;
        box.y += (f & 2) ? 3 : -3;
        double s[FT__SM_DIM];
        ft_fit_opts o;
        snprintf(path, sizeof path, "%s/f%02d.png", g_dir, f);
        assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
        ft_fit_opts_init(&o);
        o.box_kind = FT_BOX_300W;
        o.method = FT_FIT_ERT;
        assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &lm), FT_OK);
        ft__ert_box_start(g_m, &box, FT_BOX_300W, 0, s);
        for (i = 0; i < 68; i++) {
            st.pt[i].x = (float)s[2 * i];
            st.pt[i].y = (float)s[2 * i + 1];
        }
        e_start += mean_err(&st, &g_gt[f]) / NFACES;
        e_fit += mean_err(&lm, &g_gt[f]) / NFACES;
        ft_image_destroy(im);
    }
    print_message("start error %.2f px, cascade %.2f px\n", e_start, e_fit);
    assert_true(e_fit < 0.6 * e_start);
}

static void test_round_trip(void **state)
{
    ft_shape_model *m = NULL;
    ft_shape_model_info info;
    uint8_t *b2;
    size_t l2;
    (void)state;
    assert_int_equal(ft_shape_model_load_mem(g_buf, g_len, &m), FT_OK);
    assert_int_equal(ft_shape_model_encode(m, &b2, &l2), FT_OK);
    assert_int_equal(l2, g_len);
    assert_memory_equal(b2, g_buf, l2);
    ft_shape_model_get_info(m, &info);
    assert_int_equal(info.version, 7);
    assert_int_equal(info.ert_stages, 4);
    assert_int_equal(info.ert_trees, 25);
    assert_int_equal(info.ert_depth, 3);
    assert_int_equal(ft__model_ert(m)->st[1].flags, 0);
    assert_int_equal(ft__model_ert(m)->st[2].flags, FT__ERT_RESTART);
    free(b2);
    ft_shape_model_destroy(m);
}

/* The leaves (doc/model-format.md): version 7 holds int8 times a
 * multiplier per tree and coefficient, ceil(M / 127) for the largest
 * magnitude M, the largest rounded up in magnitude, so leaves so rounded
 * read back as they are; a trained model's leaves are so rounded already.
 * Versions 4 to 6 hold int16 and read every value exactly as written (the
 * fit of an older file is what it was). */
static void test_leaf_forms(void **state)
{
    /* one tree's coefficient 0 over its 8 leaves, and what version 7 makes
     * of it (multiplier ceil(12345 / 127) = 98) */
    static const int16_t in[8] = {12345, -7, 300, -12344, 49, -48, 0, 147};
    static const int16_t q7[8] = {12348, 0, 294, -12348, 98, 0, 0, 196};
    /* saturated: 32767 > 127 x 255, multiplier 255 */
    static const int16_t in2[8] = {32767, -32767, 255, 128, 127, -1, 5, 32000};
    static const int16_t q72[8] = {32385, -32385, 255, 255, 0, 0, 0, 31875};
    ft_shape_model *m = NULL, *m5 = NULL, *m7 = NULL;
    ft__ert *e;
    uint8_t *b5, *b7, *b7b;
    size_t l5, l7, l7b, P, nl;
    int j, s0, t;
    (void)state;
    /* a trained model: rounding changes nothing */
    assert_int_equal(ft_shape_model_load_mem(g_buf, g_len, &m), FT_OK);
    e = m->ert;
    P = (size_t)e->n_basis;
    nl = (size_t)1 << e->depth;
    for (s0 = 0; s0 < e->n_stages; s0++) {
        size_t n = (size_t)e->st[s0].n_trees * nl * P;
        int16_t *copy = malloc(n * sizeof *copy);
        assert_non_null(copy);
        memcpy(copy, e->st[s0].leaf, n * sizeof *copy);
        ft__ert_quantize(e);
        assert_memory_equal(copy, e->st[s0].leaf, n * sizeof *copy);
        free(copy);
    }
    /* two groups of stage 1's tree 3 set to other values */
    for (j = 0; j < 8 && j < (int)nl; j++) {
        e->st[1].leaf[(3 * nl + (size_t)j) * P] = in[j];
        e->st[1].leaf[(3 * nl + (size_t)j) * P + 1] = in2[j];
    }
    /* version 5 (int16): read exactly */
    assert_int_equal(ft__shape_model_encode_version(m, 5, &b5, &l5), FT_OK);
    assert_int_equal(ft_test_get_le32(b5 + 4), 5);
    assert_int_equal(ft_shape_model_load_mem(b5, l5, &m5), FT_OK);
    for (j = 0; j < 8 && j < (int)nl; j++) {
        assert_int_equal(m5->ert->st[1].leaf[(3 * nl + (size_t)j) * P], in[j]);
        assert_int_equal(m5->ert->st[1].leaf[(3 * nl + (size_t)j) * P + 1], in2[j]);
    }
    /* version 7: rounded, and again the same bytes */
    assert_int_equal(ft_shape_model_encode(m5, &b7, &l7), FT_OK);
    assert_int_equal(ft_test_get_le32(b7 + 4), 7);
    assert_true(l7 < l5);
    assert_int_equal(ft_shape_model_load_mem(b7, l7, &m7), FT_OK);
    for (j = 0; j < 8 && j < (int)nl; j++) {
        assert_int_equal(m7->ert->st[1].leaf[(3 * nl + (size_t)j) * P], q7[j]);
        assert_int_equal(m7->ert->st[1].leaf[(3 * nl + (size_t)j) * P + 1], q72[j]);
    }
    assert_int_equal(ft_shape_model_encode(m7, &b7b, &l7b), FT_OK);
    assert_int_equal(l7b, l7);
    assert_memory_equal(b7b, b7, l7);
    /* ... and what ft__ert_quantize makes of the int16 leaves */
    ft__ert_quantize(m5->ert);
    for (s0 = 0; s0 < e->n_stages; s0++)
        for (t = 0; t < e->st[s0].n_trees; t++)
            assert_memory_equal(m5->ert->st[s0].leaf + (size_t)t * nl * P,
                                m7->ert->st[s0].leaf + (size_t)t * nl * P,
                                nl * P * sizeof(int16_t));
    free(b5);
    free(b7);
    free(b7b);
    ft_shape_model_destroy(m);
    ft_shape_model_destroy(m5);
    ft_shape_model_destroy(m7);
}

/* Offset of the cascade section in g_buf. */
static size_t section_offset(void)
{
    ft__ert *e = g_m->ert;
    uint8_t *b;
    size_t l;
    g_m->ert = NULL;
    assert_int_equal(ft_shape_model_encode(g_m, &b, &l), FT_OK);
    g_m->ert = e;
    free(b);
    return l - 8; /* the XXH3 checksum */
}

/* buf (len bytes) with the u32 at off set to v (or cut bytes removed
 * there), resealed (version field at 4 included), loaded; why: the error */
static ft_status load_mutated_buf(const uint8_t *buf, size_t blen, size_t off, uint32_t v,
                                  size_t cut, char *why, size_t cap)
{
    uint8_t *b = malloc(blen);
    ft_shape_model *m = NULL;
    size_t len = blen - cut;
    ft_status st;
    assert_non_null(b);
    memcpy(b, buf, blen);
    if (cut)
        memmove(b + off, b + off + cut, blen - off - cut);
    else
        ft_test_le32(b + off, v);
    ft_test_model_reseal(b, len);
    st = ft_shape_model_load_mem(b, len, &m);
    snprintf(why, cap, "%s", st != FT_OK ? ft_last_error() : "");
    if (st != FT_OK)
        assert_null(m);
    ft_shape_model_destroy(m);
    free(b);
    return st;
}

static ft_status load_mutated(size_t off, uint32_t v, size_t cut, char *why,
                              size_t cap)
{
    return load_mutated_buf(g_buf, g_len, off, v, cut, why, cap);
}

static void test_bad_sections(void **state)
{
    const ft__ert *e = ft__model_ert(g_m);
    size_t s0 = section_offset(), st0 = s0 + 32;
    size_t feat = st0 + 12, basis = feat + (size_t)e->n_feat * 12;
    size_t split = basis + (size_t)e->n_basis * FT__SM_DIM * 4;
    char why[256];
    float nan = NAN;
    uint32_t nanbits;
    (void)state;
    memcpy(&nanbits, &nan, 4);
    assert_int_equal(load_mutated(s0, 0x12345678u, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_mutated(s0 + 4, 0, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_mutated(s0 + 4, 1000, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_mutated(s0 + 8, 9, 0, why, sizeof why), FT_ERR_CORRUPT);
    /* stage flags: an unknown bit, a restart on the first stage */
    assert_int_equal(load_mutated(st0 + 8, 4, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "flags"));
    /* the points' origin (FT__ERT_PTS1) is stage 0's flag alone */
    assert_int_equal(load_mutated(st0 + 8, FT__ERT_PTS1 | FT__ERT_RESTART, 0, why, sizeof why),
                     FT_ERR_CORRUPT);
    assert_int_equal(load_mutated(st0 + 8, FT__ERT_RESTART, 0, why, sizeof why),
                     FT_ERR_CORRUPT);
    /* version 3 files hold the "ERT1" section (no flags): an "ERT2" section
     * under version 3 is refused */
    {
        size_t l4 = 0, l5 = 0;
        uint8_t *b5 = NULL, *b;
        ft_shape_model *m = NULL;
        assert_int_equal(ft__shape_model_encode_version(g_m, 5, &b5, &l5), FT_OK);
        b = ft_test_model_v4(b5, l5, &l4);
        free(b5);
        assert_non_null(b);
        assert_int_equal(ft_shape_model_load_mem(b, l4, &m), FT_OK);
        ft_shape_model_destroy(m);
        m = NULL;
        ft_test_le32(b + 4, 3);
        ft_test_model_reseal(b, l4);
        assert_int_equal(ft_shape_model_load_mem(b, l4, &m), FT_ERR_CORRUPT);
        assert_null(m);
        free(b);
    }
    /* tree count larger than the bytes */
    assert_int_equal(load_mutated(st0, 4000, 0, why, sizeof why), FT_ERR_TRUNCATED);
    /* anchor out of range, offset not finite */
    assert_int_equal(load_mutated(feat, 68, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_mutated(feat + 4, nanbits, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "offset"));
    /* split feature index out of range (more than 256 features: u16
     * indices, then the int16 threshold in 1/64 grey) */
    assert_true(e->n_feat > 256);
    assert_int_equal(load_mutated(split, 0xffff0000u, 0, why, sizeof why),
                     FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "feature index"));
    {   /* the threshold: exact (training's 1/64 grey), any int16 reads */
        uint32_t w = ft_test_get_le32(g_buf + split + 4);
        assert_true(e->st[0].thr[0] * 64 ==
                    (float)(int16_t)(uint16_t)(w & 0xffffu));
        assert_int_equal(load_mutated(split + 4, (w & ~0xffffu) | 0x8001u, 0, why,
                                      sizeof why),
                         FT_OK);
    }
    assert_int_equal(load_mutated(basis, nanbits, 0, why, sizeof why), FT_ERR_CORRUPT);
    /* a section cut short, or with bytes left over */
    {   /* 8 bytes gone in the middle: the later stages misalign */
        ft_status st = load_mutated(split, 0, 8, why, sizeof why);
        assert_true(st == FT_ERR_TRUNCATED || st == FT_ERR_CORRUPT);
    }
    /* the cascade's last 4 bytes gone (an empty component section after
     * it): truncated */
    assert_int_equal(load_mutated(g_len - 20, 0, 4, why, sizeof why), FT_ERR_TRUNCATED);
    assert_int_equal(load_mutated(s0, 0, 8, why, sizeof why), FT_ERR_CORRUPT);
    /* version 7 leaves: a multiplier 0, an int8 -128 */
    {
        size_t mul = split + (((size_t)e->st[0].n_trees * (((size_t)1 << e->depth) - 1) * 6 +
                               3) & ~(size_t)3);
        size_t lv = mul + (size_t)e->st[0].n_trees * (size_t)e->n_basis;
        uint32_t w = ft_test_get_le32(g_buf + mul - 4);
        /* the splits' padding (25 x 7 splits of 6 bytes: 2 bytes) */
        assert_int_equal(e->st[0].n_trees * 7 * 6 % 4, 2);
        assert_int_equal(w >> 16, 0);
        assert_int_equal(load_mutated(mul - 4, w | 1u << 16, 0, why, sizeof why),
                         FT_ERR_CORRUPT);
        assert_non_null(strstr(why, "split padding"));
        w = ft_test_get_le32(g_buf + mul);
        assert_true((w & 0xffu) >= 1);
        assert_int_equal(load_mutated(mul, w & ~0xffu, 0, why, sizeof why),
                         FT_ERR_CORRUPT);
        assert_non_null(strstr(why, "multiplier"));
        w = ft_test_get_le32(g_buf + lv);
        assert_int_equal(load_mutated(lv, (w & ~0xffu) | 0x80u, 0, why, sizeof why),
                         FT_ERR_CORRUPT);
        assert_non_null(strstr(why, "-128"));
        assert_int_equal(load_mutated(lv, (w & ~0xffu) | 0x81u, 0, why, sizeof why),
                         FT_OK);
    }
}

static void test_methods(void **state)
{
    ft_shape_model *asm_only = NULL;
    ft_image *im = NULL;
    char path[600];
    ft_rect box = ft_landmarks_bbox(&g_gt[0]);
    ft_landmarks a, b;
    ft_fit_opts o;
    (void)state;
    snprintf(path, sizeof path, "%s/f00.png", g_dir);
    assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
    assert_int_equal(train(7, 0, &asm_only), FT_OK);
    assert_null(ft__model_ert(asm_only));
    ft_fit_opts_init(&o);
    assert_int_equal(o.method, FT_FIT_AUTO);
    o.box_kind = FT_BOX_300W;
    o.method = FT_FIT_ERT;
    assert_int_equal(ft_shape_fit(asm_only, im, &box, NULL, &o, &a), FT_ERR_UNSUPPORTED);
    o.method = FT_FIT_AUTO; /* no cascade: the ASM */
    assert_int_equal(ft_shape_fit(asm_only, im, &box, NULL, &o, &a), FT_OK);
    o.method = FT_FIT_ASM;
    assert_int_equal(ft_shape_fit(asm_only, im, &box, NULL, &o, &b), FT_OK);
    assert_memory_equal(&a, &b, sizeof a);
    /* with the cascade the two methods differ */
    o.method = FT_FIT_ERT;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &a), FT_OK);
    o.method = FT_FIT_ASM;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &b), FT_OK);
    assert_true(memcmp(&a, &b, sizeof a) != 0);
    /* ft_shape_fit_method tells the choice ft_shape_fit makes */
    assert_int_equal(ft_shape_fit_method(asm_only, NULL), FT_FIT_ASM);
    assert_int_equal(ft_shape_fit_method(g_m, NULL), FT_FIT_ERT);
    o.method = FT_FIT_AUTO;
    o.box_kind = FT_BOX_300W; /* the cascade with its ASM re-fits, from
                                  either box kind; the eyes stay unused */
    assert_int_equal(ft_shape_fit_method(g_m, &o), FT_FIT_ERT);
    o.box_kind = FT_BOX_DETECTOR;
    assert_int_equal(ft_shape_fit_method(g_m, &o), FT_FIT_ERT);
    assert_int_equal(ft_shape_fit_method(asm_only, &o), FT_FIT_ASM);
    o.method = FT_FIT_ASM;
    assert_int_equal(ft_shape_fit_method(g_m, &o), FT_FIT_ASM);
    o.method = FT_FIT_ERT;
    assert_int_equal(ft_shape_fit_method(asm_only, &o), FT_FIT_ERT);
    assert_int_equal(ft_shape_fit_method(NULL, &o), FT_FIT_ERT);
    assert_int_equal(ft_shape_fit_method(NULL, NULL), FT_FIT_ASM);
    /* what the callers skip the eye scan on: with FT_FIT_ERT the eyes
     * change nothing; the ASM's start uses them */
    {
        ft_point eyes[2];
        int i;
        eyes[0].x = eyes[0].y = eyes[1].x = eyes[1].y = 0;
        for (i = 36; i < 42; i++) {
            eyes[0].x += g_gt[0].pt[i].x / 6 + 1.5f;
            eyes[0].y += g_gt[0].pt[i].y / 6 - 1.0f;
            eyes[1].x += g_gt[0].pt[i + 6].x / 6 + 1.5f;
            eyes[1].y += g_gt[0].pt[i + 6].y / 6 + 1.0f;
        }
        o.method = FT_FIT_AUTO;
        o.box_kind = FT_BOX_DETECTOR;
        assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &a), FT_OK);
        assert_int_equal(ft_shape_fit(g_m, im, &box, eyes, &o, &b), FT_OK);
        assert_memory_equal(&a, &b, sizeof a);
        o.method = FT_FIT_ASM;
        assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &a), FT_OK);
        assert_int_equal(ft_shape_fit(g_m, im, &box, eyes, &o, &b), FT_OK);
        assert_true(memcmp(&a, &b, sizeof a) != 0);
    }
    o.method = 7;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &a), FT_ERR_INVALID_ARG);
    o.method = FT_FIT_ERT;
    o.angle = NAN;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &a), FT_ERR_INVALID_ARG);
    ft_shape_model_destroy(asm_only);
    ft_image_destroy(im);
}

/* ft_shape_track from the true shape: near it, confident; on noise less
 * confident; bad arguments refused; with component cascades FT_FIT_AUTO
 * refines the cascade's track with them. */
static void test_track(void **state)
{
    ft_image *im = NULL, *blank = NULL;
    char path[600];
    ft_landmarks out, far;
    float conf = -1, conf_blank = -1;
    int i;
    (void)state;
    snprintf(path, sizeof path, "%s/f03.png", g_dir);
    assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
    assert_int_equal(ft_shape_track(g_m, im, &g_gt[3], NULL, &out, &conf), FT_OK);
    assert_true(conf > FT_TRACK_REDETECT && conf <= 1);
    assert_true(mean_err(&out, &g_gt[3]) < 3.0);
    /* a frame without the face: the runs disagree */
    assert_int_equal(ft_image_create(SIDE, SIDE, 1, &blank), FT_OK);
    for (i = 0; i < SIDE * SIDE; i++)
        blank->data[i] = (uint8_t)((i * 7919u) >> 3);
    assert_int_equal(ft_shape_track(g_m, blank, &g_gt[3], NULL, &out, &conf_blank),
                     FT_OK);
    print_message("track confidence %.3f on the face, %.3f on noise\n", conf,
                  conf_blank);
    assert_true(conf_blank < conf);
    /* arguments */
    assert_int_equal(ft_shape_track(NULL, im, &g_gt[3], NULL, &out, &conf),
                     FT_ERR_INVALID_ARG);
    assert_int_equal(ft_shape_track(g_m, im, NULL, NULL, &out, &conf),
                     FT_ERR_INVALID_ARG);
    {   /* a hand-filled image's rows are checked */
        ft_image bad = *im;
        bad.stride = bad.width * bad.channels - 1;
        assert_int_equal(ft_shape_track(g_m, &bad, &g_gt[3], NULL, &out, &conf),
                         FT_ERR_INVALID_ARG);
        assert_non_null(strstr(ft_last_error(), "not a valid image"));
    }
    far = g_gt[3];
    far.pt[5].x = NAN;
    assert_int_equal(ft_shape_track(g_m, im, &far, NULL, &out, &conf), FT_ERR_RANGE);
    assert_true(conf == 0);
    {
        /* with component cascades (g_cbuf): FT_FIT_AUTO tracks with the
         * cascade, then refines with them (the FT_FIT_ERT track's points
         * through ft__ertc_apply), at the cascade's confidence, closer to
         * the face */
        ft_shape_model *mc = NULL;
        ft_fit_opts fo;
        ft_landmarks ert, aut;
        double sh[FT__SM_DIM];
        float c_ert = -1, c_aut = -1;
        int moved = 0;
        assert_int_equal(ft_shape_model_load_mem(g_cbuf, g_clen, &mc), FT_OK);
        ft_fit_opts_init(&fo);
        fo.method = FT_FIT_ERT;
        assert_int_equal(ft_shape_track(mc, im, &g_gt[3], &fo, &ert, &c_ert), FT_OK);
        fo.method = FT_FIT_AUTO;
        assert_int_equal(ft_shape_track(mc, im, &g_gt[3], &fo, &aut, &c_aut), FT_OK);
        assert_true(c_ert == c_aut);
        for (i = 0; i < 68; i++) {
            sh[2 * i] = ert.pt[i].x;
            sh[2 * i + 1] = ert.pt[i].y;
        }
        ft__ertc_apply(mc, ft__model_ertc(mc), im, sh);
        {
            double dmax = 0;
            for (i = 0; i < 68; i++) {
                double d = hypot(aut.pt[i].x - sh[2 * i], aut.pt[i].y - sh[2 * i + 1]);
                dmax = d > dmax ? d : dmax;
                moved += hypotf(aut.pt[i].x - ert.pt[i].x, aut.pt[i].y - ert.pt[i].y) > 1e-3f;
            }
            print_message("track: FT_FIT_AUTO against the cascade's track refined by the "
                          "components: at most %.2g px apart; %d points moved, error "
                          "%.3f -> %.3f px\n", dmax, moved, mean_err(&ert, &g_gt[3]),
                          mean_err(&aut, &g_gt[3]));
            /* (the cascade's points pass through float here, not there,
             * and a rounding may turn a tree's split: 0.55 px) */
            assert_true(dmax < 1.0);
            assert_true(mean_err(&aut, &g_gt[3]) < 0.8 * mean_err(&ert, &g_gt[3]));
            /* the chin's point is in no component: the cascade's */
            assert_float_equal(aut.pt[8].x, ert.pt[8].x, 1e-4);
            assert_float_equal(aut.pt[8].y, ert.pt[8].y, 1e-4);
        }
        assert_true(moved > 20);
        ft_shape_model_destroy(mc);
    }
    ft_image_destroy(im);
    ft_image_destroy(blank);
}

/* The mirrored image, x -> width - 1 - x. */
static ft_image *mirror_image(const ft_image *im)
{
    ft_image *o = NULL;
    int x, y, c;
    if (ft_image_create(im->width, im->height, im->channels, &o) != FT_OK)
        return NULL;
    for (y = 0; y < im->height; y++)
        for (x = 0; x < im->width; x++)
            for (c = 0; c < im->channels; c++)
                ft_image_px(o, im->width - 1 - x, y)[c] = ft_image_px(im, x, y)[c];
    return o;
}

static void flip_pts(const double *s, int w, double *o)
{
    int i;
    for (i = 0; i < 68; i++) {
        int j = ft_shape_mirror_index(i);
        o[2 * i] = (w - 1) - s[2 * j];
        o[2 * i + 1] = s[2 * j + 1];
    }
}

/* Every pass on the image and on its mirror, averaged: the fit of the
 * mirrored photo is the mirrored fit (a wrong point permutation or a wrong
 * reflection of the start breaks it); the last pass alone mirrored beats
 * or matches the unmirrored fit on the synthetic faces. */
static void test_mirror(void **state)
{
    double e_plain = 0, e_mir = 0, worst = 0;
    int f, i;
    (void)state;
    for (f = 0; f < NFACES; f++) {
        char path[600];
        ft_image *im = NULL, *mi;
        ft_rect box = ft_landmarks_bbox(&g_gt[f]);
        double s[FT__SM_DIM], sm[FT__SM_DIM], a[FT__SM_DIM], b[FT__SM_DIM],
            bb[FT__SM_DIM], p[FT__SM_DIM], sp;
        ft__ert_cfg c;
        ft_landmarks la, lb;
        box.x += (f & 1) ? 4 : -4;
        box.y += (f & 2) ? 3 : -3;
        snprintf(path, sizeof path, "%s/f%02d.png", g_dir, f);
        assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
        mi = mirror_image(im);
        assert_non_null(mi);
        ft__ert_box_start(g_m, &box, FT_BOX_300W, 0, s);
        flip_pts(s, im->width, sm);
        ft__ert_cfg_init(&c);
        c.mirror = 2;
        ft__ert_fit_cfg(g_m, ft__model_ert(g_m), im, s, &c, a, &sp);
        assert_true(sp > 0 && sp < 1);
        ft__ert_fit_cfg(g_m, ft__model_ert(g_m), mi, sm, &c, b, NULL);
        flip_pts(b, im->width, bb);
        for (i = 0; i < FT__SM_DIM; i++)
            if (fabs(a[i] - bb[i]) > worst)
                worst = fabs(a[i] - bb[i]);
        /* the defaults (last pass mirrored) against no mirror */
        ft__ert_cfg_init(&c);
        ft__ert_fit_cfg(g_m, ft__model_ert(g_m), im, s, &c, a, NULL);
        c.mirror = 0;
        ft__ert_fit_cfg(g_m, ft__model_ert(g_m), im, s, &c, p, &sp);
        assert_true(sp == 0);
        for (i = 0; i < 68; i++) {
            la.pt[i].x = (float)a[2 * i];
            la.pt[i].y = (float)a[2 * i + 1];
            lb.pt[i].x = (float)p[2 * i];
            lb.pt[i].y = (float)p[2 * i + 1];
        }
        e_mir += mean_err(&la, &g_gt[f]) / NFACES;
        e_plain += mean_err(&lb, &g_gt[f]) / NFACES;
        ft_image_destroy(mi);
        ft_image_destroy(im);
    }
    print_message("mirrored fit of the mirrored image: at most %.2g px off; "
                  "error %.3f px mirrored, %.3f px not\n", worst, e_mir, e_plain);
    assert_true(worst < 1e-3);
    assert_true(e_mir <= e_plain * 1.02);
}

/* What a re-fit from the ASM's points al gives: one pass of the cascade
 * from the mean aligned to them (c without its re-fits), the eye points
 * then half way to the ASM's. */
static void asm_started(const ft__ert_cfg *c, const ft_image *im, const ft_landmarks *al,
                        double *want)
{
    ft__ert_cfg c1 = *c;
    double s[FT__SM_DIM];
    int i;
    for (i = 0; i < 68; i++) {
        s[2 * i] = al->pt[i].x;
        s[2 * i + 1] = al->pt[i].y;
    }
    ft__ert_realign(g_m, s);
    c1.passes = 1;
    c1.asm_retry = 0;
    c1.asm_refine = 0;
    ft__ert_fit_cfg(g_m, ft__model_ert(g_m), im, s, &c1, want, NULL);
    for (i = 36; i < 48; i++) {
        want[2 * i] += 0.5 * (al->pt[i].x - want[2 * i]);
        want[2 * i + 1] += 0.5 * (al->pt[i].y - want[2 * i + 1]);
    }
}

/* FT_FIT_AUTO's re-tries: below the disagreement thresholds the cascade's
 * fit stands; above asm_retry the fit is the cascade from the ASM's fit
 * from the box, above asm_refine only from the ASM's refinement of the
 * cascade's points, with the eyes half way to the ASM's; FT_FIT_ERT never
 * re-tries. */
static void test_asm_retry(void **state)
{
    char path[600];
    ft_image *im = NULL;
    ft_rect box = ft_landmarks_bbox(&g_gt[5]);
    ft_fit_opts o;
    ft_landmarks al, lm;
    ft__ert_cfg c;
    double s[FT__SM_DIM], plain[FT__SM_DIM], r[FT__SM_DIM], want[FT__SM_DIM], sp, sp2;
    int i;
    (void)state;
    snprintf(path, sizeof path, "%s/f05.png", g_dir);
    assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
    ft_fit_opts_init(&o);
    o.box_kind = FT_BOX_300W;
    ft__ert_cfg_init(&c);
    ft__ert_box_start(g_m, &box, FT_BOX_300W, 0, s);
    ft__ert_fit_cfg(g_m, ft__model_ert(g_m), im, s, &c, plain, &sp);
    c.asm_retry = (float)(sp * 1.01);   /* not above: no re-try */
    assert_int_equal(ft__ert_fit_box_cfg(g_m, im, &box, NULL, &o, &c, r, &sp2), FT_OK);
    assert_memory_equal(r, plain, sizeof r);
    c.asm_retry = (float)(sp * 0.99);   /* above: the ASM's start */
    assert_int_equal(ft__ert_fit_box_cfg(g_m, im, &box, NULL, &o, &c, r, &sp2), FT_OK);
    o.method = FT_FIT_ASM;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &al), FT_OK);
    asm_started(&c, im, &al, want);
    for (i = 0; i < FT__SM_DIM; i++)
        assert_true(fabs(r[i] - want[i]) < 1e-9);
    assert_true(memcmp(r, plain, sizeof r) != 0);
    /* above asm_refine only: the ASM refining the cascade's points */
    c.asm_retry = 0;
    c.asm_refine = (float)(sp * 0.99);
    assert_int_equal(ft__ert_fit_box_cfg(g_m, im, &box, NULL, &o, &c, r, &sp2), FT_OK);
    for (i = 0; i < 68; i++) {
        al.pt[i].x = (float)plain[2 * i];
        al.pt[i].y = (float)plain[2 * i + 1];
    }
    assert_int_equal(ft_shape_fit_from(g_m, im, &al, &o, &al), FT_OK);
    asm_started(&c, im, &al, want);
    for (i = 0; i < FT__SM_DIM; i++)
        assert_true(fabs(r[i] - want[i]) < 1e-9);
    /* the public entry: FT_FIT_ERT is the cascade alone, mirrored */
    o.method = FT_FIT_ERT;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &lm), FT_OK);
    for (i = 0; i < 68; i++) {
        assert_true(lm.pt[i].x == (float)plain[2 * i]);
        assert_true(lm.pt[i].y == (float)plain[2 * i + 1]);
    }
    /* FT_FIT_AUTO: the refinement from the ASM's coarsest level above
     * FT__ERT_ASM_REFINE; on a face this shifted the runs disagree (the
     * first of a few shifts where they do: the test cascade's leaves
     * decide which) */
    {
        static const int sh[8][2] = {{8, -4}, {6, -5}, {8, -6}, {10, -6},
                                     {-6, 8}, {4, -10}, {-8, -8}, {-10, -10}};
        ft_rect b0 = box;
        ft__ert_cfg_init(&c);
        for (i = 0; i < 8; i++) {
            box = b0;
            box.x += (float)sh[i][0];
            box.y += (float)sh[i][1];
            assert_int_equal(ft__ert_fit_box_cfg(g_m, im, &box, NULL, &o, &c, plain, &sp),
                             FT_OK);
            if (sp > FT__ERT_ASM_REFINE + 0.005)
                break;
        }
        print_message("shifted box (%d, %d): disagreement %.4f\n", i < 8 ? sh[i][0] : 0,
                      i < 8 ? sh[i][1] : 0, sp);
        assert_true(i < 8);
    }
    ft__ert_cfg_init(&c);
    c.asm_refine = FT__ERT_ASM_REFINE;
    c.asm_refine_level = g_m->n_levels - 1;
    assert_int_equal(ft__ert_fit_box_cfg(g_m, im, &box, NULL, &o, &c, r, &sp2), FT_OK);
    o.method = FT_FIT_AUTO;
    assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &lm), FT_OK);
    for (i = 0; i < 68; i++) {
        assert_true(lm.pt[i].x == (float)r[2 * i]);
        assert_true(lm.pt[i].y == (float)r[2 * i + 1]);
    }
    c.asm_refine = 0;
    assert_int_equal(ft__ert_fit_box_cfg(g_m, im, &box, NULL, &o, &c, plain, &sp), FT_OK);
    assert_true(sp > FT__ERT_ASM_REFINE);      /* the re-fit ran */
    assert_true(memcmp(r, plain, sizeof r) != 0);
    ft_image_destroy(im);
}

/* FT_FIT_AUTO from a box on part of the face (a detector's false box):
 * the runs disagree, the starts at other scales are tried, and the one
 * the ASM matches best is kept: far better than the cascade alone. */
static void test_lost_box(void **state)
{
    double e_ert = 0, e_auto = 0, e_one = 0;
    int f, n = 0;
    (void)state;
    for (f = 0; f < NFACES; f += 3) {
        char path[600];
        ft_image *im = NULL;
        ft_rect gb = ft_landmarks_bbox(&g_gt[f]), box;
        ft_landmarks a, b;
        ft_fit_opts o;
        snprintf(path, sizeof path, "%s/f%02d.png", g_dir, f);
        assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
        /* a box 0.45 of the face's size, on its upper left */
        box.w = 0.45f * gb.w;
        box.h = 0.45f * gb.h;
        box.x = gb.x + 0.2f * gb.w;
        box.y = gb.y + 0.15f * gb.h;
        ft_fit_opts_init(&o);
        o.box_kind = FT_BOX_300W;
        o.method = FT_FIT_ERT;
        assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &a), FT_OK);
        o.method = FT_FIT_AUTO;
        assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &o, &b), FT_OK);
        e_ert += mean_err(&a, &g_gt[f]);
        e_auto += mean_err(&b, &g_gt[f]);
        {
            /* the same without the other scales */
            ft__ert_cfg c;
            double r[FT__SM_DIM];
            int i;
            ft__ert_cfg_init(&c);
            c.asm_refine = FT__ERT_ASM_REFINE;
            c.asm_refine_level = g_m->n_levels - 1;
            assert_int_equal(ft__ert_fit_box_cfg(g_m, im, &box, NULL, &o, &c, r, NULL),
                             FT_OK);
            for (i = 0; i < 68; i++) {
                a.pt[i].x = (float)r[2 * i];
                a.pt[i].y = (float)r[2 * i + 1];
            }
            e_one += mean_err(&a, &g_gt[f]);
        }
        n++;
        ft_image_destroy(im);
    }
    print_message("box on part of the face: cascade %.2f px, re-fit at the box's "
                  "scale %.2f px, default %.2f px\n", e_ert / n, e_one / n, e_auto / n);
    assert_true(e_auto < 0.8 * e_ert);
    assert_true(e_auto < 0.8 * e_one);
}

/* ft_shape_fit_face's choice (ft__fit_face_pick): from a box beside the
 * face (on its right half and past it) the default fit ends on the wrong
 * spot; given the right box and a box elsewhere (another face, not
 * overlapping) as the detector's other candidates, the pick keeps the
 * right box's fit, never the far one, and the error drops. Without a
 * detector ft_shape_fit_face is ft_shape_fit from the face's box, bit for
 * bit. */
static void test_fit_face_pick(void **state)
{
    double e_box = 0, e_pick = 0;
    int f, n = 0, switched = 0;
    (void)state;
    for (f = 0; f < NFACES; f += 2) {
        char path[600];
        ft_image *im = NULL;
        ft_rect gb = ft_landmarks_bbox(&g_gt[f]);
        ft_face face, cand[2], used;
        ft_landmarks a, b, c;
        ft_fit_opts o;
        double sp = -1;
        snprintf(path, sizeof path, "%s/f%02d.png", g_dir, f);
        assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
        memset(&face, 0, sizeof face);
        memset(cand, 0, sizeof cand);
        face.box.w = 0.5f * gb.w;
        face.box.h = 0.5f * gb.h;
        face.box.x = gb.x + 0.7f * gb.w;
        face.box.y = gb.y + 0.1f * gb.h;
        cand[0].box.x = 0; /* the image's top left corner, off the face */
        cand[0].box.y = 0;
        cand[0].box.w = cand[0].box.h = 0.8f * gb.x;
        cand[1].box = gb; /* the whole face */
        ft_fit_opts_init(&o);
        o.box_kind = FT_BOX_300W;
        assert_int_equal(ft__shape_fit_spread(g_m, im, &face.box, NULL, &o, &a, &sp),
                         FT_OK);
        assert_true(sp >= 0);
        assert_int_equal(ft_shape_fit(g_m, im, &face.box, NULL, &o, &c), FT_OK);
        assert_memory_equal(&a, &c, sizeof a);
        b = a;
        assert_int_equal(ft__fit_face_pick(g_m, im, &face, sp, cand, 2, &o, &b, &used),
                         FT_OK);
        assert_true(used.box.x != cand[0].box.x || used.box.y != cand[0].box.y);
        if (used.box.x == cand[1].box.x)
            switched++;
        else
            assert_memory_equal(&a, &b, sizeof a);
        e_box += mean_err(&a, &g_gt[f]);
        e_pick += mean_err(&b, &g_gt[f]);
        n++;
        /* no detector: the fit from the face's box (as a detector box) */
        o.box_kind = FT_BOX_DETECTOR;
        assert_int_equal(ft_shape_fit(g_m, im, &face.box, NULL, &o, &c), FT_OK);
        assert_int_equal(ft_shape_fit_face(g_m, NULL, im, &face, &o, &b, &used), FT_OK);
        assert_memory_equal(&b, &c, sizeof b);
        assert_memory_equal(&used, &face, sizeof used);
        ft_image_destroy(im);
    }
    print_message("box beside the face: fit %.2f px, with the other boxes %.2f px "
                  "(%d of %d switched)\n", e_box / n, e_pick / n, switched, n);
    assert_true(switched > 0);
    assert_true(e_pick < 0.8 * e_box);
    assert_int_equal(ft_shape_fit_face(g_m, NULL, NULL, NULL, NULL, NULL, NULL),
                     FT_ERR_INVALID_ARG);
}

/* ft__fit_face_eye_off: the fit's two eye centres' distances from the
 * detected eyes, summed, over the eyes' distance; ft__fit_face_settled
 * keeps an unsure fit whose eyes agree within 0.3 (ft_shape_fit_face then
 * tries no other box). */
static void test_fit_face_eyes(void **state)
{
    ft_landmarks sh = g_gt[0];
    ft_point eyes[2];
    double d;
    int i;
    (void)state;
    ft_landmarks_eye_centres(&g_gt[0], eyes);
    d = hypot(eyes[1].x - eyes[0].x, eyes[1].y - eyes[0].y);
    assert_true(fabs(ft__fit_face_eye_off(&g_gt[0], eyes)) < 1e-5);
    assert_true(ft__fit_face_settled(&g_gt[0], eyes));
    assert_true(ft__fit_face_eye_off(&g_gt[0], NULL) == -1);
    assert_false(ft__fit_face_settled(&g_gt[0], NULL));
    for (i = 0; i < 68; i++) /* 0.1 x d each: 0.2 */
        sh.pt[i].y += (float)(0.1 * d);
    assert_true(fabs(ft__fit_face_eye_off(&sh, eyes) - 0.2) < 1e-4);
    assert_true(ft__fit_face_settled(&sh, eyes));
    for (i = 0; i < 68; i++) /* 0.2 x d each: 0.4 */
        sh.pt[i].y += (float)(0.1 * d);
    assert_true(fabs(ft__fit_face_eye_off(&sh, eyes) - 0.4) < 1e-4);
    assert_false(ft__fit_face_settled(&sh, eyes));
    /* the eyes swapped: each fitted eye a whole distance away */
    {
        ft_point sw[2] = {eyes[1], eyes[0]};
        assert_true(fabs(ft__fit_face_eye_off(&g_gt[0], sw) - 2.0) < 1e-4);
        assert_false(ft__fit_face_settled(&g_gt[0], sw));
        sw[1] = sw[0]; /* no distance between them */
        assert_true(ft__fit_face_eye_off(&g_gt[0], sw) == -1);
    }
}

/* A synthetic face not in the training set (seeded apart from setup's). */
static ft_image *new_face(uint32_t *rs, ft_landmarks *gt)
{
    ft_test_face_params p;
    float c1 = rnd(rs), c2 = rnd(rs), c3 = rnd(rs);
    ft_test_face_default(&p, 80 + 8 * (c1 - 0.5f), 78 + 8 * (c2 - 0.5f), 90 + 20 * c3);
    p.eye_h *= 0.6f + 0.8f * rnd(rs);
    p.mouth_h *= 0.5f + 1.5f * rnd(rs);
    p.mouth_w *= 0.8f + 0.4f * rnd(rs);
    ft_test_face(&p, gt);
    return draw_face(gt);
}

/* s := g's points, interleaved */
static void lm_to_shape(const ft_landmarks *g, double *s)
{
    int i;
    for (i = 0; i < 68; i++) {
        s[2 * i] = g->pt[i].x;
        s[2 * i + 1] = g->pt[i].y;
    }
}

/* points lo..hi of s scaled by sc about their centre, then moved by
 * (dx, dy) */
static void move_part(double *s, int lo, int hi, double sc, double dx, double dy)
{
    double cx = 0, cy = 0;
    int i;
    for (i = lo; i <= hi; i++) {
        cx += s[2 * i] / (hi - lo + 1);
        cy += s[2 * i + 1] / (hi - lo + 1);
    }
    for (i = lo; i <= hi; i++) {
        s[2 * i] = cx + sc * (s[2 * i] - cx) + dx;
        s[2 * i + 1] = cy + sc * (s[2 * i + 1] - cy) + dy;
    }
}

/* err over points lo..hi */
static double part_err(const double *s, const ft_landmarks *g, int lo, int hi)
{
    double e = 0;
    int i;
    for (i = lo; i <= hi; i++)
        e += hypot(s[2 * i] - g->pt[i].x, s[2 * i + 1] - g->pt[i].y) / (hi - lo + 1);
    return e;
}

/* The component cascades (ert_comp.h): trained with the face cascade by
 * default (one eye model run on both eyes, the mouth); trained onto the
 * component-less model (ft_shape_train_components) they give the very
 * same file; on faces not trained on, from the true shape with each eye,
 * brow, jaw half, the mouth and the nose moved and scaled about its
 * centre, they bring every one back (a wrong mirror of a twin, a wrong
 * frame or move breaks it) and leave the chin; FT_FIT_AUTO runs them after
 * the cascade (the other points as without them); the file is version 9
 * (the mouth's and the jaw halves' chroma points, the second runs of the
 * face's and every part's last stages) and round-trips. */
static void test_components(void **state)
{
    static const int lo[8] = {36, 42, 48, 17, 22, 27, 0, 9},
                     hi[8] = {41, 47, 67, 21, 26, 35, 7, 16};
    ft_shape_train_opts o;
    ft_shape_model *mc = NULL, *mc2 = NULL, *back = NULL;
    ft_shape_model_info info;
    uint8_t *b1, *b2, *b3;
    size_t l1, l2, l3;
    uint32_t rs = 999;
    double e0[8] = {0, 0, 0, 0, 0, 0, 0, 0}, e1[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    int f, k, i;
    (void)state;
    train_opts(7, 1, &o);
    o.components = 1;
    assert_int_equal(ft_shape_train(g_dir, &o, &mc), FT_OK);
    assert_non_null(ft__model_ertc(mc));
    assert_null(ft__model_ertc(g_m));
    assert_int_equal(ft__model_ertc(mc)->n, 5); /* eye, mouth, brow, nose, jaw */
    assert_int_equal(ft__model_ertc(mc)->p[0].flags, FT__ERTC_TWIN);
    assert_int_equal(ft__model_ertc(mc)->p[1].flags, FT__ERTC_AVG);
    assert_int_equal(ft__model_ertc(mc)->p[2].flags, FT__ERTC_TWIN);
    assert_int_equal(ft__model_ertc(mc)->p[3].flags, FT__ERTC_AVG);
    assert_int_equal(ft__model_ertc(mc)->p[4].flags, FT__ERTC_TWIN);
    /* the default sizes (held-out, doc/bench-shape-fit.md "fifth session"):
     * stages, trees, basis; first and last point of the eye, mouth, brow,
     * nose, jaw half; their chroma feature points (doc/bench-shape.md,
     * thirteenth session); their second runs' stages (fourteenth) */
    assert_int_equal(mc->ert->n_again, FT__ERT_AGAIN_FACE);
    assert_int_equal(g_m->ert->n_again, 0); /* (trained without components) */
    {
        static const int want[5][7] = {{6, 500, 12, 36, 41, 0, 5},
                                       {10, 500, 16, 48, 67, 100, 9},
                                       {6, 200, 8, 17, 21, 0, 3},
                                       {6, 200, 8, 27, 35, 0, 5},
                                       {6, 500, 16, 0, 7, 100, 4}};
        for (k = 0; k < 5; k++) {
            const ft__ert *pe = ft__model_ertc(mc)->p[k].e;
            int np = 0;
            assert_int_equal(pe->n_stages, want[k][0]);
            assert_int_equal(pe->st[0].n_trees, want[k][1]);
            assert_int_equal(pe->st[pe->n_stages - 1].n_trees, want[k][1]);
            assert_int_equal(pe->n_basis, want[k][2]);
            assert_int_equal(pe->n_chroma, want[k][5]);
            assert_int_equal(pe->n_again, want[k][6]);
            assert_int_equal(pe->n_feat, 200 + want[k][5]);
            for (i = 0; i < 68; i++)
                np += pe->part[i];
            assert_int_equal(np, want[k][4] - want[k][3] + 1);
            assert_true(pe->part[want[k][3]] && pe->part[want[k][4]]);
        }
    }
    assert_int_equal(ft_shape_train_components(g_dir, &o, g_m, &mc2), FT_OK);
    assert_int_equal(ft_shape_model_encode(mc, &b1, &l1), FT_OK);
    assert_int_equal(ft_shape_model_encode(mc2, &b2, &l2), FT_OK);
    assert_int_equal(l1, l2);
    assert_memory_equal(b1, b2, l1);
    /* the ASM and the cascade are g_m's bytes (g_m as version 9 with the
     * face's second run: then an empty component section); the second
     * runs make it version 9 */
    {
        uint8_t *b9;
        size_t l9;
        g_m->ert->n_again = FT__ERT_AGAIN_FACE;
        assert_int_equal(ft__shape_model_encode_version(g_m, 9, &b9, &l9), FT_OK);
        g_m->ert->n_again = 0;
        assert_int_equal(l9, g_len + 8);
        assert_true(l1 > l9);
        assert_memory_equal(b1 + 8, b9 + 8, l9 - 24);
        free(b9);
    }
    assert_int_equal(ft_test_get_le32(b1 + 4), 9);
    assert_int_equal(ft_shape_model_load_mem(b1, l1, &back), FT_OK);
    ft_shape_model_get_info(back, &info);
    assert_int_equal(info.version, 9);
    assert_int_equal(ft_shape_model_encode(back, &b3, &l3), FT_OK);
    assert_int_equal(l3, l1);
    assert_memory_equal(b3, b1, l1);
    free(b2);
    free(b3);
    ft_shape_model_destroy(mc2);
    /* no base cascade: refused */
    {
        ft_shape_model *asm_only = NULL;
        assert_int_equal(train(7, 0, &asm_only), FT_OK);
        assert_int_equal(ft_shape_train_components(g_dir, &o, asm_only, &mc2),
                         FT_ERR_INVALID_ARG);
        assert_null(mc2);
        ft_shape_model_destroy(asm_only);
    }
    for (f = 0; f < 8; f++) {
        ft_landmarks gt, la, lb;
        ft_image *im = new_face(&rs, &gt);
        double s[FT__SM_DIM], r[FT__SM_DIM];
        ft_rect box = ft_landmarks_bbox(&gt);
        ft_fit_opts fo;
        assert_non_null(im);
        lm_to_shape(&gt, s);
        for (k = 0; k < 8; k++)
            move_part(s, lo[k], hi[k], f & 4 ? 1.08 : 0.93,
                      (f & 1 ? 1 : -1) * (k == 2 ? 1.2 : 0.8), (f & 2 ? 1 : -1) * 0.6);
        memcpy(r, s, sizeof r);
        ft__ertc_apply(mc, ft__model_ertc(mc), im, r);
        for (k = 0; k < 8; k++) {
            e0[k] += part_err(s, &gt, lo[k], hi[k]) / 8;
            e1[k] += part_err(r, &gt, lo[k], hi[k]) / 8;
        }
        {
            /* the chin (8): in no component, moved only by the face's
             * cascade's second run (its last stages, before the parts) */
            double q[FT__SM_DIM];
            memcpy(q, s, sizeof q);
            ft__ertc_apply_flags(mc, ft__model_ertc(mc), im, FT__ERTC_SKIP_AGAIN, q);
            assert_true(q[16] == s[16] && q[17] == s[17]);
            memcpy(q, s, sizeof q);
            ft__ert_run_last(mc, mc->ert, im, 0, mc->ert->n_again, q);
            assert_true(r[16] == q[16] && r[17] == q[17]);
            assert_true(r[16] != s[16] || r[17] != s[17]);
        }
        /* the default fit: the cascade with its re-fits (above
         * FT__ERT_COMP_REFINE, no eye blend), then the components */
        ft_fit_opts_init(&fo);
        fo.box_kind = FT_BOX_300W;
        assert_int_equal(ft_shape_fit(back, im, &box, NULL, &fo, &lb), FT_OK);
        {
            static const float sc[] = FT__ERT_LOST_SCALES;
            double w0[FT__SM_DIM], w1[FT__SM_DIM];
            ft__ert_cfg c;
            ft__ert_cfg_init(&c);
            c.asm_refine = FT__ERT_COMP_REFINE;
            c.asm_blend = FT__ERT_COMP_EYES;
            c.asm_refine_level = back->n_levels - 1;
            c.lost = FT__ERT_LOST;
            for (k = 0; k < 3; k++)
                c.lost_scale[c.n_lost++] = sc[k];
            assert_int_equal(ft__ert_fit_box_cfg(back, im, &box, NULL, &fo, &c, w0, NULL),
                             FT_OK);
            c.comp = 1;
            assert_int_equal(ft__ert_fit_box_cfg(back, im, &box, NULL, &fo, &c, w1, NULL),
                             FT_OK);
            for (i = 0; i < 68; i++) {
                la.pt[i].x = (float)w1[2 * i];
                la.pt[i].y = (float)w1[2 * i + 1];
            }
            assert_memory_equal(&la, &lb, sizeof la);
            /* that is the refinement of the cascade's fit */
            {
                double q[FT__SM_DIM];
                memcpy(q, w0, sizeof q);
                ft__ertc_apply(back, ft__model_ertc(back), im, q);
                assert_memory_equal(q, w1, sizeof q);
            }
            /* the jaw halves and the rest move */
            assert_true(memcmp(w0, w1, 16 * sizeof w0[0]) != 0);
            assert_true(memcmp(w0 + 34, w1 + 34, 102 * sizeof w0[0]) != 0);
        }
        /* --method ert: the cascade alone */
        fo.method = FT_FIT_ERT;
        assert_int_equal(ft_shape_fit(g_m, im, &box, NULL, &fo, &la), FT_OK);
        assert_int_equal(ft_shape_fit(back, im, &box, NULL, &fo, &lb), FT_OK);
        assert_memory_equal(&la, &lb, sizeof la);
        ft_image_destroy(im);
    }
    print_message("components from moved true shapes: eye %.2f -> %.2f px, other "
                  "eye %.2f -> %.2f px, mouth %.2f -> %.2f px, brows %.2f, %.2f -> "
                  "%.2f, %.2f px, nose %.2f -> %.2f px, jaw halves %.2f, %.2f -> %.2f, "
                  "%.2f px\n", e0[0], e1[0], e0[1], e1[1],
                  e0[2], e1[2], e0[3], e0[4], e1[3], e1[4], e0[5], e1[5], e0[6], e0[7],
                  e1[6], e1[7]);
    for (k = 0; k < 8; k++)
        assert_true(e1[k] < 0.6 * e0[k]);
    /* the same seed, the same components; another seed, others */
    ft_shape_model_destroy(mc2);
    mc2 = NULL;
    o.seed = 8;
    assert_int_equal(ft_shape_train_components(g_dir, &o, g_m, &mc2), FT_OK);
    assert_int_equal(ft_shape_model_encode(mc2, &b2, &l2), FT_OK);
    assert_int_equal(l2, l1);
    assert_true(memcmp(b1, b2, l1) != 0);
    assert_memory_equal(b1, b2, g_len - 8);
    free(b2);
    ft_shape_model_destroy(mc2);
    free(b1);
    ft_shape_model_destroy(back);
    ft_shape_model_destroy(mc);
}

/* The points' origin (ft_shape_train_opts.pts_origin, FT__ERTC_PTS1): the
 * faces' points written 1 pixel right and down, as 300-W's .pts put the
 * top-left pixel centre at (1, 1). Trained with pts_origin 1 the
 * components mirror the faces about the right axis: on faces not trained
 * on both eyes (the second fitted on the mirrored image) land on the
 * shifted points; trained with 0 the mirrored faces were 2 pixels off and
 * the eyes come out left of them (on these drawn faces about -0.1 and
 * -0.25 px without the components' variants, -0.14 and -0.07 with them,
 * against 0.0 and -0.03; a fit that mirrors about the other axis than its
 * training puts the twin eye 2 px off). */
/* dir1 := g_dir's faces with their points written 1-based (300-W's .pts:
 * the top-left pixel centre at (1, 1)) */
static void write_faces_1based(char *dir1, size_t cap)
{
    char path[700], src[700];
    int f, i;
    snprintf(dir1, cap, "%s_1based", g_dir);
    mkdir(dir1, 0777);
    for (f = 0; f < NFACES; f++) {
        ft_landmarks l1 = g_gt[f];
        char *text = NULL;
        FILE *fp;
        for (i = 0; i < 68; i++) {
            l1.pt[i].x += 1;
            l1.pt[i].y += 1;
        }
        snprintf(src, sizeof src, "%s/f%02d.png", g_dir, f);
        snprintf(path, sizeof path, "%s/f%02d.png", dir1, f);
        {
            uint8_t *png = NULL;
            size_t plen = 0;
            assert_int_equal(ft_read_file(src, (size_t)1 << 20, &png, &plen), FT_OK);
            assert_int_equal(ft_write_file_atomic(path, png, plen), FT_OK);
            ft_free(png);
        }
        assert_int_equal(ft_landmarks_format_pts(&l1, &text), FT_OK);
        snprintf(path, sizeof path, "%s/f%02d.pts", dir1, f);
        fp = fopen(path, "w");
        assert_non_null(fp);
        fputs(text, fp);
        fclose(fp);
        free(text);
    }
}

static void test_pts_origin(void **state)
{
    char dir1[600];
    ft_shape_train_opts o;
    ft_shape_model *mc[2] = {NULL, NULL};
    double bias[2][2] = {{0, 0}, {0, 0}};
    uint32_t rs = 4242;
    int f, i, k, org;
    (void)state;
    write_faces_1based(dir1, sizeof dir1);
    train_opts(7, 1, &o);
    o.components = 1;
    o.closed_eyes = 0; /* (the closed-eye variants blur the origin's effect
                          * on the eye model: +0.02 / -0.04 px with them) */
    o.second_pass = 0; /* (the eye's second run takes most of a wrong
                          origin's offset off again: -0.07 / -0.02 px) */
    for (org = 0; org < 2; org++) {
        o.pts_origin = org;
        assert_int_equal(ft_shape_train_components(dir1, &o, g_m, &mc[org]), FT_OK);
        assert_int_equal(!!(ft__model_ertc(mc[org])->p[0].flags & FT__ERTC_PTS1), org);
    }
    for (f = 0; f < 8; f++) {
        ft_landmarks gt;
        ft_image *im = new_face(&rs, &gt);
        double s[FT__SM_DIM], r[FT__SM_DIM];
        assert_non_null(im);
        for (i = 0; i < 68; i++) {
            s[2 * i] = gt.pt[i].x + 1;
            s[2 * i + 1] = gt.pt[i].y + 1;
        }
        for (i = 36; i < 48; i++) /* both eyes moved */
            s[2 * i] += f & 1 ? 0.8 : -0.8;
        for (org = 0; org < 2; org++) {
            memcpy(r, s, sizeof r);
            ft__ertc_apply(mc[org], ft__model_ertc(mc[org]), im, r);
            for (k = 0; k < 2; k++)
                for (i = 36 + 6 * k; i < 42 + 6 * k; i++)
                    bias[org][k] += (r[2 * i] - (gt.pt[i].x + 1)) / 48;
        }
        ft_image_destroy(im);
    }
    print_message("eyes' mean x error, points at (1, 1): pts_origin 0 %+.2f, %+.2f px; "
                  "1 %+.2f, %+.2f px\n", bias[0][0], bias[0][1], bias[1][0], bias[1][1]);
    for (k = 0; k < 2; k++)
        assert_true(fabs(bias[1][k]) < 0.15);
    /* origin 0 leaves the eyes off: the twin eye most without the
     * components' variants (-0.24 against -0.03 px), both eyes with them
     * (-0.14, -0.07: a variant turns the wrong origin's pixel offset with
     * its warp, so the mirrored faces' error no longer lies along x alone) */
    assert_true(fabs(bias[0][0]) + fabs(bias[0][1]) >
                fabs(bias[1][0]) + fabs(bias[1][1]) + 0.12);
    ft_shape_model_destroy(mc[0]);
    ft_shape_model_destroy(mc[1]);
}

/* The whole face's cascade trained on 1-based points: its mirrored
 * training faces and the fit's mirrored pass mirror about x = (w + 1) / 2
 * (FT__ERT_PTS1, kept through a version 7 file); about the 0-based axis
 * every mirrored face's points were 2 px off and the fit leaned left. */
static void test_pts_origin_cascade(void **state)
{
    char dir1[600];
    ft_shape_train_opts o;
    ft_shape_model *m[2] = {NULL, NULL};
    double bias[2] = {0, 0};
    uint32_t rs = 777;
    int f, i, org;
    (void)state;
    write_faces_1based(dir1, sizeof dir1);
    train_opts(11, 1, &o);
    for (org = 0; org < 2; org++) {
        uint8_t *b = NULL;
        size_t len = 0;
        ft_shape_model *re = NULL;
        o.pts_origin = org;
        assert_int_equal(ft_shape_train(dir1, &o, &m[org]), FT_OK);
        assert_int_equal(ft__model_ert(m[org])->origin, org);
        assert_int_equal(ft_shape_model_encode(m[org], &b, &len), FT_OK);
        assert_int_equal(ft_shape_model_load_mem(b, len, &re), FT_OK);
        assert_int_equal(ft__model_ert(re)->origin, org);
        ft_shape_model_destroy(re);
        free(b);
    }
    for (f = 0; f < 8; f++) {
        ft_landmarks gt, lm;
        ft_image *im = new_face(&rs, &gt);
        ft_rect box;
        ft_fit_opts fo;
        assert_non_null(im);
        for (i = 0; i < 68; i++) {
            gt.pt[i].x += 1;
            gt.pt[i].y += 1;
        }
        box = ft_landmarks_bbox(&gt);
        ft_fit_opts_init(&fo);
        fo.box_kind = FT_BOX_300W;
        fo.method = FT_FIT_ERT;
        for (org = 0; org < 2; org++) {
            assert_int_equal(ft_shape_fit(m[org], im, &box, NULL, &fo, &lm), FT_OK);
            for (i = 0; i < 68; i++)
                bias[org] += (lm.pt[i].x - gt.pt[i].x) / (8 * 68);
        }
        ft_image_destroy(im);
    }
    print_message("whole-face cascade, mean x error, points at (1, 1): "
                  "pts_origin 0 %+.2f px, 1 %+.2f px\n", bias[0], bias[1]);
    assert_true(fabs(bias[1]) < 0.25);
    assert_true(bias[0] < bias[1] - 0.3);
    ft_shape_model_destroy(m[0]);
    ft_shape_model_destroy(m[1]);
}

/* load_mutated on g_cbuf (the model with components) */
static ft_status load_cmut(size_t off, uint32_t v, size_t cut, char *why, size_t cap)
{
    return load_mutated_buf(g_cbuf, g_clen, off, v, cut, why, cap);
}

/* The component section (versions 6 and 7): every field checked on load;
 * a version 5 file holds none; a version 6 file must, with at least one
 * part; a version 7 file must, empty without components. */
static void test_comp_sections(void **state)
{
    size_t c0 = g_len - 16, p0 = c0 + 8, e0 = p0 + 20;
    int k;
    uint32_t eye1 = ft_test_get_le32(g_cbuf + p0 + 8); /* points 32-63 */
    char why[256];
    ft_shape_model *m = NULL;
    (void)state;
    assert_int_equal(ft_test_get_le32(g_cbuf + c0), FT__ERTC_TAG);
    assert_int_equal(eye1, 0x3fu << 4); /* 36-41 */
    assert_int_equal(load_cmut(c0, 0x12345678u, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_cmut(c0 + 4, 0, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_cmut(c0 + 4, 9, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "component count"));
    /* g_cbuf's components were trained with the default pts_origin 1 */
    assert_int_equal(ft_test_get_le32(g_cbuf + p0), FT__ERTC_TWIN | FT__ERTC_PTS1);
    assert_int_equal(load_cmut(p0, 8, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "flags"));
    assert_int_equal(load_cmut(p0 + 12, 1u << 4, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "beyond 67"));
    assert_int_equal(load_cmut(p0 + 8, 1u << 4, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "1 points"));
    assert_int_equal(load_cmut(p0 + 8, eye1 | 1u << 10, 0, why, sizeof why),
                     FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "mirror"));
    assert_int_equal(load_cmut(p0 + 16, 6, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_cmut(p0 + 16, 0x7ffffff0u, 0, why, sizeof why),
                     FT_ERR_TRUNCATED);
    /* the part's cascade: its own section's checks, and anchors on the part */
    assert_int_equal(load_cmut(e0, 0, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_int_equal(load_cmut(e0 + 32 + 12, 0, 0, why, sizeof why), FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "anchored off"));
    assert_int_equal(load_cmut(e0 + 32 + 12, 68, 0, why, sizeof why), FT_ERR_CORRUPT);
    {   /* its splits (at most 256 features): u8 indices */
        const ft__ert *pe;
        size_t sp;
        uint32_t w, nf;
        assert_int_equal(ft_shape_model_load_mem(g_cbuf, g_clen, &m), FT_OK);
        pe = ft__model_ertc(m)->p[0].e;
        nf = (uint32_t)pe->n_feat;
        assert_true(nf <= 256);
        sp = e0 + 32 + 12 + (size_t)nf * 12 + (size_t)pe->n_basis * FT__SM_DIM * 4;
        w = ft_test_get_le32(g_cbuf + sp);
        assert_int_equal(w & 0xffu, pe->st[0].fa[0]);
        assert_int_equal(w >> 8 & 0xffu, pe->st[0].fb[0]);
        ft_shape_model_destroy(m);
        m = NULL;
        assert_int_equal(load_cmut(sp, (w & ~0xffu) | nf, 0, why, sizeof why),
                         FT_ERR_CORRUPT);
        assert_non_null(strstr(why, "feature index"));
    }
    /* cut short, bytes left over */
    {
        ft_status st = load_cmut(e0 + 100, 0, 8, why, sizeof why);
        assert_true(st == FT_ERR_TRUNCATED || st == FT_ERR_CORRUPT);
    }
    assert_int_equal(load_cmut(g_clen - 12, 0, 4, why, sizeof why), FT_ERR_TRUNCATED);
    /* the empty section of a model without components: read as none */
    assert_int_equal(ft_test_get_le32(g_buf + c0), FT__ERTC_TAG);
    assert_int_equal(ft_test_get_le32(g_buf + c0 + 4), 0);
    assert_int_equal(ft_shape_model_load_mem(g_buf, g_len, &m), FT_OK);
    assert_null(ft__model_ertc(m));
    ft_shape_model_destroy(m);
    m = NULL;
    /* version 7 without it (a file cut where it begins): truncated */
    assert_int_equal(load_mutated_buf(g_buf, g_len, c0, 0, 8, why, sizeof why),
                     FT_ERR_TRUNCATED);
    assert_non_null(strstr(why, "component section"));
    /* the older forms: version 5 has no component section (the bytes after
     * the cascade), version 6 must hold one with a part */
    {
        uint8_t *b5, *b6;
        size_t l5, l6;
        assert_int_equal(ft_shape_model_load_mem(g_cbuf, g_clen, &m), FT_OK);
        /* version 6 holds no FT__ERTC_PTS1 */
        assert_int_equal(ft__shape_model_encode_version(m, 6, &b6, &l6),
                         FT_ERR_INVALID_ARG);
        for (k = 0; k < m->comp->n; k++)
            m->comp->p[k].flags &= ~FT__ERTC_PTS1;
        assert_int_equal(ft__shape_model_encode_version(m, 6, &b6, &l6), FT_OK);
        assert_int_equal(ft__shape_model_encode_version(m, 5, &b5, &l5), FT_OK);
        ft_shape_model_destroy(m);
        m = NULL;
        assert_int_equal(ft_test_get_le32(b6 + 4), 6);
        assert_int_equal(load_mutated_buf(b6, l6, 4, 6, 0, why, sizeof why), FT_OK);
        assert_int_equal(load_mutated_buf(b6, l6, l5 - 8 + 8, FT__ERTC_TWIN | FT__ERTC_PTS1,
                                          0, why, sizeof why),
                         FT_ERR_CORRUPT);
        assert_non_null(strstr(why, "flags"));
        assert_int_equal(load_mutated_buf(b6, l6, 4, 5, 0, why, sizeof why),
                         FT_ERR_CORRUPT);
        assert_non_null(strstr(why, "unexpected bytes"));
        assert_int_equal(load_mutated_buf(b5, l5, 4, 6, 0, why, sizeof why),
                         FT_ERR_TRUNCATED);
        assert_non_null(strstr(why, "component section"));
        /* version 6: no empty section; no version 6 without components */
        assert_int_equal(load_mutated_buf(b6, l6, l5 - 4, 0, 0, why, sizeof why),
                         FT_ERR_CORRUPT);
        assert_non_null(strstr(why, "component count"));
        free(b6);
        assert_int_equal(ft__shape_model_encode_version(g_m, 6, &b6, &l6),
                         FT_ERR_INVALID_ARG);
        assert_null(b6);
        free(b5);
    }
}

/* grey at (x, y) of a one-channel image, nearest pixel, clamped */
static int grey_at(const ft_image *im, double x, double y)
{
    int ix = (int)lround(x), iy = (int)lround(y);
    ix = ix < 0 ? 0 : ix >= im->width ? im->width - 1 : ix;
    iy = iy < 0 ? 0 : iy >= im->height ? im->height - 1 : iy;
    return ft_image_px(im, ix, iy)[0];
}

/* points of d whose pixel is darker than the mean of the pixels 7 px away
 * in four directions (draw_face's landmark blobs are 2-3 px wide) */
static int dark_points(const ft__ert_face *d)
{
    int i, n = 0;
    for (i = 0; i < 68; i++) {
        double x = d->gt[2 * i], y = d->gt[2 * i + 1];
        int ring = grey_at(d->grey, x + 7, y) + grey_at(d->grey, x - 7, y) +
                   grey_at(d->grey, x, y + 7) + grey_at(d->grey, x, y - 7);
        n += 4 * grey_at(d->grey, x, y) < ring;
    }
    return n;
}

/* drawn face f as the cascade training reads it: grey, its points */
static void load_ert_face(int f, ft__ert_face *out)
{
    char path[600];
    ft_image *im = NULL;
    int i;
    memset(out, 0, sizeof *out);
    snprintf(path, sizeof path, "%s/f%02d.png", g_dir, f);
    assert_int_equal(ft_image_load(path, NULL, &im), FT_OK);
    assert_int_equal(ft_image_convert(im, 1, &out->grey), FT_OK);
    ft_image_destroy(im);
    for (i = 0; i < 68; i++) {
        out->gt[2 * i] = g_gt[f].pt[i].x;
        out->gt[2 * i + 1] = g_gt[f].pt[i].y;
    }
}

/* The synthetic variants (ert_augment): each is its face warped with its
 * points (draw_face's dark landmark blobs stay under the moved points, and
 * not under the unmoved ones), turned, stretched and relit differently from
 * the others, drawn from the seed and index alone (the same bytes again,
 * other bytes for another index); amount 0 only moves the face into the
 * canvas. Training with them gives other bytes than without and the same
 * bytes twice; the leaf regularisation is wired; bad values are refused. */
static void test_augment(void **state)
{
    double mean[FT__SM_DIM], rot[8], lum[8];
    ft_shape_train_opts o;
    ft_shape_model *a = NULL, *b = NULL;
    uint8_t *ba, *bb;
    size_t la, lb;
    int f, v, i, nr = 0, moved = 0, unmoved = 0;
    (void)state;
    for (i = 0; i < FT__SM_DIM; i++)
        mean[i] = g_m->mean[i];
    for (f = 0; f < 4; f++) {
        ft__ert_face src, d0;
        load_ert_face(f, &src);
        /* amount 0: the same pixels and points, moved by one shift */
        assert_int_equal(ft__ert_aug_face(&src, mean, 0, 0, 7, f, &d0), FT_OK);
        {
            double sx = d0.gt[0] - src.gt[0], sy = d0.gt[1] - src.gt[1];
            int same = 0;
            for (i = 0; i < 68; i++) {
                assert_true(fabs(d0.gt[2 * i] - src.gt[2 * i] - sx) < 1e-6);
                assert_true(fabs(d0.gt[2 * i + 1] - src.gt[2 * i + 1] - sy) < 1e-6);
                same += abs(grey_at(d0.grey, src.gt[2 * i] + sx, src.gt[2 * i + 1] + sy) -
                            grey_at(src.grey, src.gt[2 * i], src.gt[2 * i + 1])) <= 1;
            }
            assert_true(same >= 66); /* sub-pixel shift: rounding */
        }
        ft_image_destroy(d0.grey);
        for (v = 0; v < 2; v++, nr++) {
            ft__ert_face d, d2, d3, un;
            ft__sim t;
            double s = 0;
            int x, y;
            assert_int_equal(ft__ert_aug_face(&src, mean, 1, 0, 7, 2 * f + v, &d), FT_OK);
            assert_int_equal(ft__ert_aug_face(&src, mean, 1, 0, 7, 2 * f + v, &d2), FT_OK);
            assert_int_equal(ft__ert_aug_face(&src, mean, 1, 0, 8, 2 * f + v, &d3), FT_OK);
            assert_int_equal(d.grey->width, d2.grey->width);
            assert_int_equal(d.grey->height, d2.grey->height);
            for (y = 0; y < d.grey->height; y++)
                assert_memory_equal(ft_image_px(d.grey, 0, y), ft_image_px(d2.grey, 0, y),
                                    (size_t)d.grey->width);
            assert_memory_equal(d.gt, d2.gt, sizeof d.gt);
            assert_true(memcmp(d.gt, d3.gt, sizeof d.gt) != 0); /* other seed */
            /* the points moved with the image: the blobs are under them */
            moved += dark_points(&d);
            /* ... and not under the points moved by the canvas shift only */
            un = d;
            {
                double cx = 0, cy = 0, ox = 0, oy = 0;
                for (i = 0; i < 68; i++) {
                    cx += src.gt[2 * i] / 68;
                    cy += src.gt[2 * i + 1] / 68;
                    ox += d.gt[2 * i] / 68;
                    oy += d.gt[2 * i + 1] / 68;
                }
                for (i = 0; i < 68; i++) {
                    un.gt[2 * i] = src.gt[2 * i] - cx + ox;
                    un.gt[2 * i + 1] = src.gt[2 * i + 1] - cy + oy;
                }
            }
            unmoved += dark_points(&un);
            t = ft__sim_fit(src.gt, d.gt, NULL, FT__SM_NPTS);
            rot[nr] = atan2(t.b, t.a) * 180 / 3.141592653589793;
            for (y = 0; y < d.grey->height; y++)
                for (x = 0; x < d.grey->width; x++)
                    s += ft_image_px(d.grey, x, y)[0];
            lum[nr] = s / ((double)d.grey->width * d.grey->height);
            assert_true(fabs(rot[nr]) <= 15.5); /* +-15 degrees */
            ft_image_destroy(d.grey);
            ft_image_destroy(d2.grey);
            ft_image_destroy(d3.grey);
        }
        ft_image_destroy(src.grey);
    }
    print_message("variants: %d of %d points on their blobs, %d unmoved\n", moved,
                  68 * nr, unmoved);
    assert_true(moved >= 68 * nr * 9 / 10);
    assert_true(unmoved < moved * 3 / 4);
    {
        double rmin = 1e9, rmax = -1e9, lmin = 1e9, lmax = -1e9;
        for (i = 0; i < nr; i++) {
            rmin = fmin(rmin, rot[i]);
            rmax = fmax(rmax, rot[i]);
            lmin = fmin(lmin, lum[i]);
            lmax = fmax(lmax, lum[i]);
        }
        assert_true(rmax - rmin > 5);  /* turned differently */
        assert_true(lmax - lmin > 5);  /* relit differently */
    }
    /* training with them */
    train_opts(7, 1, &o);
    o.ert_augment = 2;
    o.ert_augment_starts = 2;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_OK);
    assert_int_equal(ft_shape_train(g_dir, &o, &b), FT_OK);
    assert_int_equal(ft_shape_model_encode(a, &ba, &la), FT_OK);
    assert_int_equal(ft_shape_model_encode(b, &bb, &lb), FT_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(ba, bb, la);
    assert_int_equal(la, g_len);
    assert_true(memcmp(ba, g_buf, la) != 0);
    free(ba);
    free(bb);
    ft_shape_model_destroy(a);
    ft_shape_model_destroy(b);
    a = b = NULL;
    train_opts(7, 1, &o);
    o.ert_leaf_reg = 50;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_OK);
    assert_int_equal(ft_shape_model_encode(a, &ba, &la), FT_OK);
    assert_true(memcmp(ba, g_buf, la) != 0);
    free(ba);
    ft_shape_model_destroy(a);
    a = NULL;
    ft_shape_train_opts_init(&o);
    assert_int_equal(o.ert_augment, 0);
    train_opts(7, 1, &o);
    o.ert_augment = 17;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
    o.ert_augment = 1;
    o.ert_augment_amount = -1;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
    o.ert_augment_amount = 1;
    o.ert_leaf_reg = -1;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
    o.ert_leaf_reg = 0;
    assert_int_equal(o.closed_eyes, 2);
    o.closed_eyes = 17;
    assert_int_equal(ft_shape_train(g_dir, &o, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
    o.closed_eyes = -1;
    assert_int_equal(ft_shape_train_components(g_dir, &o, g_m, &a), FT_ERR_INVALID_ARG);
    assert_null(a);
}

/* Synthetic variants for the component cascades (ft__ertc_train_opts.n_aug,
 * ert_comp_train.c: ert_train.c's warped and relit copies of each face with
 * their points, for the components of aug_which): the same bytes for a
 * seed whatever the thread count, other bytes than without (and the same
 * when only an untrained component asks for them); an eye model trained mostly on variants (16 of each
 * face's 17 starts) still takes the moved eyes of faces not trained on back
 * to the drawn ones (it would not if the variants' points were off their
 * pixels); bad values refused. */
static void test_comp_augment(void **state)
{
    ft__ert_face faces[NFACES];
    ft__ertc_train_opts o;
    ft__ertc *a = NULL, *b = NULL, *c = NULL;
    uint8_t *ba, *bb, *bc;
    size_t la, lb, lc;
    uint32_t rs = 4242;
    double e0 = 0, e1 = 0;
    int f;
    char detail[128];
    (void)state;
    for (f = 0; f < NFACES; f++)
        load_ert_face(f, &faces[f]);
    ft__ertc_train_opts_init(&o);
    assert_int_equal(o.n_aug, 2);
    assert_int_equal(o.aug_oversample, 5);
    assert_int_equal(o.aug_which, FT__ERTC_AUG_DEFAULT);
    o.which = FT__ERTC_EYE;
    o.size[0].n_stages = 4;
    o.size[0].n_trees = 40;
    o.size[0].n_basis = 8;
    o.oversample = 1;
    o.pts_origin = 0;
    o.threads = 1;
    o.n_aug = 4;
    o.aug_oversample = 4;
    o.aug_which = 0;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail), FT_OK);
    /* variants for the mouth only: the eye model as without */
    o.aug_which = FT__ERTC_MOUTH;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &c, detail, sizeof detail), FT_OK);
    assert_int_equal(ft__ertc_encode(a, 7, &ba, &la), FT_OK);
    assert_int_equal(ft__ertc_encode(c, 7, &bc, &lc), FT_OK);
    assert_int_equal(la, lc);
    assert_memory_equal(ba, bc, la);
    free(ba);
    free(bc);
    ft__ertc_free(c);
    c = NULL;
    o.aug_which = FT__ERTC_EYE | FT__ERTC_MOUTH;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &b, detail, sizeof detail), FT_OK);
    o.threads = 2;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &c, detail, sizeof detail), FT_OK);
    assert_int_equal(ft__ertc_encode(a, 7, &ba, &la), FT_OK);
    assert_int_equal(ft__ertc_encode(b, 7, &bb, &lb), FT_OK);
    assert_int_equal(ft__ertc_encode(c, 7, &bc, &lc), FT_OK);
    assert_int_equal(la, lb);
    assert_int_equal(lb, lc);
    assert_memory_equal(bb, bc, lb);
    assert_true(memcmp(ba + 8, bb + 8, la - 8) != 0);
    free(ba);
    free(bb);
    free(bc);
    for (f = 0; f < 8; f++) {
        ft_landmarks gt;
        ft_image *im = new_face(&rs, &gt);
        double s[FT__SM_DIM], r[FT__SM_DIM];
        assert_non_null(im);
        lm_to_shape(&gt, s);
        move_part(s, 36, 41, f & 4 ? 1.08 : 0.93, f & 1 ? 0.8 : -0.8, f & 2 ? 0.6 : -0.6);
        memcpy(r, s, sizeof r);
        ft__ertc_apply(g_m, b, im, r);
        e0 += part_err(s, &gt, 36, 41) / 8;
        e1 += part_err(r, &gt, 36, 41) / 8;
        ft_image_destroy(im);
    }
    print_message("eye model with variants, from moved true eyes: %.2f -> %.2f px\n", e0, e1);
    assert_true(e1 < 0.35 * e0); /* 0.18 of 1.07 px; with the variants' points left
                                  * unwarped 0.54 */
    ft__ertc_free(a);
    ft__ertc_free(b);
    ft__ertc_free(c);
    a = NULL;
    o.aug_which = 1u << 6;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    o.aug_which = FT__ERTC_EYE;
    o.n_aug = FT__AUG_MAX + 1;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    o.n_aug = 1;
    o.aug_oversample = 0;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    o.aug_oversample = 1;
    o.aug_amount = -1;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    assert_null(a);
    for (f = 0; f < NFACES; f++)
        ft_image_destroy(faces[f].grey);
}

/* The components' starts pulled toward the mean (ft__ertc_perturb.pull;
 * by default the mouth's only, 0.3): another share for the mouth leaves
 * the eye's bytes, changes the mouth's and the same bytes come again; a
 * share outside [0, 1] is refused. (Whether it
 * helps is a held-out question: on these drawn faces a mouth model
 * trained pulled and one trained without bring mouths moved 60-90% of the
 * way to the mean mouth back equally well.) */
static void test_comp_pull(void **state)
{
    ft__ert_face faces[NFACES];
    ft__ertc_train_opts o;
    ft__ertc *a = NULL, *b = NULL, *c = NULL;
    uint8_t *ba, *bb;
    size_t la, lb;
    int f, k;
    char detail[128];
    (void)state;
    for (f = 0; f < NFACES; f++)
        load_ert_face(f, &faces[f]);
    ft__ertc_train_opts_init(&o);
    for (k = 0; k < 6; k++)
        assert_true(o.perturb[k].pull == (k == 2 ? 0.3f : 0.0f));
    o.which = FT__ERTC_EYE | FT__ERTC_MOUTH;
    for (k = 0; k < 3; k += 2) {
        o.size[k].n_stages = 4;
        o.size[k].n_trees = 40;
        o.size[k].n_basis = 8;
        o.size[k].n_chroma = 0; /* (version 7 sections below) */
    }
    o.oversample = 6;
    o.pts_origin = 0;
    o.threads = 1;
    o.n_aug = 0;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail), FT_OK);
    o.perturb[2].pull = 1.0f;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &b, detail, sizeof detail), FT_OK);
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &c, detail, sizeof detail), FT_OK);
    for (k = 0; k < 2; k++) {
        assert_int_equal(ft__ert_encode(a->p[k].e, 7, &ba, &la), FT_OK);
        assert_int_equal(ft__ert_encode(b->p[k].e, 7, &bb, &lb), FT_OK);
        assert_int_equal(la, lb);
        if (k == 0)
            assert_memory_equal(ba, bb, la);
        else
            assert_true(memcmp(ba, bb, la) != 0);
        free(ba);
        assert_int_equal(ft__ert_encode(c->p[k].e, 7, &ba, &la), FT_OK);
        assert_memory_equal(ba, bb, la);
        free(ba);
        free(bb);
    }
    ft__ertc_free(a);
    ft__ertc_free(b);
    ft__ertc_free(c);
    a = NULL;
    o.perturb[2].pull = 1.5f;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    o.perturb[2].pull = -0.1f;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    assert_null(a);
    for (f = 0; f < NFACES; f++)
        ft_image_destroy(faces[f].grey);
}

/* upper-lid gap of eye e (0: points 36-41, 1: 42-47): the mean of the
 * two lid-pair distances */
static double lid_gap(const double *s, int e)
{
    int a = 36 + 6 * e;
    return (hypot(s[2 * (a + 1)] - s[2 * (a + 5)], s[2 * (a + 1) + 1] - s[2 * (a + 5) + 1]) +
            hypot(s[2 * (a + 2)] - s[2 * (a + 4)], s[2 * (a + 2) + 1] - s[2 * (a + 4) + 1])) / 2;
}

/* Closed-eye variants (ert_closed.c): each is its face with the eyes
 * closed part way by the rig (both lids toward the corner line, the gap
 * down to shut, every point but the lids' and the brows' where it was,
 * draw_face's dark lid blobs
 * moved with the points, `open` the face's own points), the same bytes for
 * a seed and index and others for another seed. Trained into the eye
 * model (n_closed): the same bytes for any thread count, and for a
 * component that does not take them the bytes without; on closed eyes of
 * faces not trained on, started from the open eye (as the face cascade
 * leaves a shut eye), the model trained with them closes the lids most of
 * the way where the one without leaves them open. */
static void test_comp_closed(void **state)
{
    ft__ert_face faces[NFACES];
    ft__ertc_train_opts o;
    ft__ertc *a = NULL, *b = NULL, *c = NULL;
    uint8_t *ba, *bb;
    size_t la, lb;
    uint32_t rs = 777;
    double open[FT__SM_DIM], g_a = 0, g_b = 0, g_t = 0, g_o = 0, min_ratio = 1;
    int f, i, v, moved = 0;
    char detail[128];
    (void)state;
    for (f = 0; f < NFACES; f++)
        load_ert_face(f, &faces[f]);
    for (f = 0; f < 4; f++)
        for (v = 0; v < 4; v++) {
            ft__ert_face d, d2, d3;
            int e;
            assert_int_equal(ft__ert_closed_face(&faces[f], 7, 4 * f + v, &d, open), FT_OK);
            assert_non_null(d.grey);
            assert_memory_equal(open, faces[f].gt, sizeof open);
            for (i = 0; i < 68; i++) {
                int lid = (i >= 37 && i <= 38) || (i >= 40 && i <= 41) ||
                          (i >= 43 && i <= 44) || (i >= 46 && i <= 47);
                double m = hypot(d.gt[2 * i] - open[2 * i], d.gt[2 * i + 1] - open[2 * i + 1]);
                /* (the lid's field may reach a brow's inner end: its
                 * point moves with the pixels) */
                if (lid)
                    moved += m > 0.3;
                else if (i < 17 || i > 26)
                    assert_true(m < 1e-3);
            }
            for (e = 0; e < 2; e++) {
                double r = lid_gap(d.gt, e) / lid_gap(open, e);
                assert_true(r <= 1.0 + 1e-6);
                if (r < min_ratio)
                    min_ratio = r;
            }
            /* the lid blobs went down with the points (dark_points counts
             * every drawn point whose pixel is dark) */
            assert_true(dark_points(&d) >= 60);
            assert_int_equal(ft__ert_closed_face(&faces[f], 7, 4 * f + v, &d2, open), FT_OK);
            assert_int_equal(ft__ert_closed_face(&faces[f], 8, 4 * f + v, &d3, open), FT_OK);
            assert_memory_equal(d.grey->data, d2.grey->data,
                                (size_t)d.grey->stride * (size_t)d.grey->height);
            assert_memory_equal(d.gt, d2.gt, sizeof d.gt);
            assert_true(memcmp(d.gt, d3.gt, sizeof d.gt) != 0);
            ft_image_destroy(d.grey);
            ft_image_destroy(d2.grey);
            ft_image_destroy(d3.grey);
        }
    print_message("closed variants: the smallest lid gap %.2f of the face's\n", min_ratio);
    assert_true(moved >= 80); /* of 128 lid points */
    assert_true(min_ratio < 0.15);

    ft__ertc_train_opts_init(&o);
    assert_int_equal(o.closed_which, FT__ERTC_EYE);
    o.which = FT__ERTC_EYE;
    o.size[0].n_stages = 4;
    o.size[0].n_trees = 40;
    o.size[0].n_basis = 8;
    o.oversample = 2;
    o.pts_origin = 0;
    o.threads = 1;
    o.n_aug = 0;
    o.n_closed = 0;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail), FT_OK);
    /* variants asked for the mouth only: the eye model's bytes as without */
    o.n_closed = 4;
    o.closed_oversample = 3;
    o.closed_which = FT__ERTC_MOUTH;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &b, detail, sizeof detail), FT_OK);
    assert_int_equal(ft__ert_encode(a->p[0].e, 7, &ba, &la), FT_OK);
    assert_int_equal(ft__ert_encode(b->p[0].e, 7, &bb, &lb), FT_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(ba, bb, la);
    free(bb);
    ft__ertc_free(b);
    o.closed_which = FT__ERTC_EYE;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &b, detail, sizeof detail), FT_OK);
    o.threads = 2;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &c, detail, sizeof detail), FT_OK);
    assert_int_equal(ft__ert_encode(b->p[0].e, 7, &bb, &lb), FT_OK);
    assert_true(la != lb || memcmp(ba, bb, la) != 0);
    free(ba);
    assert_int_equal(ft__ert_encode(c->p[0].e, 7, &ba, &la), FT_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(ba, bb, la);
    free(ba);
    free(bb);
    /* faces not trained on, their eyes shut to 0.3 or less of the gap */
    for (f = 0; f < 12; f++) {
        ft_landmarks gt;
        ft__ert_face src, d;
        double ra[FT__SM_DIM], rb[FT__SM_DIM];
        int e, idx;
        memset(&src, 0, sizeof src);
        src.grey = new_face(&rs, &gt);
        assert_non_null(src.grey);
        for (i = 0; i < 68; i++) {
            src.gt[2 * i] = gt.pt[i].x;
            src.gt[2 * i + 1] = gt.pt[i].y;
        }
        for (idx = 1000 * (f + 1);; idx++) {
            assert_int_equal(ft__ert_closed_face(&src, 99, idx, &d, open), FT_OK);
            assert_non_null(d.grey);
            if (lid_gap(d.gt, 0) < 0.3 * lid_gap(open, 0) &&
                lid_gap(d.gt, 1) < 0.3 * lid_gap(open, 1))
                break;
            ft_image_destroy(d.grey);
        }
        memcpy(ra, open, sizeof ra);
        memcpy(rb, open, sizeof rb);
        ft__ertc_apply(g_m, a, d.grey, ra);
        ft__ertc_apply(g_m, b, d.grey, rb);
        for (e = 0; e < 2; e++) {
            g_o += lid_gap(open, e) / 24;
            g_t += lid_gap(d.gt, e) / 24;
            g_a += lid_gap(ra, e) / 24;
            g_b += lid_gap(rb, e) / 24;
        }
        ft_image_destroy(d.grey);
        ft_image_destroy(src.grey);
    }
    print_message("shut eyes: lid gap open %.2f px, truth %.2f, eye model without the "
                  "variants %.2f, with %.2f\n", g_o, g_t, g_a, g_b);
    assert_true(fabs(g_b - g_t) < 0.5 * fabs(g_a - g_t));
    ft__ertc_free(a);
    ft__ertc_free(b);
    ft__ertc_free(c);
    a = NULL;
    o.n_closed = FT__AUG_MAX + 1;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    o.n_closed = 2;
    o.closed_pull = 1.5f;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    o.closed_pull = 1;
    o.closed_oversample = 0;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &a, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    assert_null(a);
    for (f = 0; f < NFACES; f++)
        ft_image_destroy(faces[f].grey);
}

static ft_image *new_face_rgb(uint32_t *rs, ft_landmarks *gt)
{
    ft_test_face_params p;
    float c1 = rnd(rs), c2 = rnd(rs), c3 = rnd(rs);
    ft_test_face_default(&p, 80 + 8 * (c1 - 0.5f), 78 + 8 * (c2 - 0.5f), 90 + 20 * c3);
    p.mouth_h *= 0.5f + 1.5f * rnd(rs);
    p.mouth_w *= 0.8f + 0.4f * rnd(rs);
    p.mouth_y *= 0.9f + 0.2f * rnd(rs);
    ft_test_face(&p, gt);
    return draw_face_ex(gt, 1);
}

/* Chroma feature points (ft__ert.n_chroma): the chroma plane of a
 * training face is R - G + 128 (none for a grey photo) and the fit reads
 * the same floats from the photo itself (a grey photo: 128). A mouth model
 * trained with chroma points finds lips that only the chroma shows, where
 * the luma-only one cannot; it needs format 8 (version 7 refuses it, a
 * model of luma-only cascades stays version 7), round-trips, and a chroma
 * count past the feature count is refused. */
static void test_comp_chroma(void **state)
{
    ft__ert_face faces[NFACES];
    ft_landmarks gts[NFACES];
    ft__ertc_train_opts o;
    ft__ertc *lum = NULL, *chr = NULL, *back = NULL;
    ft_image *grey = NULL, *plane = NULL;
    uint8_t *b7, *b8, *b8b;
    size_t l7, l8, l8b;
    uint32_t rs = 777;
    double e0 = 0, el = 0, ec = 0;
    int f, i, k;
    char detail[128];
    (void)state;
    for (f = 0; f < NFACES; f++) {
        ft_image *im = new_face_rgb(&rs, &gts[f]);
        assert_non_null(im);
        memset(&faces[f], 0, sizeof faces[f]);
        assert_int_equal(ft_image_convert(im, 1, &faces[f].grey), FT_OK);
        assert_int_equal(ft__ert_chroma_plane(im, &faces[f].chroma), FT_OK);
        assert_non_null(faces[f].chroma);
        for (i = 0; i < 68; i++) {
            faces[f].gt[2 * i] = gts[f].pt[i].x;
            faces[f].gt[2 * i + 1] = gts[f].pt[i].y;
        }
        if (f == 0) {
            /* the plane, and the photo read as the plane */
            const uint8_t *p = ft_image_px(im, 40, 40);
            int c = (int)p[0] - (int)p[1] + 128;
            assert_int_equal(ft_image_px(faces[f].chroma, 40, 40)[0], c);
            for (k = 0; k < 200; k++) {
                double x = 2 + 150 * rnd(&rs), y = 2 + 150 * rnd(&rs);
                int fl = k & 1, box = k & 2 ? 3 : 1;
                assert_true(ft__ert_sample_chroma(im, x, y, box, fl) ==
                            ft__ert_sample(faces[f].chroma, x, y, box, fl));
            }
            assert_int_equal(ft_image_convert(im, 1, &grey), FT_OK);
            assert_int_equal(ft__ert_chroma_plane(grey, &plane), FT_OK);
            assert_null(plane); /* a grey photo has none */
            assert_true(ft__ert_sample_chroma(grey, 50.5, 60.25, 1, 0) == 128.0f);
            /* its last pixel too (a grey pixel has no second byte to read) */
            assert_true(ft__ert_sample_chroma(grey, SIDE - 1, SIDE - 1, 1, 0) == 128.0f);
        }
        ft_image_destroy(im);
    }
    ft__ertc_train_opts_init(&o);
    o.which = FT__ERTC_MOUTH;
    o.size[2].n_stages = 4;
    o.size[2].n_trees = 40;
    o.size[2].n_basis = 8;
    o.size[2].n_chroma = 0;
    o.n_feat = 100;
    o.oversample = 3;
    o.n_aug = 1;
    o.aug_oversample = 2;
    o.pts_origin = 0;
    o.threads = 2;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &lum, detail, sizeof detail), FT_OK);
    o.size[2].n_chroma = 60;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &chr, detail, sizeof detail), FT_OK);
    assert_int_equal(lum->p[0].e->n_chroma, 0);
    assert_int_equal(chr->p[0].e->n_chroma, 60);
    assert_int_equal(chr->p[0].e->n_feat, 160);
    for (f = 0; f < 8; f++) {
        ft_landmarks gt;
        ft_image *im = new_face_rgb(&rs, &gt);
        double s[FT__SM_DIM], a[FT__SM_DIM], b[FT__SM_DIM];
        assert_non_null(im);
        lm_to_shape(&gt, s);
        move_part(s, 48, 67, f & 4 ? 1.12 : 0.9, f & 1 ? 2.0 : -2.0, f & 2 ? 1.5 : -1.5);
        memcpy(a, s, sizeof a);
        memcpy(b, s, sizeof b);
        ft__ertc_apply(g_m, lum, im, a);
        ft__ertc_apply(g_m, chr, im, b);
        e0 += part_err(s, &gt, 48, 67) / 8;
        el += part_err(a, &gt, 48, 67) / 8;
        ec += part_err(b, &gt, 48, 67) / 8;
        if (f == 0) {
            /* the grey photo: every chroma point reads 128, the fit runs */
            ft_image *g1 = NULL;
            double c[FT__SM_DIM];
            memcpy(c, s, sizeof c);
            assert_int_equal(ft_image_convert(im, 1, &g1), FT_OK);
            ft__ertc_apply(g_m, chr, g1, c);
            for (i = 0; i < FT__SM_DIM; i++)
                assert_true(isfinite(c[i]));
            ft_image_destroy(g1);
        }
        ft_image_destroy(im);
    }
    print_message("isoluminant lips, from moved true mouths: %.2f px; the luma model "
                  "%.2f, with chroma points %.2f\n", e0, el, ec);
    assert_true(ec < 0.5 * e0);
    assert_true(ec < 0.6 * el);
    /* the file: version 8 only */
    assert_int_equal(ft__ertc_encode(chr, 7, &b7, &l7), FT_ERR_INVALID_ARG);
    assert_int_equal(ft__ertc_encode(lum, 7, &b7, &l7), FT_OK);
    free(b7);
    assert_int_equal(ft__ertc_encode(chr, 8, &b8, &l8), FT_OK);
    assert_int_equal(ft__ertc_decode(b8, l8, 8, &back, detail, sizeof detail), FT_OK);
    assert_int_equal(back->p[0].e->n_chroma, 60);
    assert_int_equal(ft__ertc_encode(back, 8, &b8b, &l8b), FT_OK);
    assert_int_equal(l8, l8b);
    assert_memory_equal(b8, b8b, l8);
    free(b8b);
    ft__ertc_free(back);
    back = NULL;
    /* the part's cascade at 28 (section tag, count; flags, mask, length),
     * its chroma count after its 32-byte header: past n_feat - 2 refused */
    assert_int_equal(ft__le_u32(b8 + 28 + 12), 160);
    assert_int_equal(ft__le_u32(b8 + 28 + 32), 60);
    ft__le_put_u32(b8 + 28 + 32, 159);
    assert_int_equal(ft__ertc_decode(b8, l8, 8, &back, detail, sizeof detail),
                     FT_ERR_CORRUPT);
    assert_non_null(strstr(detail, "chroma"));
    assert_null(back);
    free(b8);
    /* fewer than 2 luma points: refused */
    o.size[2].n_chroma = 99;
    o.n_feat = 1;
    assert_int_equal(ft__ertc_train(g_m, faces, NFACES, &o, &back, detail, sizeof detail),
                     FT_ERR_INVALID_ARG);
    assert_null(back);
    ft__ertc_free(lum);
    ft__ertc_free(chr);
    ft_image_destroy(grey);
    for (f = 0; f < NFACES; f++)
        ft__ert_face_free_planes(&faces[f]);
}

/* the offset of the first cascade section of tag `tag` in buf (the
 * face's: it comes first), 0 if none */
static size_t find_tag(const uint8_t *buf, size_t len, uint32_t tag)
{
    size_t k;
    for (k = 8; k + 4 <= len; k += 4)
        if (ft_test_get_le32(buf + k) == tag)
            return k;
    return 0;
}

/* The second runs (ft__ert.n_again, format version 9): by default the
 * training sets the face's cascade's last FT__ERT_AGAIN_FACE stages and
 * each part's chosen count (ft__ertc_second_runs), --no-second-pass none;
 * the trees are the same either way (the files differ by the counts
 * alone); with them the refinement brings moved true parts closer than
 * without; a version 8 file cannot hold them; a count above the
 * cascade's stages is refused on load; the file round-trips. */
static void test_second_runs(void **state)
{
    static const int lo[6] = {36, 42, 48, 17, 22, 27}, hi[6] = {41, 47, 67, 21, 26, 35};
    static const int want[5] = {5, 9, 3, 5, 4}; /* eye, mouth, brow, nose, jaw */
    ft_shape_train_opts o;
    ft_shape_model *a = NULL, *b = NULL, *back = NULL;
    ft_shape_model_info info;
    uint8_t *ba = NULL, *bb = NULL, *b2 = NULL, *b8 = NULL;
    size_t la, lb, l2, l8, off;
    uint32_t rs = 4711;
    double ea = 0, eb = 0, e0 = 0;
    char why[256];
    int k, f;
    (void)state;
    train_opts(7, 1, &o);
    o.components = 1;
    assert_int_equal(ft_shape_train_components(g_dir, &o, g_m, &a), FT_OK);
    o.second_pass = 0;
    assert_int_equal(ft_shape_train_components(g_dir, &o, g_m, &b), FT_OK);
    o.second_pass = 2;
    assert_int_equal(ft_shape_train_components(g_dir, &o, g_m, &back), FT_ERR_INVALID_ARG);
    assert_null(back);
    assert_non_null(strstr(ft_last_error(), "second_pass"));
    /* the counts */
    assert_int_equal(a->ert->n_stages, 4);
    assert_int_equal(a->ert->n_again, 4); /* (FT__ERT_AGAIN_FACE, at most all) */
    assert_int_equal(b->ert->n_again, 0);
    assert_int_equal(ft__model_ertc(a)->n, 5);
    for (k = 0; k < 5; k++) {
        assert_int_equal(ft__model_ertc(a)->p[k].e->n_again, want[k]);
        assert_int_equal(ft__model_ertc(b)->p[k].e->n_again, 0);
    }
    ft_shape_model_get_info(a, &info);
    assert_int_equal(info.version, 9);
    ft_shape_model_get_info(b, &info);
    assert_int_equal(info.version, 8);
    /* version 8 has no place for them */
    assert_int_equal(ft__shape_model_encode_version(a, 8, &b8, &l8), FT_ERR_INVALID_ARG);
    assert_null(b8);
    /* round trip; a count out of range refused */
    assert_int_equal(ft_shape_model_encode(a, &ba, &la), FT_OK);
    assert_int_equal(ft_shape_model_load_mem(ba, la, &back), FT_OK);
    assert_int_equal(ft_shape_model_encode(back, &b2, &l2), FT_OK);
    assert_int_equal(l2, la);
    assert_memory_equal(b2, ba, la);
    ft_free(b2);
    ft_shape_model_destroy(back);
    off = find_tag(ba, la, FT__ERT_TAG5);
    assert_true(off > 0);
    assert_int_equal(ft_test_get_le32(ba + off + 4), 4);  /* stages */
    assert_int_equal(ft_test_get_le32(ba + off + 36), 4); /* the count */
    assert_int_equal(load_mutated_buf(ba, la, off + 36, 4, 0, why, sizeof why), FT_OK);
    assert_int_equal(load_mutated_buf(ba, la, off + 36, 5, 0, why, sizeof why),
                     FT_ERR_CORRUPT);
    assert_non_null(strstr(why, "second-run stage count 5"));
    /* the same trees: without the counts, b's bytes */
    assert_int_equal(ft_test_model_no_again(a), 6);
    assert_int_equal(ft_shape_model_encode(a, &b2, &l2), FT_OK);
    assert_int_equal(ft_shape_model_encode(b, &bb, &lb), FT_OK);
    assert_int_equal(l2, lb);
    assert_memory_equal(b2, bb, lb);
    assert_int_equal(la, lb + 6 * 4);
    ft_free(b2);
    ft_free(bb);
    ft_shape_model_destroy(a);
    assert_int_equal(ft_shape_model_load_mem(ba, la, &a), FT_OK);
    ft_free(ba);
    /* closer from moved true parts */
    for (f = 0; f < 8; f++) {
        ft_landmarks gt;
        ft_image *im = new_face(&rs, &gt);
        double s[FT__SM_DIM], ra[FT__SM_DIM], rb[FT__SM_DIM];
        assert_non_null(im);
        lm_to_shape(&gt, s);
        for (k = 0; k < 6; k++)
            move_part(s, lo[k], hi[k], f & 4 ? 1.16 : 0.86,
                      (f & 1 ? 1 : -1) * (k == 2 ? 2.4 : 1.6), (f & 2 ? 1 : -1) * 1.2);
        memcpy(ra, s, sizeof ra);
        memcpy(rb, s, sizeof rb);
        ft__ertc_apply(a, ft__model_ertc(a), im, ra);
        ft__ertc_apply(b, ft__model_ertc(b), im, rb);
        for (k = 0; k < 6; k++) {
            e0 += part_err(s, &gt, lo[k], hi[k]) / 48;
            ea += part_err(ra, &gt, lo[k], hi[k]) / 48;
            eb += part_err(rb, &gt, lo[k], hi[k]) / 48;
        }
        /* FT__ERTC_SKIP_AGAIN: the refinement without them */
        memcpy(ra, s, sizeof ra);
        ft__ertc_apply_flags(a, ft__model_ertc(a), im, FT__ERTC_SKIP_AGAIN, ra);
        assert_memory_equal(ra, rb, sizeof ra);
        ft_image_destroy(im);
    }
    print_message("second runs: moved eyes, mouth, brows, nose %.3f px -> %.3f px "
                  "without them, %.3f px with them\n", e0, eb, ea);
    assert_true(ea < 0.95 * eb);
    ft_shape_model_destroy(a);
    ft_shape_model_destroy(b);
}

/* Files the training cannot use are skipped and told to opts.skip, each
 * once, on the calling thread: an unreadable .pts, a .pts without an
 * image, an image that does not load; the rest trains (ASM only and the
 * components' own pass over the photos). */
typedef struct skip_log {
    int n, pts_bad, lone, img_bad;
    char why[3][200];
} skip_log;

static void on_skip(void *user, const char *file, const char *why)
{
    skip_log *l = user;
    const char *b = strrchr(file, '/');
    b = b ? b + 1 : file;
    assert_non_null(why);
    assert_true(why[0] != '\0' && !strchr(why, '\n'));
    if (!strcmp(b, "bad.pts")) {
        l->pts_bad++;
        snprintf(l->why[0], sizeof l->why[0], "%s", why);
    } else if (!strcmp(b, "lone.pts")) {
        l->lone++;
        snprintf(l->why[1], sizeof l->why[1], "%s", why);
    } else if (!strcmp(b, "broken.png")) {
        l->img_bad++;
        snprintf(l->why[2], sizeof l->why[2], "%s", why);
    }
    l->n++;
}

static void test_skipped_files(void **state)
{
    char dir[600], path[700], src[700];
    ft_shape_train_opts o;
    ft_shape_model *m = NULL;
    skip_log log;
    int f, pass;
    FILE *fp;
    (void)state;
    snprintf(dir, sizeof dir, "%s_skips", g_dir);
    mkdir(dir, 0777);
    for (f = 0; f < NFACES; f++) {
        static const char *const ext[] = {"png", "pts"};
        int e;
        for (e = 0; e < 2; e++) {
            uint8_t *buf = NULL;
            size_t len = 0;
            snprintf(src, sizeof src, "%s/f%02d.%s", g_dir, f, ext[e]);
            snprintf(path, sizeof path, "%s/f%02d.%s", dir, f, ext[e]);
            assert_int_equal(ft_read_file(src, (size_t)1 << 20, &buf, &len), FT_OK);
            assert_int_equal(ft_write_file_atomic(path, buf, len), FT_OK);
            if (e == 1) { /* lone.pts and broken.pts: a good face's points */
                snprintf(path, sizeof path, "%s/%s.pts", dir, f ? "broken" : "lone");
                if (f < 2)
                    assert_int_equal(ft_write_file_atomic(path, buf, len), FT_OK);
            }
            ft_free(buf);
        }
    }
    snprintf(path, sizeof path, "%s/bad.pts", dir);
    assert_non_null(fp = fopen(path, "w"));
    fputs("version: 1\nn_points: 68\n{\n1 2\n}\n", fp);
    fclose(fp);
    snprintf(path, sizeof path, "%s/bad.png", dir);
    assert_non_null(fp = fopen(path, "w"));
    fputs("never read", fp);
    fclose(fp);
    snprintf(path, sizeof path, "%s/broken.png", dir);
    assert_non_null(fp = fopen(path, "w"));
    fputs("\x89PNG\r\n\x1a\n not the rest of one", fp);
    fclose(fp);

    for (pass = 0; pass < 2; pass++) {
        train_opts(7, pass, &o);
        memset(&log, 0, sizeof log);
        o.skip = on_skip;
        o.user = &log;
        if (pass == 0) {       /* the ASM alone: the listing and the load pass */
            assert_int_equal(ft_shape_train(dir, &o, &m), FT_OK);
        } else {               /* the components read the photos themselves */
            o.components = 1;
            o.closed_eyes = 0;
            o.second_pass = 0;
            assert_int_equal(ft_shape_train_components(dir, &o, g_m, &m), FT_OK);
        }
        print_message("pass %d skipped %d: bad.pts: %s | lone.pts: %s | broken.png: %s\n",
                      pass, log.n, log.why[0], log.why[1], log.why[2]);
        assert_int_equal(log.n, 3);
        assert_int_equal(log.pts_bad, 1);
        assert_int_equal(log.lone, 1);
        assert_int_equal(log.img_bad, 1);
        assert_non_null(strstr(log.why[1], "no lone.jpg, .png or .jpeg beside it"));
        assert_non_null(m);
        ft_shape_model_destroy(m);
        m = NULL;
    }
    /* without a callback the same training goes on quietly */
    train_opts(7, 0, &o);
    assert_int_equal(ft_shape_train(dir, &o, &m), FT_OK);
    ft_shape_model_destroy(m);
}

/* argv[1]: "cascade", "components" or "threads" runs that part (three
 * ctest tests, in parallel: each well under the timeout; "threads", the
 * training on 1-3 threads, is labelled threads and runs under
 * ThreadSanitizer in .ci/run, where the others take minutes); none: every
 * test */
int main(int argc, char **argv)
{
    const struct CMUnitTest cascade[] = {
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_train_options),
        cmocka_unit_test(test_fit_improves),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_leaf_forms),
        cmocka_unit_test(test_bad_sections),
        cmocka_unit_test(test_methods),
        cmocka_unit_test(test_track),
        cmocka_unit_test(test_mirror),
        cmocka_unit_test(test_asm_retry),
        cmocka_unit_test(test_lost_box),
        cmocka_unit_test(test_fit_face_pick),
        cmocka_unit_test(test_fit_face_eyes),
        cmocka_unit_test(test_pts_origin),
        cmocka_unit_test(test_pts_origin_cascade),
        cmocka_unit_test(test_augment),
        cmocka_unit_test(test_skipped_files),
    };
    const struct CMUnitTest components[] = {
        cmocka_unit_test(test_components),
        cmocka_unit_test(test_comp_sections),
        cmocka_unit_test(test_comp_augment),
        cmocka_unit_test(test_comp_pull),
        cmocka_unit_test(test_comp_closed),
        cmocka_unit_test(test_comp_chroma),
        cmocka_unit_test(test_second_runs),
    };
    const struct CMUnitTest threads[] = {
        cmocka_unit_test(test_deterministic_threads),
    };
    const char *half = argc > 1 ? argv[1] : "";
    int rc = 0;
    if (*half && strcmp(half, "cascade") && strcmp(half, "components") &&
        strcmp(half, "threads")) {
        fprintf(stderr, "usage: test_shape_ert [cascade|components|threads]\n");
        return 2;
    }
    /* each part its own training folder (they run at the same time) */
    snprintf(g_dir, sizeof g_dir, "%s/faces%s%s", FT_TMP_DIR, *half ? "_" : "", half);
    if (!*half || !strcmp(half, "cascade"))
        rc |= cmocka_run_group_tests_name("cascade", cascade, setup, teardown);
    if (!*half || !strcmp(half, "threads"))
        rc |= cmocka_run_group_tests_name("threads", threads, setup_cascade, teardown);
    if (!*half || !strcmp(half, "components"))
        rc |= cmocka_run_group_tests_name("components", components, setup, teardown);
    return rc;
}
