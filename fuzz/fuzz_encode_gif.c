/* Fuzz target: the animation writers, GIF and WebP (random frames ->
 * encode -> decode). Input: bytes 0-1 width and height (1..48), 2 frame
 * count (1..6), 3 channels / GIF palette mode / format bits, 4 quality,
 * then one timestamp step per frame (10 ms units), then pixels (repeated).
 * Every input is valid, so create/add/finish must succeed; the GIF is read
 * back with giflib and must have the writer's size and 1..n frames. */
#define _POSIX_C_SOURCE 200809L
#include <gif_lib.h>
#include <unistd.h>

#include "fuzz_common.h"

static char out_gif[64], out_webp[64];

static void remove_outputs(void)
{
    unlink(out_gif);
    unlink(out_webp);
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    snprintf(out_gif, sizeof out_gif, "/tmp/ft_fuzz_enc_%ld.gif", (long)getpid());
    snprintf(out_webp, sizeof out_webp, "/tmp/ft_fuzz_enc_%ld.webp", (long)getpid());
    atexit(remove_outputs);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const int chans[3] = {1, 3, 4};
    ft_anim_opts o;
    ft_anim_writer *w = NULL;
    ft_image *fr = NULL;
    int W, H, n, c, webp, i, x, y, t = 0, err = 0;
    size_t k = 0, npx;
    const uint8_t *px;
    ft_status st;

    if (size < 12)
        return 0;
    W = 1 + data[0] % 48;
    H = 1 + data[1] % 48;
    n = 1 + data[2] % 6;
    c = chans[data[3] % 3];
    webp = (data[3] & 0x40) != 0;
    if (size < (size_t)(5 + n + 1))
        return 0;
    px = data + 5 + n;
    npx = size - 5 - (size_t)n;
    ft_anim_opts_init(&o);
    o.format = webp ? FT_ANIM_WEBP : FT_ANIM_GIF;
    o.quality = data[4] % 101;
    o.threads = 1;
    o.gif_palette = (data[3] >> 3) % 3;
    o.loop_count = data[3] >> 7;
    st = ft_anim_writer_create(W, H, &o, &w);
    FT_FUZZ_CHECK(st == FT_OK);
    FT_FUZZ_CHECK(ft_image_create(W, H, c, &fr) == FT_OK);
    for (i = 0; i < n; i++) {
        for (y = 0; y < H; y++)
            for (x = 0; x < W * c; x++)
                ft_image_px(fr, 0, y)[x] = px[k++ % npx];
        st = ft_anim_writer_add(w, fr, t);
        if (st != FT_OK)
            fprintf(stderr, "add: %s: %s\n", ft_strerror(st),
                    ft_last_error());
        FT_FUZZ_CHECK(st == FT_OK);
        t += 10 * (1 + data[5 + i] % 50);
    }
    st = ft_anim_writer_finish(w, webp ? out_webp : out_gif, t);
    if (st != FT_OK)
        fprintf(stderr, "finish: %s: %s\n", ft_strerror(st),
                ft_last_error());
    FT_FUZZ_CHECK(st == FT_OK);
    ft_anim_writer_destroy(w);
    ft_image_destroy(fr);
    if (!webp) {
        GifFileType *g = DGifOpenFileName(out_gif, &err);
        FT_FUZZ_CHECK(g != NULL);
        FT_FUZZ_CHECK(DGifSlurp(g) == GIF_OK);
        FT_FUZZ_CHECK(g->SWidth == W && g->SHeight == H);
        FT_FUZZ_CHECK(g->ImageCount >= 1 && g->ImageCount <= n);
        for (i = 0; i < g->ImageCount; i++) {
            const GifImageDesc *d = &g->SavedImages[i].ImageDesc;
            FT_FUZZ_CHECK(d->Left >= 0 && d->Top >= 0 && d->Width >= 1 &&
                          d->Height >= 1 && d->Left + d->Width <= W &&
                          d->Top + d->Height <= H);
        }
        DGifCloseFile(g, &err);
    }
    return 0;
}
