/* ft_model_upgrade IN [OUT]: rewrite a shape model file (.ftsm, any
 * version this build reads: 2 to 6) in the current format (version 6
 * for a model with component cascades, else 5: doc/model-format.md), OUT
 * defaulting to IN (replaced atomically).
 *
 *   build/ft_model_upgrade models/shape68.ftsm
 *
 * Only the container changes: the model is loaded with the validating
 * loader and written by the library's encoder; before anything is written
 * the output is loaded again and must encode to the very same bytes, and
 * for a version 4 input (the format before the XXH3 checksum) every byte
 * between the version field and the checksum must be the input's (the
 * same header, ASM data and cascade section). Exit status: 0 written,
 * 1 a file that does not load or a check that fails, 2 usage. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facetoon/facetoon.h"
#include "shape/shape_internal.h"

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
                        "%d with component cascades, else %d; OUT defaults to "
                        "IN)\n", FT__SM_VERSION, FT__SM_VERSION_XXH);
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
    /* version 4 -> 5 changes the version field and the checksum only */
    if (info.version == FT__SM_VERSION_FNV &&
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
             info.version == FT__SM_VERSION_FNV ? ", content unchanged" : "");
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
