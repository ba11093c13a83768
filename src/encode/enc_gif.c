/* GIF through giflib, with libimagequant palettes and Floyd-Steinberg
 * dithering.
 *
 * add() stores each frame as the bounding rectangle of the pixels that
 * changed since the frame on screen before it (the whole canvas for the
 * first), with a mask of which pixels changed, and counts its colours.
 * Delays: a frame starts at round(ts / 10) centiseconds and ends where the
 * next starts (the last at round(end / 10)), so rounding never accumulates;
 * a frame is on screen at least FT__GIF_MIN_CS: browsers and FFmpeg show a
 * delay of 0 or 1 cs as 10 cs (a 60 fps clip played slow), so a frame that
 * would end sooner gives its place to the next one, which takes its start
 * (frames of a clip over 50 fps are dropped, the timing kept), and the
 * last one lasts 2 cs at least; a frame identical to the one shown extends
 * it.
 * finish():
 *  - palette: GLOBAL = one palette from the time-weighted colour counts of
 *    all frames; PER_FRAME = libimagequant palette per frame rectangle (a
 *    local colour table); AUTO = global, except that a frame whose changed
 *    pixels come out worse than 33 dB with it gets its own palette when that
 *    cuts the error by 30%;
 *  - remap: our own serpentine Floyd-Steinberg (below);
 *  - inside each later rectangle the unchanged pixels are the transparent
 *    index (disposal "do not dispose"): they keep showing the earlier
 *    quantised colour, so static areas never flicker with the dither.
 */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <stdbool.h>
#include <string.h>

#include <gif_lib.h>
#include <libimagequant.h>

#include "../core/ft_internal.h"
#include "encode_internal.h"
#include "core/parallel.h"

/* the shortest delay players show as written (centiseconds) */
#define FT__GIF_MIN_CS 2

/* AUTO: a frame whose changed pixels come out of the global palette (after
 * dithering) with a mean squared error per channel over this (33 dB PSNR)
 * tries a palette of its own, kept when it cuts the error by
 * FT__GIF_LOCAL_GAIN. (libimagequant's own remapping error is not usable:
 * with dithering it reports the palette's error, not the image's.) */
#define FT__GIF_AUTO_MSE 32.5
#define FT__GIF_LOCAL_GAIN 0.7
/* libimagequant speed (1 best .. 10 fastest) by quality. Measured on the
 * 50-frame 512x512 bench (doc/bench-encode.md): speed 4 gives 35.0 dB in
 * ~2x the time of speed 8 (34.2 dB); speed 7 34.5 dB. */
#define FT__GIF_SPEED(q) ((q) >= 90 ? 4 : ((q) >= 50 ? 8 : 10))

/* One frame as stored: the rectangle that changed since the frame shown
 * before it (the whole canvas for the first), its pixels, and which of them
 * changed (NULL: all). */
typedef struct {
    int x, y, w, h;
    int start;       /* centiseconds */
    uint8_t *px;     /* w * h * 4 RGBA */
    uint8_t *mask;   /* w * h, 1 = changed */
} ft__gif_frame;

typedef struct {
    int W, H;
    uint8_t *pend, *shown, *spare; /* full packed RGB canvases */
    int have_pend, pend_start;
    ft__gif_frame *fr;
    int n, cap;
    liq_attr *attr;
    liq_histogram *hist;           /* NULL in PER_FRAME mode */
    /* Colour counts for the global palette: c0 = pixels of the first
     * frame, c1 = changed pixels of the later ones. At finish the first
     * frame weighs as many times as there are frames (it stays on screen
     * where nothing changes); adding whole rectangles instead made the
     * palette favour the moving region and cost 2 dB elsewhere. */
    uint32_t *hkey;                /* 0 = empty, else 0x1000000 | rgb */
    uint32_t *hc0, *hc1;
    size_t hcap, hn;
    /* Streaming: fr[] holds the frames not written yet (the newest always
     * stays: its delay needs the next one). */
    int total;                     /* frames stored in all */
    int written;                   /* frames in the file */
    size_t held;                   /* bytes of px + mask in fr[] */
    int started;                   /* palette fixed, header written */
    GifFileType *gif;
    struct ft__gif_pal_s *gpal;    /* global palette once started */
    ColorMapObject *gmap;
    liq_result *global;
    uint32_t *coff;
    uint8_t *cand;
    int tidx;
    struct ft__membuf_s *mb;
} ft__gif_state;

typedef struct ft__membuf_s {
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

static liq_attr *ft__gif_attr(const ft_anim_writer *w)
{
    liq_attr *a = liq_attr_create();
    if (!a)
        return NULL;
    /* One index stays free for transparency. */
    if (liq_set_max_colors(a, 255) != LIQ_OK ||
        liq_set_quality(a, 0, w->opts.quality) != LIQ_OK ||
        liq_set_speed(a, FT__GIF_SPEED(w->opts.quality)) != LIQ_OK) {
        liq_attr_destroy(a);
        return NULL;
    }
    return a;
}

static void ft__gif_pal_free(struct ft__gif_pal_s *p);
static ft_status ft__gif_stream(ft_anim_writer *w, ft__gif_state *s);

static void ft__gif_destroy(void *state)
{
    ft__gif_state *s = state;
    int i;
    if (!s)
        return;
    for (i = 0; i < s->n; i++) {
        ft__free(s->fr[i].px);
        ft__free(s->fr[i].mask);
    }
    ft__free(s->fr);
    if (s->gif) {
        int e;
        EGifCloseFile(s->gif, &e);
    }
    GifFreeMapObject(s->gmap);
    if (s->global)
        liq_result_destroy(s->global);
    ft__gif_pal_free(s->gpal);
    ft__free(s->coff);
    ft__free(s->cand);
    if (s->mb)
        ft__free(s->mb->p);
    ft__free(s->mb);
    ft__free(s->pend);
    ft__free(s->shown);
    ft__free(s->spare);
    ft__free(s->hkey);
    ft__free(s->hc0);
    ft__free(s->hc1);
    if (s->hist)
        liq_histogram_destroy(s->hist);
    if (s->attr)
        liq_attr_destroy(s->attr);
    ft__free(s);
}

static ft_status ft__gif_create(ft_anim_writer *w, void **state)
{
    ft__gif_state *s = ft__calloc(1, sizeof *s);
    size_t sz;
    if (!s)
        return FT_ERR_NOMEM;
    s->W = w->width;
    s->H = w->height;
    if (!ft__mul_size((size_t)w->width * 4, (size_t)w->height, &sz)) {
        /* 4 bytes a pixel must be addressable for the RGBA copies */
        ft__free(s);
        return FT_ERR_TOO_LARGE;
    }
    sz = sz / 4 * 3;
    s->pend = ft__malloc(sz);
    s->shown = ft__malloc(sz);
    s->spare = ft__malloc(sz);
    s->attr = ft__gif_attr(w);
    if (s->attr && w->opts.gif_palette != FT_GIF_PALETTE_PER_FRAME)
        s->hist = liq_histogram_create(s->attr);
    if (!s->pend || !s->shown || !s->spare || !s->attr ||
        (w->opts.gif_palette != FT_GIF_PALETTE_PER_FRAME && !s->hist)) {
        ft__gif_destroy(s);
        return FT_ERR_NOMEM;
    }
    *state = s;
    return FT_OK;
}

static inline int ft__px3_ne(const uint8_t *a, const uint8_t *b)
{
    return a[0] != b[0] || a[1] != b[1] || a[2] != b[2];
}

/* Bounding box of the pixels that differ between the RGB canvases a and b;
 * 0 if none. */
static int ft__gif_diff_rect(const uint8_t *a, const uint8_t *b, int w, int h,
                             ft__gif_frame *e)
{
    int x, y, x0 = w, x1 = -1, y0 = h, y1 = -1;
    for (y = 0; y < h; y++) {
        const uint8_t *ra = a + (size_t)y * w * 3, *rb = b + (size_t)y * w * 3;
        if (memcmp(ra, rb, (size_t)w * 3) == 0)
            continue;
        if (y0 == h)
            y0 = y;
        y1 = y;
        for (x = 0; x < x0; x++)
            if (ft__px3_ne(ra + 3 * x, rb + 3 * x)) {
                x0 = x;
                break;
            }
        for (x = w - 1; x > x1; x--)
            if (ft__px3_ne(ra + 3 * x, rb + 3 * x)) {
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

static int ft__gif_hash_grow(ft__gif_state *s)
{
    size_t ncap = s->hcap ? s->hcap * 2 : ((size_t)1 << 16), i;
    uint32_t *k = ft__calloc(ncap, sizeof *k);
    uint32_t *c0 = ft__alloc_array(ncap, sizeof *c0);
    uint32_t *c1 = ft__alloc_array(ncap, sizeof *c1);
    if (!k || !c0 || !c1) {
        ft__free(k);
        ft__free(c0);
        ft__free(c1);
        return 0;
    }
    for (i = 0; i < s->hcap; i++)
        if (s->hkey[i]) {
            size_t j = (s->hkey[i] * 2654435761u) & (ncap - 1);
            while (k[j])
                j = (j + 1) & (ncap - 1);
            k[j] = s->hkey[i];
            c0[j] = s->hc0[i];
            c1[j] = s->hc1[i];
        }
    ft__free(s->hkey);
    ft__free(s->hc0);
    ft__free(s->hc1);
    s->hkey = k;
    s->hc0 = c0;
    s->hc1 = c1;
    s->hcap = ncap;
    return 1;
}

/* Count the colours of px (w*h RGBA; only where mask is set, if given). */
static int ft__gif_hash_add(ft__gif_state *s, const uint8_t *px,
                            const uint8_t *mask, size_t n, int first)
{
    size_t i;
    for (i = 0; i < n; i++) {
        const uint8_t *p = px + 4 * i;
        uint32_t key;
        size_t j;
        if (mask && !mask[i])
            continue;
        if (2 * (s->hn + 1) > s->hcap && !ft__gif_hash_grow(s))
            return 0;
        key = 0x1000000u | ((uint32_t)p[0] << 16) | ((uint32_t)p[1] << 8) | p[2];
        j = (key * 2654435761u) & (s->hcap - 1);
        while (s->hkey[j] && s->hkey[j] != key)
            j = (j + 1) & (s->hcap - 1);
        if (!s->hkey[j]) {
            s->hkey[j] = key;
            s->hc0[j] = s->hc1[j] = 0;
            s->hn++;
        }
        if (first)
            s->hc0[j]++;
        else
            s->hc1[j]++;
    }
    return 1;
}

/* Feed the counted colours to libimagequant. */
static ft_status ft__gif_hash_to_liq(ft_anim_writer *w, ft__gif_state *s)
{
    liq_histogram_entry *e;
    size_t i, k = 0;
    liq_error le;
    if (s->hn == 0)
        return FT_OK;
    if (s->hn > 0x7fffffff)
        return FT_ERR_TOO_LARGE;
    e = ft__alloc_array(s->hn, sizeof *e);
    if (!e)
        return FT_ERR_NOMEM;
    for (i = 0; i < s->hcap; i++)
        if (s->hkey[i]) {
            uint64_t c = (uint64_t)s->hc0[i] * (uint64_t)s->total + s->hc1[i];
            e[k].color.r = (unsigned char)(s->hkey[i] >> 16);
            e[k].color.g = (unsigned char)(s->hkey[i] >> 8);
            e[k].color.b = (unsigned char)s->hkey[i];
            e[k].color.a = 255;
            e[k].count = c > 0xffffffffu ? 0xffffffffu : (unsigned)c;
            k++;
        }
    le = liq_histogram_add_colors(s->hist, s->attr, e, (int)k, 0);
    ft__free(e);
    if (le == LIQ_OUT_OF_MEMORY)
        return FT_ERR_NOMEM; /* "out of memory", not the code */
    if (le != LIQ_OK) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "libimagequant histogram error %d", (int)le);
        return FT_ERR_ENCODE;
    }
    return FT_OK;
}

/* The pending frame is shown for a while: store what it changes. */
static ft_status ft__gif_confirm(ft_anim_writer *w, ft__gif_state *s)
{
    ft__gif_frame e;
    uint8_t *t;
    int y, x;
    size_t row;

    memset(&e, 0, sizeof e);
    e.start = s->pend_start;
    if (s->total == 0) {
        e.w = s->W;
        e.h = s->H;
    } else if (!ft__gif_diff_rect(s->shown, s->pend, s->W, s->H, &e)) {
        return FT_OK; /* identical: the frame shown goes on longer */
    }
    if (s->n == s->cap) {
        int ncap = s->cap ? s->cap * 2 : 64;
        ft__gif_frame *nf = ft__realloc(s->fr, (size_t)ncap * sizeof *nf);
        if (!nf)
            return FT_ERR_NOMEM;
        s->fr = nf;
        s->cap = ncap;
    }
    row = (size_t)e.w * 4;
    e.px = ft__alloc_array((size_t)e.h, row);
    if (s->total > 0)
        e.mask = ft__alloc_array((size_t)e.h, (size_t)e.w);
    if (!e.px || (s->total > 0 && !e.mask)) {
        ft__free(e.px);
        ft__free(e.mask);
        return FT_ERR_NOMEM;
    }
    for (y = 0; y < e.h; y++) {
        const uint8_t *p = s->pend + ((size_t)(e.y + y) * s->W + e.x) * 3;
        uint8_t *d = e.px + y * row;
        for (x = 0; x < e.w; x++) {
            d[4 * x] = p[3 * x];
            d[4 * x + 1] = p[3 * x + 1];
            d[4 * x + 2] = p[3 * x + 2];
            d[4 * x + 3] = 255;
        }
        if (e.mask) {
            const uint8_t *q = s->shown + ((size_t)(e.y + y) * s->W + e.x) * 3;
            uint8_t *m = e.mask + (size_t)y * e.w;
            for (x = 0; x < e.w; x++)
                m[x] = (uint8_t)ft__px3_ne(p + 3 * x, q + 3 * x);
        }
    }
    if (s->hist && !s->started &&
        !ft__gif_hash_add(s, e.px, e.mask, (size_t)e.w * e.h, s->total == 0)) {
        ft__free(e.px);
        ft__free(e.mask);
        return FT_ERR_NOMEM;
    }
    s->fr[s->n++] = e;
    s->total++;
    s->held += (size_t)e.w * e.h * (e.mask ? 5 : 4);
    t = s->shown;
    s->shown = s->pend;
    s->pend = t;
    return FT_OK;
}

static ft_status ft__gif_add(ft_anim_writer *w, void *state,
                             const ft_image *frame, int ts)
{
    ft__gif_state *s = state;
    int c = (ts + 5) / 10;
    uint8_t *t;

    /* packed RGB; no alpha here: RGBA is flattened onto white */
    ft__enc_pack(frame, s->spare, 3, s->W, s->H);
    if (s->have_pend && c >= s->pend_start + FT__GIF_MIN_CS) {
        ft_status st = ft__gif_confirm(w, s);
        if (st == FT_OK && w->streaming)
            st = ft__gif_stream(w, s);
        if (st != FT_OK)
            return st;
        s->have_pend = 0;
    }
    /* else the pending frame would be on screen under 2 cs: it is dropped,
     * this one shown from its start instead */
    t = s->pend;
    s->pend = s->spare;
    s->spare = t;
    if (!s->have_pend)
        s->pend_start = c;
    s->have_pend = 1;
    return FT_OK;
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

static ft_status ft__gif_giferr(ft_anim_writer *w, int err)
{
    /* giflib writes only to the memory buffer (ft__gif_write): a failed
     * write is its growth failing, out of memory as giflib's own */
    if (err == E_GIF_ERR_NOT_ENOUGH_MEM || err == E_GIF_ERR_WRITE_FAILED)
        return FT_ERR_NOMEM;
    ft__set_detail(w->detail, sizeof w->detail, "giflib: %s",
                   GifErrorString(err));
    return FT_ERR_ENCODE;
}

static ft_status ft__gif_put_frame(ft_anim_writer *w, GifFileType *gif,
                                   const ft__gif_frame *e, int delay,
                                   const uint8_t *idx, ColorMapObject *local,
                                   int tidx, int first)
{
    GraphicsControlBlock gcb;
    GifByteType ext[4];
    int y;
    gcb.DisposalMode = DISPOSE_DO_NOT;
    gcb.UserInputFlag = false;
    gcb.DelayTime = delay;
    gcb.TransparentColor = first ? NO_TRANSPARENT_COLOR : tidx;
    EGifGCBToExtension(&gcb, ext);
    /* giflib 5.2.1 forgets (leaks) the previous image's local colour table
     * when an image without one follows: drop it here. */
    if (!local && gif->Image.ColorMap) {
        GifFreeMapObject(gif->Image.ColorMap);
        gif->Image.ColorMap = NULL;
    }
    if (EGifPutExtension(gif, GRAPHICS_EXT_FUNC_CODE, 4, ext) != GIF_OK ||
        EGifPutImageDesc(gif, e->x, e->y, e->w, e->h, false, local) != GIF_OK)
        return ft__gif_giferr(w, gif->Error);
    for (y = 0; y < e->h; y++)
        if (EGifPutLine(gif, (GifPixelType *)(idx + (size_t)y * e->w), e->w) !=
            GIF_OK)
            return ft__gif_giferr(w, gif->Error);
    return FT_OK;
}

/* Our own remapping: libimagequant's took 35 ms for a 512x512 frame and
 * ~4 ms for each 190x110 changed rectangle (it rebuilds its search
 * structures and edge maps for every image), more than the rest of the
 * encode together. Nearest colour by squared RGB distance, memoised on a 7-bit
 * per channel grid, with serpentine Floyd-Steinberg error diffusion. */
#ifndef FT__GIF_CBITS
/* bits per channel of the memo grid: 7 measured +0.45 dB over 6 on the
 * bench for +15% GIF time (nearest colour of the cell centre, +-1 level) */
#define FT__GIF_CBITS 7
#endif
#define FT__GIF_CSHIFT (8 - FT__GIF_CBITS)
#define FT__GIF_CACHE (1 << (3 * FT__GIF_CBITS))
/* Dithering level 12/16 with the diffused error clamped to +-32 per channel:
 * full-strength Floyd-Steinberg cost ~2 dB PSNR on the bench for no
 * visible gain over 0.75 (libimagequant's own remap also damps its error). */
#ifndef FT__GIF_DITHER_NUM
#define FT__GIF_DITHER_NUM 12
#define FT__GIF_DITHER_MAX 32
#endif
typedef struct ft__gif_pal_s {
    int n;
    int rgb[256][3];
    uint8_t *cache; /* FT__GIF_CACHE entries, 255 = not computed */
    /* Optional (global palette): for each coarse cell (8x8x8), the
     * entries that can be nearest to some colour in it (Heckbert's locally
     * sorted search): cand[coff[c] .. coff[c + 1]). Read-only, shared by
     * the workers. A memo miss then tries ~10 entries instead of 255: the
     * misses were 60% of the GIF time on toon frames. */
    const uint32_t *coff;
    const uint8_t *cand;
} ft__gif_pal;

#ifndef FT__GIF_QBITS
#define FT__GIF_QBITS 3 /* coarse cells: 2^(3 QBITS); 3 and 4 measured alike */
#endif
#define FT__GIF_NCELL (1 << (3 * FT__GIF_QBITS))

/* Build p's candidate lists; 0 on allocation failure. */
static int ft__gif_pal_cands(const ft__gif_pal *p, uint32_t **offp,
                             uint8_t **candp)
{
    uint32_t *off = ft__alloc_array(FT__GIF_NCELL + 1, sizeof *off);
    size_t cap = FT__GIF_NCELL * 16, len = 0;
    uint8_t *cand = ft__malloc(cap);
    int cell, i, c;
    if (!off || !cand) {
        ft__free(off);
        ft__free(cand);
        return 0;
    }
    for (cell = 0; cell < FT__GIF_NCELL; cell++) {
        int lo[3], hi[3], dmin[256], best = 1 << 30;
        const int m = (1 << FT__GIF_QBITS) - 1, sh = 8 - FT__GIF_QBITS;
        lo[0] = (cell >> (2 * FT__GIF_QBITS)) << sh;
        lo[1] = ((cell >> FT__GIF_QBITS) & m) << sh;
        lo[2] = (cell & m) << sh;
        for (c = 0; c < 3; c++)
            hi[c] = lo[c] + (1 << sh) - 1;
        for (i = 0; i < p->n; i++) {
            int dn = 0, dx = 0;
            for (c = 0; c < 3; c++) {
                int v = p->rgb[i][c];
                int a = v < lo[c] ? lo[c] - v : (v > hi[c] ? v - hi[c] : 0);
                int b = v - lo[c] > hi[c] - v ? v - lo[c] : hi[c] - v;
                dn += a * a;
                dx += b * b;
            }
            dmin[i] = dn;
            if (dx < best)
                best = dx;
        }
        off[cell] = (uint32_t)len;
        for (i = 0; i < p->n; i++)
            if (dmin[i] <= best) {
                if (len == cap) {
                    uint8_t *nc = ft__realloc(cand, cap * 2);
                    if (!nc) {
                        ft__free(off);
                        ft__free(cand);
                        return 0;
                    }
                    cand = nc;
                    cap *= 2;
                }
                cand[len++] = (uint8_t)i;
            }
    }
    off[FT__GIF_NCELL] = (uint32_t)len;
    *offp = off;
    *candp = cand;
    return 1;
}

static void ft__gif_pal_free(struct ft__gif_pal_s *p)
{
    if (p)
        ft__free(p->cache);
    ft__free(p);
}

static void ft__gif_pal_set(ft__gif_pal *p, const liq_palette *lp)
{
    int i;
    p->coff = NULL;
    p->cand = NULL;
    p->n = (int)lp->count;
    for (i = 0; i < p->n; i++) {
        p->rgb[i][0] = lp->entries[i].r;
        p->rgb[i][1] = lp->entries[i].g;
        p->rgb[i][2] = lp->entries[i].b;
    }
    if (p->cache)
        memset(p->cache, 255, FT__GIF_CACHE);
}

static inline int ft__gif_nearest(ft__gif_pal *p, int r, int g, int b)
{
    int key = ((r >> FT__GIF_CSHIFT) << (2 * FT__GIF_CBITS)) |
              ((g >> FT__GIF_CSHIFT) << FT__GIF_CBITS) | (b >> FT__GIF_CSHIFT);
    int i, best = 0, cr, cg, cb, bd = 1 << 30;
    const int cm = (1 << FT__GIF_CSHIFT) - 1, half = (1 << FT__GIF_CSHIFT) / 2;
    if (p->cache[key] != 255)
        return p->cache[key];
    cr = (r & ~cm) | half;
    cg = (g & ~cm) | half;
    cb = (b & ~cm) | half;
    if (p->coff) {
        const int sh = 8 - FT__GIF_QBITS;
        int cell = ((cr >> sh) << (2 * FT__GIF_QBITS)) |
                   ((cg >> sh) << FT__GIF_QBITS) | (cb >> sh);
        uint32_t j, j1 = p->coff[cell + 1];
        for (j = p->coff[cell]; j < j1; j++) {
            int k = p->cand[j];
            int dr = p->rgb[k][0] - cr, dg = p->rgb[k][1] - cg,
                db = p->rgb[k][2] - cb;
            int d = dr * dr + dg * dg + db * db;
            if (d < bd) {
                bd = d;
                best = k;
            }
        }
    } else {
        for (i = 0; i < p->n; i++) {
            int dr = p->rgb[i][0] - cr, dg = p->rgb[i][1] - cg,
                db = p->rgb[i][2] - cb;
            int d = dr * dr + dg * dg + db * db;
            if (d < bd) {
                bd = d;
                best = i;
            }
        }
    }
    p->cache[key] = (uint8_t)best;
    return best;
}

/* Remap e's pixels into idx with dithering; err holds 6 * (w + 2) ints.
 * Returns the mean squared error per channel over the changed pixels. */
static double ft__gif_dither(ft__gif_pal *p, const ft__gif_frame *e,
                             uint8_t *idx, int *err)
{
    int W = e->w, x, y, c;
    int *cur = err, *nxt = err + 3 * (W + 2);
    double se = 0;
    size_t cnt = 0;
    memset(err, 0, sizeof(int) * 6 * (size_t)(W + 2));
    for (y = 0; y < e->h; y++) {
        int dir = (y & 1) ? -1 : 1;
        int x0 = dir > 0 ? 0 : W - 1;
        const uint8_t *row = e->px + (size_t)y * W * 4;
        uint8_t *out = idx + (size_t)y * W;
        const uint8_t *mrow = e->mask ? e->mask + (size_t)y * W : NULL;
        memset(nxt, 0, sizeof(int) * 3 * (size_t)(W + 2));
        for (x = x0; x >= 0 && x < W; x += dir) {
            int v[3], k, q;
            const int *pc;
            if (mrow && !mrow[x]) {
                /* unchanged: stays transparent, carries no error on */
                out[x] = 0;
                continue;
            }
            for (c = 0; c < 3; c++) {
                /* errors are kept in 1/16 units */
                int t = row[4 * x + c] + (cur[3 * (x + 1) + c] + 8) / 16;
                v[c] = t < 0 ? 0 : (t > 255 ? 255 : t);
            }
            k = ft__gif_nearest(p, v[0], v[1], v[2]);
            out[x] = (uint8_t)k;
            pc = p->rgb[k];
            for (c = 0; c < 3; c++) {
                int d = v[c] - pc[c];
                d = d * FT__GIF_DITHER_NUM / 16;
                d = d > FT__GIF_DITHER_MAX ? FT__GIF_DITHER_MAX
                    : (d < -FT__GIF_DITHER_MAX ? -FT__GIF_DITHER_MAX : d);
                cur[3 * (x + 1 + dir) + c] += d * 7;
                nxt[3 * (x + 1 - dir) + c] += d * 3;
                nxt[3 * (x + 1) + c] += d * 5;
                nxt[3 * (x + 1 + dir) + c] += d;
            }
            for (c = 0; c < 3; c++) {
                q = (int)row[4 * x + c] - pc[c];
                se += (double)(q * q);
            }
            cnt++;
        }
        {
            int *t = cur;
            cur = nxt;
            nxt = t;
        }
    }
    return cnt ? se / (3.0 * (double)cnt) : 0.0;
}

/* Remap one stored frame into idx (e->w * e->h indices); *lmap receives a
 * local colour table when the frame uses its own palette. */
static ft_status ft__gif_remap(liq_attr *attr, char *detail, size_t cap,
                               const ft__gif_frame *e, ft__gif_pal *gpal,
                               ft__gif_pal *lpal, int mode, uint8_t *idx,
                               uint8_t *alt, int *err, ColorMapObject **lmap,
                               int *ti)
{
    liq_image *im;
    liq_result *local = NULL;
    size_t n = (size_t)e->w * e->h;
    double eg = 0;
    liq_error le;

    *lmap = NULL;
    if (gpal) {
        eg = ft__gif_dither(gpal, e, idx, err);
        if (mode != FT_GIF_PALETTE_AUTO || eg <= FT__GIF_AUTO_MSE)
            return FT_OK;
    }
    im = liq_image_create_rgba(attr, e->px, e->w, e->h, 0);
    if (!im)
        return FT_ERR_NOMEM;
    le = liq_image_quantize(im, attr, &local);
    liq_image_destroy(im);
    if (le != LIQ_OK) {
        if (gpal)
            return FT_OK; /* keep the global palette */
        if (le == LIQ_OUT_OF_MEMORY)
            return FT_ERR_NOMEM;
        ft__set_detail(detail, cap,
                       "libimagequant could not build a palette (%d)", (int)le);
        return FT_ERR_ENCODE;
    }
    ft__gif_pal_set(lpal, liq_get_palette(local));
    if (gpal) {
        if (ft__gif_dither(lpal, e, alt, err) >= FT__GIF_LOCAL_GAIN * eg) {
            liq_result_destroy(local);
            return FT_OK;
        }
        memcpy(idx, alt, n);
    } else {
        ft__gif_dither(lpal, e, idx, err);
    }
    *lmap = ft__gif_map(liq_get_palette(local), ti);
    liq_result_destroy(local);
    return *lmap ? FT_OK : FT_ERR_NOMEM;
}


/* Remapping runs on opts.threads workers, one frame at a time each (with a
 * global palette the frames are independent); the file is then written in
 * order by the calling thread. */
typedef struct {
    ft__gif_state *s;
    int mode, tidx;
    int lim;                   /* frames fr[0 .. lim) */
    const ft__gif_pal *gsrc;   /* global palette, NULL in PER_FRAME mode */
    uint8_t **idx;             /* per frame: e->w * e->h indices */
    ColorMapObject **lmap;     /* per frame: local colour table or NULL */
    int *ti;                   /* per frame: transparent index */
    pthread_mutex_t lock;
    int next;
    ft_status st;
    char detail[FT__ENC_DETAIL];
} ft__gif_pool;

static void ft__gif_pool_fail(ft__gif_pool *p, ft_status st, const char *d)
{
    pthread_mutex_lock(&p->lock);
    if (p->st == FT_OK) {
        p->st = st;
        ft__set_detail(p->detail, sizeof p->detail, "%s", d);
    }
    pthread_mutex_unlock(&p->lock);
}

static void *ft__gif_pool_worker(void *arg)
{
    ft__gif_pool *p = arg;
    ft__gif_state *s = p->s;
    ft__gif_pal *gpal = NULL, *lpal = ft__calloc(1, sizeof *lpal);
    uint8_t *alt = ft__alloc_array((size_t)s->W, (size_t)s->H);
    int *err = ft__alloc_array((size_t)s->W + 2, 6 * sizeof *err);
    liq_attr *attr = liq_attr_copy(s->attr);
    char detail[FT__ENC_DETAIL] = "";

    if (lpal)
        lpal->cache = ft__malloc(FT__GIF_CACHE);
    if (p->gsrc) {
        gpal = ft__malloc(sizeof *gpal);
        if (gpal) {
            *gpal = *p->gsrc;
            gpal->cache = ft__malloc(FT__GIF_CACHE);
            if (gpal->cache)
                memset(gpal->cache, 255, FT__GIF_CACHE);
        }
    }
    if (!lpal || !lpal->cache || !alt || !err || !attr ||
        (p->gsrc && (!gpal || !gpal->cache))) {
        ft__gif_pool_fail(p, FT_ERR_NOMEM, "out of memory");
        goto out;
    }
    for (;;) {
        int i;
        const ft__gif_frame *e;
        ft_status st;
        pthread_mutex_lock(&p->lock);
        i = p->st == FT_OK && p->next < p->lim ? p->next++ : -1;
        pthread_mutex_unlock(&p->lock);
        if (i < 0)
            break;
        e = &s->fr[i];
        p->ti[i] = p->tidx;
        p->idx[i] = ft__alloc_array((size_t)e->w, (size_t)e->h);
        if (!p->idx[i]) {
            ft__gif_pool_fail(p, FT_ERR_NOMEM, "out of memory");
            break;
        }
        st = ft__gif_remap(attr, detail, sizeof detail, e, gpal, lpal, p->mode,
                           p->idx[i], alt, err, &p->lmap[i], &p->ti[i]);
        if (st != FT_OK) {
            ft__gif_pool_fail(p, st, detail[0] ? detail : ft_strerror(st));
            break;
        }
        if (e->mask) { /* unchanged pixels keep what is on screen */
            size_t j, np = (size_t)e->w * e->h;
            uint8_t t = (uint8_t)p->ti[i], *o = p->idx[i];
            for (j = 0; j < np; j++)
                if (!e->mask[j])
                    o[j] = t;
        }
    }
out:
    if (attr)
        liq_attr_destroy(attr);
    if (gpal)
        ft__free(gpal->cache);
    if (lpal)
        ft__free(lpal->cache);
    ft__free(gpal);
    ft__free(lpal);
    ft__free(alt);
    ft__free(err);
    return NULL;
}

static void ft__gif_pool_task(void *ctx, int i)
{
    (void)i;
    ft__gif_pool_worker(ctx);
}

/* Remap every frame on `threads` workers (the calling thread included). */
static ft_status ft__gif_remap_all(ft_anim_writer *w, ft__gif_pool *p,
                                   int threads)
{
    if (threads > p->lim)
        threads = p->lim;
    if (threads > 16)
        threads = 16;
    /* one task per worker: each takes frames from the pool until none is
     * left (a task that starts late finds none) */
    ft__parallel_for(threads, threads, ft__gif_pool_task, p);
    if (p->st != FT_OK)
        ft__set_detail(w->detail, sizeof w->detail, "%s", p->detail);
    return p->st;
}

/* Move the bytes giflib produced to the output. */
static ft_status ft__gif_flush_out(ft_anim_writer *w, ft__gif_state *s)
{
    ft_status st;
    if (s->mb->failed)
        return FT_ERR_NOMEM;
    if (s->mb->len == 0)
        return FT_OK;
    st = ft__enc_write(w, s->mb->p, s->mb->len);
    s->mb->len = 0;
    return st;
}

/* Fix the palette (from the colours counted so far: every frame when
 * called from finish, the held frames and samples when streaming) and
 * write the header. */
static ft_status ft__gif_begin(ft_anim_writer *w, ft__gif_state *s, int loops)
{
    int gerr = 0;
    ft_status st;

    s->mb = ft__calloc(1, sizeof *s->mb);
    if (!s->mb)
        return FT_ERR_NOMEM;
    if (s->hist) {
        s->gpal = ft__calloc(1, sizeof *s->gpal);
        if (!s->gpal)
            return FT_ERR_NOMEM;
        st = ft__gif_hash_to_liq(w, s);
        if (st != FT_OK)
            return st;
        liq_error le = liq_histogram_quantize(s->hist, s->attr, &s->global);
        if (le == LIQ_OUT_OF_MEMORY)
            return FT_ERR_NOMEM;
        if (le != LIQ_OK) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "libimagequant could not build a palette");
            return FT_ERR_ENCODE;
        }
        ft__gif_pal_set(s->gpal, liq_get_palette(s->global)); /* colours */
        if (!ft__gif_pal_cands(s->gpal, &s->coff, &s->cand))
            return FT_ERR_NOMEM;
        s->gpal->coff = s->coff;
        s->gpal->cand = s->cand;
        s->gmap = ft__gif_map(liq_get_palette(s->global), &s->tidx);
        if (!s->gmap)
            return FT_ERR_NOMEM;
    }
    /* the colour counts are no longer needed */
    ft__free(s->hkey);
    ft__free(s->hc0);
    ft__free(s->hc1);
    s->hkey = s->hc0 = s->hc1 = NULL;
    s->hcap = s->hn = 0;
    s->started = 1;
    s->gif = EGifOpen(s->mb, ft__gif_write, &gerr);
    if (!s->gif)
        return ft__gif_giferr(w, gerr);
    EGifSetGifVersion(s->gif, true);
    if (EGifPutScreenDesc(s->gif, s->W, s->H, 8, 0, s->gmap) != GIF_OK)
        return ft__gif_giferr(w, s->gif->Error);
    if (w->opts.loop_count != 1 && loops) {
        /* NETSCAPE2.0 counts repeats after the first play; 0 = forever. */
        int rep = w->opts.loop_count == 0 ? 0 : w->opts.loop_count - 1;
        GifByteType sub[3];
        if (rep > 65535)
            rep = 65535;
        sub[0] = 1;
        sub[1] = (GifByteType)(rep & 0xff);
        sub[2] = (GifByteType)((rep >> 8) & 0xff);
        if (EGifPutExtensionLeader(s->gif, APPLICATION_EXT_FUNC_CODE) != GIF_OK ||
            EGifPutExtensionBlock(s->gif, 11, "NETSCAPE2.0") != GIF_OK ||
            EGifPutExtensionBlock(s->gif, 3, sub) != GIF_OK ||
            EGifPutExtensionTrailer(s->gif) != GIF_OK)
            return ft__gif_giferr(w, s->gif->Error);
    }
    return ft__gif_flush_out(w, s);
}

/* Remap (in parallel) and write the held frames fr[0 .. lim), then drop
 * them; cend ends the last of them when lim == s->n. */
static ft_status ft__gif_write_frames(ft_anim_writer *w, ft__gif_state *s,
                                      int lim, int cend)
{
    ft__gif_pool pool;
    ft_status st;
    int i;

    for (i = 0; i < lim; i++) {
        int d = (i + 1 < s->n ? s->fr[i + 1].start : cend) - s->fr[i].start;
        if (d > 65535) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "a GIF frame cannot last over 655.35 s");
            return FT_ERR_RANGE;
        }
    }
    memset(&pool, 0, sizeof pool);
    pthread_mutex_init(&pool.lock, NULL);
    pool.s = s;
    pool.mode = w->opts.gif_palette;
    pool.lim = lim;
    pool.gsrc = s->gpal;
    pool.tidx = s->tidx;
    pool.idx = ft__calloc((size_t)lim, sizeof *pool.idx);
    pool.lmap = ft__calloc((size_t)lim, sizeof *pool.lmap);
    pool.ti = ft__calloc((size_t)lim, sizeof *pool.ti);
    if (!pool.idx || !pool.lmap || !pool.ti) {
        st = FT_ERR_NOMEM;
        goto out;
    }
    st = ft__gif_remap_all(w, &pool, ft__enc_threads(w->opts.threads));
    if (st != FT_OK)
        goto out;
    for (i = 0; i < lim; i++) {
        const ft__gif_frame *e = &s->fr[i];
        int d = (i + 1 < s->n ? s->fr[i + 1].start : cend) - e->start;
        st = ft__gif_put_frame(w, s->gif, e, d, pool.idx[i], pool.lmap[i],
                               pool.ti[i], s->written == 0);
        if (st != FT_OK)
            goto out;
        s->written++;
        if (s->mb->len >= ((size_t)1 << 20) &&
            (st = ft__gif_flush_out(w, s)) != FT_OK)
            goto out;
    }
    st = ft__gif_flush_out(w, s);
out:
    for (i = 0; i < lim; i++) {
        if (pool.idx)
            ft__free(pool.idx[i]);
        if (pool.lmap)
            GifFreeMapObject(pool.lmap[i]);
    }
    ft__free(pool.idx);
    ft__free(pool.lmap);
    ft__free(pool.ti);
    pthread_mutex_destroy(&pool.lock);
    if (st == FT_OK) {
        for (i = 0; i < lim; i++) {
            s->held -= (size_t)s->fr[i].w * s->fr[i].h * (s->fr[i].mask ? 5 : 4);
            ft__free(s->fr[i].px);
            ft__free(s->fr[i].mask);
        }
        memmove(s->fr, s->fr + lim, (size_t)(s->n - lim) * sizeof *s->fr);
        s->n -= lim;
    }
    return st;
}

/* Streaming: what the encoder may hold before the palette is fixed (the
 * first frames, then the palette comes from them and the samples) and
 * afterwards (a batch for the remap workers). */
#define FT__GIF_HOLD_BYTES ((size_t)48 << 20)
#define FT__GIF_BATCH 16

static ft_status ft__gif_stream(ft_anim_writer *w, ft__gif_state *s)
{
    ft_status st;
    if (!s->started) {
        if (s->held < FT__GIF_HOLD_BYTES || s->n < 2)
            return FT_OK;
        st = ft__gif_begin(w, s, 1);
        if (st != FT_OK)
            return st;
    } else if (s->n <= FT__GIF_BATCH && s->held < FT__GIF_HOLD_BYTES) {
        return FT_OK;
    }
    return ft__gif_write_frames(w, s, s->n - 1, 0);
}

/* A frame that is not shown: its colours count for the global palette as
 * much as one frame's changes (render a few over the clip before
 * streaming a long one). */
static ft_status ft__gif_sample(ft_anim_writer *w, void *state,
                                const ft_image *frame)
{
    ft__gif_state *s = state;
    uint8_t *px;
    size_t npx = (size_t)s->W * s->H;
    int ok;
    (void)w;
    if (!s->hist || s->started)
        return FT_OK;
    px = ft__alloc_array(npx, 4);
    if (!px)
        return FT_ERR_NOMEM;
    ft__enc_pack(frame, px, 4, s->W, s->H);
    ok = ft__gif_hash_add(s, px, NULL, npx, 0);
    ft__free(px);
    return ok ? FT_OK : FT_ERR_NOMEM;
}

static ft_status ft__gif_finish(ft_anim_writer *w, void *state, const int *ts,
                                int n, int end)
{
    ft__gif_state *s = state;
    int cend, k, gerr = 0;
    ft_status st;
    (void)ts;
    (void)n;

    /* The last frame; delays. */
    cend = (end + 5) / 10;
    if (cend > s->pend_start || s->total == 0) {
        st = ft__gif_confirm(w, s);
        if (st != FT_OK)
            return st;
        if (cend < s->pend_start + FT__GIF_MIN_CS) /* (everything under 15 ms too) */
            cend = s->pend_start + FT__GIF_MIN_CS;
    }
    if (!s->started) {
        for (k = 0; k < s->n; k++) {
            int d = (k + 1 < s->n ? s->fr[k + 1].start : cend) - s->fr[k].start;
            if (d > 65535) {
                ft__set_detail(w->detail, sizeof w->detail,
                               "a GIF frame cannot last over 655.35 s");
                return FT_ERR_RANGE;
            }
        }
        st = ft__gif_begin(w, s, s->n > 1);
        if (st != FT_OK)
            return st;
    }
    st = ft__gif_write_frames(w, s, s->n, cend);
    if (st != FT_OK)
        return st;
    k = EGifCloseFile(s->gif, &gerr);
    s->gif = NULL;
    if (k != GIF_OK)
        return s->mb->failed ? FT_ERR_NOMEM : ft__gif_giferr(w, gerr);
    return ft__gif_flush_out(w, s);
}

const ft__enc_backend ft__enc_gif = {ft__gif_create, NULL, ft__gif_add,
                                     ft__gif_sample, ft__gif_finish,
                                     ft__gif_destroy};
