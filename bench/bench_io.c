/* Image I/O figures: decode and encode of the sample portrait (PNG, JPEG).
 * Usage: bench_io [IMAGE] [REPEATS]   (default data/astronaut.png, 20) */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>

#include "bench_common.h"
#include "facetoon/facetoon.h"

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : FT_DATA_DIR "/astronaut.png";
    int reps = argc > 2 ? atoi(argv[2]) : 20, i;
    uint8_t *file = NULL, *png = NULL, *jpg = NULL;
    size_t flen, plen = 0, jlen = 0;
    ft_image *img = NULL, *tmp = NULL;
    double t0, t_load = 1e30, t_png_enc = 1e30, t_png_dec = 1e30,
                  t_jpg_enc = 1e30, t_jpg_dec = 1e30;

    if (reps < 1)
        reps = 1;
    if (ft_read_file(path, (size_t)1 << 30, &file, &flen) != FT_OK ||
        ft_image_load_mem(file, flen, NULL, &img) != FT_OK) {
        fprintf(stderr, "bench_io: %s: cannot load (run scripts/setup.sh)\n", path);
        return 1;
    }
    for (i = 0; i < reps; i++) {
        double t;
        t0 = ft_bench_now_ms();
        if (ft_image_load_mem(file, flen, NULL, &tmp) != FT_OK) return 1;
        t = ft_bench_now_ms() - t0; if (t < t_load) t_load = t;
        ft_image_destroy(tmp);
        ft_free(png);
        t0 = ft_bench_now_ms();
        if (ft_image_encode_png(img, &png, &plen) != FT_OK) return 1;
        t = ft_bench_now_ms() - t0; if (t < t_png_enc) t_png_enc = t;
        t0 = ft_bench_now_ms();
        if (ft_image_load_mem(png, plen, NULL, &tmp) != FT_OK) return 1;
        t = ft_bench_now_ms() - t0; if (t < t_png_dec) t_png_dec = t;
        ft_image_destroy(tmp);
        ft_free(jpg);
        t0 = ft_bench_now_ms();
        if (ft_image_encode_jpeg(img, 90, &jpg, &jlen) != FT_OK) return 1;
        t = ft_bench_now_ms() - t0; if (t < t_jpg_enc) t_jpg_enc = t;
        t0 = ft_bench_now_ms();
        if (ft_image_load_mem(jpg, jlen, NULL, &tmp) != FT_OK) return 1;
        t = ft_bench_now_ms() - t0; if (t < t_jpg_dec) t_jpg_dec = t;
        ft_image_destroy(tmp);
    }
    printf("image %s: %dx%dx%d, best of %d runs\n", path, img->width, img->height,
           img->channels, reps);
    printf("%-28s %8.2f ms\n", "load (file as given)", t_load);
    printf("%-28s %8.2f ms  (%zu bytes)\n", "PNG encode (zlib 1, UP)", t_png_enc, plen);
    printf("%-28s %8.2f ms\n", "PNG decode", t_png_dec);
    printf("%-28s %8.2f ms  (%zu bytes)\n", "JPEG encode (q90)", t_jpg_enc, jlen);
    printf("%-28s %8.2f ms\n", "JPEG decode", t_jpg_dec);
    ft_free(file);
    ft_free(png);
    ft_free(jpg);
    ft_image_destroy(img);
    return 0;
}
