#define _POSIX_C_SOURCE 200809L
/* Public face-detection API: loading, preprocessing (gray + histogram
 * equalisation, as OpenCV's samples and the references do), multi-scale
 * scan, grouping, ordering and rough eye positions. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/ft_internal.h"
#include "detect/detect_internal.h"

#define FT__GROUP_EPS 0.2 /* OpenCV's detectMultiScale grouping eps */
/* every_pass's local-contrast pass (ft__clahe): 8 x 8 tiles, histograms
 * clipped at 3 x the mean bin (not tuned: the first setting tried; of the
 * 21 training faces on which no pass found the face, the default search on
 * such a copy found 14) */
#define FT__CLAHE_TILES 8
#define FT__CLAHE_CLIP 3.f
#define FT__EYE_SCALE 1.2 /* eye pyramid step; 1.1 finds 81% vs 79% of eye
                           * pairs on 300-W val for twice the time */

void ft_detect_opts_init(ft_detect_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    o->scale_factor = FT_DETECT_DEFAULT_SCALE;
    o->min_neighbors = FT_DETECT_DEFAULT_NEIGHBORS;
    o->min_size = FT_DETECT_DEFAULT_MIN_SIZE;
    o->max_size = 0;
    o->find_eyes = 0;
    o->fallback = 1;
    o->rel_support = FT_DETECT_DEFAULT_REL_SUPPORT;
}

const char *ft_detector_default_path(void)
{
    return FT_DETECT_DEFAULT_CASCADE;
}

const char *ft_detector_default_eye_path(void)
{
    return FT_DETECT_DEFAULT_EYE_CASCADE;
}

static ft_status ft__load_file(const char *path, ft__cascade *c, char *detail,
                               size_t cap)
{
    uint8_t *buf = NULL;
    size_t len = 0;
    ft_status st;
    /* the compiled form made at build time from this very file, if any */
    if (ft__cascade_load_compiled(path, c) == FT_OK)
        return FT_OK;
    st = ft_read_file(path, FT__CASCADE_MAX_BYTES, &buf, &len);
    if (st != FT_OK) {   /* ft_read_file's detail names the file and why */
        const char *why = ft_last_error();
        if (st == FT_ERR_EMPTY || !why[0])
            ft__set_detail(detail, cap, "%s: %s", path, ft_strerror(st));
        else if (!strstr(why, path))
            ft__set_detail(detail, cap, "%s: %s", path, why);
        else
            ft__set_detail(detail, cap, "%s", why);
        return st == FT_ERR_EMPTY ? FT_ERR_CORRUPT : st;
    }
    st = ft__cascade_parse((const char *)buf, len, c, detail, cap);
    free(buf);
    if (st != FT_OK && detail && cap) {
        char tmp[256];
        snprintf(tmp, sizeof tmp, "%s", detail);
        ft__set_detail(detail, cap, "%s: %s", path, tmp);
    }
    return st;
}

/* The face cascade from xml (len bytes) when given, else from the file
 * path (NULL: the default detector, with its second and eye cascades). */
static ft_status ft__detector_new(const char *xml, size_t len, const char *path,
                                  ft_detector **out, char *detail, size_t cap)
{
    ft_detector *d;
    ft_status st;
    if (detail && cap)
        detail[0] = '\0';
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    d = ft__calloc(1, sizeof *d);
    if (!d)
        return FT_ERR_NOMEM;
    st = xml ? ft__cascade_parse(xml, len, &d->face, detail, cap)
             : ft__load_file(path ? path : FT_DETECT_DEFAULT_CASCADE, &d->face, detail,
                             cap);
    if (st != FT_OK) {
        ft__free(d);
        return st;
    }
    d->lazy_default = !xml && !path;
    pthread_mutex_init(&d->mu, NULL);
    *out = d;
    return FT_OK;
}

/* The default detector's fallback cascade, loaded on first use (NULL when
 * it is absent or unreadable, as before when it was loaded up front). */
static const ft__cascade *ft__detector_second(const ft_detector *cd)
{
    ft_detector *d = (ft_detector *)cd; /* allocated non-const by us */
    if (!d->lazy_default)
        return d->second.nstages > 0 ? &d->second : NULL;
    pthread_mutex_lock(&d->mu);
    if (!d->second_tried) {
        d->second_tried = 1;
        if (access(FT_DETECT_SECOND_CASCADE, R_OK) == 0) {
            if (ft__load_file(FT_DETECT_SECOND_CASCADE, &d->second, NULL, 0) != FT_OK)
                memset(&d->second, 0, sizeof d->second);
            /* Box geometry relative to the 68-landmark box, measured on
             * 300-W val (bench_detect): LBP-improved boxes are landmark box
             * / 1.263 with the landmark centre 0.131 box widths lower (0.014
             * right); Haar-default boxes are landmark box / 0.851, centre
             * +0.160 (x +0.004). Composed: default box -> LBP-improved box. */
            d->second_scale = 0.851f / 1.263f;
            d->second_dx = 0.004f - 0.014f * d->second_scale;
            d->second_dy = 0.160f - 0.131f * d->second_scale;
        }
    }
    pthread_mutex_unlock(&d->mu);
    return d->second.nstages > 0 ? &d->second : NULL;
}

/* The eye cascade, for a detection that searches for eyes: the one given
 * to ft_detector_load_eyes, else for the default detector the default eye
 * cascade, loaded on first use (optional: without it find_eyes finds
 * nothing). NULL when there is none. From here on the detector's eye
 * cascade is fixed (eye_used: ft_detector_load_eyes refuses). */
static const ft__cascade *ft__detector_eye(const ft_detector *cd)
{
    ft_detector *d = (ft_detector *)cd; /* allocated non-const by us */
    const ft__cascade *eye;
    pthread_mutex_lock(&d->mu);
    d->eye_used = 1;
    if (d->lazy_default && !d->eye_tried) {
        d->eye_tried = 1;
        if (access(FT_DETECT_DEFAULT_EYE_CASCADE, R_OK) == 0 &&
            ft__load_file(FT_DETECT_DEFAULT_EYE_CASCADE, &d->eye, NULL, 0) != FT_OK)
            memset(&d->eye, 0, sizeof d->eye);
    }
    eye = d->eye.nstages > 0 ? &d->eye : NULL;
    pthread_mutex_unlock(&d->mu);
    return eye;
}

ft_status ft_detector_load_mem(const char *xml, size_t len, ft_detector **out)
{
    char detail[FT__ERR_CAP] = "";
    /* no document reads as an empty one */
    ft_status st = ft__detector_new(xml ? xml : "", xml ? len : 0, NULL, out,
                                    detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

ft_status ft_detector_load(const char *path, ft_detector **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__detector_new(NULL, 0, path, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

ft_status ft_detector_load_eyes(ft_detector *d, const char *path)
{
    char detail[FT__ERR_CAP] = "";
    ft__cascade c;
    ft_status st;
    if (!d || !path)
        return ft__fail_status(FT_ERR_INVALID_ARG);
    st = ft__load_file(path, &c, detail, sizeof detail);
    if (st != FT_OK)
        return ft__fail_detail(st, detail);
    pthread_mutex_lock(&d->mu);
    if (d->eye_used) {
        /* a detection on another thread may be scanning the cascade in
         * place: it is not freed under it */
        pthread_mutex_unlock(&d->mu);
        ft__cascade_free(&c);
        return ft__fail(FT_ERR_INVALID_ARG,
                        "the eye cascade cannot be replaced once the detector has "
                        "searched for eyes (ft_detector_load_eyes comes before the "
                        "detector is used)");
    }
    ft__cascade_free(&d->eye);
    d->eye = c;
    d->eye_tried = 1; /* the default eye cascade is no longer wanted */
    pthread_mutex_unlock(&d->mu);
    return FT_OK;
}

void ft_detector_window(const ft_detector *d, int *w, int *h)
{
    if (w)
        *w = d ? d->face.win_w : 0;
    if (h)
        *h = d ? d->face.win_h : 0;
}

void ft_detector_destroy(ft_detector *d)
{
    if (!d)
        return;
    ft__cascade_free(&d->face);
    ft__cascade_free(&d->eye);
    ft__cascade_free(&d->second);
    pthread_mutex_destroy(&d->mu);
    ft__free(d);
}

void ft_faces_free(ft_face *faces)
{
    ft__free(faces);
}

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && \
    !defined(FT_NO_SIMD_DISPATCH)
#include <immintrin.h>
#define FT__GRAY_AVX2 1
/* The gray values of a row of w pixels of c (3 or 4) channels, 8 at a
 * time in the same integer arithmetic: one 32-bit gather of each pixel's
 * bytes (the pixels whose 4 bytes lie in the row), (R, G) and (B, 1) as
 * 16-bit pairs against (4899, 9617) and (1868, 1 << 13). Returns how many
 * pixels it did (a multiple of 8). */
__attribute__((target("avx2"))) static int ft__gray_row8(const uint8_t *p, int w, int c,
                                                       uint8_t *o)
{
    const __m256i lo = _mm256_set1_epi32(0xff), mid = _mm256_set1_epi32(0xff00);
    const __m256i one = _mm256_set1_epi32(1 << 16);
    const __m256i wrg = _mm256_set1_epi32(4899 | 9617 << 16);
    const __m256i wb1 = _mm256_set1_epi32(1868 | (1 << 13) << 16);
    const __m256i pick = _mm256_setr_epi32(0, 4, 0, 4, 0, 4, 0, 4);
    const __m256i step = _mm256_set1_epi32(8 * c);
    __m256i idx = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                                     _mm256_set1_epi32(c));
    int x;
    /* pixel x + 7's 4 bytes end at c (x + 7) + 4 <= c w */
    for (x = 0; c * (x + 7) + 4 <= c * w; x += 8) {
        __m256i v = _mm256_i32gather_epi32((const int *)(const void *)p, idx, 1);
        __m256i rg = _mm256_or_si256(_mm256_and_si256(v, lo),
                                     _mm256_slli_epi32(_mm256_and_si256(v, mid), 8));
        __m256i b1 = _mm256_or_si256(_mm256_and_si256(_mm256_srli_epi32(v, 16), lo), one);
        __m256i y = _mm256_srai_epi32(_mm256_add_epi32(_mm256_madd_epi16(rg, wrg),
                                                       _mm256_madd_epi16(b1, wb1)),
                                      14);
        y = _mm256_packus_epi32(y, y);
        y = _mm256_packus_epi16(y, y);
        y = _mm256_permutevar8x32_epi32(y, pick);
        _mm_storel_epi64((__m128i *)(o + x), _mm256_castsi256_si128(y));
        idx = _mm256_add_epi32(idx, step);
    }
    return x;
}
#endif

/* RGB -> gray with OpenCV's fixed-point BT.601 weights, then
 * cv::equalizeHist. */
static void ft__gray_equalize(const ft_image *img, uint8_t *g)
{
    int w = img->width, h = img->height, x, y, i;
    size_t total = (size_t)w * (size_t)h, hist[256] = {0}, sum = 0;
    uint8_t lut[256];
#ifdef FT__GRAY_AVX2
    const int avx2 = __builtin_cpu_supports("avx2");
#endif
    for (y = 0; y < h; y++) {
        const uint8_t *p = img->data + (ptrdiff_t)y * img->stride;
        uint8_t *o = g + (size_t)y * (size_t)w;
        if (img->channels == 1) {
            memcpy(o, p, (size_t)w);
        } else {
            int c = img->channels;
            x = 0;
#ifdef FT__GRAY_AVX2
            if (avx2) {
                x = ft__gray_row8(p, w, c, o);
                p += (size_t)x * (size_t)c;
            }
#endif
            for (; x < w; x++, p += c)
                o[x] = (uint8_t)((p[0] * 4899 + p[1] * 9617 + p[2] * 1868 +
                                  (1 << 13)) >> 14);
        }
        for (x = 0; x < w; x++)
            hist[o[x]]++;
    }
    i = 0;
    while (hist[i] == 0)
        i++;
    if (hist[i] == total) {
        memset(g, i, total);
        return;
    }
    {
        float scale = 255.f / (float)(total - hist[i]);
        memset(lut, 0, sizeof lut);
        lut[i++] = 0;
        for (; i < 256; i++) {
            float v;
            sum += hist[i];
            v = (float)sum * scale;
            lut[i] = (uint8_t)(v >= 255.f ? 255 : (int)lrintf(v));
        }
    }
    for (i = 0; (size_t)i < total; i++)
        g[i] = lut[g[i]];
}

static int ft__cmp_face(const void *a, const void *b)
{
    const ft_face *fa = a, *fb = b;
    float aa = fa->box.w * fa->box.h, ab = fb->box.w * fb->box.h;
    if (aa != ab)
        return aa > ab ? -1 : 1;
    if (fa->score != fb->score)
        return fa->score > fb->score ? -1 : 1;
    if (fa->box.y != fb->box.y)
        return fa->box.y < fb->box.y ? -1 : 1;
    return fa->box.x < fb->box.x ? -1 : (fa->box.x > fb->box.x);
}

/* Best eye window of the eye cascade inside [x0,x0+w) x [y0,y0+h) of the
 * equalised gray image; centre into *pt. Returns 1 when found. */
static int ft__find_eye(const ft__cascade *eye, const uint8_t *g, int gw,
                        int x0, int y0, int w, int h, float face_w,
                        float ex, float ey, ft_point *pt, ft_status *st)
{
    ft__rectvec raw = {0};
    int *wts = NULL, best = -1, mn, mx;
    size_t i;
    double bestd = 0;
    if (w < eye->win_w || h < eye->win_h)
        return 0;
    mn = (int)(face_w * 0.12f);
    mx = (int)(face_w * 0.45f);
    *st = ft__cascade_scan(eye, g + (size_t)y0 * (size_t)gw + (size_t)x0, w, h,
                           gw, FT__EYE_SCALE, mn, mn, mx, mx, &raw);
    if (*st == FT_OK)
        *st = ft__group_rects(&raw, 1, FT__GROUP_EPS, &wts);
    if (*st != FT_OK) {
        ft__free(raw.v);
        return 0;
    }
    for (i = 0; i < raw.n; i++) {
        /* prefer strong support, then closeness to the expected spot */
        double cx = x0 + raw.v[i].x + raw.v[i].w * 0.5;
        double cy = y0 + raw.v[i].y + raw.v[i].h * 0.5;
        double dd = (cx - ex) * (cx - ex) + (cy - ey) * (cy - ey);
        double score = wts[i] - dd / ((double)face_w * face_w * 0.01);
        if (best < 0 || score > bestd) {
            best = (int)i;
            bestd = score;
        }
    }
    if (best >= 0) {
        pt->x = (float)(x0 + raw.v[best].x + (raw.v[best].w - 1) * 0.5);
        pt->y = (float)(y0 + raw.v[best].y + (raw.v[best].h - 1) * 0.5);
    }
    ft__free(raw.v);
    ft__free(wts);
    return best >= 0;
}

/* Faces found by one pass, already mapped to source-image coordinates. */
typedef struct ft__facevec {
    ft_face *v;
    size_t n, cap;
} ft__facevec;

static int ft__face_push(ft__facevec *fv, const ft_face *f)
{
    if (fv->n == fv->cap) {
        size_t ncap = fv->cap ? fv->cap * 2 : 16, bytes;
        ft_face *q;
        if (!ft__mul_size(ncap, sizeof *q, &bytes))
            return 0;
        q = ft__realloc(fv->v, bytes);
        if (!q)
            return 0;
        fv->v = q;
        fv->cap = ncap;
    }
    fv->v[fv->n++] = *f;
    return 1;
}

/* Geometry of a pass image P relative to the source S:
 * s = c + M (p - c) - pad, with M the rotation by `angle` degrees. */
typedef struct ft__xform {
    double pad, angle, cx, cy, m00, m01, m10, m11;
} ft__xform;

static ft_point ft__xf_point(const ft__xform *t, double x, double y)
{
    ft_point r;
    double dx = x - t->cx, dy = y - t->cy;
    r.x = (float)(t->cx + t->m00 * dx + t->m01 * dy - t->pad);
    r.y = (float)(t->cy + t->m10 * dx + t->m11 * dy - t->pad);
    return r;
}

/* Eye pair of the face `r` in the gray pass image g (w x h). */
static ft_status ft__face_eyes(const ft__cascade *eye, const uint8_t *g, int w,
                               int h, const ft__irect *r, const ft__xform *t,
                               ft_face *f)
{
    ft_status st = FT_OK;
    /* Eye centres relative to a face box (measured on 300-W val for the
     * default cascade): x 0.23 / 0.78, y 0.22 of the box; search a band
     * around that height, each half separately, the band reaching past the
     * box so that eye windows are not cut. */
    int y0 = r->y - r->h * 3 / 20, y1 = r->y + r->h * 3 / 5;
    int xm = r->x + r->w / 2, xa = r->x - r->w / 10;
    int xe = r->x + r->w + r->w / 10;
    ft_point e0, e1;
    int ok0, ok1;
    if (y0 < 0)
        y0 = 0;
    if (y1 > h)
        y1 = h;
    if (xa < 0)
        xa = 0;
    if (xe > w)
        xe = w;
    if (y1 <= y0 || xm <= xa || xe <= xm)
        return FT_OK;
    ok0 = ft__find_eye(eye, g, w, xa, y0, xm - xa, y1 - y0, (float)r->w,
                       r->x + 0.23f * r->w, r->y + 0.22f * r->h, &e0, &st);
    if (st != FT_OK)
        return st;
    ok1 = ft__find_eye(eye, g, w, xm, y0, xe - xm, y1 - y0, (float)r->w,
                       r->x + 0.78f * r->w, r->y + 0.22f * r->h, &e1, &st);
    if (st != FT_OK)
        return st;
    if (ok0 && ok1) {
        ft_point a = ft__xf_point(t, e0.x, e0.y), b = ft__xf_point(t, e1.x, e1.y);
        f->has_eyes = 1;
        f->eye[0] = a.x <= b.x ? a : b;
        f->eye[1] = a.x <= b.x ? b : a;
    }
    return FT_OK;
}

/* Scan + group + relative-support filter + eyes on one pass image. */
static ft_status ft__pass1(const ft_detector *d, const ft__cascade *fc,
                           const uint8_t *g, int w, int h,
                           const ft_detect_opts *o, int min_size, int max_size,
                           const ft__xform *t, ft__facevec *out)
{
    ft__rectvec raw = {0};
    int *wts = NULL, best = 0, minw, minh;
    size_t i;
    ft_status st;

    minw = min_size > fc->win_w ? min_size : fc->win_w;
    minh = (int)lrint((double)minw * fc->win_h / fc->win_w);
    st = ft__cascade_scan(fc, g, w, h, w, o->scale_factor, minw, minh,
                          max_size, max_size, &raw);
    if (st == FT_OK)
        st = ft__group_rects(&raw, o->min_neighbors, FT__GROUP_EPS, &wts);
    if (st != FT_OK)
        goto done;
    for (i = 0; i < raw.n; i++)
        if (wts[i] > best)
            best = wts[i];
    for (i = 0; i < raw.n && st == FT_OK; i++) {
        const ft__irect *r = &raw.v[i];
        ft_face f;
        ft_point c;
        if (o->rel_support > 0 && (float)wts[i] < o->rel_support * (float)best &&
            wts[i] < FT_DETECT_KEEP_SUPPORT)
            continue;
        memset(&f, 0, sizeof f);
        c = ft__xf_point(t, r->x + (r->w - 1) * 0.5, r->y + (r->h - 1) * 0.5);
        f.box.w = (float)r->w;
        f.box.h = (float)r->h;
        f.box.x = c.x - (f.box.w - 1) * 0.5f;
        f.box.y = c.y - (f.box.h - 1) * 0.5f;
        if (fc == &d->second) {
            c.x += d->second_dx * f.box.w;
            c.y += d->second_dy * f.box.w;
            f.box.w *= d->second_scale;
            f.box.h *= d->second_scale;
            f.box.x = c.x - (f.box.w - 1) * 0.5f;
            f.box.y = c.y - (f.box.h - 1) * 0.5f;
        }
        if (t->angle == 0) { /* keep OpenCV's integer boxes exact */
            f.box.x = (float)lrint(f.box.x);
            f.box.y = (float)lrint(f.box.y);
        }
        f.neighbors = wts[i];
        f.score = (float)wts[i];
        f.angle = (float)t->angle;
        if (o->find_eyes) {
            const ft__cascade *eye = ft__detector_eye(d);
            if (eye)
                st = ft__face_eyes(eye, g, w, h, r, t, &f);
        }
        if (st == FT_OK && !ft__face_push(out, &f))
            st = FT_ERR_NOMEM;
    }
done:
    ft__free(raw.v);
    ft__free(wts);
    return st;
}

/* One search of cascade fc: with an explicit opts.min_size a single
 * scan; with min_size 0 (automatic) the large faces first (from
 * FT_DETECT_AUTO_MIN_FRAC x side) and, only when none is found, the smaller
 * ones (from FT_DETECT_AUTO_MIN_FRAC2 x side). side = shorter side of the
 * caller's image. */
static ft_status ft__pass(const ft_detector *d, const ft__cascade *fc,
                          const uint8_t *g, int w, int h,
                          const ft_detect_opts *o, int side,
                          const ft__xform *t, ft__facevec *out)
{
    size_t n0 = out->n;
    int big, small, mx;
    ft_status st;
    if (o->min_size > 0)
        return ft__pass1(d, fc, g, w, h, o, o->min_size, o->max_size, t, out);
    big = (int)lrintf(FT_DETECT_AUTO_MIN_FRAC * (float)side);
    small = (int)lrintf(FT_DETECT_AUTO_MIN_FRAC2 * (float)side);
    st = ft__pass1(d, fc, g, w, h, o, big, o->max_size, t, out);
    if (st != FT_OK || out->n > n0 || big <= fc->win_w || small >= big)
        return st;
    mx = o->max_size > 0 && o->max_size < big ? o->max_size : big;
    return ft__pass1(d, fc, g, w, h, o, small, mx, t, out);
}

/* Replicate-border padding by `pad` pixels on every side. */
static uint8_t *ft__pad_gray(const uint8_t *g, int w, int h, int pad)
{
    int pw = w + 2 * pad, ph = h + 2 * pad, y;
    uint8_t *p = ft__alloc_array((size_t)pw, (size_t)ph);
    if (!p)
        return NULL;
    for (y = 0; y < ph; y++) {
        int sy = ft__clampi(y - pad, 0, h - 1);
        const uint8_t *s = g + (size_t)sy * (size_t)w;
        uint8_t *o = p + (size_t)y * (size_t)pw;
        memset(o, s[0], (size_t)pad);
        memcpy(o + pad, s, (size_t)w);
        memset(o + pad + w, s[w - 1], (size_t)pad);
    }
    return p;
}

/* dst(p) = src(c + M (p - c)), bilinear, replicated border. */
static void ft__rotate_gray(const uint8_t *src, int w, int h,
                            const ft__xform *t, uint8_t *dst)
{
    int x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double dx = x - t->cx, dy = y - t->cy;
            double sx = t->cx + t->m00 * dx + t->m01 * dy;
            double sy = t->cy + t->m10 * dx + t->m11 * dy;
            int x0, y0, x1, y1;
            double fx, fy, v;
            sx = sx < 0 ? 0 : (sx > w - 1 ? w - 1 : sx);
            sy = sy < 0 ? 0 : (sy > h - 1 ? h - 1 : sy);
            x0 = (int)sx, y0 = (int)sy;
            x1 = x0 + 1 < w ? x0 + 1 : x0;
            y1 = y0 + 1 < h ? y0 + 1 : y0;
            fx = sx - x0, fy = sy - y0;
            v = (1 - fy) * ((1 - fx) * src[(size_t)y0 * w + x0] +
                            fx * src[(size_t)y0 * w + x1]) +
                fy * ((1 - fx) * src[(size_t)y1 * w + x0] +
                      fx * src[(size_t)y1 * w + x1]);
            dst[(size_t)y * w + x] = (uint8_t)(v + 0.5);
        }
}

/* The transform of a pass image that is the image itself, padded by pad
 * pixels on every side. */
static void ft__id_xform(int pad, ft__xform *t)
{
    memset(t, 0, sizeof *t);
    t->m00 = t->m11 = 1;
    t->pad = pad;
}

/* The transform of the pass image turned by sgn x FT_DETECT_FALLBACK_ANGLE
 * degrees about the centre of a w x h image. */
static void ft__rot_xform(int sgn, int w, int h, ft__xform *t)
{
    double a = sgn * (double)FT_DETECT_FALLBACK_ANGLE * 3.14159265358979 / 180;
    memset(t, 0, sizeof *t);
    t->angle = sgn * FT_DETECT_FALLBACK_ANGLE;
    t->cx = (w - 1) * 0.5;
    t->cy = (h - 1) * 0.5;
    t->m00 = cos(a), t->m01 = -sin(a), t->m10 = sin(a), t->m11 = cos(a);
}

/* opts.every_pass: the passes of the fallback chain, whatever the others
 * found, from min_size (automatic: the large faces' bound) up; the padded
 * one runs on a locally equalised copy (ft__clahe) and at a pyramid step
 * of at most FT_DETECT_DEFAULT_SCALE (a plain padded pass as well added
 * nothing on the training faces: held-out 8 and training 25 failures
 * through ft_shape_fit_face with or without it). */
static ft_status ft__every_pass1(const ft_detector *d, const uint8_t *gray, int w,
                                 int h, const ft_detect_opts *o, int lo, int hi,
                                 int side, ft__facevec *fv)
{
    int pad = (int)lrintf(FT_DETECT_FALLBACK_PAD * (float)side);
    const ft__cascade *second = ft__detector_second(d);
    uint8_t *buf = ft__alloc_array((size_t)(w + 2 * pad), (size_t)(h + 2 * pad));
    ft__xform t;
    ft_status st;
    int sgn;
    if (!buf)
        return FT_ERR_NOMEM;
    ft__id_xform(0, &t);
    st = ft__pass1(d, &d->face, gray, w, h, o, lo, hi, &t, fv);
    for (sgn = 1; st == FT_OK && sgn >= -1; sgn -= 2) {
        ft__rot_xform(sgn, w, h, &t);
        ft__rotate_gray(gray, w, h, &t, buf);
        st = ft__pass1(d, &d->face, buf, w, h, o, lo, hi, &t, fv);
    }
    if (st == FT_OK && second) {
        ft__id_xform(0, &t);
        st = ft__pass1(d, second, gray, w, h, o, lo, hi, &t, fv);
    }
    if (st == FT_OK && w + 2 * pad <= FT_MAX_DIM && h + 2 * pad <= FT_MAX_DIM) {
        /* local contrast (a face in shadow next to a bright background),
         * on a padded copy (faces cut by the frame) */
        ft_image v;
        uint8_t *loc = ft__alloc_array((size_t)w, (size_t)h), *eq = NULL;
        st = loc ? ft__clahe(gray, w, h, FT__CLAHE_TILES, FT__CLAHE_CLIP, loc)
                 : FT_ERR_NOMEM;
        if (st == FT_OK) {
            memset(&v, 0, sizeof v);
            v.width = w;
            v.height = h;
            v.channels = 1;
            v.stride = w;
            v.data = loc;
            eq = ft__alloc_array((size_t)w, (size_t)h);
            if (eq)
                ft__gray_equalize(&v, eq); /* as every pass's input */
            ft__free(buf);
            buf = eq ? ft__pad_gray(eq, w, h, pad) : NULL;
            if (!buf)
                st = FT_ERR_NOMEM;
        }
        if (st == FT_OK) {
            /* its faces are weakly supported: at most the default step */
            ft_detect_opts o2 = *o;
            if (o2.scale_factor > FT_DETECT_DEFAULT_SCALE)
                o2.scale_factor = FT_DETECT_DEFAULT_SCALE;
            ft__id_xform(pad, &t);
            st = ft__pass1(d, &d->face, buf, w + 2 * pad, h + 2 * pad, &o2, lo, hi,
                           &t, fv);
        }
        ft__free(loc);
        ft__free(eq);
    }
    ft__free(buf);
    return st;
}

/* every_pass: where the smallest face asked for spans FT__EVERY_WINDOWS
 * windows or more, the passes run on a q x q average of the image (q =
 * that many windows over the face's size: the scan of such faces reads a
 * downscaled image anyway) so that the rotated, padded and equalised
 * copies of a large photo cost little; the boxes are mapped back. */
#define FT__EVERY_WINDOWS 2
static ft_status ft__every_pass(const ft_detector *d, const uint8_t *gray, int w,
                                int h, const ft_detect_opts *o, int side,
                                ft__facevec *fv)
{
    int lo = o->min_size > 0 ? o->min_size
                             : (int)lrintf(FT_DETECT_AUTO_MIN_FRAC * (float)side);
    int q = lo / (FT__EVERY_WINDOWS * d->face.win_w), sw, sh, x, y, i, j;
    size_t n0 = fv->n, k;
    uint8_t *small;
    ft_status st;
    if (q < 2 || w / q < d->face.win_w || h / q < d->face.win_h)
        return ft__every_pass1(d, gray, w, h, o, lo, o->max_size, side, fv);
    sw = w / q;
    sh = h / q;
    small = ft__alloc_array((size_t)sw, (size_t)sh);
    if (!small)
        return FT_ERR_NOMEM;
    for (y = 0; y < sh; y++)
        for (x = 0; x < sw; x++) {
            unsigned sum = 0;
            for (j = 0; j < q; j++)
                for (i = 0; i < q; i++)
                    sum += gray[(size_t)(y * q + j) * (size_t)w + (size_t)(x * q + i)];
            small[(size_t)y * (size_t)sw + (size_t)x] =
                (uint8_t)((sum + (unsigned)(q * q) / 2) / (unsigned)(q * q));
        }
    st = ft__every_pass1(d, small, sw, sh, o, lo / q, o->max_size / q, side / q, fv);
    ft__free(small);
    for (k = n0; k < fv->n; k++) {
        /* small pixel i covers source pixels q i .. q i + q - 1 */
        ft_face *f = &fv->v[k];
        float cx = (f->box.x + (f->box.w - 1) * 0.5f) * (float)q + (float)(q - 1) * 0.5f;
        float cy = (f->box.y + (f->box.h - 1) * 0.5f) * (float)q + (float)(q - 1) * 0.5f;
        f->box.w *= (float)q;
        f->box.h *= (float)q;
        f->box.x = cx - (f->box.w - 1) * 0.5f;
        f->box.y = cy - (f->box.h - 1) * 0.5f;
        if (f->angle == 0) {
            f->box.x = (float)lrint(f->box.x);
            f->box.y = (float)lrint(f->box.y);
        }
    }
    return st;
}

/* 1 when img is an image ft_detect reads (1, 3 or 4 channels, within
 * FT_MAX_DIM, its rows as long as its width) */
static int ft__detect_img_ok(const ft_image *img)
{
    return img && img->data && img->width >= 1 && img->height >= 1 &&
           img->width <= FT_MAX_DIM && img->height <= FT_MAX_DIM &&
           (img->channels == 1 || img->channels == 3 || img->channels == 4) &&
           img->stride >= (ptrdiff_t)img->width * img->channels;
}

/* img's gray, equalised, as the upright pass reads it (*gray: free with
 * ft__free) */
static ft_status ft__detect_gray(const ft_image *img, uint8_t **gray)
{
    size_t npix;
    *gray = NULL;
    if (!ft__mul_size((size_t)img->width, (size_t)img->height, &npix))
        return FT_ERR_TOO_LARGE;
    *gray = ft__alloc_array(npix, 1);
    if (!*gray)
        return FT_ERR_NOMEM;
    ft__gray_equalize(img, *gray);
    return FT_OK;
}

static ft_status ft__detect_impl(const ft_detector *d, const ft_image *img,
                    const ft_detect_opts *opts, ft_face **faces, int *n)
{
    ft_detect_opts o;
    ft__facevec fv = {0};
    ft__xform t;
    uint8_t *gray = NULL, *padded = NULL, *rot = NULL;
    ft_status st = FT_OK;
    int w, h, side;

    if (faces)
        *faces = NULL;
    if (n)
        *n = 0;
    if (!d || !faces || !n || !ft__detect_img_ok(img))
        return FT_ERR_INVALID_ARG;
    if (opts)
        o = *opts;
    else
        ft_detect_opts_init(&o);
    if (!(o.scale_factor > 1.001f && o.scale_factor <= 4.f) ||
        o.min_neighbors < 0 || o.min_neighbors > 1000 || o.min_size < 0 ||
        o.max_size < 0 || !(o.rel_support >= 0.f && o.rel_support <= 1.f))
        return FT_ERR_INVALID_ARG;
    w = img->width;
    h = img->height;
    if (w < d->face.win_w || h < d->face.win_h)
        return FT_OK;
    st = ft__detect_gray(img, &gray);
    if (st != FT_OK)
        return st;

    ft__id_xform(0, &t);
    side = w < h ? w : h;
    if (o.every_pass) {
        st = ft__every_pass(d, gray, w, h, &o, side, &fv);
        goto found;
    }
    st = ft__pass(d, &d->face, gray, w, h, &o, side, &t, &fv);
    if (st == FT_OK && fv.n == 0 && o.fallback) {
        /* 1: tilted heads (rotated copies, replicated border in the
         * corners); 2: faces cut by the frame (padded copy) */
        int pad = (int)lrintf(FT_DETECT_FALLBACK_PAD * (float)(w < h ? w : h));
        int pw = w + 2 * pad, ph = h + 2 * pad, sgn;
        rot = ft__alloc_array((size_t)w, (size_t)h);
        if (!rot) {
            st = FT_ERR_NOMEM;
            goto done;
        }
        for (sgn = 1; st == FT_OK && fv.n == 0 && sgn >= -1; sgn -= 2) {
            ft__rot_xform(sgn, w, h, &t);
            ft__rotate_gray(gray, w, h, &t, rot);
            st = ft__pass(d, &d->face, rot, w, h, &o, side, &t, &fv);
        }
        if (st == FT_OK && fv.n == 0 && pw <= FT_MAX_DIM && ph <= FT_MAX_DIM) {
            ft__id_xform(pad, &t);
            padded = ft__pad_gray(gray, w, h, pad);
            if (!padded) {
                st = FT_ERR_NOMEM;
                goto done;
            }
            st = ft__pass(d, &d->face, padded, pw, ph, &o, side, &t, &fv);
        }
    }
    if (st == FT_OK && fv.n == 0 && o.fallback && ft__detector_second(d)) {
        ft__id_xform(0, &t);
        st = ft__pass(d, &d->second, gray, w, h, &o, side, &t, &fv);
    }
found:
    if (st != FT_OK || fv.n == 0)
        goto done;
    qsort(fv.v, fv.n, sizeof *fv.v, ft__cmp_face);
    if (fv.n > (size_t)INT32_MAX) {
        st = FT_ERR_TOO_LARGE;
        goto done;
    }
    *faces = fv.v;
    *n = (int)fv.n;
    fv.v = NULL;
done:
    ft__free(fv.v);
    ft__free(gray);
    ft__free(padded);
    ft__free(rot);
    return st;
}

ft_status ft_detect(const ft_detector *d, const ft_image *img,
                    const ft_detect_opts *opts, ft_face **faces, int *n)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__detect_impl(d, img, opts, faces, n), seq);
}

static ft_status ft__detect_eyes_impl(const ft_detector *d, const ft_image *img,
                                      ft_face *face)
{
    const ft__cascade *eye;
    ft__xform t;
    ft__irect r;
    uint8_t *gray;
    ft_status st;
    if (!d || !face || !ft__detect_img_ok(img))
        return FT_ERR_INVALID_ARG;
    if (!(fabsf(face->box.x) <= FT_MAX_DIM && fabsf(face->box.y) <= FT_MAX_DIM &&
          face->box.w >= 1 && face->box.w <= FT_MAX_DIM && face->box.h >= 1 &&
          face->box.h <= FT_MAX_DIM))
        return FT_ERR_INVALID_ARG;
    face->has_eyes = 0;
    memset(face->eye, 0, sizeof face->eye);
    if (face->angle != 0 || !(eye = ft__detector_eye(d)))
        return FT_OK;
    /* the upright pass's image and the face's box in it, as ft_detect's
     * find_eyes searches them */
    st = ft__detect_gray(img, &gray);
    if (st != FT_OK)
        return st;
    ft__id_xform(0, &t);
    r.x = (int)lrintf(face->box.x);
    r.y = (int)lrintf(face->box.y);
    r.w = (int)lrintf(face->box.w);
    r.h = (int)lrintf(face->box.h);
    st = ft__face_eyes(eye, gray, img->width, img->height, &r, &t, face);
    ft__free(gray);
    return st;
}

ft_status ft_detect_eyes(const ft_detector *d, const ft_image *img, ft_face *face)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__detect_eyes_impl(d, img, face), seq);
}
