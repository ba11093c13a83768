/*
 * Allocation-failure injection for the loaders.
 *
 * This test binary interposes malloc/calloc/realloc/free (the executable's
 * definitions win over libc's for every shared library too, so libpng,
 * libjpeg, libexif, cJSON and libxml2 allocations are counted as well) and
 * forwards to glibc's allocator (or the sanitizer runtime's under
 * -DFT_SANITIZE=ON). For each loader and input it first counts the
 * allocations of a successful load, then runs the load again once per
 * allocation with exactly that allocation failing, and checks:
 *   - the load reports an error (or, when a library recovers by itself, it
 *     succeeds with output identical to the reference),
 *   - the output pointer is NULL on error,
 *   - every block allocated during the call was freed (no leak),
 *   - and of course, no crash.
 * The interposer's state is global, which is fine for a single-threaded
 * test program; the library itself has no such hook.
 */
#define _GNU_SOURCE /* dladdr */
#include <dlfcn.h>
#include <fcntl.h>

#include <png.h>
#include <libxml/xmlerror.h>
#include <libxml/parser.h>
#include <pthread.h>

#include "ft_test.h"
#include "ft_test_png.h"
#include "facetoon/expr.h"
#include "shape/shape_internal.h" /* ft__shape_model_encode_version */
#include "ft_test_model.h"

/* ---- the interposer ------------------------------------------------------ */

#include "ft_test_alloc.h"   /* real_malloc ..., NOASAN */

static int armed;          /* count (and maybe fail) allocations */
static pthread_t owner;    /* the thread whose allocations are counted */
static long alloc_calls;   /* allocation calls while armed */
static long fail_at;       /* 1-based call to fail; 0 = none */
static long failed_calls;  /* how many were refused */
static size_t biggest;     /* largest single request while armed */

/* Live blocks allocated while armed: open addressing, deletion by
 * tombstone. */
#define LIVE_CAP (1 << 16)
#define TOMB ((void *)1)
static void *live[LIVE_CAP];
static void *live_site[LIVE_CAP];   /* caller of the allocation */
static size_t live_size[LIVE_CAP];
static long live_count;
static size_t live_bytes;  /* their sizes added up */
static size_t peak_bytes;  /* the most live_bytes was since arm() */

NOASAN static size_t live_hash(const void *p)
{
    uintptr_t v = (uintptr_t)p;
    v ^= v >> 17;
    v *= 0x9E3779B97F4A7C15ull;
    return (size_t)(v >> 40) & (LIVE_CAP - 1);
}

NOASAN static void live_add(void *p, size_t n, void *site)
{
    size_t i = live_hash(p);
    while (live[i] && live[i] != TOMB)
        i = (i + 1) & (LIVE_CAP - 1);
    live[i] = p;
    live_site[i] = site;
    live_size[i] = n;
    live_count++;
    live_bytes += n;
    if (live_bytes > peak_bytes)
        peak_bytes = live_bytes;
}

/* 1 when every live block was allocated from inside the shared object
 * whose file name contains `lib`. */
static int live_all_from(const char *lib)
{
    size_t i;
    for (i = 0; i < LIVE_CAP; i++)
        if (live[i] && live[i] != TOMB) {
            Dl_info info;
            if (!dladdr(live_site[i], &info) || !info.dli_fname ||
                !strstr(info.dli_fname, lib))
                return 0;
        }
    return 1;
}

/* For a failure report: the blocks still live (size, allocating caller;
 * resolve with addr2line -e <binary or library>). */
static void live_print(void)
{
    size_t i;
    for (i = 0; i < LIVE_CAP; i++)
        if (live[i] && live[i] != TOMB) {
            Dl_info info;
            if (dladdr(live_site[i], &info) && info.dli_fname)
                printf("    leaked %zu bytes, allocated from %s+0x%lx\n",
                       live_size[i], info.dli_fname,
                       (unsigned long)((char *)live_site[i] -
                                       (char *)info.dli_fbase));
            else
                printf("    leaked %zu bytes, allocated from %p\n",
                       live_size[i], live_site[i]);
        }
}

/* 1 (and *size, when size is set, its size) when p was live. */
NOASAN static int live_del(void *p, size_t *size)
{
    size_t i = live_hash(p);
    while (live[i]) {
        if (live[i] == p) {
            live[i] = TOMB;
            live_count--;
            live_bytes -= live_size[i];
            if (size)
                *size = live_size[i];
            return 1;
        }
        i = (i + 1) & (LIVE_CAP - 1);
    }
    return 0;
}

static void live_reset(void)
{
    memset(live, 0, sizeof live);
    live_count = 0;
    live_bytes = 0;
    peak_bytes = 0;
}

/* 1 when this allocation must fail. */
/* Only the test's own thread is counted: the loaders are single-threaded,
 * and threads of other libraries (a BLAS pool, the sanitizer's start of a
 * thread) must neither fail nor race on the table. */
NOASAN static int counting(void)
{
    return armed && pthread_equal(pthread_self(), owner);
}

NOASAN static int inject(size_t n)
{
    if (!counting())
        return 0;
    alloc_calls++;
    if (n > biggest)
        biggest = n;
    if (fail_at && alloc_calls == fail_at) {
        failed_calls++;
        return 1;
    }
    return 0;
}

NOASAN void *malloc(size_t n)
{
    void *p;
    if (inject(n))
        return NULL;
    p = real_malloc(n);
    if (p && counting())
        live_add(p, n, __builtin_return_address(0));
    return p;
}

NOASAN void *calloc(size_t n, size_t size)
{
    void *p;
    if (inject(size && n > SIZE_MAX / size ? SIZE_MAX : n * size))
        return NULL;
    p = real_calloc(n, size);
    if (p && counting())
        live_add(p, n * size, __builtin_return_address(0));
    return p;
}

NOASAN void *realloc(void *old, size_t n)
{
    void *p;
    int tracked;
    size_t old_n = 0;
    if (inject(n))
        return NULL;
    tracked = old && counting() && live_del(old, &old_n);
    p = real_realloc(old, n);
    if (!p) {
        if (tracked)
            live_add(old, old_n, __builtin_return_address(0));
        return NULL;
    }
    if (counting() && (tracked || !old))
        live_add(p, n, __builtin_return_address(0));
    return p;
}

NOASAN void free(void *p)
{
    if (!p)
        return;
    if (counting())
        live_del(p, NULL);
    real_free(p);
}

/* ---- driving the loaders ------------------------------------------------ */

/* One loader call: returns its status; *sig gets a digest of the output
 * (for comparing a recovered run with the reference). The output is freed
 * inside the call so that the leak check covers destroy paths too. */
typedef ft_status (*loader_fn)(const void *ctx, uint64_t *sig);

static void arm(long fail)
{
    live_reset();
    alloc_calls = 0;
    failed_calls = 0;
    biggest = 0;
    fail_at = fail;
    owner = pthread_self();
    armed = 1;
}

static void disarm(void)
{
    armed = 0;
}

static uint64_t digest(const void *p, size_t n, uint64_t h)
{
    const uint8_t *b = p;
    size_t i;
    for (i = 0; i < n; i++)
        h = (h ^ b[i]) * 1099511628211ull;
    return h;
}

/* Known issue (reported, FUZZING.md): when an allocation inside libexif
 * fails, io_jpeg.c reads "no orientation" and returns the unrotated image
 * with FT_OK. Loads flagged KNOWN_EXIF_OOM count such runs instead of
 * failing; every other loader must error out or give the same result. */
#define KNOWN_EXIF_OOM 1
/* libxml2 2.9.14 (Debian 12) itself leaks buffers on some of its own
 * allocation failures (xmlBufCreateSize inside xmlCtxtReadMemory). Leaks
 * whose every block comes from inside libxml2 are counted and shown, not
 * failed (and freed here, so LeakSanitizer's exit report stays clean); a
 * block allocated by facetoon still fails the test, and so does any leak
 * of a successful load. */
#define KNOWN_LIBXML2_OOM_LEAK 2
/* Every failure must come back as FT_ERR_NOMEM (not as corrupt data). */
#define EXPECT_NOMEM 4

/* Free the blocks of a known library leak (unreachable: LeakSanitizer
 * agrees) so that the sanitizer's exit report stays about facetoon. */
static void release_live(void)
{
    size_t i;
    for (i = 0; i < LIVE_CAP; i++)
        if (live[i] && live[i] != TOMB)
            real_free(live[i]);
    live_reset();
}

static long run_all_failures(const char *what, loader_fn fn, const void *ctx,
                             int flags)
{
    uint64_t ref = 0, sig;
    long n, k, errors = 0, nomem = 0, degraded = 0, libleaks = 0;
    ft_status st;

    arm(0);
    st = fn(ctx, &ref);
    disarm();
    n = alloc_calls;
    if (st != FT_OK || live_count != 0)
        fail_msg("%s: reference load gave %s, %ld blocks left", what,
                 ft_strerror(st), live_count);
    assert_true(n > 0);
    for (k = 1; k <= n; k++) {
        sig = 0;
        arm(k);
        st = fn(ctx, &sig);
        disarm();
        if (live_count != 0 && (flags & KNOWN_LIBXML2_OOM_LEAK) &&
            live_all_from("libxml2")) {
            release_live();
            libleaks++;
        }
        if (live_count != 0) {
            /* One-time caches (gettext's catalogue state, which libexif's
             * error messages initialise) look like leaks on first use:
             * the same failure must leak again to count. */
            sig = 0;
            arm(k);
            st = fn(ctx, &sig);
            disarm();
        }
        if (live_count != 0 && (flags & KNOWN_LIBXML2_OOM_LEAK) &&
            live_all_from("libxml2")) {
            release_live();
            libleaks++;
        }
        if (live_count != 0)
            live_print();
        if (live_count != 0)
            fail_msg("%s: allocation %ld/%ld failing leaks %ld blocks (%s)",
                     what, k, n, live_count, ft_strerror(st));
        if (st == FT_OK) {
            if (sig != ref && (flags & KNOWN_EXIF_OOM))
                degraded++;
            else if (sig != ref)
                fail_msg("%s: allocation %ld/%ld failing gave FT_OK with a "
                         "different result", what, k, n);
        } else {
            errors++;
            nomem += st == FT_ERR_NOMEM;
            if ((flags & EXPECT_NOMEM) && st != FT_ERR_NOMEM)
                fail_msg("%s: allocation %ld/%ld failing gave \"%s\", not "
                         "out of memory", what, k, n, ft_strerror(st));
        }
    }
    printf("  %-28s %4ld allocations; %4ld failures -> error (%ld as "
           "FT_ERR_NOMEM), %ld recovered\n",
           what, n, errors, nomem, n - errors - degraded);
    if (libleaks)
        printf("  %-28s KNOWN ISSUE: %ld failures leaked blocks allocated "
               "inside libxml2 (its own OOM paths)\n", what, libleaks);
    if (degraded)
        printf("  %-28s KNOWN ISSUE: %ld failures inside libexif gave FT_OK "
               "without the EXIF rotation\n", what, degraded);
    return n;
}

typedef struct {
    const uint8_t *buf;
    size_t len;
} blob;

static ft_status load_image(const void *ctx, uint64_t *sig)
{
    const blob *b = ctx;
    ft_image *im = (ft_image *)ctx; /* poison */
    int y;
    ft_status st = ft_image_load_mem(b->buf, b->len, NULL, &im);
    if (st != FT_OK) {
        if (im != NULL)
            return FT_ERR_INTERNAL; /* reported as a mismatch below */
        return st;
    }
    *sig = digest(&im->width, sizeof im->width, 14695981039346656037ull);
    *sig = digest(&im->height, sizeof im->height, *sig);
    *sig = digest(&im->channels, sizeof im->channels, *sig);
    for (y = 0; y < im->height; y++)
        *sig = digest(ft_image_px(im, 0, y),
                      (size_t)im->width * (size_t)im->channels, *sig);
    ft_image_destroy(im);
    return FT_OK;
}

static ft_status load_landmarks(const void *ctx, uint64_t *sig)
{
    const blob *b = ctx;
    ft_landmarks lm;
    ft_rect box;
    ft_status st = ft_landmarks_parse((const char *)b->buf, b->len, 0, &lm, &box);
    if (st == FT_OK) {
        *sig = digest(&lm, sizeof lm, 14695981039346656037ull);
        *sig = digest(&box, sizeof box, *sig);
    }
    return st;
}

static ft_status load_image_file(const void *ctx, uint64_t *sig)
{
    ft_image *im = NULL;
    ft_status st = ft_image_load((const char *)ctx, NULL, &im);
    if (st == FT_OK) {
        *sig = digest(im->data, (size_t)im->stride * (size_t)im->height,
                      14695981039346656037ull);
        ft_image_destroy(im);
    }
    return st;
}

static ft_status load_detector(const void *ctx, uint64_t *sig)
{
    const blob *b = ctx;
    ft_detector *d = NULL;
    ft_status st = ft_detector_load_mem((const char *)b->buf, b->len, &d);
    if (st == FT_OK) {
        *sig = 1;
        ft_detector_destroy(d);
    }
    /* libxml2 keeps the last error (a strdup'ed message) in per-thread
     * state until the next error: not a leak of the loader. */
    xmlResetLastError();
    return st;
}

static ft_status load_shape(const void *ctx, uint64_t *sig)
{
    const blob *b = ctx;
    ft_shape_model *m = NULL;
    ft_status st = ft_shape_model_load_mem(b->buf, b->len, &m);
    if (st == FT_OK) {
        ft_landmarks mean;
        ft_shape_model_mean(m, &mean);
        *sig = digest(&mean, sizeof mean, 14695981039346656037ull);
        ft_shape_model_destroy(m);
    }
    return st;
}

static ft_status load_timeline(const void *ctx, uint64_t *sig)
{
    const blob *b = ctx;
    ft_timeline *tl = NULL;
    ft_status st = ft_timeline_parse_json((const char *)b->buf, b->len, &tl);
    if (st == FT_OK) {
        ft_rig_params p;
        int frames = ft_timeline_frames(tl);
        memset(&p, 0, sizeof p);
        ft_timeline_eval(tl, ft_timeline_frame_time(tl, frames / 2), &p);
        *sig = digest(&p, sizeof p, 14695981039346656037ull);
        *sig = digest(&frames, sizeof frames, *sig);
        ft_timeline_destroy(tl);
    }
    return st;
}

/* JPEG with an EXIF APP1 (orientation 6) spliced in after SOI. */
static uint8_t *with_exif(const uint8_t *jpg, size_t len, size_t *outlen)
{
    static const uint8_t app1[] = {
        0xFF, 0xE1, 0x00, 0x22, 'E', 'x', 'i', 'f', 0, 0,
        'I', 'I', 42, 0, 8, 0, 0, 0, 1, 0,
        0x12, 0x01, 3, 0, 1, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0, 0,
    };
    uint8_t *o = malloc(len + sizeof app1);
    assert_non_null(o);
    memcpy(o, jpg, 2);
    memcpy(o + 2, app1, sizeof app1);
    memcpy(o + 2 + sizeof app1, jpg + 2, len - 2);
    *outlen = len + sizeof app1;
    return o;
}

static void test_images(void **state)
{
    static const int chans[] = {1, 3, 4};
    size_t i;
    (void)state;
    for (i = 0; i < 3; i++) {
        ft_image *a = ft_test_gradient(37, 23, chans[i], 5);
        uint8_t *png = NULL, *jpg = NULL, *ex = NULL;
        size_t plen, jlen, elen;
        blob b;
        char what[64];
        assert_non_null(a);
        assert_int_equal(ft_image_encode_png(a, &png, &plen), FT_OK);
        assert_int_equal(ft_image_encode_jpeg(a, 85, &jpg, &jlen), FT_OK);
        ex = with_exif(jpg, jlen, &elen);
        b.buf = png;
        b.len = plen;
        snprintf(what, sizeof what, "PNG %d channel(s)", chans[i]);
        run_all_failures(what, load_image, &b, EXPECT_NOMEM);
        b.buf = jpg;
        b.len = jlen;
        snprintf(what, sizeof what, "JPEG from %d channel(s)", chans[i]);
        run_all_failures(what, load_image, &b, 0);
        b.buf = ex;
        b.len = elen;
        snprintf(what, sizeof what, "JPEG+EXIF from %d ch", chans[i]);
        run_all_failures(what, load_image, &b, KNOWN_EXIF_OOM);
        ft_free(png);
        ft_free(jpg);
        free(ex);
        ft_image_destroy(a);
    }
}

static void test_image_file(void **state)
{
    char path[600];
    ft_image *a = ft_test_gradient(20, 20, 3, 4);
    (void)state;
    snprintf(path, sizeof path, "%s/g.png", ft_test_tmpdir());
    assert_int_equal(ft_image_save_png(a, path), FT_OK);
    run_all_failures("ft_image_load (file)", load_image_file, path, 0);
    ft_image_destroy(a);
}

/* A complete small PNG whose IHDR claims 100000 x 100000 RGB: IHDR, a
 * 2-byte IDAT, IEND, all CRCs valid. It is refused before any big
 * allocation. */
static void test_huge_header_no_big_alloc(void **state)
{
    uint8_t png[FT_TEST_PNG_HEADER_LEN];
    ft_image *im = NULL;
    ft_status st;
    (void)state;
    ft_test_png_header(png, 100000, 100000);
    arm(0);
    st = ft_image_load_mem(png, sizeof png, NULL, &im);
    disarm();
    assert_int_equal(st, FT_ERR_TOO_LARGE);
    assert_null(im);
    assert_int_equal(live_count, 0);
    printf("  100000x100000 PNG header: %ld allocations, largest %zu bytes\n",
           alloc_calls, biggest);
    assert_true(biggest < ((size_t)1 << 20));
}

/* ---- a PNG of text chunks ----------------------------------------------- */

/* img (grey) as a PNG with `before` zTXt chunks before its pixels and
 * `after` behind them, each of `text_len` bytes of text (some KB once
 * compressed), plus a tEXt, a compressed iTXt and a sPLT. */
static membuf png_with_text(const ft_image *img, int before, int after, size_t text_len)
{
    membuf m = {NULL, 0, 0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    char *text = malloc(text_len + 1);
    png_text t[64];
    png_sPLT_entry e = {10, 20, 30, 255, 1};
    png_sPLT_t splt;
    int k, y;
    assert_non_null(text);
    assert_true(before + 2 <= 64 && after <= 64);
    memset(text, 'a', text_len);
    text[text_len] = '\0';
    memset(t, 0, sizeof t);
    for (k = 0; k < 64; k++) {
        t[k].compression = PNG_TEXT_COMPRESSION_zTXt;
        t[k].key = (char *)"Comment";
        t[k].text = text;
        t[k].text_length = text_len;
    }
    t[before].compression = PNG_TEXT_COMPRESSION_NONE;
    t[before].text = (char *)"plain";
    t[before].text_length = 5;
    t[before + 1].compression = PNG_ITXT_COMPRESSION_zTXt;
    t[before + 1].lang = (char *)"en";
    t[before + 1].lang_key = (char *)"Comment";
    splt.name = (char *)"palette";
    splt.depth = 8;
    splt.entries = &e;
    splt.nentries = 1;
    png_set_write_fn(png, &m, mb_write, mb_flush);
    png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, 8,
                 PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_text(png, info, t, before + 2);
    png_set_sPLT(png, info, &splt, 1);
    png_write_info(png, info);
    for (y = 0; y < img->height; y++)
        png_write_row(png, img->data + (ptrdiff_t)y * img->stride);
    if (after)
        png_set_text(png, info, t, after);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    free(text);
    return m;
}

/* Text chunks that inflate to far more than the file: 8 zTXt chunks of
 * 16 MB each before the pixels and 4 after, in a 200 KB PNG. libpng kept
 * every one (up to 1000, each within the 64 MB chunk limit): 168 MB at the
 * peak here, 2.5 GB and 20 s for 40 chunks of 60 MB. They are skipped now:
 * the image decodes, its pixels exact, and the decoder's memory stays that
 * of a small image. */
static void test_png_text_chunks_skipped(void **state)
{
    ft_image *a = ft_test_gradient(64, 48, 1, 4), *im = NULL;
    membuf m = png_with_text(a, 8, 4, (size_t)16 << 20);
    ft_status st;
    (void)state;
    arm(0);
    st = ft_image_load_mem(m.buf, m.len, NULL, &im);
    disarm();
    printf("  %zu-byte PNG, 12 zTXt chunks of 16 MB: %ld allocations, peak %zu bytes\n",
           m.len, alloc_calls, peak_bytes);
    assert_int_equal(st, FT_OK);
    assert_int_equal(im->channels, 1);
    assert_int_equal(ft_test_diff_pixels(a, im), 0);
    ft_image_destroy(im);
    assert_true(m.len < ((size_t)1 << 20));
    assert_true(peak_bytes < ((size_t)1 << 20));
    free(m.buf);
    ft_image_destroy(a);
}

/* path made a sparse file of `size` bytes (no disk used) that starts with
 * `head` (may be NULL). */
static void sparse_file(const char *path, off_t size, const void *head, size_t hlen)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    assert_true(fd >= 0);
    if (head)
        assert_int_equal(write(fd, head, hlen), (ssize_t)hlen);
    assert_int_equal(ftruncate(fd, size), 0);
    assert_int_equal(close(fd), 0);
}

/* A regular file is read into one buffer of its size (fstat; it was grown
 * by doubling, 7 reallocations for 3 MB); what is not an image is refused
 * from its first bytes and a file over the 2 GB limit from its size, before
 * any large buffer exists (a sparse 1 GB of zeros was read whole to say
 * "unrecognised file format", a sparse 3 GB PNG read up to 2 GB to say
 * "image exceeds the pixel limit"). */
static void test_file_read_sized(void **state)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    char path[600];
    uint8_t *data, *buf = NULL;
    size_t size = (size_t)3 << 20, len = 0, i;
    ft_image *im = NULL;
    ft_status st;
    unsigned seed = 5;
    FILE *f;
    (void)state;
    snprintf(path, sizeof path, "%s/three_mb.bin", ft_test_tmpdir());
    data = malloc(size);
    assert_non_null(data);
    for (i = 0; i < size; i++) {
        seed = seed * 1103515245u + 12345u;
        data[i] = (uint8_t)(seed >> 16);
    }
    f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, size, f), size);
    assert_int_equal(fclose(f), 0);
    arm(0);
    st = ft_read_file(path, (size_t)64 << 20, &buf, &len);
    disarm();
    printf("  3 MB file: %ld allocations, largest %zu bytes\n", alloc_calls, biggest);
    assert_int_equal(st, FT_OK);
    assert_int_equal(len, size);
    assert_memory_equal(buf, data, size);
    assert_int_equal(biggest, size + 1); /* its size, and one byte to see the end */
    assert_true(alloc_calls <= 3);       /* stdio's FILE and buffer, the data */
    ft_free(buf);
    free(data);
    unlink(path);

    snprintf(path, sizeof path, "%s/zeros.png", ft_test_tmpdir());
    sparse_file(path, (off_t)1 << 30, NULL, 0);
    arm(0);
    st = ft_image_load(path, NULL, &im);
    disarm();
    printf("  sparse 1 GB of zeros: %s; %ld allocations, largest %zu bytes\n",
           ft_last_error(), alloc_calls, biggest);
    assert_int_equal(st, FT_ERR_FORMAT);
    assert_null(im);
    assert_string_equal(ft_last_error(), "unrecognised file format");
    assert_int_equal(live_count, 0);
    assert_true(biggest < ((size_t)1 << 20));
    unlink(path);

    snprintf(path, sizeof path, "%s/huge.png", ft_test_tmpdir());
    sparse_file(path, (off_t)3 << 30, sig, sizeof sig);
    arm(0);
    st = ft_image_load(path, NULL, &im);
    disarm();
    printf("  sparse 3 GB PNG: %s; %ld allocations, largest %zu bytes\n",
           ft_last_error(), alloc_calls, biggest);
    assert_int_equal(st, FT_ERR_TOO_LARGE);
    assert_null(im);
    assert_string_equal(ft_last_error(), "file larger than the 2 GB limit");
    assert_int_equal(live_count, 0);
    assert_true(biggest < ((size_t)1 << 20));
    unlink(path);
}

static void test_landmarks(void **state)
{
    ft_landmarks lm[2];
    char *pts = NULL, *json = NULL;
    blob b;
    int i;
    (void)state;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        lm[0].pt[i].x = 100.0f + (float)(i * 3 % 50);
        lm[0].pt[i].y = 80.0f + (float)(i * 7 % 60);
        lm[1].pt[i].x = lm[0].pt[i].x + 200.0f;
        lm[1].pt[i].y = lm[0].pt[i].y;
    }
    assert_int_equal(ft_landmarks_format_pts(&lm[0], &pts), FT_OK);
    assert_int_equal(ft_landmarks_format_json(lm, NULL, 2, &json), FT_OK);
    b.buf = (const uint8_t *)pts;
    b.len = strlen(pts);
    run_all_failures(".pts landmarks", load_landmarks, &b, 0);
    b.buf = (const uint8_t *)json;
    b.len = strlen(json);
    run_all_failures("JSON landmarks", load_landmarks, &b, 0);
    ft_free(pts);
    ft_free(json);
}

static void test_timeline(void **state)
{
    static const char doc[] =
        "{\"duration\": 4, \"fps\": 25, \"loop\": true, \"blink\": true, "
        "\"seed\": 7, \"keyframes\": ["
        "{\"t\": 0, \"expr\": {\"happiness\": 0}, \"ease\": \"smooth\"},"
        "{\"t\": 1.2, \"expr\": {\"happiness\": 1, \"surprise\": 0.3}, \"mouth\": 0.1},"
        "{\"t\": 2.5, \"expr\": \"sad=0.8\", \"eyes\": 0.8, \"ease\": \"hold\"},"
        "{\"t\": 4, \"expr\": {}}]}";
    blob b;
    (void)state;
    b.buf = (const uint8_t *)doc;
    b.len = sizeof doc - 1;
    run_all_failures("JSON timeline", load_timeline, &b, 0);
}

/* The detector and the shape model: the real files, when this machine has
 * them (opencv-data's cascade; the shipped model). */
static void test_cascade(void **state)
{
    static const char *const paths[] = {
        "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml",
    };
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_detector *d = NULL;
    ft_status st;
    blob b;
    (void)state;
    if (ft_read_file(paths[0], (size_t)64 << 20, &buf, &len) != FT_OK) {
        printf("  SKIP: %s is absent (Debian's opencv-data)\n", paths[0]);
        skip();
        return;
    }
    /* the cascade loads without injected failures, so every failure
     * run_all_failures injects is the one it checks */
    st = ft_detector_load_mem((const char *)buf, len, &d);
    ft_detector_destroy(d);
    assert_int_equal(st, FT_OK);
    b.buf = buf;
    b.len = len;
    run_all_failures("LBP cascade XML", load_detector, &b,
                     KNOWN_LIBXML2_OOM_LEAK);
    ft_free(buf);
}

static void test_shape_model(void **state)
{
    const char *path = FT_SOURCE_DIR "/models/shape68.ftsm";
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_shape_model *m = NULL;
    ft_status st;
    blob b;
    (void)state;
    if (ft_read_file(path, (size_t)256 << 20, &buf, &len) != FT_OK) {
        printf("  SKIP: %s is absent\n", path);
        skip();
        return;
    }
    st = ft_shape_model_load_mem(buf, len, &m);
    ft_shape_model_destroy(m);
    assert_int_equal(st, FT_OK);
    b.buf = buf;
    b.len = len;
    run_all_failures("shape model", load_shape, &b, 0);
    /* its luma-only part in the version 6 form (int16 leaves) */
    assert_int_equal(ft_shape_model_load_mem(buf, len, &m), FT_OK);
    ft_free(buf);
    buf = NULL;
    ft_test_model_origin0(m);
    ft_test_model_luma_only(m);
    st = ft__shape_model_encode_version(m, 6, &buf, &len);
    ft_shape_model_destroy(m);
    assert_int_equal(st, FT_OK);
    b.buf = buf;
    b.len = len;
    run_all_failures("shape model, version 6", load_shape, &b, 0);
    ft_free(buf);
}

/* libxml2 prints allocation failures through its generic error handler
 * even with XML_PARSE_NOERROR (reported: the library must not print);
 * quiet here so the test log stays readable. */
static void quiet_xml(void *ctx, const char *msg, ...)
{
    (void)ctx;
    (void)msg;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_images),
        cmocka_unit_test(test_image_file),
        cmocka_unit_test(test_huge_header_no_big_alloc),
        cmocka_unit_test(test_file_read_sized),
        cmocka_unit_test(test_png_text_chunks_skipped),
        cmocka_unit_test(test_landmarks),
        cmocka_unit_test(test_timeline),
        cmocka_unit_test(test_cascade),
        cmocka_unit_test(test_shape_model),
    };
    xmlSetGenericErrorFunc(NULL, quiet_xml);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
