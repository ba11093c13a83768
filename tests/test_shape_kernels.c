/* Shape module: the SIMD kernels (picked at run time on x86-64 CPUs with
 * AVX2 + FMA) against the portable code they replace, on the committed
 * model's real profiles and on levels derived from synthetic images: the
 * Mahalanobis distance, a level's blur / gradients / cell histograms, and
 * the 2D descriptor; the fit's P^T W P, axpy and dot against their
 * formulas; the regression cascade's tree sums, basis projection and
 * grey samples against its portable code, exactly. All come from the one
 * kernel table (kernels.c). Where the CPU or the build has no SIMD kernels both
 * sides would run the portable code: the test skips (exit 77) there. */
#define _DEFAULT_SOURCE /* MAP_ANONYMOUS */
#include <math.h>
#include <sys/mman.h>
#include <unistd.h>

#include "ft_test.h"
#include "shape/ert_internal.h"
#include "shape/kernels.h"

#define MODEL FT_SOURCE_DIR "/models/shape68.ftsm"

static ft_shape_model *g_m;

static int setup(void **state)
{
    (void)state;
    return ft_shape_model_load(MODEL, &g_m) == FT_OK ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    ft_shape_model_destroy(g_m);
    return 0;
}

/* deterministic uniform numbers in [0, 1) */
static float next01(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (float)(*s >> 8) / 16777216.0f;
}

static void assert_close(float a, float b, float rel, const char *what, int k)
{
    float tol = rel * (fabsf(b) > 1.0f ? fabsf(b) : 1.0f);
    if (!(fabsf(a - b) <= tol))
        fail_msg("%s %d: %.7g (dispatched) vs %.7g (portable)", what, k, a, b);
}

static void test_prof_dist(void **state)
{
    uint32_t seed = 12345;
    float g[FT__SM_MAX_DESC];
    int l, i, j, t, checked = 0;
    (void)state;
    for (l = 0; l < g_m->n_levels; l++)
        for (i = 0; i < FT__SM_NPTS; i++) {
            const ft__profile *p = &g_m->prof[l * FT__SM_NPTS + i];
            for (t = 0; t < 4; t++) {
                /* t 0: the mean itself; 1: the mean along an eigenvector;
                 * 2, 3: random descriptors of unit length */
                float n = 0;
                for (j = 0; j < p->dim; j++)
                    g[j] = t == 0 ? p->mean[j]
                         : t == 1 && p->kind != FT__PROF_1D
                             ? p->mean[j] + 0.3f * p->evec[j]
                             : next01(&seed) - (p->kind == FT__PROF_1D ? 0.5f : 0.0f);
                for (j = 0; j < p->dim && t >= 2; j++)
                    n += g[j] * g[j];
                for (j = 0; j < p->dim && t >= 2; j++)
                    g[j] /= sqrtf(n);
                assert_close(ft__prof_dist(p, g), ft__prof_dist_portable(p, g), 1e-4f,
                             "profile distance", l * FT__SM_NPTS + i);
                checked++;
            }
        }
    assert_int_equal(checked, 4 * g_m->n_levels * FT__SM_NPTS);
}

/* A level of w x h with its buffers, the derived images from a smooth
 * random image plus edges, cells limited to roi (or all of it). */
typedef struct {
    ft__level L;
    float *block, *hsum, *raw;
} level_t;

static void level_make(level_t *lv, int w, int h, const int *roi, uint32_t seed)
{
    size_t np = (size_t)w * h, nb = (size_t)g_m->patch_bins;
    int x, y;
    memset(lv, 0, sizeof *lv);
    lv->block = calloc(np * (4 + nb) + np * nb + 2 * (size_t)w * nb, sizeof(float));
    assert_non_null(lv->block);
    lv->L.w = w;
    lv->L.h = h;
    lv->L.img = lv->block;
    lv->L.mag = lv->L.img + np;
    lv->L.ori = lv->L.mag + np;
    lv->L.cells = lv->L.ori + np;
    lv->raw = lv->L.cells + np * nb;
    lv->hsum = lv->raw + np;
    lv->L.rx0 = roi ? roi[0] : 0;
    lv->L.ry0 = roi ? roi[1] : 0;
    lv->L.rx1 = roi ? roi[2] : w - 1;
    lv->L.ry1 = roi ? roi[3] : h - 1;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            float v = 100.0f + 60.0f * sinf(0.21f * x + 0.13f * y) +
                      40.0f * (((x / 7) + (y / 5)) & 1) + 10.0f * next01(&seed);
            lv->raw[(size_t)y * w + x] = v;
        }
}

static void test_derive_and_descriptor(void **state)
{
    static const int sizes[][2] = {{48, 48}, {96, 96}, {37, 50}, {9, 13}};
    size_t si;
    (void)state;
    for (si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
        int w = sizes[si][0], h = sizes[si][1], r, k;
        for (r = 0; r < 2; r++) {
            /* r 1: cells only inside a rectangle, as level 0 of a fit */
            int roi[4] = {w / 5, h / 4, w - 1 - w / 6, h - 1 - h / 5};
            level_t a, b;
            size_t np = (size_t)w * h, nb = (size_t)g_m->patch_bins, i;
            int x, y;
            level_make(&a, w, h, r ? roi : NULL, 7u + (uint32_t)si);
            level_make(&b, w, h, r ? roi : NULL, 7u + (uint32_t)si);
            ft__level_derive_ex(g_m, &a.L, a.raw, a.hsum, 0);
            ft__level_derive_ex(g_m, &b.L, b.raw, b.hsum, 1);
            for (i = 0; i < np; i++) {
                assert_close(a.L.img[i], b.L.img[i], 1e-6f, "blurred pixel", (int)i);
                assert_close(a.L.mag[i], b.L.mag[i], 1e-5f, "gradient magnitude", (int)i);
            }
            /* orientation bins agree but for pixels whose bin position sits
             * at the wrap-around, where 7.9999 and 0 are the same bin */
            for (i = 0; i < np; i++) {
                float d = fabsf(a.L.ori[i] - b.L.ori[i]);
                if (d > 4.0f)
                    d = 8.0f - d;
                assert_close(d, 0.0f, 1e-3f, "orientation bin", (int)i);
            }
            for (y = a.L.ry0; y <= a.L.ry1; y++)
                for (x = a.L.rx0; x <= a.L.rx1; x++)
                    for (i = 0; i < nb; i++) {
                        size_t q = ((size_t)y * w + x) * nb + i;
                        /* running sums in another order: relative to the
                         * cell's total magnitude */
                        assert_close(a.L.cells[q], b.L.cells[q], 1e-3f, "cell histogram",
                                     (int)q);
                    }
            /* descriptors on the same (portable) level, inside and at the
             * borders, where the cells clamp; with the model's 3 x 3 cells
             * and with the 1, 2 and 4 the SIMD kernel also unrolls for (the
             * level's cell histograms do not depend on the cell count) */
            for (k = 0; k < 4 * 40; k++) {
                float da[FT__SM_MAX_DESC], db[FT__SM_MAX_DESC];
                ft_shape_model mc = *g_m;
                int u = k % 40 < 4 ? (k & 1 ? w - 1 : 0) : (k * 7919) % w;
                int v = k % 40 < 4 ? (k & 2 ? h - 1 : 0) : (k * 104729) % h;
                int d, j;
                static const int cells[4] = {0, 1, 2, 4};
                mc.patch_cells = k < 40 ? g_m->patch_cells : cells[k / 40];
                d = mc.patch_cells * mc.patch_cells * mc.patch_bins;
                ft__desc2d(&mc, &b.L, u, v, da);
                ft__desc2d_portable(&mc, &b.L, u, v, db);
                for (j = 0; j < d; j++)
                    assert_close(da[j], db[j], 1e-5f, "descriptor value", k * d + j);
            }
            free(a.block);
            free(b.block);
        }
    }
}

/* The fit's kernels from the same table (P^T W P, axpy, dot over the shape
 * coordinates) against the plain double formulas, on the model's modes. */
static void test_fit_kernels(void **state)
{
    const ft__shape_kernels *K = ft__kern();
    uint32_t seed = 99;
    int k = g_m->n_modes - g_m->n_modes % 4, r, i, j, t;
    double *pt, *ws, *A, w[FT__SM_NPTS], x[FT__SM_DIM], y[FT__SM_DIM], p[FT__SM_DIM];
    (void)state;
    assert_non_null(K->gram4);
    assert_non_null(K->axpy_dim);
    assert_non_null(K->dot_dim);
    assert_true(k >= 4);
    pt = calloc((size_t)FT__SM_DIM * k, sizeof *pt);
    ws = calloc((size_t)FT__SM_DIM * k, sizeof *ws);
    A = calloc((size_t)k * k, sizeof *A);
    assert_true(pt && ws && A);
    for (r = 0; r < FT__SM_DIM; r++)
        for (i = 0; i < k; i++)
            pt[(size_t)r * k + i] = g_m->modes[(size_t)i * FT__SM_DIM + r];
    for (i = 0; i < FT__SM_NPTS; i++)
        w[i] = 0.25 + next01(&seed);
    K->gram4(pt, w, k, A, ws);
    for (i = 0; i < k; i++)
        for (j = i; j < k; j++) {
            double s = 0;
            for (r = 0; r < FT__SM_DIM; r++)
                s += w[r / 2] * pt[(size_t)r * k + i] * pt[(size_t)r * k + j];
            if (!(fabs(A[(size_t)i * k + j] - s) <= 1e-12 * (fabs(s) > 1 ? fabs(s) : 1)))
                fail_msg("P^T W P [%d][%d]: %.17g (table) vs %.17g (formula)", i, j,
                         A[(size_t)i * k + j], s);
        }
    for (t = 0; t < 4; t++) {
        double a = 2.0 * next01(&seed) - 1.0, dot = 0, got;
        for (j = 0; j < FT__SM_DIM; j++) {
            x[j] = y[j] = 10.0 * next01(&seed) - 5.0;
            p[j] = g_m->modes[(size_t)t * FT__SM_DIM + j];
        }
        K->axpy_dim(x, a, p);
        for (j = 0; j < FT__SM_DIM; j++) {
            y[j] += a * p[j];
            if (!(fabs(x[j] - y[j]) <= 1e-12))
                fail_msg("axpy %d: %.17g (table) vs %.17g (formula)", j, x[j], y[j]);
        }
        for (j = 0; j < FT__SM_DIM; j++)
            dot += x[j] * p[j];
        got = K->dot_dim(x, p);
        if (!(fabs(got - dot) <= 1e-12 * (fabs(dot) > 1 ? fabs(dot) : 1)))
            fail_msg("dot: %.17g (table) vs %.17g (formula)", got, dot);
    }
    free(pt);
    free(ws);
    free(A);
}

/* The cascade's kernels (ert_fit.c) against its portable code, which they
 * must match bit for bit: the tree walks and leaf sums on random trees
 * (basis sizes below, at and above 64, not multiples of 8 too; depths 3-5)
 * and the basis projection on random rows with some sums zero. Also the
 * luma product table (every build) against the float formula for every
 * colour. */
static void test_ert_kernels(void **state)
{
    const ft__shape_kernels *K = ft__kern();
    static const int sizes[] = {40, 8, 13, 64, 77, 136, 12, 10, 14, 15, 16, 71};
    uint32_t seed = 7;
    size_t q;
    int r, g, b;
    (void)state;
    assert_non_null(K->ert_leaves);
    assert_non_null(K->ert_project);
    for (q = 0; q < sizeof sizes / sizeof sizes[0]; q++) {
        const int P = sizes[q], depth = 3 + (int)(q % 3), nt = 150, nf = 300;
        const int ns = (1 << depth) - 1, nl = 1 << depth;
        float vals[300], *thr = malloc(sizeof(float) * (size_t)nt * ns);
        float *basis = malloc(sizeof(float) * (size_t)P * FT__SM_DIM);
        uint16_t *fa = malloc(sizeof(uint16_t) * (size_t)nt * ns);
        uint16_t *fb = malloc(sizeof(uint16_t) * (size_t)nt * ns);
        int16_t *leaf = malloc(sizeof(int16_t) * (size_t)nt * nl * P);
        int32_t acc[FT__SM_DIM], ref[FT__SM_DIM];
        double c[FT__SM_DIM], d1[FT__SM_DIM], d2[FT__SM_DIM];
        int ks[FT__SM_DIM], nk = 0, i, k;
        assert_true(thr && basis && fa && fb && leaf);
        for (i = 0; i < nf; i++)
            vals[i] = 255 * next01(&seed);
        for (i = 0; i < nt * ns; i++) {
            fa[i] = (uint16_t)(next01(&seed) * nf);
            fb[i] = (uint16_t)(next01(&seed) * nf);
            thr[i] = 100 * next01(&seed) - 50;
        }
        for (i = 0; i < nt * nl * P; i++)
            leaf[i] = (int16_t)(65535 * next01(&seed) - 32768);
        for (i = 0; i < P * FT__SM_DIM; i++)
            basis[i] = 2 * next01(&seed) - 1;
        memset(acc, 0, sizeof acc);
        memset(ref, 0, sizeof ref);
        K->ert_leaves(vals, fa, fb, thr, leaf, nt, depth, P, acc);
        for (k = 0; k < nt; k++) {
            int node = 0, dd;
            for (dd = 0; dd < depth; dd++)
                node = 2 * node + 1 + (vals[fa[k * ns + node]] - vals[fb[k * ns + node]] >
                                       thr[k * ns + node]);
            for (i = 0; i < P; i++)
                ref[i] += leaf[((size_t)k * nl + (size_t)(node - ns)) * P + i];
        }
        for (i = 0; i < P; i++)
            if (acc[i] != ref[i])
                fail_msg("leaf sum P %d [%d]: %d (table) vs %d", P, i, acc[i], ref[i]);
        for (k = 0; k < P; k++)
            if (k % 5 != 2) { /* some rows left out, as zero sums are */
                c[nk] = (double)ref[k] * 1.25e-5f;
                ks[nk++] = k;
            }
        for (r = 0; r < 4; r++) {
            /* every coordinate, and ranges as a component's points give */
            static const int c0s[4] = {0, 72, 97, 131}, c1s[4] = {FT__SM_DIM, 84, 136, 134};
            for (i = 0; i < FT__SM_DIM; i++)
                d1[i] = d2[i] = 0;
            K->ert_project(c, ks, nk, basis, d1, c0s[r], c1s[r]);
            for (k = 0; k < nk; k++)
                for (i = c0s[r]; i < c1s[r]; i++)
                    d2[i] += c[k] * basis[(size_t)ks[k] * FT__SM_DIM + i];
            for (i = c0s[r]; i < c1s[r]; i++)
                if (memcmp(&d1[i], &d2[i], sizeof d1[i]))
                    fail_msg("projection P %d [%d]: %a (table) vs %a", P, i, d1[i], d2[i]);
        }
        free(thr);
        free(basis);
        free(fa);
        free(fb);
        free(leaf);
    }
    for (r = 0; r < 256; r++)
        for (g = 0; g < 256; g++)
            for (b = 0; b < 256; b++) {
                float want = 0.299f * r + 0.587f * g + 0.114f * b;
                float got = K->luma3[0][r] + K->luma3[1][g] + K->luma3[2][b];
                if (memcmp(&want, &got, sizeof want))
                    fail_msg("luma %d %d %d: %a (table) vs %a", r, g, b, got, want);
            }
}

/* The cascade's samples (ert_sample) against the scalar ft__ert_sample, bit
 * for bit: 3- and 4-channel images (views with padded rows too), points
 * inside, on the edges, far outside and NaN, every box filter size the
 * scalar code has, mirrored and not; each image's bytes once right after
 * and once right before an unreadable page, so that a read outside them
 * (which ASan does not see in a gather) crashes the test. */
static void test_ert_sample(void **state)
{
    const ft__shape_kernels *K = ft__kern();
    static const int dims[][4] = {/* w, h, channels, row padding */
                                  {2, 1, 3, 0}, {2, 2, 4, 0}, {3, 7, 3, 0},   {17, 5, 3, 5},
                                  {40, 33, 3, 0}, {40, 33, 4, 4}, {64, 48, 3, 1}};
    uint32_t seed = 11;
    size_t q;
    (void)state;
    assert_non_null(K->ert_sample);
    for (q = 0; q < sizeof dims / sizeof dims[0]; q++) {
        const int w = dims[q][0], h = dims[q][1], ch = dims[q][2];
        const ptrdiff_t stride = (ptrdiff_t)w * ch + dims[q][3];
        const size_t bytes = (size_t)stride * (size_t)(h - 1) + (size_t)w * ch;
        const size_t pg = (size_t)sysconf(_SC_PAGESIZE);
        const size_t span = (bytes + pg - 1) / pg * pg;
        uint8_t *map = mmap(NULL, span + 2 * pg, PROT_READ | PROT_WRITE,
                            MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        uint8_t *px;
        double shape[FT__SM_DIM];
        uint8_t anchor[64];
        float off[128], got[64], want;
        ft_image img;
        int i, f, flip, rep, end;
        assert_true(map != MAP_FAILED);
        assert_int_equal(mprotect(map, pg, PROT_NONE), 0);
        assert_int_equal(mprotect(map + pg + span, pg, PROT_NONE), 0);
        for (end = 0; end < 2; end++) {
            px = map + pg + (end ? span - bytes : 0);
            for (i = 0; i < (int)bytes; i++)
                px[i] = (uint8_t)(256 * next01(&seed));
            img.width = w;
            img.height = h;
            img.channels = ch;
            img.stride = stride;
            img.data = px;
            img.owns = 0;
            for (rep = 0; rep < 40; rep++) {
                for (i = 0; i < FT__SM_NPTS; i++) {
                    float u = next01(&seed);
                    /* mostly inside; some on the edges, far outside, NaN */
                    shape[2 * i] = u < 0.05f   ? -1e9
                                   : u < 0.1f  ? w - 1
                                   : u < 0.15f ? 0
                                               : (w + 6) * next01(&seed) - 3;
                    shape[2 * i + 1] = u > 0.97f   ? NAN
                                       : u > 0.93f ? 1e12
                                       : u > 0.9f  ? h - 1
                                                   : (h + 6) * next01(&seed) - 3;
                }
                for (i = 0; i < 64; i++) {
                    anchor[i] = (uint8_t)(FT__SM_NPTS * next01(&seed));
                    off[2 * i] = 0.4f * next01(&seed) - 0.2f;
                    off[2 * i + 1] = 0.4f * next01(&seed) - 0.2f;
                }
                for (f = 1; f <= 6; f++)
                    for (flip = 0; flip < 2; flip++) {
                        const double ta = 3 + 40 * next01(&seed), tb = 20 * next01(&seed) - 10;
                        int k = K->ert_sample(&img, shape, anchor, off, 61, ta, tb, f, flip, got);
                        assert_int_equal(k, w * ch < 8 ? 0 : 56);
                        for (i = 0; i < k; i++) {
                            const int a = anchor[i];
                            const double ox = off[2 * i], oy = off[2 * i + 1];
                            want = ft__ert_sample(&img, shape[2 * a] + ta * ox - tb * oy,
                                                  shape[2 * a + 1] + tb * ox + ta * oy, f, flip);
                            if (memcmp(&want, &got[i], sizeof want))
                                fail_msg("sample %dx%dx%d f %d flip %d [%d]: %a (table) vs %a", w,
                                         h, ch, f, flip, i, got[i], want);
                        }
                    }
            }
            /* images it leaves to the scalar code */
            img.channels = 1;
            img.stride = w;
            assert_int_equal(K->ert_sample(&img, shape, anchor, off, 64, 1, 0, 1, 0, got), 0);
        }
        munmap(map, span + 2 * pg);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prof_dist),
        cmocka_unit_test(test_derive_and_descriptor),
        cmocka_unit_test(test_fit_kernels),
        cmocka_unit_test(test_ert_kernels),
        cmocka_unit_test(test_ert_sample),
    };
    /* comparing the portable code with itself would prove nothing */
#ifdef FT__AVX2
    /* the kernel table holds what this CPU runs (kernels.c) */
    if (!ft__kern()->dist2d72r12 || !ft__kern()->level_derive8 || !ft__kern()->desc2d8 ||
        !ft__kern()->gram4) {
        printf("SKIP: no AVX2 + FMA on this CPU: no SIMD kernel to check\n");
        return FT_TEST_SKIP;
    }
#else
    printf("SKIP: no SIMD kernels in this build (FT_NO_SIMD_DISPATCH or not "
           "x86-64): nothing to compare the portable code with\n");
    return FT_TEST_SKIP;
#endif
    return cmocka_run_group_tests(tests, setup, teardown);
}
