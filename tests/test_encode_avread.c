/* The video module's readers (av/av_decode.h) on driver files made here
 * (tests/ft_test_avmux.h: the library's own MP4 writer, then libavformat):
 * a display matrix turns the frames upright. */
#define _DEFAULT_SOURCE
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <libavcodec/avcodec.h>

#include "ft_test.h"
#include "ft_test_avmux.h"
#include "av/av_decode.h"
#include "facetoon/driver.h"

/* ------------------------------------------------------------------ */
/* Display matrices                                                     */
/* ------------------------------------------------------------------ */

/* The upright picture: four flat quadrants (red, green / blue, white) on
 * a 64 x 48 frame, and a dark square near the top-left corner. */
static ft_image *upright(void)
{
    ft_image *im = NULL;
    int x, y;
    assert_int_equal(ft_image_create(64, 48, 3, &im), FT_OK);
    for (y = 0; y < 48; y++)
        for (x = 0; x < 64; x++) {
            uint8_t *p = im->data + (size_t)y * im->stride + (size_t)x * 3;
            int right = x >= 32, low = y >= 24;
            static const uint8_t col[4][3] = {
                {220, 30, 30}, {30, 200, 40}, {40, 50, 210}, {235, 235, 235}};
            const uint8_t *c = col[low * 2 + right];
            if (x >= 4 && x < 12 && y >= 4 && y < 12)
                c = (const uint8_t[3]){10, 10, 10};
            p[0] = c[0];
            p[1] = c[1];
            p[2] = c[2];
        }
    return im;
}

/* The stored picture of a camera whose frames must be shown `how`:
 * 'l' stored turned a quarter counter-clockwise (shown turned clockwise:
 * the phone's rotate=90), 'r' the other way, 'u' upside down, 'm'
 * mirrored left-right, 't' transposed (rows stored as columns), '0' as
 * shown. */
static ft_image *stored(const ft_image *u, char how)
{
    int W = u->width, H = u->height, tr = how == 'l' || how == 'r' || how == 't';
    int w = tr ? H : W, h = tr ? W : H, x, y;
    ft_image *s = NULL;
    assert_int_equal(ft_image_create(w, h, 3, &s), FT_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int ux = x, uy = y;   /* the upright pixel stored at (x, y) */
            switch (how) {
            case 'l': ux = W - 1 - y; uy = x; break;
            case 'r': ux = y; uy = H - 1 - x; break;
            case 'u': ux = W - 1 - x; uy = H - 1 - y; break;
            case 'm': ux = W - 1 - x; break;
            case 't': ux = y; uy = x; break;
            default: break;
            }
            memcpy(s->data + (size_t)y * s->stride + (size_t)x * 3,
                   u->data + (size_t)uy * u->stride + (size_t)ux * 3, 3);
        }
    return s;
}

static void test_display_matrix(void **state)
{
    static const struct {
        char how;
        double angle;     /* av_display_rotation_set; NAN: the matrix below */
        int32_t m[4];     /* a, b, c, d (16.16) when angle is NAN */
        int has;          /* 0: no display matrix */
    } cases[] = {
        {'l', 90.0, {0}, 1},      /* the phone's: a = 0, b = 1, c = -1, d = 0 */
        {'r', -90.0, {0}, 1},
        {'u', 180.0, {0}, 1},
        {'m', NAN, {-65536, 0, 0, 65536}, 1},
        {'t', NAN, {0, 65536, 65536, 0}, 1},
        {'0', 0.0, {0}, 0},
    };
    ft_image *u = upright();
    char mp4[600], rot[600];
    size_t k;
    (void)state;
    snprintf(mp4, sizeof mp4, "%s/stored.mp4", ft_test_tmpdir());
    snprintf(rot, sizeof rot, "%s/rotated.mp4", ft_test_tmpdir());
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        ft_image *s = stored(u, cases[k].how), *frames[3] = {s, s, s};
        int32_t m[9];
        ft_test_mux mx;
        ft_video_reader *r = NULL;
        const ft_image *f;
        double t;
        int n = 0;
        if (isnan(cases[k].angle)) {
            memset(m, 0, sizeof m);
            m[0] = cases[k].m[0];
            m[1] = cases[k].m[1];
            m[3] = cases[k].m[2];
            m[4] = cases[k].m[3];
            m[8] = 1 << 30;
        } else {
            av_display_rotation_set(m, cases[k].angle);
        }
        if (cases[k].how == 'l') {
            /* what a phone filming upright on its sideways sensor writes */
            assert_int_equal(m[0], 0);
            assert_int_equal(m[1], 65536);
            assert_int_equal(m[3], -65536);
            assert_int_equal(m[4], 0);
        }
        memset(&mx, 0, sizeof mx);
        mx.matrix = cases[k].has ? m : NULL;
        assert_int_equal(ft_test_write_mp4(mp4, frames, 3, 10), 0);
        assert_int_equal(ft_test_remux(mp4, rot, "mp4", &mx), 0);
        assert_int_equal(ft_video_open(rot, FT_VIDEO_FILE, 25.0, &r), FT_OK);
        while (ft_video_read(r, &f, &t) == FT_OK && f) {
            double psnr_up = ft_test_psnr(f, u);
            printf("case %c: frame %d %d x %d, %.1f dB against the upright picture\n",
                   cases[k].how, n, f->width, f->height, psnr_up);
            /* upright: its size and its pixels (H.264 keeps flat colours
             * within a few levels; a frame left turned or mirrored is
             * another picture, under 12 dB) */
            assert_int_equal(f->width, 64);
            assert_int_equal(f->height, 48);
            assert_true(psnr_up > 22.0);
            n++;
        }
        assert_true(n >= 1);
        ft_video_close(r);
        ft_image_destroy(s);
        /* the stored picture itself is not upright (but for '0') */
        if (cases[k].how == 'm' || cases[k].how == 'u') {
            ft_image *again = stored(u, cases[k].how);
            assert_true(ft_test_psnr(again, u) < 12.0);
            ft_image_destroy(again);
        }
    }
    ft_image_destroy(u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_display_matrix),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
