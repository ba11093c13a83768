/* Fuzz target: OpenCV cascade XML loading (ft_detector_load_mem).
 * Input: an XML document. A cascade that loads is run once on a small
 * synthetic image (bounded work) and must give sane boxes. */
#include <math.h>

#include "fuzz_common.h"

static ft_image *test_image(void)
{
    ft_image *im = NULL;
    int x, y;
    if (ft_image_create(64, 64, 1, &im) != FT_OK)
        return NULL;
    for (y = 0; y < 64; y++)
        for (x = 0; x < 64; x++) {
            int dx = x - 32, dy = y - 30;
            /* a dark ellipse with two darker "eyes" on a light ground */
            int v = dx * dx * 4 + dy * dy * 3 < 2400 ? 150 : 220;
            if ((dy + 8) * (dy + 8) + (dx - 10) * (dx - 10) < 16 ||
                (dy + 8) * (dy + 8) + (dx + 10) * (dx + 10) < 16)
                v = 40;
            ft_image_px(im, x, y)[0] = (uint8_t)v;
        }
    return im;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char detail[256];
    ft_detector *d = (ft_detector *)detail; /* poison */
    ft_status st;

    memset(detail, 'x', sizeof detail);
    detail[0] = '\0';
    st = ft_detector_load_mem((const char *)data, size, &d);
    ft_fuzz_check_status(st);
    if (st != FT_OK) {
        FT_FUZZ_CHECK(d == NULL);
        ft_fuzz_check_error();
        return 0;
    }
    FT_FUZZ_CHECK(d != NULL);
    {
        ft_image *im = test_image();
        ft_detect_opts o;
        ft_face *faces = NULL;
        int n = -1, i;
        ft_detect_opts_init(&o);
        if (im && ft_detect(d, im, &o, &faces, &n) == FT_OK) {
            FT_FUZZ_CHECK(n >= 0 && (n == 0 || faces));
            for (i = 0; i < n; i++) {
                const ft_rect *b = &faces[i].box;
                FT_FUZZ_CHECK(isfinite(b->x) && isfinite(b->y) && b->w > 0 &&
                              b->h > 0 && isfinite(faces[i].score));
            }
            ft_faces_free(faces);
        }
        ft_image_destroy(im);
    }
    ft_detector_destroy(d);
    return 0;
}
