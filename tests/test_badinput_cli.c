/*
 * The bad-input table, run through the built `facetoon` tool (FT_CLI): each
 * row is one test. Fixtures are made here, in code; the rows that need a
 * face paste data/astronaut.png (scaled, rotated, greyscaled, ...) and are
 * skipped visibly when it is absent. Every subcommand is built: no row
 * is skipped for a missing command.
 *
 *   row                         expectation
 *   empty file                  exit 1, one line, "empty file"
 *   truncated JPEG / PNG        exit 1, one line, "truncated file"
 *   PNG header 100000x100000    exit 1, "side limit of 65535", small peak memory
 *   photo with no face          exit 1, "no face found" (detect, landmarks)
 *   several faces               largest first; landmarks --face N picks one
 *   greyscale / alpha           found like the colour original
 *   EXIF-rotated JPEG           found where it is in the upright photo
 *   the sample photo            found with default options (74 px face)
 *   tiny face (< 40 px)         clean: found, or exit 1 with one line
 *   40 MP photo                 works, peak memory bounded
 *   NaN / inf / out-of-image    exit 1, one line (landmarks --from)
 *   options out of range        exit 2 (usage error)
 */
#define _GNU_SOURCE /* wait4 */
#include <errno.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/types.h>
#include <sys/wait.h>

#include "ft_test_cli.h"
#include "io/io_internal.h"

#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

/* ---- running the tool -------------------------------------------------- */

typedef struct {
    int code;          /* exit status, -1 when killed by a signal */
    long maxrss_kb;    /* peak resident set of the child */
    char out[16384];
    char err[4096];
} run_result;

static void slurp(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    size_t n = f ? fread(buf, 1, cap - 1, f) : 0;
    buf[n] = '\0';
    if (f)
        fclose(f);
}

/* Run FT_CLI with the NULL-terminated argument list (no shell). */
static void run_cli(run_result *r, const char *const *args)
{
    char of[600], ef[600];
    const char *argv[32];
    int n = 0, status = 0;
    struct rusage ru;
    pid_t pid;

    snprintf(of, sizeof of, "%s/stdout.txt", ft_test_tmpdir());
    snprintf(ef, sizeof ef, "%s/stderr.txt", ft_test_tmpdir());
    argv[n++] = FT_CLI;
    while (args[n - 1] && n < 31) {
        argv[n] = args[n - 1];
        n++;
    }
    argv[n] = NULL;
    fflush(stdout);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int o = open(of, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        int e = open(ef, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (o < 0 || e < 0 || dup2(o, 1) < 0 || dup2(e, 2) < 0)
            _exit(126);
        execv(FT_CLI, (char *const *)argv);
        _exit(127);
    }
    memset(&ru, 0, sizeof ru);
    while (wait4(pid, &status, 0, &ru) < 0)
        assert_int_equal(errno, EINTR);
    r->code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r->maxrss_kb = ru.ru_maxrss;
    slurp(of, r->out, sizeof r->out);
    slurp(ef, r->err, sizeof r->err);
}

/* Runtime failure: exit 1, exactly one "facetoon: ..." line with `needle`. */
static void expect_fail(const run_result *r, const char *needle)
{
    if (r->code != 1 || ft_test_count_lines(r->err) != 1 ||
        strncmp(r->err, "facetoon: ", 10) != 0 ||
        (needle && !strstr(r->err, needle)))
        fail_msg("expected exit 1 with one line containing '%s'; got exit %d, "
                 "stderr: %s", needle ? needle : "", r->code, r->err);
}

/* Usage error for a bad VALUE of option `opt`: an unknown option or a
 * misplaced argument would also exit 2, so the one-line message must name
 * the option or the value and not call the option unknown. */
static void expect_usage(const run_result *r, const char *opt, const char *val)
{
    if (r->code != 2 || ft_test_count_lines(r->err) != 1 ||
        strncmp(r->err, "facetoon: ", 10) != 0 ||
        strstr(r->err, "unknown option") || strstr(r->err, "is unknown") ||
        strstr(r->err, "unrecognized") || strstr(r->err, "expected, got") ||
        (!strstr(r->err, opt + 2) && !strstr(r->err, val)))
        fail_msg("expected a usage error about %s %s (exit 2, one line); got "
                 "exit %d, stderr: %s", opt, val, r->code, r->err);
}

/* ---- fixtures ------------------------------------------------------------ */

static const char *tmp_path(const char *name)
{
    static char paths[8][600];
    static int next;
    char *p = paths[next++ % 8];
    snprintf(p, 600, "%s/%s", ft_test_tmpdir(), name);
    return p;
}

static void write_bytes(const char *path, const void *buf, size_t len)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(buf, 1, len, f), len);
    assert_int_equal(fclose(f), 0);
}

static ft_image *load_astronaut(void)
{
    ft_image *im = NULL;
    if (ft_image_load(ASTRONAUT, NULL, &im) != FT_OK) {
        printf("  SKIP: %s is absent\n", ASTRONAUT);
        skip();
    }
    return im;
}

/* The portrait's head and shoulders: a 256 x 256 crop of the 512 x 512
 * photo in which the ~74 px face fills more than a quarter of the side,
 * well above the detector's automatic minimum size (8% of the shorter
 * side), in every fixture made from it. */
static ft_image *astronaut(void)
{
    ft_image *im = load_astronaut(), *crop = NULL;
    ft_image v;
    assert_true(im->width >= 353 && im->height >= 256);
    v = ft_image_view(im, 97, 0, 256, 256);
    assert_int_equal(ft_image_create(256, 256, im->channels, &crop), FT_OK);
    assert_int_equal(ft_image_copy_pixels(&v, crop), FT_OK);
    ft_image_destroy(im);
    return crop;
}

/* Bilinear resize to w x h (same channels). */
static ft_image *resize(const ft_image *src, int w, int h)
{
    ft_image *dst = NULL;
    int x, y, c;
    assert_int_equal(ft_image_create(w, h, src->channels, &dst), FT_OK);
    for (y = 0; y < h; y++) {
        double sy = ((double)y + 0.5) * src->height / h - 0.5;
        int y0 = (int)floor(sy);
        double fy = sy - y0;
        int ya = y0 < 0 ? 0 : y0, yb = y0 + 1 >= src->height ? src->height - 1 : y0 + 1;
        if (ya >= src->height)
            ya = src->height - 1;
        for (x = 0; x < w; x++) {
            double sx = ((double)x + 0.5) * src->width / w - 0.5;
            int x0 = (int)floor(sx);
            double fx = sx - x0;
            int xa = x0 < 0 ? 0 : x0, xb = x0 + 1 >= src->width ? src->width - 1 : x0 + 1;
            uint8_t *d = ft_image_px(dst, x, y);
            if (xa >= src->width)
                xa = src->width - 1;
            for (c = 0; c < src->channels; c++) {
                double v = (1 - fy) * ((1 - fx) * ft_image_px(src, xa, ya)[c] +
                                       fx * ft_image_px(src, xb, ya)[c]) +
                           fy * ((1 - fx) * ft_image_px(src, xa, yb)[c] +
                                 fx * ft_image_px(src, xb, yb)[c]);
                d[c] = (uint8_t)(v + 0.5);
            }
        }
    }
    return dst;
}

/* Paste src into dst at (x0, y0), clipped. */
static void paste(ft_image *dst, const ft_image *src, int x0, int y0)
{
    int x, y;
    assert_int_equal(src->channels, dst->channels);
    for (y = 0; y < src->height; y++)
        for (x = 0; x < src->width; x++)
            if (x0 + x >= 0 && y0 + y >= 0 && x0 + x < dst->width &&
                y0 + y < dst->height)
                memcpy(ft_image_px(dst, x0 + x, y0 + y), ft_image_px(src, x, y),
                       (size_t)src->channels);
}

static void fill(ft_image *im, uint8_t v)
{
    int y;
    for (y = 0; y < im->height; y++)
        memset(ft_image_px(im, 0, y), v, (size_t)im->width * (size_t)im->channels);
}

static void save_png(const ft_image *im, const char *path)
{
    assert_int_equal(ft_image_save_png(im, path), FT_OK);
}

static void save_jpeg(const ft_image *im, const char *path)
{
    assert_int_equal(ft_image_save_jpeg(im, 92, path), FT_OK);
}

/* Faces from `facetoon detect` output: up to max boxes. */
static int parse_boxes(const char *out, ft_rect *b, int max)
{
    int n = 0;
    const char *p = out;
    while (n < max && *p) {
        float s;
        if (sscanf(p, "%f %f %f %f %f", &b[n].x, &b[n].y, &b[n].w, &b[n].h, &s) == 5)
            n++;
        p = strchr(p, '\n');
        if (!p)
            break;
        p++;
    }
    return n;
}

static float iou(ft_rect a, ft_rect b)
{
    float x0 = fmaxf(a.x, b.x), y0 = fmaxf(a.y, b.y);
    float x1 = fminf(a.x + a.w, b.x + b.w), y1 = fminf(a.y + a.h, b.y + b.h);
    float in = (x1 > x0 && y1 > y0) ? (x1 - x0) * (y1 - y0) : 0;
    return in / (a.w * a.h + b.w * b.h - in);
}

/* The face box `detect` reports on an image file (the largest). */
static ft_rect detect_one(const char *path)
{
    run_result r;
    ft_rect b[4];
    const char *args[] = {"detect", path, NULL};
    run_cli(&r, args);
    if (r.code != 0 || parse_boxes(r.out, b, 4) < 1)
        fail_msg("detect %s: exit %d, %s", path, r.code, r.err);
    return b[0];
}

/* Mean of the 68 points of a .pts text. */
static int pts_mean(const char *text, ft_point *mean)
{
    ft_landmarks lm;
    int i;
    if (ft_landmarks_parse(text, strlen(text), 0, &lm, NULL) != FT_OK)
        return 0;
    mean->x = mean->y = 0;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        mean->x += lm.pt[i].x / FT_NLANDMARKS;
        mean->y += lm.pt[i].y / FT_NLANDMARKS;
    }
    return 1;
}

static int inside(ft_point p, ft_rect b)
{
    return p.x >= b.x && p.y >= b.y && p.x <= b.x + b.w && p.y <= b.y + b.h;
}

/* ---- rows: damaged files ------------------------------------------------ */

static void test_empty_file(void **state)
{
    run_result r;
    const char *p = tmp_path("empty.png");
    const char *det[] = {"detect", p, NULL};
    const char *lm[] = {"landmarks", p, NULL};
    (void)state;
    write_bytes(p, "", 0);
    run_cli(&r, det);
    expect_fail(&r, "empty file");
    run_cli(&r, lm);
    expect_fail(&r, "empty file");
    {
        const char *gif = tmp_path("empty_demo.gif");
        const char *demo[] = {"demo", "-q", "--image", p, "-o", gif, NULL};
        run_cli(&r, demo);
        expect_fail(&r, "empty file");
        assert_true(access(gif, F_OK) != 0);
    }
}

static void test_truncated_jpeg_png(void **state)
{
    ft_image *a = ft_test_gradient(200, 150, 3, 8);
    uint8_t *png = NULL, *jpg = NULL;
    size_t plen, jlen;
    run_result r;
    const char *pp = tmp_path("trunc.png"), *jp = tmp_path("trunc.jpg");
    const char *det_p[] = {"detect", pp, NULL}, *det_j[] = {"detect", jp, NULL};
    (void)state;
    assert_int_equal(ft_image_encode_png(a, &png, &plen), FT_OK);
    assert_int_equal(ft_image_encode_jpeg(a, 90, &jpg, &jlen), FT_OK);
    write_bytes(pp, png, plen * 2 / 3);
    write_bytes(jp, jpg, jlen * 2 / 3);
    run_cli(&r, det_p);
    expect_fail(&r, "truncated");
    run_cli(&r, det_j);
    expect_fail(&r, "truncated");
    ft_free(png);
    ft_free(jpg);
    ft_image_destroy(a);
}

static void test_huge_png_header(void **state)
{
    uint8_t png[FT_TEST_PNG_HEADER_LEN];
    run_result r;
    const char *p = tmp_path("huge.png");
    const char *det[] = {"detect", p, NULL};
    (void)state;
    ft_test_png_header(png, 100000, 100000);
    write_bytes(p, png, sizeof png);
    run_cli(&r, det);
    expect_fail(&r, "a side over the side limit of 65535");
    /* 30 GB of pixels were never allocated (generous bound: sanitizer
     * builds start at ~100 MB). */
    printf("  100000x100000 header: peak RSS %ld KB\n", r.maxrss_kb);
    assert_true(r.maxrss_kb < 400 * 1024);
}

/* ---- rows: photos ------------------------------------------------------- */

static void test_no_face(void **state)
{
    ft_image *a = ft_test_gradient(320, 240, 3, 40);
    run_result r;
    const char *p = tmp_path("noface.png");
    const char *det[] = {"detect", p, NULL};
    const char *lm[] = {"landmarks", p, NULL};
    (void)state;
    fill(a, 128);
    {
        /* smooth ramps only: nothing face-like */
        int x, y;
        for (y = 0; y < a->height; y++)
            for (x = 0; x < a->width; x++) {
                uint8_t *px = ft_image_px(a, x, y);
                px[0] = (uint8_t)(x * 255 / 319);
                px[1] = (uint8_t)(y * 255 / 239);
                px[2] = 100;
            }
    }
    save_png(a, p);
    run_cli(&r, det);
    expect_fail(&r, "no face found");
    run_cli(&r, lm);
    expect_fail(&r, "no face");
    {
        const char *gif = tmp_path("noface.gif"), *png = tmp_path("noface_c.png");
        const char *ani[] = {"animate", "-q", "-o", gif, p, NULL};
        const char *car[] = {"caricature", "-o", png, p, NULL};
        run_cli(&r, ani);
        expect_fail(&r, "no face");
        run_cli(&r, car);
        expect_fail(&r, "no face");
        assert_true(access(gif, F_OK) != 0 && access(png, F_OK) != 0);
    }
    ft_image_destroy(a);
}

static void test_several_faces(void **state)
{
    ft_image *a = astronaut(), *small, *canvas = NULL;
    const char *p = tmp_path("two_faces.png");
    const char *det[] = {"detect", p, NULL};
    const char *lm0[] = {"landmarks", p, NULL};
    const char *lm1[] = {"landmarks", "--face", "1", p, NULL};
    const char *lm9[] = {"landmarks", "--face", "9", p, NULL};
    run_result r;
    ft_rect b[8];
    ft_point m = {0.0f, 0.0f};
    int n;
    (void)state;
    /* Two heads, the one on the right 1/0.85 times larger. Both faces fill
     * over 30 % of the canvas height: the detector's default search does
     * not report faces under that next to a larger one (by design, so that
     * small background faces stay out; FUZZING.md finding 10). */
    {
        ft_image v = ft_image_view(a, 38, 32, 180, 180), *head = NULL;
        assert_int_equal(ft_image_create(180, 180, 3, &head), FT_OK);
        assert_int_equal(ft_image_copy_pixels(&v, head), FT_OK);
        ft_image_destroy(a);
        a = head;
    }
    small = resize(a, a->width * 85 / 100, a->height * 85 / 100);
    assert_int_equal(ft_image_create(a->width + small->width + 40, a->height,
                                     3, &canvas), FT_OK);
    fill(canvas, 90);
    paste(canvas, small, 10, a->height - small->height);
    paste(canvas, a, small->width + 40, 0);
    save_png(canvas, p);
    run_cli(&r, det);
    assert_int_equal(r.code, 0);
    n = parse_boxes(r.out, b, 8);
    printf("  detect found %d faces: first %.0fx%.0f at %.0f,%.0f\n", n,
           (double)b[0].w, (double)b[0].h, (double)b[0].x, (double)b[0].y);
    assert_true(n >= 2);
    /* largest first, and the largest is the full-size face on the right */
    assert_true(b[0].w >= b[1].w);
    assert_true(b[0].x > (float)small->width);
    run_cli(&r, lm0);
    assert_int_equal(r.code, 0);
    assert_true(pts_mean(r.out, &m));
    assert_true(inside(m, b[0]));
    run_cli(&r, lm1);
    assert_int_equal(r.code, 0);
    assert_true(pts_mean(r.out, &m));
    assert_true(inside(m, b[1]));
    /* a face index past the last face is a clean runtime error */
    run_cli(&r, lm9);
    if (r.code != 1 && r.code != 2)
        fail_msg("--face 9 of %d faces: exit %d", n, r.code);
    assert_int_equal(ft_test_count_lines(r.err), 1);
    ft_image_destroy(canvas);
    ft_image_destroy(small);
    ft_image_destroy(a);
}

static void test_grey_and_alpha(void **state)
{
    ft_image *a = astronaut(), *g = NULL, *rgba = NULL;
    const char *pc = tmp_path("colour.png"), *pg = tmp_path("grey.jpg"),
               *pa = tmp_path("alpha.png");
    const char *lm[] = {"landmarks", pg, NULL};
    ft_rect bc, bg, ba;
    run_result r;
    int x, y;
    (void)state;
    assert_int_equal(ft_image_convert(a, 1, &g), FT_OK);
    assert_int_equal(ft_image_convert(a, 4, &rgba), FT_OK);
    /* a translucent gradient alpha: the detector must use the colours */
    for (y = 0; y < rgba->height; y++)
        for (x = 0; x < rgba->width; x++)
            ft_image_px(rgba, x, y)[3] = (uint8_t)(128 + (x * 127) / rgba->width);
    save_png(a, pc);
    save_jpeg(g, pg);
    save_png(rgba, pa);
    bc = detect_one(pc);
    bg = detect_one(pg);
    ba = detect_one(pa);
    printf("  IoU with colour: grey %.2f, alpha %.2f\n", (double)iou(bc, bg),
           (double)iou(bc, ba));
    assert_true(iou(bc, bg) > 0.6f);
    assert_true(iou(bc, ba) > 0.6f);
    run_cli(&r, lm);
    assert_int_equal(r.code, 0);
    ft_image_destroy(g);
    ft_image_destroy(rgba);
    ft_image_destroy(a);
}

/* The photo stored rotated 90 degrees CCW with EXIF orientation 6 ("rotate
 * 90 CW to display"): the face must be found where it is when upright. */
static void test_exif_rotated(void **state)
{
    static const uint8_t app1[] = {
        0xFF, 0xE1, 0x00, 0x22, 'E', 'x', 'i', 'f', 0, 0,
        'I', 'I', 42, 0, 8, 0, 0, 0, 1, 0,
        0x12, 0x01, 3, 0, 1, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0, 0,
    };
    ft_image *a = astronaut(), *stored = NULL;
    uint8_t *jpg = NULL, *withexif;
    size_t jlen;
    const char *pu = tmp_path("upright.jpg"), *pr = tmp_path("exif6.jpg");
    ft_rect bu, br;
    (void)state;
    /* stored = upright rotated 90 CCW (the transform of orientation 8) */
    assert_int_equal(ft__apply_orientation(a, 8, &stored), FT_OK);
    save_jpeg(a, pu);
    assert_int_equal(ft_image_encode_jpeg(stored, 92, &jpg, &jlen), FT_OK);
    withexif = malloc(jlen + sizeof app1);
    assert_non_null(withexif);
    memcpy(withexif, jpg, 2);
    memcpy(withexif + 2, app1, sizeof app1);
    memcpy(withexif + 2 + sizeof app1, jpg + 2, jlen - 2);
    write_bytes(pr, withexif, jlen + sizeof app1);
    bu = detect_one(pu);
    br = detect_one(pr);
    printf("  upright %.0f,%.0f %.0fx%.0f; EXIF-rotated %.0f,%.0f %.0fx%.0f\n",
           (double)bu.x, (double)bu.y, (double)bu.w, (double)bu.h, (double)br.x,
           (double)br.y, (double)br.w, (double)br.h);
    assert_true(iou(bu, br) > 0.6f);
    free(withexif);
    ft_free(jpg);
    ft_image_destroy(stored);
    ft_image_destroy(a);
}

/* The whole sample photo with default options: its face is ~74 px, 14 % of
 * the side (pins the automatic minimum size of commit 43a4461, which
 * missed it). */
static void test_sample_photo_defaults(void **state)
{
    run_result r;
    ft_rect b[4];
    const char *det[] = {"detect", ASTRONAUT, NULL};
    const char *lm[] = {"landmarks", ASTRONAUT, NULL};
    ft_point m;
    (void)state;
    ft_image_destroy(load_astronaut());
    run_cli(&r, det);
    if (r.code != 0 || parse_boxes(r.out, b, 4) < 1)
        fail_msg("detect on the sample photo: exit %d: %s", r.code, r.err);
    run_cli(&r, lm);
    if (r.code != 0 || !pts_mean(r.out, &m) || !inside(m, b[0]))
        fail_msg("landmarks on the sample photo: exit %d: %s", r.code, r.err);
}

static void test_tiny_face(void **state)
{
    ft_image *a = astronaut(), *tiny, *canvas = NULL;
    const char *p = tmp_path("tiny.png");
    const char *det[] = {"detect", p, NULL};
    const char *lm[] = {"landmarks", p, NULL};
    ft_rect full, b[4];
    run_result r;
    int n, i;
    (void)state;
    save_png(a, tmp_path("full.png"));
    full = detect_one(tmp_path("full.png"));
    /* scale so that the face box is ~30 px */
    {
        int w = (int)(a->width * 30.0f / full.w), h = (int)(a->height * 30.0f / full.w);
        tiny = resize(a, w, h);
    }
    assert_int_equal(ft_image_create(320, 240, 3, &canvas), FT_OK);
    fill(canvas, 120);
    paste(canvas, tiny, 100, 70);
    save_png(canvas, p);
    run_cli(&r, det);
    if (r.code == 0) {
        n = parse_boxes(r.out, b, 4);
        assert_true(n >= 1);
        for (i = 0; i < n; i++)
            assert_true(b[i].x >= -1 && b[i].y >= -1 && b[i].x + b[i].w <= 321 &&
                        b[i].y + b[i].h <= 241);
    } else {
        expect_fail(&r, NULL);
    }
    printf("  ~30 px face: detect exit %d %s", r.code, r.code ? r.err : "\n");
    run_cli(&r, lm);
    if (r.code == 0) {
        ft_landmarks l;
        assert_int_equal(ft_landmarks_parse(r.out, strlen(r.out), 0, &l, NULL), FT_OK);
        assert_int_equal(ft_landmarks_check(&l, 320, 240, 2.0f), FT_OK);
    } else {
        expect_fail(&r, NULL);
    }
    printf("  ~30 px face: landmarks exit %d %s", r.code, r.code ? r.err : "\n");
    ft_image_destroy(canvas);
    ft_image_destroy(tiny);
    ft_image_destroy(a);
}

/* 40 MP (7300 x 5480): the head-and-shoulders crop scaled to 5480 x 5480
 * on a wider canvas. Detection with default options must find the face where the
 * 512 px photo has it (scaled), within bounded memory. */
static void test_40mp_photo(void **state)
{
    ft_image *a = astronaut(), *face, *big = NULL;
    const char *small = tmp_path("40mp_ref.png"), *p = tmp_path("40mp.jpg");
    const char *ref_args[] = {"detect", small, NULL};
    const char *det[] = {"detect", p, NULL};
    const int S = 5480, X0 = 900;
    run_result r;
    ft_rect ref[4], b[4];
    float k;
    (void)state;
    save_png(a, small);
    run_cli(&r, ref_args);
    if (r.code != 0 || parse_boxes(r.out, ref, 4) < 1)
        fail_msg("detect on the portrait: exit %d: %s", r.code, r.err);
    k = (float)S / (float)a->width;
    ref[0].x = ref[0].x * k + X0;
    ref[0].y *= k;
    ref[0].w *= k;
    ref[0].h *= k;
    face = resize(a, S, S);
    assert_int_equal(ft_image_create(7300, 5480, 3, &big), FT_OK);
    fill(big, 100);
    paste(big, face, X0, 0);
    ft_image_destroy(face);
    save_jpeg(big, p);
    ft_image_destroy(big);
    run_cli(&r, det);
    printf("  40 MP detect: exit %d, peak RSS %ld MB\n", r.code, r.maxrss_kb / 1024);
    assert_int_equal(r.code, 0);
    assert_true(parse_boxes(r.out, b, 4) >= 1);
    printf("  face %.0f,%.0f %.0fx%.0f, expected %.0f,%.0f %.0fx%.0f\n",
           (double)b[0].x, (double)b[0].y, (double)b[0].w, (double)b[0].h,
           (double)ref[0].x, (double)ref[0].y, (double)ref[0].w, (double)ref[0].h);
    assert_true(iou(b[0], ref[0]) > 0.5f);
    /* the decoded photo alone is 120 MB; the whole run stays within 1.5 GB */
    assert_true(r.maxrss_kb < 1536 * 1024);
    ft_image_destroy(a);
}

/* ---- rows: landmark files and options ----------------------------------- */

static void write_pts(const char *path, const char *bad_line, int bad_index)
{
    FILE *f = fopen(path, "w");
    int i;
    assert_non_null(f);
    fprintf(f, "version: 1\nn_points: 68\n{\n");
    for (i = 0; i < FT_NLANDMARKS; i++) {
        if (i == bad_index)
            fprintf(f, "%s\n", bad_line);
        else
            fprintf(f, "%d %d\n", 150 + (i * 37) % 200, 120 + (i * 53) % 250);
    }
    fprintf(f, "}\n");
    fclose(f);
}

static void test_bad_landmark_files(void **state)
{
    static const char *const bad[] = {"nan 200", "200 inf", "-inf 3",
                                      "5000 200", "200 -3000", "1e30 1"};
    ft_image *a = ft_test_gradient(512, 512, 3, 16);
    const char *img = tmp_path("lm_base.png"), *pts = tmp_path("bad.pts");
    const char *out = tmp_path("lm_out.png"), *gif = tmp_path("lm_out.gif");
    const char *const *cmds[3];
    const char *lm[] = {"landmarks", "--from", pts, img, NULL};
    const char *car[] = {"caricature", "--points", pts, "-o", out, img, NULL};
    const char *ani[] = {"animate", "--points", pts, "--duration", "0.2",
                         "--fps", "5", "-o", gif, img, NULL};
    run_result r;
    size_t i, c;
    (void)state;
    cmds[0] = lm;
    cmds[1] = car;
    cmds[2] = ani;
    save_png(a, img);
    for (i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        write_pts(pts, bad[i], 40);
        for (c = 0; c < 3; c++) {
            run_cli(&r, cmds[c]);
            if (r.code != 1 || ft_test_count_lines(r.err) != 1)
                fail_msg("%s %s with point '%s': exit %d, stderr: %s",
                         cmds[c][0], cmds[c][1], bad[i], r.code, r.err);
        }
    }
    assert_true(access(out, F_OK) != 0 && access(gif, F_OK) != 0);
    ft_image_destroy(a);
}

typedef struct {
    const char *args[10];
} cli_row;

static void test_options_out_of_range(void **state)
{
    static const cli_row rows[] = {
        {{"detect", "--min-size", "0", "@IMG", NULL}},
        {{"detect", "--min-size", "-5", "@IMG", NULL}},
        {{"detect", "--min-size", "1e9", "@IMG", NULL}},
        {{"detect", "--min-size", "abc", "@IMG", NULL}},
        {{"landmarks", "--face", "-1", "@IMG", NULL}},
        {{"landmarks", "--box", "1,2,-3,4", "@IMG", NULL}},
        {{"landmarks", "--box", "nan,2,3,4", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--fps", "-5", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--fps", "0", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--fps", " 5", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--fps", "5 ", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--duration", "\t1", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--duration", "0", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--duration", "-1", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--duration", "1e-50", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--expr", "happiness=1e9", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--expr", "glee=1", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--expr", "fear,afraid=1", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--size", "0", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--threads", "-1", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--eyes", "1e9", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--mouth", "nan", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--brows", "5", "@IMG", NULL}},
        {{"animate", "-o", "@OUT", "--face", "-2", "@IMG", NULL}},
        {{"caricature", "-o", "@OUT", "--exaggerate", "1e9", "@IMG", NULL}},
        {{"caricature", "-o", "@OUT", "--exaggerate", "nan", "@IMG", NULL}},
        {{"render", "-o", "@OUT", "--expr", "surprise=-1", "@IMG", NULL}},
        {{"demo", "--fps", "-5", NULL}},
        {{"demo", "--hold", "0", NULL}},
        {{"demo", "--size", "10", NULL}},
        {{"demo", "--exaggerate", "1e9", NULL}},
        {{"demo", "--style", "glitter", NULL}},
    };
    ft_image *a = ft_test_gradient(64, 64, 3, 8);
    const char *img = tmp_path("opt.png"), *out = tmp_path("opt_out.gif");
    size_t i;
    int checked = 0;
    (void)state;
    save_png(a, img);
    for (i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        const char *args[10];
        run_result r;
        int k;
        for (k = 0; rows[i].args[k]; k++)
            args[k] = strcmp(rows[i].args[k], "@IMG") == 0   ? img
                      : strcmp(rows[i].args[k], "@OUT") == 0 ? out
                                                             : rows[i].args[k];
        args[k] = NULL;
        run_cli(&r, args);
        {
            /* the option under test is the last one before IMAGE */
            int o = rows[i].args[k - 1][0] == '@' ? k - 3 : k - 2;
            printf("  facetoon %s %s %s -> exit %d\n", rows[i].args[0],
                   rows[i].args[o], rows[i].args[o + 1], r.code);
            expect_usage(&r, rows[i].args[o], rows[i].args[o + 1]);
        }
        checked++;
    }
    printf("  %d option rows checked\n", checked);
    assert_int_equal(checked, (int)(sizeof rows / sizeof rows[0]));
    assert_true(access(out, F_OK) != 0); /* no output from a usage error */
    ft_image_destroy(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_empty_file),
        cmocka_unit_test(test_truncated_jpeg_png),
        cmocka_unit_test(test_huge_png_header),
        cmocka_unit_test(test_no_face),
        cmocka_unit_test(test_several_faces),
        cmocka_unit_test(test_grey_and_alpha),
        cmocka_unit_test(test_exif_rotated),
        cmocka_unit_test(test_sample_photo_defaults),
        cmocka_unit_test(test_tiny_face),
        cmocka_unit_test(test_40mp_photo),
        cmocka_unit_test(test_bad_landmark_files),
        cmocka_unit_test(test_options_out_of_range),
    };
    if (access(FT_CLI, X_OK) != 0) {
        printf("SKIP: %s is not built\n", FT_CLI);
        return FT_TEST_SKIP;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}
