/* Fuzz target: face detection on arbitrary pixels (ft_detect with the
 * default cascade, loaded once). Input: byte 0-1 width and height (1..128),
 * byte 2 channels (1, 3, 4) and option bits (0x80: no fallback passes,
 * which are ~10x the cost of the main scan), byte 3 min_size, then the
 * pixels (repeated to fill the image). Boxes must be finite, positive, sorted
 * largest first, and lie around the image; eye points finite. Skipped
 * (returns at once) when the default cascade is not installed. */
#include <math.h>

#include "fuzz_common.h"

static ft_detector *det;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    if (ft_detector_load(NULL, &det) != FT_OK) {
        det = NULL;
        fprintf(stderr, "fuzz_detect_image: WARNING: no default cascade (%s): "
                "every input is skipped\n", ft_detector_default_path());
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const int chans[3] = {1, 3, 4};
    ft_image *im = NULL;
    ft_detect_opts o;
    ft_face *faces = NULL;
    int w, h, c, n = -1, i, x, y;
    size_t k = 0, npx;
    const uint8_t *px;
    ft_status st;

    if (!det || size < 5)
        return 0;
    w = 1 + data[0] % 128;
    h = 1 + data[1] % 128;
    c = chans[data[2] % 3];
    px = data + 4;
    npx = size - 4;
    if (ft_image_create(w, h, c, &im) != FT_OK)
        return 0;
    for (y = 0; y < h; y++)
        for (x = 0; x < w * c; x++)
            ft_image_px(im, 0, y)[x] = px[k++ % npx];
    ft_detect_opts_init(&o);
    if (data[2] & 0x10)
        o.min_size = 1 + data[3] % 64;
    o.find_eyes = (data[2] & 0x20) != 0;
    if (data[2] & 0x80)
        o.fallback = 0;
    if (data[2] & 0x40)
        o.scale_factor = 1.01f + (float)(data[3] % 100) / 100.0f;
    st = ft_detect(det, im, &o, &faces, &n);
    ft_fuzz_check_status(st);
    if (st == FT_OK) {
        FT_FUZZ_CHECK(n >= 0 && (n == 0) == (faces == NULL));
        for (i = 0; i < n; i++) {
            const ft_face *f = &faces[i];
            FT_FUZZ_CHECK(isfinite(f->box.x) && isfinite(f->box.y) &&
                          isfinite(f->box.w) && isfinite(f->box.h) &&
                          isfinite(f->score));
            FT_FUZZ_CHECK(f->box.w > 0 && f->box.h > 0);
            /* boxes may reach past the border (padding pass), not far */
            FT_FUZZ_CHECK(f->box.x > -2.0f * w && f->box.y > -2.0f * h &&
                          f->box.x + f->box.w < 3.0f * w &&
                          f->box.y + f->box.h < 3.0f * h);
            if (i > 0)
                FT_FUZZ_CHECK(f->box.w * f->box.h <=
                              faces[i - 1].box.w * faces[i - 1].box.h * 1.0001f);
            if (f->has_eyes)
                FT_FUZZ_CHECK(isfinite(f->eye[0].x) && isfinite(f->eye[0].y) &&
                              isfinite(f->eye[1].x) && isfinite(f->eye[1].y));
        }
        ft_faces_free(faces);
    }
    ft_image_destroy(im);
    return 0;
}
