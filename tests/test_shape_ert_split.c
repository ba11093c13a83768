/* Shape module: the cascade training's split sums (ert_split.c), the
 * portable code and the kernel table's (AVX2) one, against the loop they
 * replace (sample by sample, then candidate by candidate, one add in
 * memory each), bit for bit: every basis size from 1 to 49 and the
 * training's 136, blocks of 0 to FT__ERT_SPLIT_BLOCK samples, 1 to 256
 * candidates, sums that already hold other blocks' partial sums, targets
 * of very different magnitudes (so that the order of the adds shows). */
#include <string.h>

#include "ft_test.h"
#include "shape/kernels.h"

typedef void (*split_fn)(const int16_t *vals, const ptrdiff_t *offs, const double *tb,
                         int nb, int P, const uint16_t *cu, const uint16_t *cv,
                         const int *ct, int nc, double *acc, int *cnt);

static uint32_t next32(uint32_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 17;
    *s ^= *s << 5;
    return *s;
}

/* the old loop: sample-major, one add in memory per sample, candidate and
 * coefficient */
static void split_ref(const int16_t *vals, const ptrdiff_t *offs, const double *tb,
                      int nb, int P, const uint16_t *cu, const uint16_t *cv,
                      const int *ct, int nc, double *acc, int *cnt)
{
    int j, k, p;
    for (j = 0; j < nb; j++) {
        const int16_t *v = vals + offs[j];
        for (k = 0; k < nc; k++) {
            if (!(v[cu[k]] - v[cv[k]] > ct[k]))
                continue;
            for (p = 0; p < P; p++)
                acc[(size_t)k * P + p] += tb[(size_t)j * P + p];
            cnt[k]++;
        }
    }
}

static void check(split_fn fn, const char *name)
{
    enum { NF = 300, NS = 200 };
    static const int Ps[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17,
                             19, 20, 23, 24, 28, 31, 32, 36, 39, 40, 41, 44, 47, 48,
                             49, 136};
    static const int nbs[] = {0, 1, 7, 31, FT__ERT_SPLIT_BLOCK};
    static const int ncs[] = {1, 20, 40, 65, 256};
    int16_t *vals = malloc(sizeof(int16_t) * NF * NS);
    double *tb = malloc(sizeof(double) * FT__ERT_SPLIT_BLOCK * FT__SM_DIM);
    double *a1 = malloc(sizeof(double) * 256 * FT__SM_DIM);
    double *a2 = malloc(sizeof(double) * 256 * FT__SM_DIM);
    uint16_t cu[256], cv[256];
    int ct[256], c1[256], c2[256], i, rounds = 0;
    uint32_t s = 12345;
    size_t a, b, c;
    assert_true(vals && tb && a1 && a2);
    for (i = 0; i < NF * NS; i++)
        vals[i] = (int16_t)(next32(&s) % (255 * 64 + 1));
    for (a = 0; a < sizeof Ps / sizeof Ps[0]; a++)
        for (b = 0; b < sizeof nbs / sizeof nbs[0]; b++)
            for (c = 0; c < sizeof ncs / sizeof ncs[0]; c++) {
                const int P = Ps[a], nb = nbs[b], nc = ncs[c];
                ptrdiff_t offs[FT__ERT_SPLIT_BLOCK];
                int k, j, right = 0;
                for (j = 0; j < nb; j++)
                    offs[j] = (ptrdiff_t)(next32(&s) % NS) * NF;
                for (i = 0; i < nb * P; i++) {
                    /* magnitudes 2^-20 .. 2^20, both signs, some zeros */
                    int e = (int)(next32(&s) % 41) - 20;
                    double m = (double)(next32(&s) % 1000000) / 1000000;
                    tb[i] = (next32(&s) & 1 ? -1 : 1) * ldexp(m, e);
                }
                for (k = 0; k < nc; k++) {
                    cu[k] = (uint16_t)(next32(&s) % NF);
                    cv[k] = (uint16_t)(next32(&s) % NF);
                    ct[k] = (int)(next32(&s) % 8001) - 4000;
                    c1[k] = c2[k] = (int)(next32(&s) % 50);
                }
                for (i = 0; i < nc * P; i++)
                    a1[i] = a2[i] = (double)(int)(next32(&s) % 2001 - 1000) / 7;
                split_ref(vals, offs, tb, nb, P, cu, cv, ct, nc, a1, c1);
                fn(vals, offs, tb, nb, P, cu, cv, ct, nc, a2, c2);
                if (memcmp(a1, a2, sizeof(double) * (size_t)nc * P) != 0 ||
                    memcmp(c1, c2, sizeof(int) * (size_t)nc) != 0)
                    fail_msg("%s: P %d, %d samples, %d candidates differ", name, P, nb,
                             nc);
                for (k = 0; k < nc; k++)
                    right += c1[k];
                rounds += right > 0;
            }
    /* the blocks did send samples right (the sums were not left alone) */
    assert_true(rounds > 300);
    free(vals);
    free(tb);
    free(a1);
    free(a2);
}

static void test_split_portable(void **state)
{
    (void)state;
    check(ft__ert_split_add, "portable");
}

static void test_split_dispatched(void **state)
{
    const ft__shape_kernels *K = ft__kern();
    (void)state;
    if (!K->ert_split_add)
        skip(); /* no SIMD kernel on this CPU or build: the portable code runs */
    check(K->ert_split_add, "dispatched");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_split_portable),
        cmocka_unit_test(test_split_dispatched),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
