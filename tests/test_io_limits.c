/* Image loading against hostile input: what is not an image is refused
 * from its first bytes (a stream of zeros through a FIFO), and a FIFO or
 * standard input still carries a real image. All fixtures are made here. */
#define _DEFAULT_SOURCE
#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/types.h>
#include <sys/wait.h>

#include "ft_test.h"

#include <jpeglib.h>
#include <jerror.h>

#include "io/io_jpeg_internal.h"

/* ---- helpers ------------------------------------------------------------ */

/* A child that opens `fifo` for writing (or writes to fd when fifo is
 * NULL) and writes `data` (or zeros when data is NULL) until `total` bytes
 * or a failed write (the reader went away). *written, in memory shared
 * with the parent, counts what the reader took or the pipe holds. */
static pid_t writer(const char *fifo, int fd, const uint8_t *data, long total,
                    volatile long *written)
{
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        static uint8_t zeros[65536];
        long done = 0;
        signal(SIGPIPE, SIG_IGN);
        if (fifo)
            fd = open(fifo, O_WRONLY);
        if (fd < 0)
            _exit(1);
        while (done < total) {
            long n = total - done < (long)sizeof zeros ? total - done : (long)sizeof zeros;
            ssize_t w = write(fd, data ? data + done : zeros, (size_t)n);
            if (w <= 0)
                break;
            done += w;
            *written = done;
        }
        close(fd);
        _exit(0);
    }
    return pid;
}

/* w x h RGB of pseudo-random bytes: a PNG of it does not compress. */
static ft_image *noise_image(int w, int h, unsigned seed)
{
    ft_image *im = NULL;
    int x, y;
    assert_int_equal(ft_image_create(w, h, 3, &im), FT_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w * 3; x++) {
            seed = seed * 1103515245u + 12345u;
            im->data[(ptrdiff_t)y * im->stride + x] = (uint8_t)(seed >> 16);
        }
    return im;
}

static volatile long *shared_counter(void)
{
    void *p = mmap(NULL, sizeof(long), PROT_READ | PROT_WRITE,
                   MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    assert_true(p != MAP_FAILED);
    *(volatile long *)p = 0;
    return p;
}

static void wait_child(pid_t pid)
{
    int status = 0;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
}

/* ---- streams ------------------------------------------------------------ */

/* 64 MB of zeros through a FIFO (as /dev/zero would be, for ever): refused
 * as no image format after the first bytes. Before, all of it was read
 * (doubling the buffer up to the 2 GB file limit for /dev/zero, then "image
 * exceeds the pixel limit"); now the writer gets no further than what the
 * pipe holds (64 KB) and the reader's first read. */
static void test_fifo_of_zeros_refused_early(void **state)
{
    char fifo[600];
    volatile long *written = shared_counter();
    ft_image *im = (ft_image *)0x1;
    ft_status st;
    pid_t pid;
    (void)state;
    ft_test_tmp_path(fifo, sizeof fifo, "zeros.fifo");
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    pid = writer(fifo, -1, NULL, (long)64 << 20, written);
    st = ft_image_load(fifo, NULL, &im);
    wait_child(pid);
    printf("  FIFO of zeros: %s after the writer wrote %ld bytes\n", ft_last_error(),
           *written);
    assert_int_equal(st, FT_ERR_FORMAT);
    assert_null(im);
    assert_string_equal(ft_last_error(), "unrecognised file format");
    assert_true(*written < (1L << 20));
    unlink(fifo);
    munmap((void *)written, sizeof(long));
}

/* A real PNG still loads through a FIFO and through standard input ("-"),
 * which have no size to read ahead: the buffer grows as the data comes. */
static void test_fifo_and_stdin_still_load(void **state)
{
    ft_image *a = noise_image(200, 150, 7), *b = NULL;
    uint8_t *png = NULL;
    size_t plen = 0;
    char fifo[600];
    volatile long *written = shared_counter();
    int fds[2], saved;
    pid_t pid;
    (void)state;
    assert_int_equal(ft_image_encode_png(a, &png, &plen), FT_OK);
    assert_true(plen > 65536); /* more than the first read */
    ft_test_tmp_path(fifo, sizeof fifo, "png.fifo");
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    pid = writer(fifo, -1, png, (long)plen, written);
    assert_int_equal(ft_image_load(fifo, NULL, &b), FT_OK);
    wait_child(pid);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    ft_image_destroy(b);
    b = NULL;
    unlink(fifo);
    /* standard input: a pipe in place of fd 0 for the call */
    assert_int_equal(pipe(fds), 0);
    pid = writer(NULL, fds[1], png, (long)plen, written);
    close(fds[1]);
    saved = dup(0);
    assert_true(saved >= 0);
    assert_int_equal(dup2(fds[0], 0), 0);
    close(fds[0]);
    clearerr(stdin);
    assert_int_equal(ft_image_load("-", NULL, &b), FT_OK);
    assert_int_equal(dup2(saved, 0), 0);
    close(saved);
    clearerr(stdin);
    wait_child(pid);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    ft_image_destroy(b);
    ft_free(png);
    ft_image_destroy(a);
    munmap((void *)written, sizeof(long));
}

/* ---- JPEG --------------------------------------------------------------- */

/* img as a progressive JPEG (libjpeg's simple progression; colour 4:2:0,
 * or 4:4:4 with full_chroma), malloc'ed. */
static uint8_t *progressive_jpeg_c(const ft_image *img, int full_chroma, size_t *len)
{
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr e;
    unsigned char *buf = NULL;
    unsigned long n = 0;
    int y;
    c.err = jpeg_std_error(&e);
    jpeg_create_compress(&c);
    jpeg_mem_dest(&c, &buf, &n);
    c.image_width = (JDIMENSION)img->width;
    c.image_height = (JDIMENSION)img->height;
    c.input_components = img->channels;
    c.in_color_space = img->channels == 1 ? JCS_GRAYSCALE : JCS_RGB;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, 90, TRUE);
    if (full_chroma && img->channels == 3) {
        int ci;
        for (ci = 0; ci < 3; ci++)
            c.comp_info[ci].h_samp_factor = c.comp_info[ci].v_samp_factor = 1;
    }
    jpeg_simple_progression(&c);
    jpeg_start_compress(&c, TRUE);
    for (y = 0; y < img->height; y++) {
        JSAMPROW r = img->data + (ptrdiff_t)y * img->stride;
        jpeg_write_scanlines(&c, &r, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    *len = n;
    return buf;
}

static uint8_t *progressive_jpeg(const ft_image *img, size_t *len)
{
    return progressive_jpeg_c(img, 0, len);
}

/* The offset of jpg's first marker FF `code` (0 when there is none). */
static size_t find_marker(const uint8_t *jpg, size_t len, int code)
{
    size_t i;
    for (i = 2; i + 1 < len; i++)
        if (jpg[i] == 0xFF && jpg[i + 1] == code)
            return i;
    return 0;
}

/* Scans (SOS markers) in a JPEG, and where the last one starts. */
static int count_scans(const uint8_t *jpg, size_t len, size_t *last)
{
    size_t i;
    int n = 0;
    for (i = 2; i + 1 < len; i++)
        if (jpg[i] == 0xFF && jpg[i + 1] == 0xDA) {
            n++;
            *last = i;
        }
    return n;
}

/* jpg with its last scan (an AC refinement, up to its EOI) repeated until
 * the file has `scans` scans: what a scan bomb is made of (libjpeg warns
 * of a bogus progression and decodes on). malloc'ed. */
static uint8_t *repeat_last_scan(const uint8_t *jpg, size_t len, int scans, size_t *outlen)
{
    size_t last = 0, seg, at;
    int have = count_scans(jpg, len, &last), k;
    uint8_t *out;
    assert_true(have >= 2 && have <= scans);
    assert_true(jpg[len - 2] == 0xFF && jpg[len - 1] == 0xD9);
    seg = len - 2 - last;
    out = malloc(len + (size_t)(scans - have) * seg);
    assert_non_null(out);
    memcpy(out, jpg, len - 2);
    at = len - 2;
    for (k = have; k < scans; k++, at += seg)
        memcpy(out + at, jpg + last, seg);
    out[at++] = 0xFF;
    out[at++] = 0xD9;
    *outlen = at;
    return out;
}

/* A progressive JPEG with one scan repeated: 100 scans decode (libjpeg
 * warns, facetoon does not mind), 101 are refused with their own message,
 * whether decoded whole or shrunk (max_side). Before, every scan was
 * decoded: 20000 of them in a 1.5 MB file took 45 s. */
static void test_jpeg_scan_limit(void **state)
{
    ft_image *a = ft_test_gradient(24, 16, 3, 64), *im = NULL;
    size_t len = 0, blen = 0, last = 0;
    uint8_t *jpg = progressive_jpeg(a, &len), *bomb;
    ft_load_opts lo;
    int shrunk;
    (void)state;
    assert_int_equal(count_scans(jpg, len, &last), 10);
    assert_int_equal(ft_image_load_mem(jpg, len, NULL, &im), FT_OK);
    assert_true(ft_test_psnr(a, im) > 30.0);
    ft_image_destroy(im);
    im = NULL;
    ft_load_opts_init(&lo);
    for (shrunk = 0; shrunk < 2; shrunk++) {
        lo.max_side = shrunk ? 8 : 0;
        bomb = repeat_last_scan(jpg, len, 100, &blen);
        assert_int_equal(ft_image_load_mem(bomb, blen, &lo, &im), FT_OK);
        assert_int_equal(im->width, shrunk ? 8 : 24);
        ft_image_destroy(im);
        im = NULL;
        free(bomb);
        bomb = repeat_last_scan(jpg, len, 101, &blen);
        assert_int_equal(ft_image_load_mem(bomb, blen, &lo, &im), FT_ERR_UNSUPPORTED);
        assert_null(im);
        assert_string_equal(ft_last_error(),
                            "JPEG with more than 100 scans (a progressive one has about 10)");
        free(bomb);
    }
    free(jpg);
    ft_image_destroy(a);
}

/* A JPEG that libjpeg cannot decode here for what it is, not for bad data:
 * each says so (FT_ERR_UNSUPPORTED) instead of "corrupt data". Made from a
 * baseline JPEG by changing its SOF marker: 12-bit (SOF1, precision 12),
 * lossless (SOF3), hierarchical (SOF5); and, encoded by libjpeg, a JPEG of
 * 2 components, which has no colour space to convert from. */
static void test_jpeg_unsupported_variants(void **state)
{
    static const struct {
        int sof, precision;
        const char *detail;
    } cases[] = {
        {0xC1, 12, "12-bit JPEG is not supported"},
        {0xC3, 8, "lossless JPEG is not supported"},
        {0xC5, 8, "hierarchical JPEG is not supported"},
    };
    ft_image *a = ft_test_gradient(32, 24, 3, 8), *im = NULL;
    uint8_t *jpg = NULL, *v;
    size_t len = 0, sof, k;
    (void)state;
    assert_int_equal(ft_image_encode_jpeg(a, 90, &jpg, &len), FT_OK);
    sof = find_marker(jpg, len, 0xC0);
    assert_true(sof > 0);
    v = malloc(len);
    assert_non_null(v);
    for (k = 0; k < sizeof cases / sizeof *cases; k++) {
        memcpy(v, jpg, len);
        v[sof + 1] = (uint8_t)cases[k].sof;
        v[sof + 4] = (uint8_t)cases[k].precision;
        assert_int_equal(ft_image_load_mem(v, len, NULL, &im), FT_ERR_UNSUPPORTED);
        assert_null(im);
        assert_string_equal(ft_last_error(), cases[k].detail);
    }
    free(v);
    ft_free(jpg);
    {   /* two components (JCS_UNKNOWN), written by libjpeg */
        struct jpeg_compress_struct c;
        struct jpeg_error_mgr e;
        unsigned char *buf = NULL;
        unsigned long n = 0;
        uint8_t row[2 * 16];
        int y;
        c.err = jpeg_std_error(&e);
        jpeg_create_compress(&c);
        jpeg_mem_dest(&c, &buf, &n);
        c.image_width = 16;
        c.image_height = 8;
        c.input_components = 2;
        c.in_color_space = JCS_UNKNOWN;
        jpeg_set_defaults(&c);
        jpeg_set_colorspace(&c, JCS_UNKNOWN);
        jpeg_start_compress(&c, TRUE);
        memset(row, 100, sizeof row);
        for (y = 0; y < 8; y++) {
            JSAMPROW r = row;
            jpeg_write_scanlines(&c, &r, 1);
        }
        jpeg_finish_compress(&c);
        jpeg_destroy_compress(&c);
        assert_int_equal(ft_image_load_mem(buf, n, NULL, &im), FT_ERR_UNSUPPORTED);
        assert_null(im);
        assert_string_equal(ft_last_error(), "JPEG with 2 colour components is not supported");
        free(buf);
    }
    ft_image_destroy(a);
}

/* libjpeg's memory limit. A progressive JPEG keeps the whole image's
 * coefficients, 2 bytes per pixel and component: a 9984 x 9984 4:4:4 one
 * (within the 100 MP default) needs 570 MB, over the 512 MB limit every
 * file had, and was refused as "corrupt data" (JERR_NO_BACKING_STORE). The
 * limit now follows the pixel limit (read from a header only: no 100 MP
 * decode here), and a buffer over it is FT_ERR_TOO_LARGE with its own
 * message (a decoder with a 512 KB limit on a small progressive JPEG). */
static void test_jpeg_memory_limit(void **state)
{
    ft_image *a = ft_test_gradient(512, 256, 3, 16);
    size_t len = 0, sof;
    uint8_t *jpg = progressive_jpeg_c(a, 1, &len);
    struct jpeg_decompress_struct d;
    ft__jpeg_err jerr;
    volatile ft_status st = FT_OK;
    uint64_t need = 0;
    int ci;
    (void)state;
    memset(&d, 0, sizeof d);
    memset(&jerr, 0, sizeof jerr);
    d.err = jpeg_std_error(&jerr.pub);
    jerr.pub.error_exit = ft__jpeg_error_exit;
    jerr.pub.emit_message = ft__jpeg_emit;
    jerr.pub.output_message = ft__jpeg_output_message;
    /* its SOF2 made to claim 9984 x 9984: only the header is read */
    sof = find_marker(jpg, len, 0xC2);
    assert_true(sof > 0);
    jpg[sof + 5] = 9984 >> 8;
    jpg[sof + 6] = 9984 & 0xFF;
    jpg[sof + 7] = 9984 >> 8;
    jpg[sof + 8] = 9984 & 0xFF;
    if (setjmp(jerr.jb) == 0) {
        jpeg_create_decompress(&d);
        jpeg_mem_src(&d, jpg, (unsigned long)len);
        jpeg_read_header(&d, TRUE);
        assert_true(jpeg_has_multiple_scans(&d));
        for (ci = 0; ci < d.num_components; ci++)   /* as jdcoefct.c asks */
            need += (uint64_t)((d.comp_info[ci].width_in_blocks + d.comp_info[ci].h_samp_factor - 1) /
                               d.comp_info[ci].h_samp_factor * d.comp_info[ci].h_samp_factor) *
                    ((d.comp_info[ci].height_in_blocks + d.comp_info[ci].v_samp_factor - 1) /
                     d.comp_info[ci].v_samp_factor * d.comp_info[ci].v_samp_factor) *
                    sizeof(JBLOCK);
        printf("  9984 x 9984 progressive 4:4:4: %llu MB of coefficients, limit %ld MB\n",
               (unsigned long long)(need >> 20),
               ft__jpeg_memory_limit(&d, FT_DEFAULT_MAX_PIXELS) >> 20);
        assert_true(need > ((uint64_t)512 << 20));
        assert_true((uint64_t)ft__jpeg_memory_limit(&d, FT_DEFAULT_MAX_PIXELS) > need);
    } else {
        fail_msg("reading the header failed: %s", ft_strerror(ft__jpeg_decode_error(&d)));
    }
    jpeg_destroy_decompress(&d);
    free(jpg);
    /* a real refusal: the 512 x 256 original with a 512 KB limit (it needs
     * 768 KB of coefficients) */
    jpg = progressive_jpeg_c(a, 1, &len);
    memset(&d, 0, sizeof d);
    d.err = jpeg_std_error(&jerr.pub);
    jerr.pub.error_exit = ft__jpeg_error_exit;
    jerr.pub.emit_message = ft__jpeg_emit;
    jerr.pub.output_message = ft__jpeg_output_message;
    if (setjmp(jerr.jb) == 0) {
        jpeg_create_decompress(&d);
        jpeg_mem_src(&d, jpg, (unsigned long)len);
        jpeg_read_header(&d, TRUE);
        d.mem->max_memory_to_use = 512L << 10;
        jpeg_start_decompress(&d);
    } else {
        st = ft__jpeg_decode_error(&d);
    }
    assert_int_equal(jerr.pub.msg_code, JERR_NO_BACKING_STORE);
    assert_int_equal(st, FT_ERR_TOO_LARGE);
    assert_string_equal(ft_last_error(), "JPEG needs more than the decoder's 512 KB memory limit");
    jpeg_destroy_decompress(&d);
    /* and the loader decodes it, whole and shrunk */
    {
        ft_image *im = NULL;
        ft_load_opts lo;
        ft_load_opts_init(&lo);
        assert_int_equal(ft_image_load_mem(jpg, len, &lo, &im), FT_OK);
        assert_true(ft_test_psnr(a, im) > 30.0);
        ft_image_destroy(im);
        lo.max_side = 100;
        assert_int_equal(ft_image_load_mem(jpg, len, &lo, &im), FT_OK);
        assert_int_equal(im->width, 100);
        ft_image_destroy(im);
    }
    free(jpg);
    ft_image_destroy(a);
}

/* ---- size limits -------------------------------------------------------- */

/* An image refused for its size says which limit and its size: a 16 x
 * 100000 PNG has 1.6 MP, within the pixel limit, but a side over 65535
 * (it said "image exceeds the pixel limit", as every refusal did); a JPEG
 * side over libjpeg's 65500; the pixel limit with the count, the default's
 * and a settable one. */
static void test_size_limit_messages(void **state)
{
    uint8_t hdr[FT_TEST_PNG_HEADER_LEN], *jpg = NULL;
    ft_image *a = ft_test_gradient(40, 30, 3, 4), *im = NULL;
    size_t hlen, jlen = 0, sof;
    ft_load_opts lo;
    (void)state;
    hlen = ft_test_png_header(hdr, 16, 100000);
    assert_int_equal(ft_image_load_mem(hdr, hlen, NULL, &im), FT_ERR_TOO_LARGE);
    assert_string_equal(ft_last_error(),
                        "image is 16 x 100000 pixels, a side over the side limit of 65535");
    hlen = ft_test_png_header(hdr, 20000, 20000);
    assert_int_equal(ft_image_load_mem(hdr, hlen, NULL, &im), FT_ERR_TOO_LARGE);
    assert_string_equal(ft_last_error(),
                        "image is 20000 x 20000 pixels (400 MP), over the pixel limit of 100 MP");
    assert_int_equal(ft_image_encode_jpeg(a, 90, &jpg, &jlen), FT_OK);
    ft_load_opts_init(&lo);
    lo.max_pixels = 1000;
    assert_int_equal(ft_image_load_mem(jpg, jlen, &lo, &im), FT_ERR_TOO_LARGE);
    assert_string_equal(ft_last_error(),
                        "image is 40 x 30 pixels (1200), over the pixel limit of 1000");
    sof = find_marker(jpg, jlen, 0xC0);
    assert_true(sof > 0);
    jpg[sof + 5] = 0;      /* height 16 */
    jpg[sof + 6] = 16;
    jpg[sof + 7] = 0xFF;   /* width 65510 */
    jpg[sof + 8] = 0xE6;
    assert_int_equal(ft_image_load_mem(jpg, jlen, NULL, &im), FT_ERR_TOO_LARGE);
    assert_string_equal(ft_last_error(),
                        "image is 65510 x 16 pixels, a side over the side limit of 65500");
    assert_null(im);
    ft_free(jpg);
    ft_image_destroy(a);
}

/* ---- shrinking ---------------------------------------------------------- */

/* One output pixel of a shrunk decode may cover more than 2^32 / 255 =
 * 16.8 M input pixels: a 5000 x 5000 PNG at max_side 1 (25 M each). Its sums
 * were 32-bit and wrapped (a white 9000 x 9000 gave 43, not 255). */
static void test_shrink_large_area(void **state)
{
    static const uint8_t values[2] = {255, 201};
    ft_image *a = NULL, *im = NULL;
    uint8_t *png = NULL;
    size_t len = 0;
    ft_load_opts lo;
    int k;
    (void)state;
    assert_int_equal(ft_image_create(5000, 5000, 1, &a), FT_OK);
    ft_load_opts_init(&lo);
    for (k = 0; k < 2; k++) {
        memset(a->data, values[k], (size_t)a->stride * (size_t)a->height);
        assert_int_equal(ft_image_encode_png(a, &png, &len), FT_OK);
        lo.max_side = 1;
        assert_int_equal(ft_image_load_mem(png, len, &lo, &im), FT_OK);
        assert_int_equal(im->width, 1);
        assert_int_equal(im->height, 1);
        assert_int_equal(im->data[0], values[k]);
        ft_image_destroy(im);
        /* 2 x 2 output pixels: 6.25 M inputs each, within 32 bits before too */
        lo.max_side = 2;
        assert_int_equal(ft_image_load_mem(png, len, &lo, &im), FT_OK);
        assert_int_equal(im->width, 2);
        assert_int_equal(ft_image_px(im, 1, 1)[0], values[k]);
        ft_image_destroy(im);
        ft_free(png);
    }
    ft_image_destroy(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fifo_of_zeros_refused_early),
        cmocka_unit_test(test_fifo_and_stdin_still_load),
        cmocka_unit_test(test_jpeg_scan_limit),
        cmocka_unit_test(test_jpeg_unsupported_variants),
        cmocka_unit_test(test_jpeg_memory_limit),
        cmocka_unit_test(test_size_limit_messages),
        cmocka_unit_test(test_shrink_large_area),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
