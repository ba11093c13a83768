/* The video module's readers (av/av_decode.h) on driver files made here
 * (tests/ft_test_avmux.h: the library's own MP4 writer, then libavformat):
 * a display matrix turns the frames upright, a file cut short keeps its
 * frames. */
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

/* ------------------------------------------------------------------ */
/* Files cut short                                                      */
/* ------------------------------------------------------------------ */

/* A textured clip whose every frame moves (each packet holds data). */
static void textured_clip(const char *path, int n)
{
    ft_image *frames[40];
    int i, x, y;
    assert_true(n <= 40);
    for (i = 0; i < n; i++) {
        assert_int_equal(ft_image_create(160, 120, 3, &frames[i]), FT_OK);
        for (y = 0; y < 120; y++)
            for (x = 0; x < 160; x++) {
                uint8_t *p = frames[i]->data + (size_t)y * frames[i]->stride + (size_t)x * 3;
                unsigned v = (unsigned)((x + 3 * i) * 7 ^ (y * 13)) * 2654435761u;
                p[0] = (uint8_t)(v >> 24);
                p[1] = (uint8_t)(v >> 16);
                p[2] = (uint8_t)((x + y + 5 * i) * 3);
            }
    }
    assert_int_equal(ft_test_write_mp4(path, frames, n, 25), 0);
    for (i = 0; i < n; i++)
        ft_image_destroy(frames[i]);
}

/* Frames read to the end (-1 - the status on an error). */
static int read_all(const char *path, double *last)
{
    ft_video_reader *r = NULL;
    const ft_image *f;
    double t, prev = -1.0;
    int n = 0;
    ft_status st;
    assert_int_equal(ft_video_open(path, FT_VIDEO_FILE, 25.0, &r), FT_OK);
    while ((st = ft_video_read(r, &f, &t)) == FT_OK && f) {
        assert_true(t > prev);
        prev = t;
        n++;
    }
    ft_video_close(r);
    if (last)
        *last = prev;
    return st == FT_OK ? n : -1 - (int)st;
}

static void test_truncated(void **state)
{
    char clip[600], cut[600];
    int64_t pos[64];
    int size[64], np, k, n;
    double last;
    FILE *f;
    (void)state;
    snprintf(clip, sizeof clip, "%s/whole.mp4", ft_test_tmpdir());
    snprintf(cut, sizeof cut, "%s/cut.mp4", ft_test_tmpdir());
    textured_clip(clip, 30);
    np = ft_test_packet_spans(clip, pos, size, 64);
    assert_int_equal(np, 30);
    assert_int_equal(read_all(clip, NULL), 30);
    /* cut in the middle of packet 20 (file order: decoding order): the
     * 20 whole packets before it are 20 frames */
    k = 20;
    assert_true(pos[k] > 0 && size[k] > 8);
    assert_int_equal(ft_test_copy_prefix(clip, cut, (long)(pos[k] + size[k] / 2)), 0);
    n = read_all(cut, &last);
    printf("cut in packet %d of %d: %d frames, the last at %.3f s\n", k, np, n, last);
    assert_true(n >= k && n <= k + 1);
    assert_true(last >= (k - 1) / 25.0 - 1e-6);
    /* cut just after a whole packet: the same, no error either */
    assert_int_equal(ft_test_copy_prefix(clip, cut, (long)(pos[k] + size[k])), 0);
    n = read_all(cut, NULL);
    assert_true(n >= k + 1 && n <= k + 2);
    /* cut inside the first packet: nothing decodes, the file is corrupt */
    assert_int_equal(ft_test_copy_prefix(clip, cut, (long)(pos[0] + size[0] / 2)), 0);
    assert_int_equal(read_all(cut, NULL), -1 - (int)FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "cannot decode the video"));
    /* damage with more video after it stays an error: packet 20's first
     * NAL length made larger than the packet */
    assert_int_equal(ft_test_copy_prefix(clip, cut, 1L << 30), 0);
    f = fopen(cut, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, (long)pos[k], SEEK_SET), 0);
    assert_int_equal(fwrite("\x7f\xff\xff\xff", 1, 4, f), 4);
    fclose(f);
    assert_int_equal(read_all(cut, NULL), -1 - (int)FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "cannot decode the video"));
    remove(clip);
    remove(cut);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_display_matrix),
        cmocka_unit_test(test_truncated),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
