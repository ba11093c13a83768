/*
 * Allocation-failure injection for the GIF and WebP writers: out of memory
 * inside libimagequant or libwebp is reported as out of memory.
 *
 * As test_alloc_loaders, this binary interposes malloc/calloc/realloc/free
 * (the executable's definitions win for libimagequant and libwebp too) and
 * counts the allocations of the test's thread. A small animation is first
 * written without failures; then once per allocation with exactly that one
 * failing (errno set to ENOMEM, as glibc's malloc does). Every run must
 * succeed or fail with FT_ERR_NOMEM or a message that says memory ("out of
 * memory", "Cannot allocate memory" from a file call): not "libimagequant
 * histogram error 101" or "WebP: ERROR adding frame. WebPMuxError: -1.",
 * what a failed allocation inside those libraries used to read as. The
 * writers run with one thread, so every allocation is counted.
 *
 * Known issue (not ours): libimagequant 2.17 (Debian 12) dereferences
 * NULL inside liq_histogram_quantize when one of its own allocations
 * fails, so libimagequant's allocations are not failed here (the caller
 * of malloc is looked up with dladdr); its LIQ_OUT_OF_MEMORY answers are
 * mapped to FT_ERR_NOMEM all the same (enc_gif.c).
 */
#define _GNU_SOURCE /* dladdr */
#include <dlfcn.h>
#include <errno.h>
#include <pthread.h>

#include "ft_test.h"

#include "ft_test_alloc.h"   /* real_malloc ..., NOASAN */

static int armed;
static pthread_t owner;
static long alloc_calls, fail_at;

/* 1 when the allocation's caller is inside libimagequant. */
static int from_liq(void *site)
{
    Dl_info info;
    return dladdr(site, &info) && info.dli_fname && strstr(info.dli_fname, "libimagequant");
}

NOASAN static int inject_at(void *site)
{
    if (!armed || !pthread_equal(pthread_self(), owner))
        return 0;
    {
        int was = armed;
        int liq;
        armed = 0; /* dladdr may allocate */
        liq = from_liq(site);
        armed = was;
        if (liq)
            return 0;
    }
    if (++alloc_calls == fail_at) {
        errno = ENOMEM;
        return 1;
    }
    return 0;
}

#define inject() inject_at(__builtin_return_address(0))

NOASAN void *malloc(size_t n)
{
    return inject() ? NULL : real_malloc(n);
}

NOASAN void *calloc(size_t n, size_t size)
{
    return inject() ? NULL : real_calloc(n, size);
}

NOASAN void *realloc(void *old, size_t n)
{
    return inject() ? NULL : real_realloc(old, n);
}

NOASAN void free(void *p)
{
    if (p)
        real_free(p);
}

#define NF 4
#define W 48
#define H 40

/* One animation: create, NF frames, finish. The status of the first
 * failing call (FT_OK when none); its message in msg. */
static ft_status write_anim(ft_anim_format fmt, ft_gif_palette pal, ft_image **fr,
                            const char *path, char *msg, size_t cap)
{
    ft_anim_opts o;
    ft_anim_writer *w = NULL;
    ft_status st;
    int i;
    ft_anim_opts_init(&o);
    o.format = fmt;
    o.threads = 1;
    o.gif_palette = pal;
    st = ft_anim_writer_create(W, H, &o, &w);
    for (i = 0; st == FT_OK && i < NF; i++)
        st = ft_anim_writer_add(w, fr[i], i * 100);
    if (st == FT_OK)
        st = ft_anim_writer_finish(w, path, NF * 100);
    snprintf(msg, cap, "%s", st == FT_OK ? "" : ft_last_error());
    ft_anim_writer_destroy(w);
    return st;
}

static void run_all(const char *what, ft_anim_format fmt, ft_gif_palette pal,
                    const char *name)
{
    ft_image *fr[NF];
    char path[600], msg[512];
    long n, k, fails = 0, bad = 0;
    int i;
    for (i = 0; i < NF; i++) {
        /* frames of unlike colours: palettes and changed rectangles */
        fr[i] = ft_test_gradient(W, H, 3, 3 + 2 * i);
        assert_non_null(fr[i]);
    }
    ft_test_tmp_path(path, sizeof path, name);
    owner = pthread_self();
    alloc_calls = 0;
    fail_at = 0;
    armed = 1;
    assert_int_equal(write_anim(fmt, pal, fr, path, msg, sizeof msg), FT_OK);
    armed = 0;
    n = alloc_calls;
    assert_true(n > 10);
    for (k = 1; k <= n; k++) {
        ft_status st;
        alloc_calls = 0;
        fail_at = k;
        armed = 1;
        st = write_anim(fmt, pal, fr, path, msg, sizeof msg);
        armed = 0;
        if (st == FT_OK)
            continue;
        fails++;
        if (st != FT_ERR_NOMEM && !strstr(msg, "memory")) {
            if (bad++ < 5)
                printf("  %s, allocation %ld of %ld failing: status %d, \"%s\"\n",
                       what, k, n, (int)st, msg);
        }
    }
    printf("  %s: %ld allocations, %ld failing runs, %ld not out of memory\n", what,
           n, fails, bad);
    for (i = 0; i < NF; i++)
        ft_image_destroy(fr[i]);
    assert_true(fails > 0);
    assert_int_equal(bad, 0);
}

static void test_gif_global(void **state)
{
    (void)state;
    run_all("GIF, global palette", FT_ANIM_GIF, FT_GIF_PALETTE_GLOBAL, "g.gif");
}

static void test_gif_per_frame(void **state)
{
    (void)state;
    run_all("GIF, palette per frame", FT_ANIM_GIF, FT_GIF_PALETTE_PER_FRAME, "p.gif");
}

static void test_webp(void **state)
{
    (void)state;
    run_all("WebP", FT_ANIM_WEBP, FT_GIF_PALETTE_AUTO, "a.webp");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gif_global),
        cmocka_unit_test(test_gif_per_frame),
        cmocka_unit_test(test_webp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
