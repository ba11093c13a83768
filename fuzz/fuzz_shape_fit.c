/* Fuzz target: the ASM fit (ft_shape_fit) from an arbitrary box on
 * arbitrary pixels, with the shipped model (loaded once). Input: bytes 0-1
 * width and height (8..160), 2-9 the box (x, y, w, h as signed 16-bit in
 * quarter pixels), 10 option bits, then grey pixels. An accepted fit gives
 * 68 finite points; a box outside the image is FT_ERR_RANGE, never a crash.
 * Skipped when models/shape68.ftsm is absent. */
#include <math.h>

#include "fuzz_common.h"

static ft_shape_model *model;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    if (ft_shape_model_load(NULL, &model) != FT_OK) {
        model = NULL;
        fprintf(stderr, "fuzz_shape_fit: WARNING: no shape model (%s): every "
                "input is skipped\n", ft_shape_default_model_path()
                                          ? ft_shape_default_model_path()
                                          : "models/shape68.ftsm absent");
    }
    return 0;
}

static float s16(const uint8_t *p)
{
    return (float)(int16_t)(uint16_t)(p[0] | p[1] << 8) / 4.0f;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ft_image *im = NULL;
    ft_rect box;
    ft_point eyes[2];
    ft_fit_opts o;
    ft_landmarks lm;
    int w, h, x, y, i;
    size_t k = 0, npx;
    ft_status st;

    if (!model || size < 12)
        return 0;
    w = 8 + data[0] % 153;
    h = 8 + data[1] % 153;
    box.x = s16(data + 2);
    box.y = s16(data + 4);
    box.w = s16(data + 6);
    box.h = s16(data + 8);
    npx = size - 11;
    if (ft_image_create(w, h, 1, &im) != FT_OK)
        return 0;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            ft_image_px(im, x, y)[0] = data[11 + k++ % npx];
    ft_fit_opts_init(&o);
    o.use_weights = !(data[10] & 1);
    o.max_iters = 1 + (data[10] >> 1) % 4;
    o.box_kind = (data[10] & 0x20) ? FT_BOX_300W : FT_BOX_DETECTOR;
    eyes[0].x = box.x + 0.3f * box.w;
    eyes[0].y = eyes[1].y = box.y + 0.4f * box.h;
    eyes[1].x = box.x + 0.7f * box.w;
    st = ft_shape_fit(model, im, &box, (data[10] & 0x40) ? eyes : NULL, &o, &lm);
    ft_fuzz_check_status(st);
    if (st == FT_OK)
        for (i = 0; i < FT_NLANDMARKS; i++)
            FT_FUZZ_CHECK(isfinite(lm.pt[i].x) && isfinite(lm.pt[i].y));
    ft_image_destroy(im);
    return 0;
}
