/* The model file's format versions (doc/model-format.md): the shipped
 * model is version 9 (int8 leaves with a multiplier per tree and
 * coefficient, its component cascades after the cascade, the mouth's
 * reading the chroma too, the second runs of the cascades' last stages);
 * without its second runs it is version 8. Its luma-only part (the
 * model without the chroma-reading components and the second runs:
 * version 7) written in the older forms
 * (version 6: int16 leaves with the components; 5: without them; 4: the
 * FNV-1a checksum) loads to the same leaves and fits to the same points
 * bit for bit; a checksum that does not match its version is refused in
 * each; ft_model_upgrade (tools/model_upgrade.c) turns every older form
 * into the version 7 one and leaves the shipped file as it is. Uses only
 * the model committed in models/ and the sample photo. */
#define _DEFAULT_SOURCE /* truncate */
#include <sys/wait.h>

#include "ft_test.h"
#include "ft_test_model.h"
#include "shape/ert_comp.h"

#define MODEL FT_SOURCE_DIR "/models/shape68.ftsm"
#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

static uint8_t *g_ship; /* the shipped file (version 9) */
static uint8_t *g_v8;   /* it without its second runs (version 8) */
static size_t g_lv8;
static uint8_t *g_ship0; /* its luma-only part as version 7 with origin 0
                            (ft_test_model_origin0): what the files of
                            versions 4-6 below hold */
static size_t g_lship0;
static size_t g_lship;
static uint8_t *g_v6;   /* its version 6 form (int16 leaves) */
static size_t g_len6;
static uint8_t *g_buf;  /* its version 5 form: int16, no components */
static size_t g_len;
static uint8_t *g_v4;   /* its version 4 form */
static size_t g_len4;
static uint8_t *g_nc;   /* version 7 without the components */
static size_t g_lnc;

static int setup(void **state)
{
    (void)state;
    ft_shape_model *m = NULL;
    ft__ertc *c;
    if (ft_read_file(MODEL, (size_t)64 << 20, &g_ship, &g_lship) != FT_OK)
        return -1;
    if (ft_shape_model_load_mem(g_ship, g_lship, &m) != FT_OK)
        return -1;
    if (!m->ert || m->ert->origin != 1) /* trained on 300-W's 1-based points */
        return -1;
    if (ft_test_model_no_again(m) < 2)
        return -1;
    if (ft_shape_model_encode(m, &g_v8, &g_lv8) != FT_OK)
        return -1;
    ft_test_model_origin0(m);
    /* the luma-only part (the shipped model's mouth reads the chroma) */
    if (ft_test_model_luma_only(m) < 1)
        return -1;
    if (ft_shape_model_encode(m, &g_ship0, &g_lship0) != FT_OK)
        return -1;
    if (ft__shape_model_encode_version(m, 6, &g_v6, &g_len6) != FT_OK ||
        ft__shape_model_encode_version(m, 5, &g_buf, &g_len) != FT_OK)
        return -1;
    c = m->comp;
    m->comp = NULL;
    if (ft_shape_model_encode(m, &g_nc, &g_lnc) != FT_OK)
        return -1;
    m->comp = c;
    ft_shape_model_destroy(m);
    g_v4 = ft_test_model_v4(g_buf, g_len, &g_len4);
    return g_v4 ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    ft_free(g_ship);
    ft_free(g_ship0);
    ft_free(g_v8);
    ft_free(g_v6);
    ft_free(g_buf);
    ft_free(g_nc);
    free(g_v4);
    return 0;
}

/* bytes before the cascade section (header and ASM data) */
static size_t asm_bytes(void)
{
    ft_shape_model *m = NULL;
    uint8_t *b = NULL;
    size_t l = 0;
    ft__ert *e;
    assert_int_equal(ft_shape_model_load_mem(g_buf, g_len, &m), FT_OK);
    e = m->ert;
    m->ert = NULL;
    assert_int_equal(ft_shape_model_encode(m, &b, &l), FT_OK);
    m->ert = e;
    ft_free(b);
    ft_shape_model_destroy(m);
    return l - 8;
}

static void test_shipped_is_current(void **state)
{
    uint64_t h = (uint64_t)XXH3_64bits(g_ship, g_lship - 8);
    ft_shape_model *m = NULL;
    uint8_t *e = NULL;
    size_t l = 0, a = asm_bytes();
    (void)state;
    if (ft_test_get_le32(g_ship + 4) != 9)
        printf("models/shape68.ftsm is format version %u, not 9 (int8 leaves, "
               "chroma feature points, second runs; ft_model_upgrade rewrites it)\n",
               (unsigned)ft_test_get_le32(g_ship + 4));
    assert_int_equal(ft_test_get_le32(g_ship + 4), 9);
    assert_true(g_lship <= (size_t)10000000); /* issue 18: <= 10 MB */
    /* the trailer is XXH3-64 of every byte before it, little-endian */
    assert_int_equal(ft_test_get_le32(g_ship + g_lship - 8), (uint32_t)h);
    assert_int_equal(ft_test_get_le32(g_ship + g_lship - 4), (uint32_t)(h >> 32));
    /* its older forms: the same header and ASM data, then the int16
     * cascade ("ERT2"), more bytes */
    assert_int_equal(ft_test_get_le32(g_v6 + 4), 6);
    assert_int_equal(ft_test_get_le32(g_buf + 4), 5);
    assert_memory_equal(g_ship + 8, g_v6 + 8, a - 8);
    assert_memory_equal(g_ship + 8, g_buf + 8, a - 8);
    assert_int_equal(ft_test_get_le32(g_ship + a), FT__ERT_TAG5);
    /* without the second runs: version 8, a 4-byte shorter header in each
     * of its cascades (the face's and the parts') */
    assert_int_equal(ft_test_get_le32(g_v8 + 4), 8);
    assert_int_equal(ft_test_get_le32(g_v8 + a), FT__ERT_TAG4);
    assert_memory_equal(g_ship + 8, g_v8 + 8, a - 8);
    assert_true(g_lv8 < g_lship && (g_lship - g_lv8) % 4 == 0 &&
                (g_lship - g_lv8) / 4 >= 2);
    assert_int_equal(ft_test_get_le32(g_v6 + a), FT__ERT_TAG2);
    assert_true(g_len6 > g_lship0 + g_lship0 / 4); /* (the luma-only part's) */
    /* without the components: an empty component section ends it */
    assert_int_equal(ft_test_get_le32(g_nc + g_lnc - 16), FT__ERTC_TAG);
    assert_int_equal(ft_test_get_le32(g_nc + g_lnc - 12), 0);
    /* it loads with its components and encodes to itself */
    assert_int_equal(ft_shape_model_load_mem(g_ship, g_lship, &m), FT_OK);
    assert_non_null(m->comp);
    assert_int_equal(ft_shape_model_encode(m, &e, &l), FT_OK);
    assert_int_equal(l, g_lship);
    assert_memory_equal(e, g_ship, l);
    ft_free(e);
    ft_shape_model_destroy(m);
}

/* every leaf of a and b equal */
static int same_leaves(const ft__ert *a, const ft__ert *b)
{
    int s;
    if (a->n_stages != b->n_stages || a->depth != b->depth || a->n_basis != b->n_basis)
        return 0;
    for (s = 0; s < a->n_stages; s++) {
        size_t n = (size_t)a->st[s].n_trees * ((size_t)1 << a->depth) *
                   (size_t)a->n_basis;
        if (a->st[s].n_trees != b->st[s].n_trees ||
            memcmp(a->st[s].leaf, b->st[s].leaf, n * sizeof(int16_t)) != 0)
            return 0;
    }
    return 1;
}

/* the default fit of the sample photo's face (box in pixels) */
static void fit(const ft_shape_model *m, const ft_image *im, ft_landmarks *lm)
{
    ft_rect box = {182, 78, 92, 98};
    ft_fit_opts o;
    ft_fit_opts_init(&o);
    assert_int_equal(ft_shape_fit(m, im, &box, NULL, &o, lm), FT_OK);
}

static void test_older_versions_load(void **state)
{
    const uint8_t *bufs[4] = {g_ship0, g_v6, g_buf, g_v4};
    const size_t lens[4] = {g_lship0, g_len6, g_len, g_len4};
    const int versions[4] = {7, 6, 5, 4};
    ft_shape_model *ms[4] = {NULL, NULL, NULL, NULL}, *nc = NULL;
    ft_landmarks lm[4], lnc;
    ft_image *im = NULL;
    int k;
    (void)state;
    if (access(ASTRONAUT, R_OK) != 0) {   /* made by scripts/setup.sh */
        print_message("SKIP: %s is absent\n", ASTRONAUT);
        skip();
    }
    assert_int_equal(ft_image_load(ASTRONAUT, NULL, &im), FT_OK);
    assert_int_equal(ft_shape_model_load_mem(g_nc, g_lnc, &nc), FT_OK);
    assert_null(nc->comp);
    fit(nc, im, &lnc);
    for (k = 0; k < 4; k++) {
        ft_shape_model_info info;
        uint8_t *e = NULL;
        size_t l = 0;
        assert_int_equal(ft_shape_model_load_mem(bufs[k], lens[k], &ms[k]), FT_OK);
        ft_shape_model_get_info(ms[k], &info);
        assert_int_equal(info.version, versions[k]);
        assert_true(info.ert_stages > 0);
        /* the same leaves (the int16 of versions 4 to 6 read as written) */
        assert_true(same_leaves(ms[k]->ert, ms[0]->ert));
        assert_int_equal(ms[k]->comp != NULL, k < 2);
        /* written again: the version 7 file (without the components) */
        assert_int_equal(ft_shape_model_encode(ms[k], &e, &l), FT_OK);
        if (k < 2) {
            assert_int_equal(l, g_lship0);
            assert_memory_equal(e, g_ship0, l);
        } else {
            assert_int_equal(l, g_lnc);
            assert_memory_equal(e, g_nc, l);
        }
        ft_free(e);
        /* the same points, bit for bit */
        fit(ms[k], im, &lm[k]);
        assert_memory_equal(&lm[k], k < 2 ? &lm[0] : &lnc, sizeof lm[k]);
    }
    /* the components move the points */
    assert_memory_not_equal(&lm[0], &lnc, sizeof lnc);
    /* and the shipped file's origin (1) moves them from origin 0's, its
     * second runs from its version 8 form's */
    {
        ft_shape_model *sh = NULL, *s8 = NULL;
        ft_landmarks ls, l8;
        assert_int_equal(ft_shape_model_load_mem(g_ship, g_lship, &sh), FT_OK);
        assert_int_equal(ft_shape_model_load_mem(g_v8, g_lv8, &s8), FT_OK);
        fit(sh, im, &ls);
        fit(s8, im, &l8);
        assert_memory_not_equal(&ls, &lm[0], sizeof ls);
        assert_memory_not_equal(&ls, &l8, sizeof ls);
        ft_shape_model_destroy(sh);
        ft_shape_model_destroy(s8);
    }
    for (k = 0; k < 4; k++)
        ft_shape_model_destroy(ms[k]);
    ft_shape_model_destroy(nc);
    ft_image_destroy(im);
}

/* From a path (a regular file is mapped, anything else read): the same
 * model as from memory, for either version; errors as before */
static void test_load_path(void **state)
{
    char v4[600];
    ft_shape_model *m = NULL;
    ft_shape_model_info info;
    uint8_t *e = NULL;
    size_t l = 0;
    (void)state;
    assert_int_equal(ft_shape_model_load(MODEL, &m), FT_OK);
    assert_int_equal(ft_shape_model_encode(m, &e, &l), FT_OK);
    assert_int_equal(l, g_lship);
    assert_memory_equal(e, g_ship, g_lship);
    ft_free(e);
    ft_shape_model_destroy(m);
    ft_test_tmp_path(v4, sizeof v4, "path_v4.ftsm");
    assert_int_equal(ft_write_file_atomic(v4, g_v4, g_len4), FT_OK);
    m = NULL;
    assert_int_equal(ft_shape_model_load(v4, &m), FT_OK);
    ft_shape_model_get_info(m, &info);
    assert_int_equal(info.version, 4);
    assert_int_equal(ft_shape_model_encode(m, &e, &l), FT_OK);
    assert_memory_equal(e, g_nc, g_lnc);
    ft_free(e);
    ft_shape_model_destroy(m);
    /* cut short on disk: truncated, as from memory */
    assert_int_equal(truncate(v4, (off_t)(g_len4 - 100)), 0);
    m = NULL;
    assert_int_equal(ft_shape_model_load(v4, &m), FT_ERR_TRUNCATED);
    assert_null(m);
    /* an empty file, a folder: not mapped, read as before */
    assert_int_equal(truncate(v4, 0), 0);
    assert_int_equal(ft_shape_model_load(v4, &m), FT_ERR_EMPTY);
    assert_null(m);
    assert_int_not_equal(ft_shape_model_load(ft_test_tmpdir(), &m), FT_OK);
    assert_null(m);
    assert_non_null(strstr(ft_last_error(), ft_test_tmpdir()));
    unlink(v4);
}

static ft_status load_copy(const uint8_t *b, size_t len, size_t flip, int bit)
{
    uint8_t *c = malloc(len);
    ft_shape_model *m = NULL;
    ft_status st;
    assert_non_null(c);
    memcpy(c, b, len);
    c[flip] ^= (uint8_t)(1u << bit);
    st = ft_shape_model_load_mem(c, len, &m);
    if (st == FT_OK)
        ft_shape_model_destroy(m);
    else
        assert_null(m);
    free(c);
    return st;
}

static void test_checksums(void **state)
{
    uint8_t *c;
    ft_shape_model *m = NULL;
    (void)state;
    /* one flipped bit anywhere after the header sizes, or in the checksum
     * itself: refused for its checksum, in every version */
    assert_int_equal(load_copy(g_ship, g_lship, g_lship / 2, 3), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "checksum"));
    assert_int_equal(load_copy(g_ship, g_lship, g_lship - 8, 0), FT_ERR_CORRUPT);
    assert_int_equal(load_copy(g_v6, g_len6, g_len6 / 2, 5), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "checksum"));
    assert_int_equal(load_copy(g_buf, g_len, g_len / 2, 3), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "checksum"));
    assert_int_equal(load_copy(g_buf, g_len, g_len - 1, 7), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "checksum"));
    assert_int_equal(load_copy(g_buf, g_len, g_len - 8, 0), FT_ERR_CORRUPT);
    assert_int_equal(load_copy(g_v4, g_len4, g_len4 / 2, 3), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "checksum"));
    assert_int_equal(load_copy(g_v4, g_len4, g_len4 - 1, 0), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "checksum"));
    /* version 5 under the old checksum, version 4 under the new one: the
     * length no longer matches what the sizes announce */
    c = malloc(g_len6 > g_len ? g_len6 : g_len);
    assert_non_null(c);
    memcpy(c, g_buf, g_len);
    ft_test_le32(c + 4, 4);
    {
        uint64_t h = (uint64_t)XXH3_64bits(c, g_len - 8);
        ft_test_le32(c + g_len - 8, (uint32_t)h);
        ft_test_le32(c + g_len - 4, (uint32_t)(h >> 32));
    }
    assert_int_not_equal(ft_shape_model_load_mem(c, g_len, &m), FT_OK);
    assert_null(m);
    memcpy(c, g_v4, g_len4);
    ft_test_le32(c + 4, 5);
    ft_test_model_reseal(c, g_len4);
    assert_int_equal(ft_shape_model_load_mem(c, g_len4, &m), FT_ERR_TRUNCATED);
    assert_null(m);
    /* the int16 sections under version 7, the int8 ones under version 6:
     * refused by their tag */
    memcpy(c, g_v6, g_len6);
    ft_test_le32(c + 4, 7);
    ft_test_model_reseal(c, g_len6);
    assert_int_equal(ft_shape_model_load_mem(c, g_len6, &m), FT_ERR_CORRUPT);
    assert_null(m);
    memcpy(c, g_ship, g_lship);
    ft_test_le32(c + 4, 6);
    ft_test_model_reseal(c, g_lship);
    assert_int_equal(ft_shape_model_load_mem(c, g_lship, &m), FT_ERR_CORRUPT);
    assert_null(m);
    /* the version 8 sections under version 7: refused by their tag */
    memcpy(c, g_v8, g_lv8);
    ft_test_le32(c + 4, 7);
    ft_test_model_reseal(c, g_lv8);
    assert_int_equal(ft_shape_model_load_mem(c, g_lv8, &m), FT_ERR_CORRUPT);
    assert_null(m);
    /* the version 9 sections under version 8: refused by their tag; the
     * version 8 ones under version 9 too */
    memcpy(c, g_ship, g_lship);
    ft_test_le32(c + 4, 8);
    ft_test_model_reseal(c, g_lship);
    assert_int_equal(ft_shape_model_load_mem(c, g_lship, &m), FT_ERR_CORRUPT);
    assert_null(m);
    memcpy(c, g_v8, g_lv8);
    ft_test_le32(c + 4, 9);
    ft_test_model_reseal(c, g_lv8);
    assert_int_equal(ft_shape_model_load_mem(c, g_lv8, &m), FT_ERR_CORRUPT);
    assert_null(m);
    /* a version after 9 is refused by version */
    memcpy(c, g_ship, g_lship);
    ft_test_le32(c + 4, 10);
    assert_int_equal(ft_shape_model_load_mem(c, g_lship, &m), FT_ERR_VERSION);
    assert_non_null(strstr(ft_last_error(), "versions 2 to 9"));
    free(c);
}

static int run_upgrade(const char *args)
{
    char cmd[1500];
    int rc;
    snprintf(cmd, sizeof cmd, "'%s' %s >/dev/null 2>&1", FT_MODEL_UPGRADE, args);
    rc = system(cmd);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

/* the file at path is exactly want (wlen bytes) */
static void assert_file(const char *path, const uint8_t *want, size_t wlen)
{
    uint8_t *got = NULL;
    size_t glen = 0;
    assert_int_equal(ft_read_file(path, (size_t)64 << 20, &got, &glen), FT_OK);
    assert_int_equal(glen, wlen);
    assert_memory_equal(got, want, wlen);
    ft_free(got);
}

static void test_upgrade_tool(void **state)
{
    char v4[600], out[600], bad[600], args[1300];
    uint8_t *bytes;
    (void)state;
    ft_test_tmp_path(v4, sizeof v4, "v4.ftsm");
    ft_test_tmp_path(out, sizeof out, "v7.ftsm");
    ft_test_tmp_path(bad, sizeof bad, "bad.ftsm");
    assert_int_equal(ft_write_file_atomic(v4, g_v4, g_len4), FT_OK);
    /* IN OUT: the version 4 file becomes the version 7 file (its leaves
     * are the shipped ones already: quantising them changes nothing) */
    snprintf(args, sizeof args, "'%s' '%s'", v4, out);
    assert_int_equal(run_upgrade(args), 0);
    assert_file(out, g_nc, g_lnc);
    /* IN alone: rewritten in place; a version 7 file stays as it is */
    snprintf(args, sizeof args, "'%s'", v4);
    assert_int_equal(run_upgrade(args), 0);
    assert_int_equal(run_upgrade(args), 0);
    assert_file(v4, g_nc, g_lnc);
    /* the version 6 form: the shipped file with origin 0 (version 6
     * has no place for the origin) */
    assert_int_equal(ft_write_file_atomic(v4, g_v6, g_len6), FT_OK);
    assert_int_equal(run_upgrade(args), 0);
    assert_file(v4, g_ship0, g_lship0);
    /* a corrupt input: refused, nothing written */
    bytes = malloc(g_len4);
    assert_non_null(bytes);
    memcpy(bytes, g_v4, g_len4);
    bytes[g_len4 / 3] ^= 1;
    assert_int_equal(ft_write_file_atomic(bad, bytes, g_len4), FT_OK);
    free(bytes);
    unlink(out);
    snprintf(args, sizeof args, "'%s' '%s'", bad, out);
    assert_int_equal(run_upgrade(args), 1);
    assert_int_not_equal(access(out, F_OK), 0);
    /* the shipped version 7 file stays as it is */
    assert_int_equal(ft_write_file_atomic(v4, g_ship, g_lship), FT_OK);
    snprintf(args, sizeof args, "'%s'", v4);
    assert_int_equal(run_upgrade(args), 0);
    assert_file(v4, g_ship, g_lship);
    /* usage */
    assert_int_equal(run_upgrade(""), 2);
    unlink(v4);
    unlink(bad);
    assert_int_equal(ft_test_temps_left(), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shipped_is_current),
        cmocka_unit_test(test_older_versions_load),
        cmocka_unit_test(test_checksums),
        cmocka_unit_test(test_load_path),
        cmocka_unit_test(test_upgrade_tool),
    };
    FT_TEST_REQUIRE_PATH(MODEL);
    return cmocka_run_group_tests(tests, setup, teardown);
}
