/* ft_model_upgrade IN [OUT]: rewrite a shape model file (.ftsm, any
 * version this build reads: 2 to 9) in the current format (version 7 for
 * a model with a regression cascade, its leaves as int8 times a
 * multiplier per tree and coefficient, 8 when a cascade of it reads the
 * chroma, 9 when some cascade runs its last stages a second time; 5 for
 * an ASM-only model:
 * doc/model-format.md), OUT defaulting to IN (replaced atomically).
 *
 *   build/ft_model_upgrade models/shape68.ftsm
 *
 * The model is loaded with the validating loader and written by the
 * library's encoder; before anything is written the output is loaded
 * again and must encode to the very same bytes. For an input of versions
 * 4 to 6 with a cascade the leaves are rounded to the version 7 form
 * (the report says "leaves quantised"); an ASM-only
 * version 4 file must keep every byte between the version field and the
 * checksum (the same header and ASM data). Exit status: 0 written, 1 a
 * file that does not load or a check that fails, 2 usage. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facetoon/facetoon.h"
#include "shape/ert_comp.h"

static int fail(const char *path, const char *what)
{
    fprintf(stderr, "ft_model_upgrade: %s: %s\n", path, what);
    return 1;
}

int main(int argc, char **argv)
{
    const char *in, *out;
    uint8_t *old = NULL, *enc = NULL, *again = NULL;
    size_t olen = 0, elen = 0, alen = 0;
    ft_shape_model *m = NULL, *m2 = NULL;
    ft_shape_model_info info;
    int rc = 1;
    char what[600];

    if (argc < 2 || argc > 3 || argv[1][0] == '-') {
        fprintf(stderr, "usage: ft_model_upgrade IN.ftsm [OUT.ftsm]\n"
                        "rewrites a shape model in the current format (version "
                        "%d with a regression cascade, %d when it reads the "
                        "chroma, %d with second runs; else %d; OUT defaults "
                        "to IN)\n", FT__SM_VERSION_Q8, FT__SM_VERSION_CHROMA,
                FT__SM_VERSION_AGAIN, FT__SM_VERSION_XXH);
        return 2;
    }
    in = argv[1];
    out = argc == 3 ? argv[2] : argv[1];
    if (ft_read_file(in, FT__SM_MAX_BYTES, &old, &olen) != FT_OK)
        return fail(in, ft_last_error());
    if (ft_shape_model_load_mem(old, olen, &m) != FT_OK) {
        rc = fail(in, ft_last_error());
        goto done;
    }
    ft_shape_model_get_info(m, &info);
    if (ft_shape_model_encode(m, &enc, &elen) != FT_OK) {
        rc = fail(in, ft_last_error());
        goto done;
    }
    /* the output as the loader reads it encodes to the same bytes */
    if (ft_shape_model_load_mem(enc, elen, &m2) != FT_OK ||
        ft_shape_model_encode(m2, &again, &alen) != FT_OK || alen != elen ||
        memcmp(again, enc, elen) != 0) {
        rc = fail(in, "the rewritten model does not read back as written");
        goto done;
    }
    /* an ASM-only version 4 file: version field and checksum only */
    if (info.version == FT__SM_VERSION_FNV && !m->ert &&
        (elen != olen + 4 || memcmp(enc, old, 4) != 0 ||
         memcmp(enc + 8, old + 8, olen - 12) != 0)) {
        rc = fail(in, "the version 4 content changed in the rewrite");
        goto done;
    }
    if (ft_write_file_atomic(out, enc, elen) != FT_OK) {
        rc = fail(out, ft_last_error());
        goto done;
    }
    snprintf(what, sizeof what, "version %d (%zu bytes) -> %s: version %d (%zu bytes)%s",
             info.version, olen, out,
             (int)(enc[4] | enc[5] << 8 | enc[6] << 16 | (unsigned)enc[7] << 24), elen,
             !m->ert ? ", content unchanged"
             : info.version < FT__SM_VERSION_Q8 ? ", leaves quantised" : "");
    printf("ft_model_upgrade: %s: %s\n", in, what);
    rc = 0;
done:
    ft_shape_model_destroy(m);
    ft_shape_model_destroy(m2);
    ft_free(old);
    ft_free(enc);
    ft_free(again);
    return rc;
}
