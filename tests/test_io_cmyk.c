/* CMYK and YCCK JPEGs (Adobe, inverted ink as Photoshop writes them) decode
 * to the RGB they show; they were refused as "corrupt data" before. */
#include "ft_test.h"

#include <jpeglib.h>

/* A w x h JPEG in colour space cs (JCS_CMYK or JCS_YCCK) whose inverted
 * CMYK is R, G, B ramps with no black: it shows the ft_test_gradient. */
static uint8_t *cmyk_jpeg(int w, int h, J_COLOR_SPACE cs, unsigned long *len)
{
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr e;
    unsigned char *buf = NULL;
    uint8_t *row = malloc((size_t)w * 4);
    ft_image *g = ft_test_gradient(w, h, 3, 32);
    int x;
    assert_non_null(row);
    assert_non_null(g);
    c.err = jpeg_std_error(&e);
    jpeg_create_compress(&c);
    jpeg_mem_dest(&c, &buf, len);
    c.image_width = (JDIMENSION)w;
    c.image_height = (JDIMENSION)h;
    c.input_components = 4;
    c.in_color_space = JCS_CMYK;
    jpeg_set_defaults(&c);
    jpeg_set_colorspace(&c, cs); /* writes the Adobe marker */
    jpeg_set_quality(&c, 95, TRUE);
    jpeg_start_compress(&c, TRUE);
    while (c.next_scanline < c.image_height) {
        const uint8_t *p = g->data + (ptrdiff_t)c.next_scanline * g->stride;
        JSAMPROW r = row;
        for (x = 0; x < w; x++) {
            row[4 * x] = p[3 * x];         /* inverted C = R */
            row[4 * x + 1] = p[3 * x + 1]; /* inverted M = G */
            row[4 * x + 2] = p[3 * x + 2]; /* inverted Y = B */
            row[4 * x + 3] = 255;          /* no black ink */
        }
        jpeg_write_scanlines(&c, &r, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    free(row);
    ft_image_destroy(g);
    return buf;
}

static void check(J_COLOR_SPACE cs, const char *name)
{
    unsigned long len = 0;
    uint8_t *buf = cmyk_jpeg(96, 64, cs, &len);
    ft_image *img = NULL, *ref = ft_test_gradient(96, 64, 3, 32);
    double p;
    assert_int_equal(ft_image_load_mem(buf, len, NULL, &img), FT_OK);
    assert_int_equal(img->channels, 3);
    assert_int_equal(img->width, 96);
    assert_int_equal(img->height, 64);
    p = ft_test_psnr(ref, img);
    printf("# %s JPEG: %.1f dB against the RGB it encodes\n", name, p);
    assert_true(p > 30.0);
    ft_image_destroy(img);
    ft_image_destroy(ref);
    free(buf);
}

static void test_cmyk(void **state)
{
    (void)state;
    check(JCS_CMYK, "CMYK");
}

static void test_ycck(void **state)
{
    (void)state;
    check(JCS_YCCK, "YCCK");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cmyk),
        cmocka_unit_test(test_ycck),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
