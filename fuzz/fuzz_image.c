/* Fuzz target: PNG/JPEG decoding through ft_image_load_mem.
 * Input: the bytes of one encoded file. Decoded images are capped at 1 MP
 * (the 100 MP default would let one input eat the fuzzer's RSS limit);
 * every output byte is read, and small results are re-encoded as PNG and
 * decoded again, which must give the same pixels. A decoded image is then
 * decoded again shrunk (ft_load_opts.max_side, the CLI's working size:
 * row-by-row area average, JPEG DCT scaling), the side chosen from the
 * input's size, EXIF orientation on or off from its last byte: it must
 * decode too, with the same channels and a longer side of exactly
 * min(max_side, the full image's longer side). */
#include "fuzz_common.h"

#define FUZZ_MAX_PIXELS ((uint64_t)1 << 20)

static void check_image(const ft_image *img)
{
    int y;
    FT_FUZZ_CHECK(img && img->data && img->owns);
    FT_FUZZ_CHECK(img->width >= 1 && img->height >= 1);
    FT_FUZZ_CHECK((uint64_t)img->width * (uint64_t)img->height <= FUZZ_MAX_PIXELS);
    FT_FUZZ_CHECK(img->channels == 1 || img->channels == 3 || img->channels == 4);
    FT_FUZZ_CHECK(img->stride >= (ptrdiff_t)img->width * img->channels);
    for (y = 0; y < img->height; y++)
        ft_fuzz_touch(img->data + (ptrdiff_t)y * img->stride,
                      (size_t)img->width * (size_t)img->channels);
}

static void roundtrip_png(const ft_image *img)
{
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_image *back = NULL;
    int y;
    ft_status st = ft_image_encode_png(img, &buf, &len);
    FT_FUZZ_CHECK(st == FT_OK);
    st = ft_image_load_mem(buf, len, NULL, &back);
    FT_FUZZ_CHECK(st == FT_OK);
    FT_FUZZ_CHECK(back->width == img->width && back->height == img->height &&
                  back->channels == img->channels);
    for (y = 0; y < img->height; y++)
        FT_FUZZ_CHECK(memcmp(ft_image_px(img, 0, y), ft_image_px(back, 0, y),
                             (size_t)img->width * (size_t)img->channels) == 0);
    ft_image_destroy(back);
    ft_free(buf);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ft_load_opts o;
    ft_image *img = (ft_image *)&o; /* poison: must be reset to NULL */
    ft_status st;

    ft_load_opts_init(&o);
    o.max_pixels = FUZZ_MAX_PIXELS;
    st = ft_image_load_mem(data, size, &o, &img);
    ft_fuzz_check_status(st);
    if (st != FT_OK) {
        FT_FUZZ_CHECK(img == NULL);
        return 0;
    }
    check_image(img);
    {
        int longer = img->width >= img->height ? img->width : img->height;
        int m = 1 + (int)(size % 97u), l2;
        ft_image *small = (ft_image *)&o;
        o.max_side = m;
        o.no_orientation = data[size - 1] & 1;
        st = ft_image_load_mem(data, size, &o, &small);
        FT_FUZZ_CHECK(st == FT_OK);
        check_image(small);
        FT_FUZZ_CHECK(small->channels == img->channels);
        l2 = small->width >= small->height ? small->width : small->height;
        FT_FUZZ_CHECK(l2 == (longer < m ? longer : m));
        ft_image_destroy(small);
    }
    if ((uint64_t)img->width * (uint64_t)img->height <= 4096)
        roundtrip_png(img);
    ft_image_destroy(img);
    return 0;
}
