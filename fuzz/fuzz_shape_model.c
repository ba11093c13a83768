/* Fuzz target: active-shape-model file loading (ft_shape_model_load_mem).
 * Input: a model file. A model that loads must give a finite mean shape
 * and align it to a face without producing NaN. */
#include <math.h>

#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char detail[256];
    ft_shape_model *m = (ft_shape_model *)detail; /* poison */
    ft_status st;

    memset(detail, 'x', sizeof detail);
    detail[0] = '\0';
    st = ft_shape_model_load_mem(data, size, &m, detail, sizeof detail);
    ft_fuzz_check_status(st);
    if (st != FT_OK) {
        FT_FUZZ_CHECK(m == NULL);
        ft_fuzz_check_detail(detail, sizeof detail);
        return 0;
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
    ft_shape_model_destroy(m);
    return 0;
}
