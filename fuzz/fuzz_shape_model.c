/* Fuzz target: active-shape-model file loading (ft_shape_model_load_mem).
 * Input: a model file. A model that loads must give a finite mean shape
 * and align it to a face; one with a regression cascade also runs it from
 * a box on a small synthetic image (every index it follows was validated),
 * and its component cascades (versions 6 and 7) from that box's start.
 * The file ends with a checksum of the bytes before it (versions 5-7: XXH3-64,
 * before: FNV-1a 32); an input refused for its checksum alone is loaded
 * again with the checksum fixed, so mutations reach the fields behind it. */
#include <math.h>

#include "fuzz_common.h"

#include "../tests/ft_test_model.h" /* the checksums, computed independently */
#include "../src/shape/ert_comp.h"    /* the component cascades' stage */

static void load_one(const uint8_t *data, size_t size, int *bad_checksum)
{
    char detail[256];
    ft_shape_model *m = (ft_shape_model *)detail; /* poison */
    ft_status st;

    memset(detail, 'x', sizeof detail);
    detail[0] = '\0';
    st = ft_shape_model_load_mem(data, size, &m);
    ft_fuzz_check_status(st);
    if (st != FT_OK) {
        FT_FUZZ_CHECK(m == NULL);
        ft_fuzz_check_error();
        *bad_checksum = strstr(ft_last_error(), "checksum") != NULL;
        return;
    }
    FT_FUZZ_CHECK(m != NULL);
    {
        ft_landmarks mean, face, aligned;
        int i;
        ft_shape_model_mean(m, &mean);
        for (i = 0; i < FT_NLANDMARKS; i++) {
            FT_FUZZ_CHECK(isfinite(mean.pt[i].x) && isfinite(mean.pt[i].y));
            /* a plausible face: the mean scaled to 100 px around (200, 200) */
            face.pt[i].x = 200.0f + 100.0f * mean.pt[i].x + (float)(i % 3);
            face.pt[i].y = 200.0f + 100.0f * mean.pt[i].y - (float)(i % 5);
        }
        ft_shape_align_mean(m, &face, &aligned);
        ft_fuzz_touch(&aligned, sizeof aligned);
    }
    {
        ft_shape_model_info info;
        ft_shape_model_get_info(m, &info);
        if (info.ert_stages > 0 && info.ert_trees * info.ert_stages <= 4096) {
            ft_image *im = NULL;
            if (ft_image_create(48, 40, 3, &im) == FT_OK) {
                ft_rect box = {8, 6, 30, 28};
                ft_fit_opts fo;
                ft_landmarks out;
                int i;
                for (i = 0; i < 48 * 40 * 3; i++)
                    im->data[i] = (uint8_t)(i * 13);
                ft_fit_opts_init(&fo);
                fo.method = FT_FIT_ERT;
                if (ft_shape_fit(m, im, &box, NULL, &fo, &out) == FT_OK)
                    ft_fuzz_touch(&out, sizeof out);
                if (ft__model_ertc(m)) {
                    double s[2 * FT_NLANDMARKS];
                    ft__ert_box_start(m, &box, FT_BOX_DETECTOR, 0, s);
                    ft__ertc_apply(m, ft__model_ertc(m), im, s);
                    ft_fuzz_touch(s, sizeof s);
                }
                ft_image_destroy(im);
            }
        }
    }
    ft_shape_model_destroy(m);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int bad_checksum = 0;
    load_one(data, size, &bad_checksum);
    if (bad_checksum && size >= 8) {
        uint8_t *fixed = malloc(size);
        if (!fixed)
            return 0;
        memcpy(fixed, data, size);
        ft_test_model_reseal(fixed, size);
        bad_checksum = 0;
        load_one(fixed, size, &bad_checksum);
        FT_FUZZ_CHECK(!bad_checksum);
        free(fixed);
    }
    return 0;
}
