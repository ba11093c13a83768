/* ft_cascade_compile XML OUT [XML OUT ...]: the compiled form of OpenCV
 * cascade XML files (src/detect/cascade_bin.c), run at build time for the
 * default cascades of include/facetoon/detect.h; the library reads OUT (in
 * the data folder's cascades/) instead of parsing XML while XML is the file
 * it was made from. Each output is decoded again and compared with the
 * parse, array by array, before it is written. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/ft_internal.h"
#include "detect/detect_internal.h"
#include "facetoon/facetoon.h"

#define SAME(a, b, n) ((n) == 0 || ((a) && (b) && memcmp((a), (b), (n)) == 0))

static int same(const ft__cascade *a, const ft__cascade *b)
{
    return a->type == b->type && a->win_w == b->win_w && a->win_h == b->win_h &&
           a->nstages == b->nstages && a->nweaks == b->nweaks &&
           a->nnodes == b->nnodes && a->nleaves == b->nleaves &&
           a->nfeatures == b->nfeatures && a->has_tilted == b->has_tilted &&
           a->stumps == b->stumps &&
           SAME(a->stages, b->stages, (size_t)a->nstages * sizeof *a->stages) &&
           SAME(a->weaks, b->weaks, (size_t)a->nweaks * sizeof *a->weaks) &&
           SAME(a->nodes, b->nodes, (size_t)a->nnodes * sizeof *a->nodes) &&
           SAME(a->leaves, b->leaves, (size_t)a->nleaves * sizeof *a->leaves) &&
           SAME(a->rest_max, b->rest_max, (size_t)a->nweaks * sizeof *a->rest_max) &&
           (a->type != FT__FEAT_LBP ||
            (SAME(a->subsets, b->subsets,
                  (size_t)a->nnodes * FT__LBP_SUBSET_WORDS * sizeof *a->subsets) &&
             SAME(a->lbp, b->lbp, (size_t)a->nfeatures * sizeof *a->lbp))) &&
           (a->type != FT__FEAT_HAAR ||
            SAME(a->haar, b->haar, (size_t)a->nfeatures * sizeof *a->haar));
}

static int compile(const char *xml, const char *out)
{
    char detail[512] = "";
    uint8_t *src = NULL, *bin = NULL;
    size_t len = 0, blen = 0;
    ft__cascade c, back;
    ft_status st = ft_read_file(xml, FT__CASCADE_MAX_BYTES, &src, &len);
    if (st != FT_OK) {
        fprintf(stderr, "ft_cascade_compile: %s: %s\n", xml, ft_strerror(st));
        return 1;
    }
    memset(&c, 0, sizeof c);
    st = ft__cascade_parse((const char *)src, len, &c, detail, sizeof detail);
    free(src);
    if (st != FT_OK) {
        fprintf(stderr, "ft_cascade_compile: %s: %s\n", xml, detail);
        return 1;
    }
    st = ft__cascade_encode(&c, xml, &bin, &blen);
    if (st == FT_OK)
        st = ft__cascade_decode(bin, blen, xml, &back);
    if (st != FT_OK || !same(&c, &back)) {
        fprintf(stderr, "ft_cascade_compile: %s: the compiled form does not "
                "read back as the XML (%s)\n", xml, ft_strerror(st));
        return 1;
    }
    st = ft_write_file_atomic(out, bin, blen);
    if (st != FT_OK) {
        fprintf(stderr, "ft_cascade_compile: %s: %s\n", out, ft_strerror(st));
        return 1;
    }
    ft__cascade_free(&c);
    ft__cascade_free(&back);
    free(bin);
    return 0;
}

int main(int argc, char **argv)
{
    int i;
    if (argc < 3 || argc % 2 == 0) {
        fprintf(stderr, "usage: ft_cascade_compile XML OUT [XML OUT ...]\n");
        return 2;
    }
    for (i = 1; i + 1 < argc; i += 2)
        if (compile(argv[i], argv[i + 1]) != 0)
            return 1;
    return 0;
}
