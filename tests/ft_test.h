/* Test helpers: cmocka, fixtures made in code, visible skips. */
#ifndef FT_TEST_H
#define FT_TEST_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <math.h>

#include <cmocka.h>
#include <dirent.h>

#include "facetoon/facetoon.h"

/* Exit code ctest reports as "skipped" (SKIP_RETURN_CODE). */
#define FT_TEST_SKIP 77

/* Return FT_TEST_SKIP from main, loudly, when `path` is not readable. */
#define FT_TEST_REQUIRE_PATH(path)                                            \
    do {                                                                      \
        if (access((path), R_OK) != 0) {                                      \
            printf("SKIP: %s is absent\n", (path));                           \
            return FT_TEST_SKIP;                                              \
        }                                                                     \
    } while (0)

/* Gradient fixture: R = x ramp, G = y ramp, B = checkerboard of `cell`. */
static inline ft_image *ft_test_gradient(int w, int h, int channels, int cell)
{
    ft_image *im = NULL;
    int x, y, c;
    if (ft_image_create(w, h, channels, &im) != FT_OK)
        return NULL;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            uint8_t *p = ft_image_px(im, x, y);
            uint8_t v[4];
            v[0] = (uint8_t)(w > 1 ? x * 255 / (w - 1) : 0);
            v[1] = (uint8_t)(h > 1 ? y * 255 / (h - 1) : 0);
            v[2] = (uint8_t)((((x / cell) + (y / cell)) & 1) ? 220 : 30);
            v[3] = (uint8_t)(255 - (x + y) % 200);
            if (channels == 1)
                p[0] = (uint8_t)((v[0] + v[1] + v[2]) / 3);
            else
                for (c = 0; c < channels; c++)
                    p[c] = v[c];
        }
    return im;
}

/* Peak signal-to-noise ratio in dB (inf when identical). */
static inline double ft_test_psnr(const ft_image *a, const ft_image *b)
{
    double se = 0;
    size_t n = 0;
    int x, y, c;
    for (y = 0; y < a->height; y++)
        for (x = 0; x < a->width; x++)
            for (c = 0; c < a->channels; c++) {
                double d = (double)ft_image_px(a, x, y)[c] -
                           (double)ft_image_px(b, x, y)[c];
                se += d * d;
                n++;
            }
    if (se == 0)
        return 1e9;
    return 10.0 * log10(255.0 * 255.0 / (se / (double)n));
}

/* Count of pixels differing between two same-sized images. */
static inline long ft_test_diff_pixels(const ft_image *a, const ft_image *b)
{
    long n = 0;
    int x, y;
    for (y = 0; y < a->height; y++)
        for (x = 0; x < a->width; x++)
            if (memcmp(ft_image_px(a, x, y), ft_image_px(b, x, y),
                       (size_t)a->channels) != 0)
                n++;
    return n;
}

/* Size of the PNG made by ft_test_png_header. */
#define FT_TEST_PNG_HEADER_LEN (8 + 25 + 14 + 12)

static inline uint32_t ft_test_png_crc(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

static inline void ft_test_put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* A complete small PNG whose IHDR claims w x h 8-bit RGB, followed by a
 * 2-byte IDAT and IEND, all CRCs valid: FT_TEST_PNG_HEADER_LEN bytes. */
static inline size_t ft_test_png_header(uint8_t *out, uint32_t w, uint32_t h)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    uint8_t *c = out + 8;
    memcpy(out, sig, 8);
    ft_test_put_be32(c, 13);
    memcpy(c + 4, "IHDR", 4);
    ft_test_put_be32(c + 8, w);
    ft_test_put_be32(c + 12, h);
    c[16] = 8; /* depth */
    c[17] = 2; /* RGB */
    c[18] = c[19] = c[20] = 0;
    ft_test_put_be32(c + 21, ft_test_png_crc(c + 4, 17));
    c += 25;
    ft_test_put_be32(c, 2);
    memcpy(c + 4, "IDAT", 4);
    c[8] = 0x78;
    c[9] = 0x01;
    ft_test_put_be32(c + 10, ft_test_png_crc(c + 4, 6));
    c += 14;
    ft_test_put_be32(c, 0);
    memcpy(c + 4, "IEND", 4);
    ft_test_put_be32(c + 8, ft_test_png_crc(c + 4, 4));
    return FT_TEST_PNG_HEADER_LEN;
}

/* A large face and a small one, 2.2x and 0.9x the sample portrait's head
 * (its 200 x 200 region at x 130, y 40; nearest pixel), at (10, 40) and
 * (650, 200) of a grey 900 x 520 RGB canvas; the small face's box centre
 * is near (735, 284). astronaut must be RGB. */
static inline ft_status ft_test_two_faces(const ft_image *astronaut, ft_image **out)
{
    static const double scale[2] = {2.2, 0.9};
    static const int at[2][2] = {{10, 40}, {650, 200}};
    ft_status st = ft_image_create(900, 520, 3, out);
    int k, x, y;
    if (st != FT_OK)
        return st;
    memset((*out)->data, 128, (size_t)(*out)->stride * (size_t)(*out)->height);
    for (k = 0; k < 2; k++) {
        int side = (int)(200 * scale[k]);
        for (y = 0; y < side; y++)
            for (x = 0; x < side; x++)
                memcpy(ft_image_px(*out, at[k][0] + x, at[k][1] + y),
                       ft_image_px((ft_image *)astronaut, 130 + (int)(x / scale[k]),
                                   40 + (int)(y / scale[k])),
                       3);
    }
    return FT_OK;
}

/* The per-test temporary folder's name when the test runs in parts
 * (ft_test_tmpdir_part); "" otherwise. */
static inline char *ft__test_tmpdir_name(void)
{
    static char name[sizeof FT_TMP_DIR + 64];
    return name;
}

/* A test run as several ctest tests at once (one executable, a part named
 * on its command line) gives each part its own temporary folder,
 * FT_TMP_DIR_<part>: one part's temporaries are never counted by another
 * (ft_test_temps_left). Called in main, before any test. */
static inline void ft_test_tmpdir_part(const char *part)
{
    snprintf(ft__test_tmpdir_name(), sizeof FT_TMP_DIR + 64, "%s_%s", FT_TMP_DIR, part);
}

/* Make (and return) the per-test temporary folder. */
static inline const char *ft_test_tmpdir(void)
{
    const char *d = ft__test_tmpdir_name()[0] ? ft__test_tmpdir_name() : FT_TMP_DIR;
    mkdir(d, 0755);
    return d;
}

/* Remove everything under dir (dir itself too unless keep): what remove()
 * refuses (a folder with entries) is emptied first; a symbolic link is
 * removed, never followed. */
static inline void ft_test_rm_tree(const char *dir, int keep)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char path[4096];
    if (!d)
        return;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (snprintf(path, sizeof path, "%s/%s", dir, e->d_name) >= (int)sizeof path)
            continue;
        if (remove(path) != 0)
            ft_test_rm_tree(path, 0);
    }
    closedir(d);
    if (!keep)
        remove(dir);
}

/* Start from an empty per-test temporary folder. */
static inline void ft_test_clear_tmpdir(void)
{
    ft_test_rm_tree(ft_test_tmpdir(), 1);
}

/* "<tmpdir>/<name>" into buf. */
static inline void ft_test_tmp_path(char *buf, size_t cap, const char *name)
{
    snprintf(buf, cap, "%s/%s", ft_test_tmpdir(), name);
}

/* Write text (NULL: nothing, an empty file) to path, replacing it. */
static inline void ft_test_write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    if (text)
        fputs(text, f);
    assert_int_equal(fclose(f), 0);
}

/* Entries of dir other than "." and ".." whose name holds part (NULL:
 * every entry); -1 when dir cannot be read. */
static inline int ft_test_dir_entries(const char *dir, const char *part)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d)
        return -1;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0 &&
            (!part || strstr(e->d_name, part)))
            n++;
    closedir(d);
    return n;
}

/* Entries of the test folder whose name holds ".facetoon-" (the
 * temporaries of an output being written). */
static inline int ft_test_temps_left(void)
{
    int n = ft_test_dir_entries(ft_test_tmpdir(), ".facetoon-");
    assert_true(n >= 0);
    return n;
}

/* 1 when a mapping of this process has `name` in its path (a library or
 * module that was loaded). */
static inline int ft_test_mapped(const char *name)
{
    char line[4096];
    int found = 0;
    FILE *f = fopen("/proc/self/maps", "r");
    assert_non_null(f);
    while (fgets(line, sizeof line, f))
        if (strstr(line, name))
            found = 1;
    fclose(f);
    return found;
}

#endif
