/* The model file's format versions (doc/model-format.md): the shipped
 * model is version 6 (its component cascades after the cascade); without
 * them it is written as version 5 (XXH3-64 checksum), whose version 4 form
 * (FNV-1a) still loads to the same model; a checksum that does not match
 * its version is refused in either; ft_model_upgrade (tools/model_upgrade.c)
 * turns the version 4 file into the version 5 one byte for byte and leaves
 * the shipped file as it is. Uses only the model committed in models/. */
#define _DEFAULT_SOURCE /* truncate */
#include <sys/wait.h>

#include "ft_test.h"
#include "ft_test_model.h"
#include "shape/ert_comp.h"

#define MODEL FT_SOURCE_DIR "/models/shape68.ftsm"

static uint8_t *g_ship; /* the shipped file (version 6) */
static size_t g_lship;
static uint8_t *g_buf; /* its version 5 form: without the components */
static size_t g_len;
static uint8_t *g_v4;  /* its version 4 form */
static size_t g_len4;

static int setup(void **state)
{
    (void)state;
    ft_shape_model *m = NULL;
    ft__ertc *c;
    if (ft_read_file(MODEL, (size_t)64 << 20, &g_ship, &g_lship) != FT_OK)
        return -1;
    if (ft_shape_model_load_mem(g_ship, g_lship, &m) != FT_OK)
        return -1;
    c = m->comp;
    m->comp = NULL;
    if (ft_shape_model_encode(m, &g_buf, &g_len) != FT_OK)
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
    ft_free(g_buf);
    free(g_v4);
    return 0;
}

static void test_shipped_is_current(void **state)
{
    uint64_t h = (uint64_t)XXH3_64bits(g_ship, g_lship - 8);
    ft_shape_model *m = NULL;
    uint8_t *e = NULL;
    size_t l = 0;
    (void)state;
    if (ft_test_get_le32(g_ship + 4) != 6)
        printf("models/shape68.ftsm is format version %u, not 6 (a model with "
               "component cascades)\n", (unsigned)ft_test_get_le32(g_ship + 4));
    assert_int_equal(ft_test_get_le32(g_ship + 4), 6);
    /* the trailer is XXH3-64 of every byte before it, little-endian */
    assert_int_equal(ft_test_get_le32(g_ship + g_lship - 8), (uint32_t)h);
    assert_int_equal(ft_test_get_le32(g_ship + g_lship - 4), (uint32_t)(h >> 32));
    /* its version 5 form: the same bytes up to the component section */
    assert_int_equal(ft_test_get_le32(g_buf + 4), 5);
    assert_true(g_lship > g_len);
    assert_memory_equal(g_ship + 8, g_buf + 8, g_len - 16);
    assert_int_equal(ft_test_get_le32(g_ship + g_len - 8), FT__ERTC_TAG);
    /* it loads with its components and encodes to itself */
    assert_int_equal(ft_shape_model_load_mem(g_ship, g_lship, &m), FT_OK);
    assert_non_null(m->comp);
    assert_int_equal(ft_shape_model_encode(m, &e, &l), FT_OK);
    assert_int_equal(l, g_lship);
    assert_memory_equal(e, g_ship, l);
    ft_free(e);
    ft_shape_model_destroy(m);
}

static void test_both_versions_load(void **state)
{
    ft_shape_model *m5 = NULL, *m4 = NULL;
    ft_shape_model_info i5, i4;
    uint8_t *e5 = NULL, *e4 = NULL;
    size_t l5 = 0, l4 = 0;
    (void)state;
    assert_int_equal(ft_shape_model_load_mem(g_buf, g_len, &m5), FT_OK);
    assert_int_equal(ft_shape_model_load_mem(g_v4, g_len4, &m4), FT_OK);
    ft_shape_model_get_info(m5, &i5);
    ft_shape_model_get_info(m4, &i4);
    assert_int_equal(i5.version, 5);
    assert_int_equal(i4.version, 4);
    assert_true(i4.ert_stages > 0);
    i4.version = 5;
    assert_memory_equal(&i4, &i5, sizeof i4);
    /* the same model: both encode (in version 5) to the shipped bytes */
    assert_int_equal(ft_shape_model_encode(m5, &e5, &l5), FT_OK);
    assert_int_equal(ft_shape_model_encode(m4, &e4, &l4), FT_OK);
    assert_int_equal(l5, g_len);
    assert_int_equal(l4, g_len);
    assert_memory_equal(e5, g_buf, g_len);
    assert_memory_equal(e4, g_buf, g_len);
    ft_free(e5);
    ft_free(e4);
    ft_shape_model_destroy(m5);
    ft_shape_model_destroy(m4);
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
    assert_memory_equal(e, g_buf, g_len);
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
     * itself: refused for its checksum, in both versions */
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
    c = malloc(g_len);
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
    /* a version after 6 is refused by version */
    memcpy(c, g_buf, g_len);
    ft_test_le32(c + 4, 7);
    assert_int_equal(ft_shape_model_load_mem(c, g_len, &m), FT_ERR_VERSION);
    assert_non_null(strstr(ft_last_error(), "versions 2 to 6"));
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

static void test_upgrade_tool(void **state)
{
    char v4[600], out[600], bad[600], args[1300];
    uint8_t *got = NULL, *bytes;
    size_t glen = 0;
    (void)state;
    ft_test_tmp_path(v4, sizeof v4, "v4.ftsm");
    ft_test_tmp_path(out, sizeof out, "v5.ftsm");
    ft_test_tmp_path(bad, sizeof bad, "bad.ftsm");
    assert_int_equal(ft_write_file_atomic(v4, g_v4, g_len4), FT_OK);
    /* IN OUT: the version 4 file becomes the shipped version 5 file */
    snprintf(args, sizeof args, "'%s' '%s'", v4, out);
    assert_int_equal(run_upgrade(args), 0);
    assert_int_equal(ft_read_file(out, (size_t)64 << 20, &got, &glen), FT_OK);
    assert_int_equal(glen, g_len);
    assert_memory_equal(got, g_buf, g_len);
    ft_free(got);
    /* IN alone: rewritten in place; a version 5 file stays as it is */
    snprintf(args, sizeof args, "'%s'", v4);
    assert_int_equal(run_upgrade(args), 0);
    assert_int_equal(run_upgrade(args), 0);
    assert_int_equal(ft_read_file(v4, (size_t)64 << 20, &got, &glen), FT_OK);
    assert_int_equal(glen, g_len);
    assert_memory_equal(got, g_buf, g_len);
    ft_free(got);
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
    /* the shipped version 6 file stays as it is */
    assert_int_equal(ft_write_file_atomic(v4, g_ship, g_lship), FT_OK);
    snprintf(args, sizeof args, "'%s'", v4);
    assert_int_equal(run_upgrade(args), 0);
    assert_int_equal(ft_read_file(v4, (size_t)64 << 20, &got, &glen), FT_OK);
    assert_int_equal(glen, g_lship);
    assert_memory_equal(got, g_ship, g_lship);
    ft_free(got);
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
        cmocka_unit_test(test_both_versions_load),
        cmocka_unit_test(test_checksums),
        cmocka_unit_test(test_load_path),
        cmocka_unit_test(test_upgrade_tool),
    };
    FT_TEST_REQUIRE_PATH(MODEL);
    return cmocka_run_group_tests(tests, setup, teardown);
}
