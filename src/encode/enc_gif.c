/* GIF through giflib, with libimagequant palettes and Floyd-Steinberg
 * dithering.
 *
 * Frames are kept (packed RGBA) until finish, because one global palette
 * needs the colours of every frame. Then:
 *  - delays: frame i starts at round(ts_i / 10) centiseconds and ends where
 *    the next starts (the last at round(end / 10)), so rounding never
 *    accumulates; a frame with a 0 cs delay is never shown and is dropped,
 *    and a frame identical to the one before extends it;
 *  - palette: GLOBAL = one libimagequant histogram over all frames, one
 *    palette; PER_FRAME = a palette per frame (a local colour table);
 *    AUTO = global unless its quality falls more than FT__GIF_AUTO_SLACK
 *    points below what a frame's own palette reaches (first and last frame
 *    measured), then per frame;
 *  - frames after the first store only the bounding rectangle of the
 *    pixels that changed; inside it the pixels that did not change are the
 *    transparent index (disposal "do not dispose"), so they keep showing
 *    the earlier quantised colour and static areas do not flicker with the
 *    dither pattern.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdbool.h>
#include <string.h>

#include <gif_lib.h>
#include <libimagequant.h>

#include "../core/ft_internal.h"
#include "encode_internal.h"

#define FT__GIF_AUTO_SLACK 3

typedef struct {
    uint8_t **frame;  /* packed RGBA, width * height * 4 */
    int n, cap;
} ft__gif_state;

typedef struct {
    uint8_t *p;
    size_t len, cap;
    int failed;
} ft__membuf;

static int ft__gif_write(GifFileType *gif, const GifByteType *data, int len)
{
    ft__membuf *m = gif->UserData;
    if (len <= 0)
        return 0;
    if (m->len + (size_t)len > m->cap) {
        size_t ncap = m->cap ? m->cap * 2 : 65536;
        uint8_t *np;
        while (ncap < m->len + (size_t)len)
            ncap *= 2;
        np = ft__realloc(m->p, ncap);
        if (!np) {
            m->failed = 1;
            return 0;
        }
        m->p = np;
        m->cap = ncap;
    }
    memcpy(m->p + m->len, data, (size_t)len);
    m->len += (size_t)len;
    return len;
}

static ft_status ft__gif_create(ft_anim_writer *w, void **state)
{
    (void)w;
    *state = ft__calloc(1, sizeof(ft__gif_state));
    return *state ? FT_OK : FT_ERR_NOMEM;
}

static ft_status ft__gif_add(ft_anim_writer *w, void *state,
                             const ft_image *frame, int ts)
{
    ft__gif_state *s = state;
    size_t sz;
    (void)ts;
    if (s->n == s->cap) {
        int ncap = s->cap ? s->cap * 2 : 64;
        uint8_t **nf = ft__realloc(s->frame, (size_t)ncap * sizeof *nf);
        if (!nf)
            return FT_ERR_NOMEM;
        s->frame = nf;
        s->cap = ncap;
    }
    if (!ft__mul_size((size_t)w->width * 4, (size_t)w->height, &sz))
        return FT_ERR_TOO_LARGE;
    s->frame[s->n] = ft__malloc(sz);
    if (!s->frame[s->n])
        return FT_ERR_NOMEM;
    ft__enc_pack(frame, s->frame[s->n], 4, w->width, w->height);
    /* GIF here has no alpha: flatten onto white. */
    if (frame->channels == 4) {
        uint8_t *p = s->frame[s->n];
        size_t i, np = sz / 4;
        for (i = 0; i < np; i++, p += 4) {
            unsigned a = p[3], k;
            for (k = 0; k < 3; k++)
                p[k] = (uint8_t)((p[k] * a + 255u * (255u - a) + 127u) / 255u);
            p[3] = 255;
        }
    }
    s->n++;
    return FT_OK;
}

typedef struct {
    int src;            /* index into s->frame */
    int delay;          /* centiseconds */
    int x, y, w, h;     /* rectangle stored */
} ft__gif_emit;

/* Bounding box of the pixels that differ between a and b; 0 if none. */
static int ft__gif_diff_rect(const uint8_t *a, const uint8_t *b, int w, int h,
                             ft__gif_emit *e)
{
    int x, y, x0 = w, x1 = -1, y0 = h, y1 = -1;
    const uint32_t *pa = (const uint32_t *)(const void *)a;
    const uint32_t *pb = (const uint32_t *)(const void *)b;
    for (y = 0; y < h; y++) {
        const uint32_t *ra = pa + (size_t)y * w, *rb = pb + (size_t)y * w;
        if (memcmp(ra, rb, (size_t)w * 4) == 0)
            continue;
        if (y0 == h)
            y0 = y;
        y1 = y;
        for (x = 0; x < x0; x++)
            if (ra[x] != rb[x]) {
                x0 = x;
                break;
            }
        for (x = w - 1; x > x1; x--)
            if (ra[x] != rb[x]) {
                x1 = x;
                break;
            }
    }
    if (y1 < 0)
        return 0;
    e->x = x0;
    e->y = y0;
    e->w = x1 - x0 + 1;
    e->h = y1 - y0 + 1;
    return 1;
}

static liq_attr *ft__gif_attr(const ft_anim_writer *w)
{
    liq_attr *a = liq_attr_create();
    if (!a)
        return NULL;
    /* One index stays free for transparency. */
    if (liq_set_max_colors(a, 255) != LIQ_OK ||
        liq_set_quality(a, 0, w->opts.quality) != LIQ_OK ||
        liq_set_speed(a, 4) != LIQ_OK) {
        liq_attr_destroy(a);
        return NULL;
    }
    return a;
}

/* Quantisation quality (0..100) a frame reaches with its own palette. */
static int ft__gif_own_quality(liq_attr *a, const uint8_t *rgba, int w, int h)
{
    liq_image *im = liq_image_create_rgba(a, rgba, w, h, 0);
    liq_result *r = NULL;
    int q = -1;
    if (!im)
        return -1;
    if (liq_image_quantize(im, a, &r) == LIQ_OK) {
        q = liq_get_quantization_quality(r);
        liq_result_destroy(r);
    }
    liq_image_destroy(im);
    return q;
}

static ColorMapObject *ft__gif_map(const liq_palette *pal, int *tidx)
{
    int n = 2, i;
    ColorMapObject *m;
    while (n < (int)pal->count + 1)
        n *= 2;
    m = GifMakeMapObject(n, NULL);
    if (!m)
        return NULL;
    for (i = 0; i < n; i++) {
        GifColorType c = {0, 0, 0};
        if (i < (int)pal->count) {
            c.Red = pal->entries[i].r;
            c.Green = pal->entries[i].g;
            c.Blue = pal->entries[i].b;
        }
        m->Colors[i] = c;
    }
    *tidx = (int)pal->count;
    return m;
}

static ft_status ft__gif_put_frame(ft_anim_writer *w, GifFileType *gif,
                                   const ft__gif_emit *e, const uint8_t *idx,
                                   ColorMapObject *local, int tidx, int first)
{
    GraphicsControlBlock gcb;
    GifByteType ext[4];
    int y;
    gcb.DisposalMode = DISPOSE_DO_NOT;
    gcb.UserInputFlag = false;
    gcb.DelayTime = e->delay;
    gcb.TransparentColor = first ? NO_TRANSPARENT_COLOR : tidx;
    EGifGCBToExtension(&gcb, ext);
    if (EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, ext) != GIF_OK ||
        EGifPutImageDesc(gif, e->x, e->y, e->w, e->h, false, local) != GIF_OK)
        goto fail;
    for (y = 0; y < e->h; y++)
        if (EGifPutLine(gif, (GifPixelType *)(idx + (size_t)y * e->w), e->w) !=
            GIF_OK)
            goto fail;
    return FT_OK;
fail:
    ft__set_detail(w->detail, sizeof w->detail, "giflib: %s",
                   GifErrorString(gif->Error));
    return FT_ERR_ENCODE;
}

static ft_status ft__gif_finish(ft_anim_writer *w, void *state,
                                const char *path, const int *ts, int n,
                                int end)
{
    ft__gif_state *s = state;
    ft__gif_emit *em = NULL;
    int ne = 0, i, k, mode = w->opts.gif_palette, gerr = 0, tidx = 0;
    int W = w->width, H = w->height;
    size_t npx = (size_t)W * (size_t)H;
    liq_attr *attr = NULL;
    liq_histogram *hist = NULL;
    liq_result *global = NULL;
    ColorMapObject *gmap = NULL;
    GifFileType *gif = NULL;
    uint8_t *idx = NULL;
    void **rows = NULL;
    ft__membuf mb = {NULL, 0, 0, 0};
    ft_status st = FT_ERR_ENCODE;

    /* 1. Which frames are shown, for how long. */
    em = ft__alloc_array((size_t)n, sizeof *em);
    idx = ft__malloc(npx);
    rows = ft__alloc_array((size_t)H, sizeof *rows);
    if (!em || !idx || !rows) {
        st = FT_ERR_NOMEM;
        goto out;
    }
    for (i = 0; i < n; i++) {
        int c0 = (ts[i] + 5) / 10;
        int c1 = i + 1 < n ? (ts[i + 1] + 5) / 10 : (end + 5) / 10;
        ft__gif_emit e;
        if (c1 <= c0)
            continue; /* never on screen */
        e.src = i;
        e.delay = c1 - c0;
        e.x = e.y = 0;
        e.w = W;
        e.h = H;
        if (ne > 0 && !ft__gif_diff_rect(s->frame[em[ne - 1].src],
                                          s->frame[i], W, H, &e)) {
            em[ne - 1].delay += c1 - c0;
            continue;
        }
        em[ne++] = e;
    }
    if (ne == 0) { /* every frame shorter than 5 ms: show the last one */
        em[0].src = n - 1;
        em[0].delay = 1;
        em[0].x = em[0].y = 0;
        em[0].w = W;
        em[0].h = H;
        ne = 1;
    }
    for (i = 0; i < ne; i++)
        if (em[i].delay > 65535) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "a GIF frame cannot last over 655.35 s");
            st = FT_ERR_RANGE;
            goto out;
        }

    /* 2. Palette(s). */
    attr = ft__gif_attr(w);
    if (!attr) {
        st = FT_ERR_NOMEM;
        goto out;
    }
    if (mode != FT_GIF_PALETTE_PER_FRAME) {
        hist = liq_histogram_create(attr);
        if (!hist) {
            st = FT_ERR_NOMEM;
            goto out;
        }
        for (i = 0; i < ne; i++) {
            /* Only the changed rectangle adds colours (the rest repeats). */
            const ft__gif_emit *e = &em[i];
            liq_image *im;
            liq_error le;
            for (k = 0; k < e->h; k++)
                rows[k] = s->frame[e->src] +
                          ((size_t)(e->y + k) * W + (size_t)e->x) * 4;
            im = liq_image_create_rgba_rows(attr, rows, e->w, e->h, 0);
            if (!im) {
                st = FT_ERR_NOMEM;
                goto out;
            }
            le = liq_histogram_add_image(hist, attr, im);
            liq_image_destroy(im);
            if (le != LIQ_OK) {
                ft__set_detail(w->detail, sizeof w->detail,
                               "libimagequant histogram error %d", (int)le);
                goto out;
            }
        }
        if (liq_histogram_quantize(hist, attr, &global) != LIQ_OK) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "libimagequant could not build a palette");
            goto out;
        }
        if (mode == FT_GIF_PALETTE_AUTO && ne > 1) {
            int qg = liq_get_quantization_quality(global);
            int q0 = ft__gif_own_quality(attr, s->frame[em[0].src], W, H);
            int q1 = ft__gif_own_quality(attr, s->frame[em[ne - 1].src], W, H);
            int qo = q0 > q1 ? q0 : q1;
            if (qg >= 0 && qo >= 0 && qg + FT__GIF_AUTO_SLACK < qo)
                mode = FT_GIF_PALETTE_PER_FRAME;
        }
        if (mode != FT_GIF_PALETTE_PER_FRAME) {
            liq_set_dithering_level(global, 1.0f);
            gmap = ft__gif_map(liq_get_palette(global), &tidx);
            if (!gmap) {
                st = FT_ERR_NOMEM;
                goto out;
            }
        }
    }

    /* 3. The file. */
    gif = EGifOpen(&mb, ft__gif_write, &gerr);
    if (!gif) {
        ft__set_detail(w->detail, sizeof w->detail, "giflib: %s",
                       GifErrorString(gerr));
        goto out;
    }
    EGifSetGifVersion(gif, true);
    if (EGifPutScreenDesc(gif, W, H, 8, 0, gmap) != GIF_OK) {
        ft__set_detail(w->detail, sizeof w->detail, "giflib: %s",
                       GifErrorString(gif->Error));
        goto out;
    }
    if (w->opts.loop_count != 1 && ne > 1) {
        /* NETSCAPE2.0 counts repeats after the first play; 0 = forever. */
        int rep = w->opts.loop_count == 0 ? 0 : w->opts.loop_count - 1;
        GifByteType sub[3];
        sub[0] = 1;
        sub[1] = (GifByteType)(rep > 65535 ? 0xff : rep & 0xff);
        sub[2] = (GifByteType)(rep > 65535 ? 0xff : (rep >> 8) & 0xff);
        if (EGifPutExtensionLeader(gif, APPLICATION_EXT_FUNC_CODE) != GIF_OK ||
            EGifPutExtensionBlock(gif, 11, "NETSCAPE2.0") != GIF_OK ||
            EGifPutExtensionBlock(gif, 3, sub) != GIF_OK ||
            EGifPutExtensionTrailer(gif) != GIF_OK) {
            ft__set_detail(w->detail, sizeof w->detail, "giflib: %s",
                           GifErrorString(gif->Error));
            goto out;
        }
    }
    for (i = 0; i < ne; i++) {
        const ft__gif_emit *e = &em[i];
        const uint8_t *cur = s->frame[e->src];
        const uint8_t *prev = i ? s->frame[em[i - 1].src] : NULL;
        liq_image *im;
        liq_result *local = NULL, *res = global;
        ColorMapObject *lmap = NULL;
        int ti = tidx, x, y;
        liq_error le;

        for (k = 0; k < e->h; k++)
            rows[k] = (void *)(cur + ((size_t)(e->y + k) * W + (size_t)e->x) * 4);
        im = liq_image_create_rgba_rows(attr, rows, e->w, e->h, 0);
        if (!im) {
            st = FT_ERR_NOMEM;
            goto out;
        }
        if (mode == FT_GIF_PALETTE_PER_FRAME) {
            if (liq_image_quantize(im, attr, &local) != LIQ_OK) {
                liq_image_destroy(im);
                ft__set_detail(w->detail, sizeof w->detail,
                               "libimagequant could not build a palette");
                goto out;
            }
            liq_set_dithering_level(local, 1.0f);
            res = local;
        }
        le = liq_write_remapped_image(res, im, idx, (size_t)e->w * e->h);
        if (le == LIQ_OK && local) {
            lmap = ft__gif_map(liq_get_palette(local), &ti);
            if (!lmap)
                le = LIQ_OUT_OF_MEMORY;
        }
        liq_image_destroy(im);
        if (local)
            liq_result_destroy(local);
        if (le != LIQ_OK) {
            GifFreeMapObject(lmap);
            ft__set_detail(w->detail, sizeof w->detail,
                           "libimagequant remapping error %d", (int)le);
            st = le == LIQ_OUT_OF_MEMORY ? FT_ERR_NOMEM : FT_ERR_ENCODE;
            goto out;
        }
        if (prev) /* unchanged pixels keep what is on screen */
            for (y = 0; y < e->h; y++) {
                const uint32_t *a = (const uint32_t *)(const void *)(
                    cur + ((size_t)(e->y + y) * W + (size_t)e->x) * 4);
                const uint32_t *b = (const uint32_t *)(const void *)(
                    prev + ((size_t)(e->y + y) * W + (size_t)e->x) * 4);
                uint8_t *o = idx + (size_t)y * e->w;
                for (x = 0; x < e->w; x++)
                    if (a[x] == b[x])
                        o[x] = (uint8_t)ti;
            }
        st = ft__gif_put_frame(w, gif, e, idx, lmap, ti, i == 0);
        GifFreeMapObject(lmap);
        if (st != FT_OK)
            goto out;
        st = FT_ERR_ENCODE;
    }
    k = EGifCloseFile(gif, &gerr);
    gif = NULL;
    if (k != GIF_OK || mb.failed) {
        ft__set_detail(w->detail, sizeof w->detail, "giflib: %s",
                       mb.failed ? "out of memory" : GifErrorString(gerr));
        st = mb.failed ? FT_ERR_NOMEM : FT_ERR_ENCODE;
        goto out;
    }
    st = ft_write_file_atomic(path, mb.p, mb.len);
    if (st != FT_OK)
        ft__set_detail(w->detail, sizeof w->detail, "cannot write %s", path);
out:
    if (gif)
        EGifCloseFile(gif, &gerr);
    GifFreeMapObject(gmap);
    if (global)
        liq_result_destroy(global);
    if (hist)
        liq_histogram_destroy(hist);
    if (attr)
        liq_attr_destroy(attr);
    ft__free(mb.p);
    ft__free(em);
    ft__free(idx);
    ft__free(rows);
    return st;
}

static void ft__gif_destroy(void *state)
{
    ft__gif_state *s = state;
    int i;
    for (i = 0; i < s->n; i++)
        ft__free(s->frame[i]);
    ft__free(s->frame);
    ft__free(s);
}

const ft__enc_backend ft__enc_gif = {ft__gif_create, ft__gif_add,
                                     ft__gif_finish, ft__gif_destroy};
