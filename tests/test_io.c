/* Image I/O: PNG/JPEG round trips, conversions, EXIF orientation, bad
 * files, atomic writes. All fixtures are made here. */
#include <dirent.h>
#include <png.h>
#include <libexif/exif-data.h>

#include "ft_test.h"
#include "ft_test_png.h"

/* ---- helpers ------------------------------------------------------------ */

/* Write a w x h PNG of the given libpng colour type / bit depth with a
 * deterministic pattern; sample value v(x,y) = (x*7 + y*13) & 0xFF. */
static membuf make_png(int w, int h, int ctype, int depth, int interlace)
{
    membuf m = {NULL, 0, 0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    int ch = ctype == PNG_COLOR_TYPE_GRAY ? 1 : ctype == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
           : ctype == PNG_COLOR_TYPE_RGB ? 3 : ctype == PNG_COLOR_TYPE_RGBA ? 4 : 1;
    int bps = depth == 16 ? 2 : 1;
    uint8_t *row = calloc((size_t)w * ch * bps + 8, 1);
    int x, y, c;
    png_set_write_fn(png, &m, mb_write, mb_flush);
    png_set_IHDR(png, info, w, h, depth, ctype, interlace, 0, 0);
    if (ctype == PNG_COLOR_TYPE_PALETTE) {
        png_color pal[4] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}};
        png_byte trns[4] = {255, 128, 255, 255};
        png_set_PLTE(png, info, pal, 4);
        png_set_tRNS(png, info, trns, 4, NULL);
    }
    png_write_info(png, info);
    {
        int passes = png_set_interlace_handling(png), p;
        for (p = 0; p < passes; p++)
            for (y = 0; y < h; y++) {
                memset(row, 0, (size_t)w * ch * bps + 8);
                for (x = 0; x < w; x++)
                    for (c = 0; c < ch; c++) {
                        int v = (x * 7 + y * 13 + c * 50) & 0xFF;
                        if (ctype == PNG_COLOR_TYPE_PALETTE) {
                            /* 2-bit indices packed MSB first */
                            int idx = (x + y) & 3;
                            row[x / 4] |= (uint8_t)(idx << (6 - 2 * (x % 4)));
                        } else if (depth == 16) {
                            row[(x * ch + c) * 2] = (uint8_t)v;
                            row[(x * ch + c) * 2 + 1] = 0x80;
                        } else {
                            row[x * ch + c] = (uint8_t)v;
                        }
                    }
                png_write_row(png, row);
            }
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    free(row);
    return m;
}

/* ---- tests -------------------------------------------------------------- */

static void test_png_roundtrip_exact(void **state)
{
    int chs[3] = {1, 3, 4}, i;
    (void)state;
    for (i = 0; i < 3; i++) {
        ft_image *a = ft_test_gradient(37, 23, chs[i], 3), *b = NULL;
        uint8_t *buf = NULL;
        size_t len = 0;
        assert_int_equal(ft_image_encode_png(a, &buf, &len), FT_OK);
        assert_int_equal(ft_detect_format(buf, len), FT_FORMAT_PNG);
        assert_int_equal(ft_image_load_mem(buf, len, NULL, &b), FT_OK);
        assert_int_equal(b->channels, chs[i]);
        assert_int_equal(b->width, 37);
        assert_int_equal(b->height, 23);
        assert_int_equal(ft_test_diff_pixels(a, b), 0);
        ft_free(buf);
        ft_image_destroy(a);
        ft_image_destroy(b);
    }
}

static void test_png_view_stride(void **state)
{
    /* A view with stride > width*channels encodes only its own pixels. */
    ft_image *a = ft_test_gradient(40, 30, 3, 5), *b = NULL, v;
    uint8_t *buf = NULL;
    size_t len = 0;
    (void)state;
    v = ft_image_view(a, 5, 7, 20, 11);
    assert_int_equal(ft_image_encode_png(&v, &buf, &len), FT_OK);
    assert_int_equal(ft_image_load_mem(buf, len, NULL, &b), FT_OK);
    assert_int_equal(b->width, 20);
    assert_int_equal(ft_test_diff_pixels(&v, b), 0);
    ft_free(buf);
    ft_image_destroy(a);
    ft_image_destroy(b);
}

static void test_png_variants(void **state)
{
    ft_image *im = NULL;
    membuf m;
    (void)state;
    /* grey 8 -> 1 channel, exact */
    m = make_png(9, 5, PNG_COLOR_TYPE_GRAY, 8, 0);
    assert_int_equal(ft_image_load_mem(m.buf, m.len, NULL, &im), FT_OK);
    assert_int_equal(im->channels, 1);
    assert_int_equal(ft_image_px(im, 3, 2)[0], (3 * 7 + 2 * 13) & 0xFF);
    ft_image_destroy(im);
    free(m.buf);
    /* grey + alpha -> RGBA */
    m = make_png(9, 5, PNG_COLOR_TYPE_GRAY_ALPHA, 8, 0);
    assert_int_equal(ft_image_load_mem(m.buf, m.len, NULL, &im), FT_OK);
    assert_int_equal(im->channels, 4);
    assert_int_equal(ft_image_px(im, 3, 2)[0], (3 * 7 + 2 * 13) & 0xFF);
    assert_int_equal(ft_image_px(im, 3, 2)[1], ft_image_px(im, 3, 2)[0]);
    assert_int_equal(ft_image_px(im, 3, 2)[3], (3 * 7 + 2 * 13 + 50) & 0xFF);
    ft_image_destroy(im);
    free(m.buf);
    /* palette with tRNS -> RGBA */
    m = make_png(8, 4, PNG_COLOR_TYPE_PALETTE, 2, 0);
    assert_int_equal(ft_image_load_mem(m.buf, m.len, NULL, &im), FT_OK);
    assert_int_equal(im->channels, 4);
    assert_memory_equal(ft_image_px(im, 1, 0), "\x00\xff\x00\x80", 4); /* idx 1 */
    assert_memory_equal(ft_image_px(im, 3, 0), "\x0a\x14\x1e\xff", 4); /* idx 3 */
    ft_image_destroy(im);
    free(m.buf);
    /* 16-bit RGB -> 8-bit, rounded from the high byte (+0x80 low byte) */
    m = make_png(6, 3, PNG_COLOR_TYPE_RGB, 16, 0);
    assert_int_equal(ft_image_load_mem(m.buf, m.len, NULL, &im), FT_OK);
    assert_int_equal(im->channels, 3);
    {
        int v = (2 * 7 + 1 * 13) & 0xFF, got = ft_image_px(im, 2, 1)[0];
        assert_true(got == v || got == v + 1);
    }
    ft_image_destroy(im);
    free(m.buf);
    /* Adam7 interlaced RGBA */
    m = make_png(13, 11, PNG_COLOR_TYPE_RGBA, 8, PNG_INTERLACE_ADAM7);
    assert_int_equal(ft_image_load_mem(m.buf, m.len, NULL, &im), FT_OK);
    assert_int_equal(ft_image_px(im, 12, 10)[2], (12 * 7 + 10 * 13 + 100) & 0xFF);
    ft_image_destroy(im);
    free(m.buf);
}

static void test_jpeg_roundtrip_psnr(void **state)
{
    ft_image *a = ft_test_gradient(64, 48, 3, 8), *b = NULL, *g = NULL, *gb = NULL;
    uint8_t *buf = NULL;
    size_t len = 0;
    double psnr;
    (void)state;
    assert_int_equal(ft_image_encode_jpeg(a, 95, &buf, &len), FT_OK);
    assert_int_equal(ft_detect_format(buf, len), FT_FORMAT_JPEG);
    assert_int_equal(ft_image_load_mem(buf, len, NULL, &b), FT_OK);
    assert_int_equal(b->channels, 3);
    psnr = ft_test_psnr(a, b);
    printf("JPEG q95 PSNR %.2f dB\n", psnr);
    assert_true(psnr >= 35.0);
    ft_free(buf);
    /* grey stays one channel */
    assert_int_equal(ft_image_convert(a, 1, &g), FT_OK);
    assert_int_equal(ft_image_encode_jpeg(g, 95, &buf, &len), FT_OK);
    assert_int_equal(ft_image_load_mem(buf, len, NULL, &gb), FT_OK);
    assert_int_equal(gb->channels, 1);
    assert_true(ft_test_psnr(g, gb) >= 35.0);
    ft_free(buf);
    assert_int_equal(ft_image_encode_jpeg(a, 0, &buf, &len), FT_ERR_RANGE);
    ft_image_destroy(a);
    ft_image_destroy(b);
    ft_image_destroy(g);
    ft_image_destroy(gb);
}

/* ft_jpeg_stream: every frame's bytes equal ft_image_encode_jpeg's, for
 * changes of every size and place (odd sizes: partial edge MCUs; 4:2:0,
 * 4:4:4, grey, RGBA), unchanged frames, a new size; and the changed region
 * is all it re-transforms (a frame with one changed pixel costs less than
 * a full encode: not timed, the libjpeg work is counted by callgrind in
 * BENCHMARKS.md; here the bytes are what is checked). */
static void test_jpeg_stream_same_bytes(void **state)
{
    static const struct {
        int w, h, ch, q;
    } cases[] = {{131, 77, 3, 85}, {64, 48, 3, 85}, {97, 61, 4, 92}, {45, 39, 1, 75},
                 {16, 16, 3, 50}};
    unsigned seed = 777;
    size_t k;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof *cases; k++) {
        ft_image *a = ft_test_gradient(cases[k].w, cases[k].h, cases[k].ch, 8);
        ft_jpeg_stream *s = NULL;
        int f, x, y, m = cases[k].q >= 90 || cases[k].ch == 1 ? 8 : 16;
        long mcus = (long)((cases[k].w + m - 1) / m) * ((cases[k].h + m - 1) / m);
        assert_int_equal(ft_jpeg_stream_create(cases[k].q, &s), FT_OK);
        for (f = 0; f < 12; f++) {
            uint8_t *b1 = NULL, *b2 = NULL;
            size_t l1 = 0, l2 = 0;
            if (f > 0 && f != 4) {   /* frame 4: unchanged */
                int x0, y0, pw, ph;
                seed = seed * 1103515245u + 12345u;
                x0 = (int)((seed >> 8) % (unsigned)a->width);
                seed = seed * 1103515245u + 12345u;
                y0 = (int)((seed >> 8) % (unsigned)a->height);
                pw = f == 7 ? a->width : 1 + (int)((seed >> 20) % 29u);
                ph = 1 + (int)((seed >> 4) % 21u);
                for (y = y0; y < y0 + ph && y < a->height; y++)
                    for (x = f == 7 ? 0 : x0; x < x0 + pw && x < a->width; x++)
                        ft_image_px(a, x, y)[f % a->channels] ^= 0x5A;
            }
            assert_int_equal(ft_jpeg_stream_encode(s, a, &b1, &l1), FT_OK);
            if (f == 4)
                assert_int_equal(ft_jpeg_stream_last_mcus(s), 0);
            else if (f > 0 && f != 7 && a->width > 16)
                assert_true(ft_jpeg_stream_last_mcus(s) > 0 &&
                            ft_jpeg_stream_last_mcus(s) < mcus);
            assert_int_equal(ft_image_encode_jpeg(a, cases[k].q, &b2, &l2), FT_OK);
            assert_int_equal(l1, l2);
            assert_memory_equal(b1, b2, l1);
            ft_free(b1);
            ft_free(b2);
        }
        /* another size starts over */
        {
            ft_image *c = ft_test_gradient(cases[k].w + 3, cases[k].h, cases[k].ch, 5);
            uint8_t *b1 = NULL, *b2 = NULL;
            size_t l1 = 0, l2 = 0;
            assert_int_equal(ft_jpeg_stream_encode(s, c, &b1, &l1), FT_OK);
            assert_int_equal(ft_image_encode_jpeg(c, cases[k].q, &b2, &l2), FT_OK);
            assert_int_equal(l1, l2);
            assert_memory_equal(b1, b2, l1);
            ft_free(b1);
            ft_free(b2);
            ft_image_destroy(c);
        }
        ft_jpeg_stream_destroy(s);
        ft_image_destroy(a);
    }
    {
        ft_jpeg_stream *s = NULL;
        uint8_t *b = NULL;
        size_t l = 0;
        assert_int_equal(ft_jpeg_stream_create(0, &s), FT_ERR_RANGE);
        assert_null(s);
        assert_int_equal(ft_jpeg_stream_create(85, &s), FT_OK);
        assert_int_equal(ft_jpeg_stream_encode(s, NULL, &b, &l), FT_ERR_INVALID_ARG);
        ft_jpeg_stream_destroy(s);
        ft_jpeg_stream_destroy(NULL);
    }
}

/* Insert an APP1 Exif segment with the given orientation after SOI. */
static uint8_t *jpeg_with_orientation(const uint8_t *jpg, size_t len, int o,
                                      size_t *outlen)
{
    ExifData *ed = exif_data_new();
    ExifEntry *e = exif_entry_new();
    unsigned char *ex = NULL;
    unsigned int exlen = 0;
    uint8_t *out;
    exif_data_set_byte_order(ed, EXIF_BYTE_ORDER_INTEL);
    exif_content_add_entry(ed->ifd[EXIF_IFD_0], e);
    exif_entry_initialize(e, EXIF_TAG_ORIENTATION);
    exif_set_short(e->data, EXIF_BYTE_ORDER_INTEL, (ExifShort)o);
    exif_data_save_data(ed, &ex, &exlen);
    exif_entry_unref(e);
    exif_data_unref(ed);
    out = malloc(len + exlen + 4);
    memcpy(out, jpg, 2);
    out[2] = 0xFF;
    out[3] = 0xE1;
    out[4] = (uint8_t)((exlen + 2) >> 8);
    out[5] = (uint8_t)(exlen + 2);
    memcpy(out + 6, ex, exlen);
    memcpy(out + 6 + exlen, jpg + 2, len - 2);
    *outlen = len + exlen + 4;
    free(ex);
    return out;
}

static void test_jpeg_exif_orientation(void **state)
{
    /* Left half black, right half white, top rows red: after orientation 6
     * (rotate 90 CW) the red band is on the right, black on top. */
    ft_image *a = NULL, *b = NULL, *c = NULL;
    uint8_t *buf = NULL, *rot;
    size_t len = 0, rlen;
    ft_load_opts lo;
    int x, y;
    (void)state;
    assert_int_equal(ft_image_create(48, 32, 3, &a), FT_OK);
    for (y = 0; y < 32; y++)
        for (x = 0; x < 48; x++) {
            uint8_t *p = ft_image_px(a, x, y);
            if (y < 8) { p[0] = 255; p[1] = 0; p[2] = 0; }
            else memset(p, x < 24 ? 0 : 255, 3);
        }
    assert_int_equal(ft_image_encode_jpeg(a, 95, &buf, &len), FT_OK);
    rot = jpeg_with_orientation(buf, len, 6, &rlen);
    assert_int_equal(ft_image_load_mem(rot, rlen, NULL, &b), FT_OK);
    assert_int_equal(b->width, 32);
    assert_int_equal(b->height, 48);
    assert_true(ft_image_px(b, 30, 24)[0] > 200 && ft_image_px(b, 30, 24)[1] < 60); /* red right */
    assert_true(ft_image_px(b, 10, 5)[0] < 40);   /* black top */
    assert_true(ft_image_px(b, 10, 42)[1] > 215); /* white bottom */
    ft_load_opts_init(&lo);
    lo.no_orientation = 1;
    assert_int_equal(ft_image_load_mem(rot, rlen, &lo, &c), FT_OK);
    assert_int_equal(c->width, 48);
    ft_free(buf);
    free(rot);
    ft_image_destroy(a);
    ft_image_destroy(b);
    ft_image_destroy(c);
}

static void test_orientation_all(void **state)
{
    /* Each of the 8 EXIF orientations applied to the stored pixels must
     * put the stored top-left pixel where the tag says. */
    extern ft_status ft__apply_orientation(const ft_image *, int, ft_image **);
    static const int tl[9][2] = {{0, 0}, {0, 0}, {1, 0}, {1, 1}, {0, 1},
                                 {0, 0}, {1, 0}, {1, 1}, {0, 1}};
    ft_image *a = NULL;
    int o;
    (void)state;
    assert_int_equal(ft_image_create(5, 3, 1, &a), FT_OK);
    ft_image_px(a, 0, 0)[0] = 200;
    for (o = 1; o <= 8; o++) {
        ft_image *b = NULL;
        int x, y;
        assert_int_equal(ft__apply_orientation(a, o, &b), FT_OK);
        x = tl[o][0] ? b->width - 1 : 0;
        y = tl[o][1] ? b->height - 1 : 0;
        assert_int_equal(b->width, o >= 5 ? 3 : 5);
        assert_int_equal(ft_image_px(b, x, y)[0], 200);
        ft_image_destroy(b);
    }
    ft_image_destroy(a);
}

static void test_bad_files(void **state)
{
    ft_image *im = (ft_image *)0x1;
    ft_image *a = ft_test_gradient(40, 30, 3, 4);
    uint8_t *png = NULL, *jpg = NULL, hdr[128];
    size_t plen, jlen, hlen, i;
    ft_load_opts lo;
    (void)state;
    assert_int_equal(ft_image_encode_png(a, &png, &plen), FT_OK);
    assert_int_equal(ft_image_encode_jpeg(a, 90, &jpg, &jlen), FT_OK);
    /* empty */
    assert_int_equal(ft_image_load_mem(png, 0, NULL, &im), FT_ERR_EMPTY);
    assert_null(im);
    /* not an image */
    assert_int_equal(ft_image_load_mem((const uint8_t *)"hello world", 11, NULL, &im),
                     FT_ERR_FORMAT);
    /* truncated at several points */
    for (i = 4; i < plen; i += plen / 7)
        assert_int_equal(ft_image_load_mem(png, i, NULL, &im), FT_ERR_TRUNCATED);
    for (i = 2; i < jlen - 2; i += jlen / 7) {
        ft_status st = ft_image_load_mem(jpg, i, NULL, &im);
        assert_int_equal(st, FT_ERR_TRUNCATED);
        assert_null(im);
    }
    /* corrupt PNG data: flip a byte of the IDAT payload (CRC mismatch) */
    png[plen - 20] ^= 0x55;
    assert_int_equal(ft_image_load_mem(png, plen, NULL, &im), FT_ERR_CORRUPT);
    /* 100000 x 100000 PNG: refused by the header check (max dimension) */
    hlen = ft_test_png_header(hdr, 100000, 100000);
    assert_int_equal(ft_image_load_mem(hdr, hlen, NULL, &im), FT_ERR_TOO_LARGE);
    assert_null(im);
    /* 20000 x 20000 = 400 MP: within the dimension cap, over the pixel cap */
    hlen = ft_test_png_header(hdr, 20000, 20000);
    assert_int_equal(ft_image_load_mem(hdr, hlen, NULL, &im), FT_ERR_TOO_LARGE);
    /* a settable limit */
    ft_load_opts_init(&lo);
    lo.max_pixels = 1000;
    assert_int_equal(ft_image_load_mem(jpg, jlen, &lo, &im), FT_ERR_TOO_LARGE);
    lo.max_pixels = 1200;
    assert_int_equal(ft_image_load_mem(jpg, jlen, &lo, &im), FT_OK);
    ft_image_destroy(im);
    im = NULL;
    /* JPEG whose SOF claims 60000 x 60000 */
    for (i = 2; i + 9 < jlen; i++)
        if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) {
            jpg[i + 5] = 0xEA; jpg[i + 6] = 0x60;   /* height 60000 */
            jpg[i + 7] = 0xEA; jpg[i + 8] = 0x60;   /* width 60000 */
            break;
        }
    assert_int_equal(ft_image_load_mem(jpg, jlen, NULL, &im), FT_ERR_TOO_LARGE);
    assert_null(im);
    ft_free(png);
    ft_free(jpg);
    ft_image_destroy(a);
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d)
        return -1;
    while ((e = readdir(d)))
        if (e->d_name[0] != '.')
            n++;
    closedir(d);
    return n;
}

static void test_files_atomic(void **state)
{
    char dir[512], path[600], bad[600], named[600];
    ft_image *a = ft_test_gradient(20, 10, 3, 2), *b = NULL;
    uint8_t *buf;
    size_t len;
    (void)state;
    snprintf(dir, sizeof dir, "%s/atomic", ft_test_tmpdir());
    mkdir(dir, 0755);
    {   /* start from an empty folder */
        DIR *d = opendir(dir);
        struct dirent *e;
        while (d && (e = readdir(d))) {
            char f[800];
            if (e->d_name[0] == '.')
                continue;
            snprintf(f, sizeof f, "%s/%s", dir, e->d_name);
            unlink(f);
        }
        if (d)
            closedir(d);
    }
    snprintf(path, sizeof path, "%s/out.png", dir);
    unlink(path);
    assert_int_equal(ft_image_save_png(a, path), FT_OK);
    assert_int_equal(count_entries(dir), 1);   /* no temp files left */
    assert_int_equal(ft_image_load(path, NULL, &b), FT_OK);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    ft_image_destroy(b);
    /* a PNG named .jpg is still read as PNG: format by content */
    snprintf(named, sizeof named, "%s/really_png.jpg", dir);
    assert_int_equal(ft_image_save_png(a, named), FT_OK);
    assert_int_equal(ft_image_load(named, NULL, &b), FT_OK);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    ft_image_destroy(b);
    /* JPEG to file */
    snprintf(named, sizeof named, "%s/x.jpeg", dir);
    assert_int_equal(ft_image_save_jpeg(a, 90, named), FT_OK);
    assert_int_equal(ft_image_load(named, NULL, &b), FT_OK);
    ft_image_destroy(b);
    /* failing write: folder does not exist -> error, nothing written */
    snprintf(bad, sizeof bad, "%s/missing/out.png", dir);
    assert_int_equal(ft_image_save_png(a, bad), FT_ERR_IO);
    assert_int_equal(access(bad, F_OK), -1);
    /* failing encode never touches the existing file */
    {
        ft_image empty = *a;
        empty.width = 0;
        assert_int_equal(ft_image_save_png(&empty, path), FT_ERR_INVALID_ARG);
        assert_int_equal(ft_image_load(path, NULL, &b), FT_OK);
        assert_int_equal(ft_test_diff_pixels(a, b), 0);
        ft_image_destroy(b);
    }
    /* reading */
    assert_int_equal(ft_image_load("/nonexistent/x.png", NULL, &b), FT_ERR_IO);
    assert_string_equal(ft_last_error(), "cannot open /nonexistent/x.png: No such file or directory");
    /* a folder opens but does not read */
    assert_int_equal(ft_image_load(ft_test_tmpdir(), NULL, &b), FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "Is a directory"));
    snprintf(named, sizeof named, "%s/empty.png", dir);
    assert_int_equal(ft_write_file_atomic(named, "", 0), FT_OK);
    assert_int_equal(ft_image_load(named, NULL, &b), FT_ERR_EMPTY);
    assert_int_equal(ft_read_file(path, 10, &buf, &len), FT_ERR_TOO_LARGE);
    assert_string_equal(ft_last_error(), "file larger than the 10 bytes limit");
    ft_image_destroy(a);
}

/* An ft_image filled in by hand is checked before it is encoded. */
static void test_encode_checks_image(void **state)
{
    ft_image *a = ft_test_gradient(8, 8, 3, 2), bad = *a;
    uint8_t *buf = NULL;
    size_t len = 0;
    (void)state;
    bad.width = 70000;
    assert_int_equal(ft_image_encode_png(&bad, &buf, &len), FT_ERR_INVALID_ARG);
    assert_non_null(strstr(ft_last_error(), "not a valid image: 70000 x 8"));
    bad = *a;
    bad.stride = 5;
    assert_int_equal(ft_image_encode_jpeg(&bad, 90, &buf, &len), FT_ERR_INVALID_ARG);
    assert_null(buf);
    ft_image_destroy(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encode_checks_image),
        cmocka_unit_test(test_png_roundtrip_exact),
        cmocka_unit_test(test_png_view_stride),
        cmocka_unit_test(test_png_variants),
        cmocka_unit_test(test_jpeg_roundtrip_psnr),
        cmocka_unit_test(test_jpeg_exif_orientation),
        cmocka_unit_test(test_orientation_all),
        cmocka_unit_test(test_bad_files),
        cmocka_unit_test(test_jpeg_stream_same_bytes),
        cmocka_unit_test(test_files_atomic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
