/* Toon rendering: determinism, locality, frame cache = full render, flat
 * areas stay flat, lines on edges, presets and options, channels, errors. */
#include "ft_test.h"

#include "facetoon/toon.h"
#include "ft_test_face.h"

/* A "portrait" fixture: gradient background, an ellipse face with two dark
 * eyes and a mouth, some texture. */
static ft_image *portrait(int w, int h, int channels)
{
    ft_image *im = NULL;
    int x, y, c;
    if (ft_image_create(w, h, channels, &im) != FT_OK)
        return NULL;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            double fx = (x - w * 0.5) / (w * 0.3), fy = (y - h * 0.45) / (h * 0.38);
            double ex = (x - w * 0.38) / (w * 0.05), ey = (y - h * 0.38) / (h * 0.03);
            double ex2 = (x - w * 0.62) / (w * 0.05);
            double mx = (x - w * 0.5) / (w * 0.12), my = (y - h * 0.62) / (h * 0.03);
            int v[4];
            v[0] = 60 + x * 100 / w;
            v[1] = 90 + y * 80 / h;
            v[2] = 150 + ((x * 7 + y * 13) % 11);
            v[3] = 255 - (x % 50);
            if (fx * fx + fy * fy < 1.0) {
                v[0] = 225 - (y % 3);
                v[1] = 180 + (x % 2);
                v[2] = 150;
            }
            if (ex * ex + ey * ey < 1.0 || ex2 * ex2 + ey * ey < 1.0 ||
                mx * mx + my * my < 1.0) {
                v[0] = 50;
                v[1] = 30;
                v[2] = 40;
            }
            if (channels == 1)
                p[0] = (uint8_t)((v[0] + v[1] + v[2]) / 3);
            else
                for (c = 0; c < channels; c++)
                    p[c] = (uint8_t)v[c];
        }
    return im;
}

static ft_image *blank(const ft_image *like)
{
    ft_image *im = NULL;
    if (ft_image_create(like->width, like->height, like->channels, &im) != FT_OK)
        return NULL;
    memset(im->data, 0xCD, (size_t)im->height * im->stride);
    return im;
}

static void test_deterministic(void **state)
{
    ft_image *src = portrait(97, 83, 3), *a = blank(src), *b = blank(src);
    ft_toon_opts o;
    (void)state;
    ft_toon_opts_init(&o);
    assert_int_equal(ft_toon_apply(src, &o, a), FT_OK);
    assert_int_equal(ft_toon_apply(src, &o, b), FT_OK);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    /* it changed the picture */
    assert_true(ft_test_diff_pixels(src, a) > 97 * 83 / 4);
    ft_image_destroy(src);
    ft_image_destroy(a);
    ft_image_destroy(b);
}

static void test_locality(void **state)
{
    ft_image *src = portrait(160, 120, 3), *a = blank(src), *b = blank(src);
    ft_toon_opts o;
    int s, x, y, far_changed = 0, near_changed = 0;
    (void)state;
    assert_int_equal(ft_toon_preset("comic", &o), FT_OK);
    s = ft_toon_support(&o);
    assert_true(s > 0 && s < 64);
    assert_int_equal(ft_toon_apply(src, &o, a), FT_OK);
    /* change a 3x3 patch at (150, 110) to black */
    for (y = 108; y < 111; y++)
        for (x = 148; x < 151; x++)
            memset(ft_image_px(src, x, y), 0, 3);
    assert_int_equal(ft_toon_apply(src, &o, b), FT_OK);
    for (y = 0; y < 120; y++)
        for (x = 0; x < 160; x++) {
            int dx = x < 148 ? 148 - x : (x > 150 ? x - 150 : 0);
            int dy = y < 108 ? 108 - y : (y > 110 ? y - 110 : 0);
            int diff = memcmp(ft_image_px(a, x, y), ft_image_px(b, x, y), 3) != 0;
            if (dx > s || dy > s)
                far_changed += diff;
            else
                near_changed += diff;
        }
    assert_int_equal(far_changed, 0);
    assert_true(near_changed > 0);
    ft_image_destroy(src);
    ft_image_destroy(a);
    ft_image_destroy(b);
}

static void test_cache_equals_full(void **state)
{
    const int w = 131, h = 117;
    ft_image *src = portrait(w, h, 4), *full = blank(src), *cached = blank(src);
    ft_toon *t;
    ft_toon_opts o;
    int f, x, y;
    (void)state;
    ft_toon_opts_init(&o);
    assert_int_equal(ft_toon_create(&o, &t), FT_OK);
    for (f = 0; f < 6; f++) {
        /* a moving "eyelid" patch, then an unchanged frame */
        if (f > 0 && f != 3)
            for (y = 40 + f; y < 50 + f; y++)
                for (x = 45; x < 60; x++) {
                    uint8_t *p = ft_image_px(src, x, y);
                    p[0] = (uint8_t)(p[0] + 37 * f);
                    p[1] = (uint8_t)(p[1] ^ (f * 11));
                }
        memset(cached->data, 0xCD, (size_t)h * cached->stride);
        assert_int_equal(ft_toon_render(t, src, cached), FT_OK);
        assert_int_equal(ft_toon_apply(src, &o, full), FT_OK);
        assert_int_equal(ft_test_diff_pixels(full, cached), 0);
        if (f == 0)
            assert_int_equal(ft_toon_last_rendered_pixels(t), (long)w * h);
        else if (f == 3)
            assert_int_equal(ft_toon_last_rendered_pixels(t), 0);
        else
            assert_true(ft_toon_last_rendered_pixels(t) < (long)w * h);
    }
    /* only the alpha changes: the colour planes stay, the output's alpha
     * follows */
    for (y = 70; y < 75; y++)
        for (x = 20; x < 90; x++)
            ft_image_px(src, x, y)[3] ^= 0x81;
    assert_int_equal(ft_toon_render(t, src, cached), FT_OK);
    assert_int_equal(ft_toon_apply(src, &o, full), FT_OK);
    assert_int_equal(ft_test_diff_pixels(full, cached), 0);
    assert_true(ft_toon_last_rendered_pixels(t) > 0);
    /* a new size renders in full */
    {
        ft_image *s2 = portrait(64, 64, 4), *d2 = blank(s2), *f2 = blank(s2);
        assert_int_equal(ft_toon_render(t, s2, d2), FT_OK);
        assert_int_equal(ft_toon_apply(s2, &o, f2), FT_OK);
        assert_int_equal(ft_test_diff_pixels(d2, f2), 0);
        ft_toon_reset(t);
        assert_int_equal(ft_toon_render(t, s2, d2), FT_OK);
        assert_int_equal(ft_toon_last_rendered_pixels(t), 64L * 64);
        ft_image_destroy(s2);
        ft_image_destroy(d2);
        ft_image_destroy(f2);
    }
    ft_toon_destroy(t);
    ft_toon_destroy(NULL);
    ft_image_destroy(src);
    ft_image_destroy(full);
    ft_image_destroy(cached);
}

static void test_cache_many_regions(void **state)
{
    /* patches at odd and even offsets, of odd and even sizes, near the
     * edges: every cached frame equals a full render, for every preset */
    const int w = 203, h = 151;
    ft_image *src = portrait(w, h, 3), *full = blank(src), *cached = blank(src);
    ft_toon *t;
    ft_toon_opts o;
    const char *name;
    int f, x, y, pi;
    unsigned seed = 12345;
    (void)state;
    for (pi = 0; (name = ft_toon_preset_name(pi)) != NULL; pi++) {
        assert_int_equal(ft_toon_preset(name, &o), FT_OK);
        assert_int_equal(ft_toon_create(&o, &t), FT_OK);
        for (f = 0; f < 8; f++) {
            int x0, y0, pw, ph;
            seed = seed * 1103515245u + 12345u;
            x0 = (int)((seed >> 8) % (unsigned)w);
            seed = seed * 1103515245u + 12345u;
            y0 = (int)((seed >> 8) % (unsigned)h);
            pw = 1 + (int)((seed >> 20) % 23u);
            ph = 1 + (int)((seed >> 4) % 17u);
            for (y = y0; y < y0 + ph && y < h; y++)
                for (x = x0; x < x0 + pw && x < w; x++)
                    ft_image_px(src, x, y)[f % 3] ^= 0x3C;
            assert_int_equal(ft_toon_render(t, src, cached), FT_OK);
            assert_int_equal(ft_toon_apply(src, &o, full), FT_OK);
            assert_int_equal(ft_test_diff_pixels(full, cached), 0);
        }
        ft_toon_destroy(t);
    }
    ft_image_destroy(src);
    ft_image_destroy(full);
    ft_image_destroy(cached);
}

static void test_flat_and_edges(void **state)
{
    ft_image *src, *dst;
    ft_toon_opts o;
    int x, y, dark_min = 255, flat_dark = -1;
    (void)state;
    assert_int_equal(ft_image_create(64, 48, 3, &src), FT_OK);
    /* flat grey: stays flat (no lines, one quantised colour) */
    memset(src->data, 128, (size_t)48 * src->stride);
    dst = blank(src);
    ft_toon_opts_init(&o);
    assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
    for (y = 0; y < 48; y++)
        for (x = 0; x < 64; x++)
            assert_memory_equal(ft_image_px(dst, x, y), ft_image_px(dst, 0, 0), 3);
    /* a vertical step: dark line on the dark side next to the edge */
    for (y = 0; y < 48; y++)
        for (x = 0; x < 64; x++)
            memset(ft_image_px(src, x, y), x < 32 ? 90 : 200, 3);
    assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
    flat_dark = ft_image_px(dst, 5, 20)[0];
    for (x = 26; x < 32; x++)
        dark_min = ft_image_px(dst, x, 20)[0] < dark_min ? ft_image_px(dst, x, 20)[0] : dark_min;
    assert_true(dark_min < flat_dark / 2);
    /* the bright side far from the edge has no ink */
    assert_true(ft_image_px(dst, 58, 20)[0] > 150);
    /* lines off: no dark line */
    o.line_strength = 0.0f;
    assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
    for (x = 26; x < 32; x++)
        assert_true(ft_image_px(dst, x, 20)[0] >= flat_dark - 2);
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

static void test_quantisation(void **state)
{
    /* a horizontal luma ramp through 'poster' (3 levels, hard steps) gives
     * only a few distinct grey values */
    ft_image *src, *dst;
    ft_toon_opts o;
    int x, seen[256] = {0}, distinct = 0;
    (void)state;
    assert_int_equal(ft_image_create(256, 16, 1, &src), FT_OK);
    for (x = 0; x < 256 * 16; x++)
        src->data[x] = (uint8_t)(x % 256);
    dst = blank(src);
    assert_int_equal(ft_toon_preset("poster", &o), FT_OK);
    o.smooth_iters = 0;
    assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
    for (x = 0; x < 256; x++)
        seen[dst->data[8 * dst->stride + x]]++;
    for (x = 0; x < 256; x++)
        distinct += seen[x] > 3;
    assert_true(distinct <= 6);
    assert_true(distinct >= 3);
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

static void test_channels(void **state)
{
    int ch[] = {1, 3, 4}, i, x, y;
    (void)state;
    for (i = 0; i < 3; i++) {
        ft_image *src = portrait(33, 21, ch[i]), *dst = blank(src);
        ft_toon_opts o;
        ft_toon_opts_init(&o);
        assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
        if (ch[i] == 4)
            for (y = 0; y < 21; y++)
                for (x = 0; x < 33; x++)
                    assert_int_equal(ft_image_px(dst, x, y)[3], ft_image_px(src, x, y)[3]);
        ft_image_destroy(src);
        ft_image_destroy(dst);
    }
    /* tiny and odd sizes */
    for (i = 1; i <= 5; i++) {
        ft_image *src = portrait(i, 6 - i, 3), *dst = blank(src);
        ft_toon_opts o;
        assert_int_equal(ft_toon_preset("comic", &o), FT_OK);
        assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
        ft_image_destroy(src);
        ft_image_destroy(dst);
    }
    /* a view with a stride larger than the row */
    {
        ft_image *big = portrait(80, 60, 3), *dst, *copy;
        ft_image v = ft_image_view(big, 10, 7, 51, 40);
        ft_toon_opts o;
        ft_toon_opts_init(&o);
        assert_int_equal(ft_image_create(51, 40, 3, &copy), FT_OK);
        assert_int_equal(ft_image_copy_pixels(&v, copy), FT_OK);
        dst = blank(copy);
        assert_int_equal(ft_toon_apply(&v, &o, dst), FT_OK);
        {
            ft_image *d2 = blank(copy);
            assert_int_equal(ft_toon_apply(copy, &o, d2), FT_OK);
            assert_int_equal(ft_test_diff_pixels(dst, d2), 0);
            ft_image_destroy(d2);
        }
        ft_image_destroy(big);
        ft_image_destroy(copy);
        ft_image_destroy(dst);
    }
}

static void test_presets_and_options(void **state)
{
    ft_toon_opts o, d;
    int i;
    const char *name;
    ft_image *src = portrait(40, 30, 3), *dst = blank(src);
    (void)state;
    for (i = 0; (name = ft_toon_preset_name(i)) != NULL; i++) {
        assert_int_equal(ft_toon_preset(name, &o), FT_OK);
        assert_int_equal(ft_toon_opts_check(&o), FT_OK);
        assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
    }
    assert_true(i >= 4);
    assert_null(ft_toon_preset_name(-1));
    ft_toon_opts_init(&d);
    o = d;
    assert_int_equal(ft_toon_preset("Toon", &o), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_toon_preset(NULL, &o), FT_ERR_INVALID_ARG);
    assert_memory_equal(&o, &d, sizeof o);
    assert_int_equal(ft_toon_preset("toon", &o), FT_OK);
    assert_memory_equal(&o, &d, sizeof o);
    o.levels = 1;
    assert_int_equal(ft_toon_opts_check(&o), FT_ERR_RANGE);
    assert_int_equal(ft_toon_apply(src, &o, dst), FT_ERR_RANGE);
    o = d;
    o.smooth_radius = 9;
    assert_int_equal(ft_toon_opts_check(&o), FT_ERR_RANGE);
    o = d;
    o.line_sigma = NAN;
    assert_int_equal(ft_toon_opts_check(&o), FT_ERR_RANGE);
    o = d;
    o.saturation = -1.0f;
    {
        ft_toon *t = NULL;
        assert_int_equal(ft_toon_create(&o, &t), FT_ERR_RANGE);
        assert_null(t);
    }
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

static void test_errors(void **state)
{
    ft_image *src = portrait(20, 20, 3), *other, *grey;
    ft_toon *t;
    (void)state;
    assert_int_equal(ft_image_create(21, 20, 3, &other), FT_OK);
    assert_int_equal(ft_image_create(20, 20, 1, &grey), FT_OK);
    assert_int_equal(ft_toon_apply(src, NULL, other), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_toon_apply(src, NULL, grey), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_toon_apply(src, NULL, src), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_toon_apply(NULL, NULL, src), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_toon_create(NULL, NULL), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_toon_create(NULL, &t), FT_OK);
    assert_int_equal(ft_toon_render(t, src, other), FT_ERR_INVALID_ARG);
    assert_int_equal(ft_toon_render(NULL, src, other), FT_ERR_INVALID_ARG);
    ft_toon_destroy(t);
    ft_image_destroy(src);
    ft_image_destroy(other);
    ft_image_destroy(grey);
}

/* The synthetic face of ft_test_face.h on a flat skin-coloured image. */
static ft_image *skin(int w, int h)
{
    ft_image *im = NULL;
    int x, y;
    if (ft_image_create(w, h, 3, &im) != FT_OK)
        return NULL;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            p[0] = 210;
            p[1] = 170;
            p[2] = 140;
        }
    return im;
}

static void face_lm(ft_landmarks *lm, float cx, float cy, float s)
{
    ft_test_face_params fp;
    ft_test_face_default(&fp, cx, cy, s);
    ft_test_face(&fp, lm);
}

static int is_ink(const uint8_t *p)
{
    return p[0] + p[1] + p[2] < 3 * 50;
}

/* Count pixels in [x0,x1) x [y0,y1) that satisfy f. */
static int count_px(const ft_image *im, int x0, int y0, int x1, int y1,
                    int (*f)(const uint8_t *))
{
    int x, y, n = 0;
    for (y = y0; y < y1; y++)
        for (x = x0; x < x1; x++)
            n += f(ft_image_px(im, x, y));
    return n;
}

static int is_white(const uint8_t *p)
{
    return p[0] > 235 && p[1] > 235 && p[2] > 225;
}

static void test_face_strokes(void **state)
{
    ft_image *a = skin(240, 240), *b = skin(240, 240), *orig = skin(240, 240);
    ft_landmarks lm;
    ft_toon_opts o;
    float open[2] = {1.0f, 1.0f};
    int x, y, changed_far = 0, up, lo, ex, ey, ew;
    (void)state;
    face_lm(&lm, 120, 120, 160);
    ft_toon_opts_init(&o);
    assert_int_equal(ft_toon_draw_face(&o, &lm, open, a), FT_OK);
    assert_int_equal(ft_toon_draw_face(&o, &lm, open, b), FT_OK);
    assert_int_equal(ft_test_diff_pixels(a, b), 0); /* deterministic */
    /* it drew something, and only near the face */
    assert_true(ft_test_diff_pixels(a, orig) > 500);
    for (y = 0; y < 240; y++)
        for (x = 0; x < 240; x++)
            if ((x < 5 || x > 234 || y < 5) &&
                memcmp(ft_image_px(a, x, y), ft_image_px(orig, x, y), 3) != 0)
                changed_far++;
    assert_int_equal(changed_far, 0);
    /* image-left eye: white of the eye inside, and the upper lid heavier
     * (more ink) than the lower */
    ex = (int)((lm.pt[36].x + lm.pt[39].x) / 2);
    ey = (int)((lm.pt[37].y + lm.pt[41].y) / 2);
    ew = (int)(lm.pt[39].x - lm.pt[36].x);
    assert_true(count_px(a, ex - ew / 2, ey - ew / 2, ex + ew / 2, ey + ew / 2, is_white) > 3);
    up = count_px(a, ex - ew / 2, ey - ew / 2, ex + ew / 2, ey - ew / 8, is_ink);
    lo = count_px(a, ex - ew / 2, ey + ew / 8, ex + ew / 2, ey + ew / 2, is_ink);
    assert_true(up > lo);
    /* ink on the mouth line */
    assert_true(count_px(a, (int)lm.pt[48].x, (int)lm.pt[51].y, (int)lm.pt[54].x,
                         (int)lm.pt[57].y + 1, is_ink) > 10);
    /* stroke_width 0: nothing drawn */
    o.stroke_width = 0.0f;
    assert_int_equal(ft_toon_draw_face(&o, &lm, open, b), FT_OK);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    ft_image_destroy(a);
    ft_image_destroy(b);
    ft_image_destroy(orig);
}

static void test_face_closed_eye_and_smile(void **state)
{
    ft_image *open_im = skin(240, 240), *shut = skin(240, 240), *smile = skin(240, 240);
    ft_landmarks lm, sm;
    ft_toon_opts o;
    float open[2] = {1.0f, 1.0f}, closed[2] = {0.0f, 1.0f};
    int ex0, ey0, ex1, ey1, x, y, far = 0, i;
    (void)state;
    face_lm(&lm, 120, 120, 160);
    ft_toon_opts_init(&o);
    assert_int_equal(ft_toon_draw_face(&o, &lm, open, open_im), FT_OK);
    assert_int_equal(ft_toon_draw_face(&o, &lm, closed, shut), FT_OK);
    ex0 = (int)lm.pt[36].x - 2;
    ex1 = (int)lm.pt[39].x + 3;
    ey0 = (int)lm.pt[37].y - 8;
    ey1 = (int)lm.pt[41].y + 8;
    /* closed: no white of the eye, but a lash curve (ink) */
    assert_true(count_px(open_im, ex0, ey0, ex1, ey1, is_white) > 3);
    assert_int_equal(count_px(shut, ex0, ey0, ex1, ey1, is_white), 0);
    assert_true(count_px(shut, ex0, ey0, ex1, ey1, is_ink) > 10);
    /* the other eye is untouched by the first eye's state */
    for (y = ey0; y < ey1; y++)
        for (x = (int)lm.pt[42].x - 2; x < (int)lm.pt[45].x + 3; x++)
            assert_memory_equal(ft_image_px(open_im, x, y), ft_image_px(shut, x, y), 3);
    /* a smile: lift the mouth corners; the mouth line bends, and only the
     * pixels near the mouth change */
    sm = lm;
    for (i = 0; i < 2; i++) {
        int c = i ? 54 : 48, ci = i ? 64 : 60;
        sm.pt[c].y -= 8.0f;
        sm.pt[ci].y -= 7.0f;
    }
    assert_int_equal(ft_toon_draw_face(&o, &sm, open, smile), FT_OK);
    assert_true(ft_test_diff_pixels(open_im, smile) > 20);
    for (y = 0; y < 240; y++)
        for (x = 0; x < 240; x++)
            if (y < (int)lm.pt[33].y &&
                memcmp(ft_image_px(open_im, x, y), ft_image_px(smile, x, y), 3) != 0)
                far++;
    assert_int_equal(far, 0);
    ft_image_destroy(open_im);
    ft_image_destroy(shut);
    ft_image_destroy(smile);
}

/* ft_toon_render_face through the frame cache: the same frame twice is
 * identical; a change far from the face changes pixels only near it; the
 * flat layer inside the face carries no lines of its own. */
static void test_render_face_stable(void **state)
{
    ft_image *src = portrait(200, 160, 3), *a = blank(src), *b = blank(src), *c = blank(src);
    ft_landmarks lm;
    ft_toon *t;
    int x, y, far = 0;
    (void)state;
    face_lm(&lm, 100, 72, 100);
    assert_int_equal(ft_toon_create(NULL, &t), FT_OK);
    assert_int_equal(ft_toon_render_face(t, src, &lm, NULL, a), FT_OK);
    assert_int_equal(ft_toon_render_face(t, src, &lm, NULL, b), FT_OK);
    assert_int_equal(ft_test_diff_pixels(a, b), 0);
    for (y = 140; y < 150; y++)
        for (x = 5; x < 15; x++)
            memset(ft_image_px(src, x, y), 255, 3);
    assert_int_equal(ft_toon_render_face(t, src, &lm, NULL, c), FT_OK);
    assert_true(ft_test_diff_pixels(b, c) > 0);
    for (y = 0; y < 160; y++)
        for (x = 0; x < 200; x++)
            if ((x > 80 || y < 80) && memcmp(ft_image_px(b, x, y), ft_image_px(c, x, y), 3) != 0)
                far++;
    assert_int_equal(far, 0);
    /* grey and bad input */
    {
        ft_image *g = portrait(20, 20, 1), *gd = blank(g);
        assert_int_equal(ft_toon_render_face(t, g, &lm, NULL, gd), FT_ERR_INVALID_ARG);
        assert_int_equal(ft_toon_draw_face(NULL, &lm, NULL, a), FT_ERR_INVALID_ARG);
        ft_toon_opts o;
        ft_toon_opts_init(&o);
        lm.pt[3].x = NAN;
        assert_int_equal(ft_toon_draw_face(&o, &lm, NULL, a), FT_ERR_INVALID_ARG);
        o.stroke_width = -1.0f;
        lm.pt[3].x = 1.0f;
        assert_int_equal(ft_toon_draw_face(&o, &lm, NULL, a), FT_ERR_RANGE);
        ft_image_destroy(g);
        ft_image_destroy(gd);
    }
    ft_toon_destroy(t);
    ft_image_destroy(src);
    ft_image_destroy(a);
    ft_image_destroy(b);
    ft_image_destroy(c);
}

/* Flat regions: a smooth two-tone "face" renders as a handful of palette
 * colours with exactly flat interiors. */
static void test_flat_palette(void **state)
{
    ft_image *src = ft_test_gradient(128, 96, 3, 1000), *dst;
    ft_toon_opts o;
    int x, y, flat = 0, total = 0;
    static uint32_t seen[4096];
    int nseen = 0, i;
    (void)state;
    assert_non_null(src);
    dst = blank(src);
    ft_toon_opts_init(&o);
    assert_int_equal(ft_toon_apply(src, &o, dst), FT_OK);
    for (y = 1; y < 95; y++)
        for (x = 1; x < 127; x++) {
            const uint8_t *p = ft_image_px(dst, x, y);
            uint32_t v = (uint32_t)p[0] << 16 | p[1] << 8 | p[2];
            total++;
            flat += memcmp(p, ft_image_px(dst, x + 1, y), 3) == 0 &&
                    memcmp(p, ft_image_px(dst, x, y + 1), 3) == 0;
            for (i = 0; i < nseen && seen[i] != v; i++)
                ;
            if (i == nseen && nseen < 4096)
                seen[nseen++] = v;
        }
    /* the source has ~12000 distinct colours */
    assert_true(nseen < 150);
    assert_true(flat > total * 7 / 10);
    ft_image_destroy(src);
    ft_image_destroy(dst);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_locality),
        cmocka_unit_test(test_cache_equals_full),
        cmocka_unit_test(test_cache_many_regions),
        cmocka_unit_test(test_flat_and_edges),
        cmocka_unit_test(test_quantisation),
        cmocka_unit_test(test_channels),
        cmocka_unit_test(test_presets_and_options),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_face_strokes),
        cmocka_unit_test(test_face_closed_eye_and_smile),
        cmocka_unit_test(test_render_face_stable),
        cmocka_unit_test(test_flat_palette),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
