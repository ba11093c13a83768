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
    ft_status st = ft_read_file(path, FT__CASCADE_MAX_BYTES, &buf, &len);
    if (st != FT_OK) {
        ft__set_detail(detail, cap, "%s: %s", path, ft_strerror(st));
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

ft_status ft_detector_load_mem(const char *xml, size_t len, ft_detector **out,
                               char *detail, size_t cap)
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
    st = ft__cascade_parse(xml, len, &d->face, detail, cap);
    if (st != FT_OK) {
        ft__free(d);
        return st;
    }
    *out = d;
    return FT_OK;
}

ft_status ft_detector_load(const char *path, ft_detector **out, char *detail,
                           size_t cap)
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
    st = ft__load_file(path ? path : FT_DETECT_DEFAULT_CASCADE, &d->face,
                       detail, cap);
    if (st != FT_OK) {
        ft__free(d);
        return st;
    }
    /* the eye cascade is optional: without it find_eyes finds nothing */
    if (access(FT_DETECT_DEFAULT_EYE_CASCADE, R_OK) == 0 &&
        ft__load_file(FT_DETECT_DEFAULT_EYE_CASCADE, &d->eye, NULL, 0) != FT_OK)
        memset(&d->eye, 0, sizeof d->eye);
    *out = d;
    return FT_OK;
}

ft_status ft_detector_load_eyes(ft_detector *d, const char *path, char *detail,
                                size_t cap)
{
    ft__cascade c;
    ft_status st;
    if (detail && cap)
        detail[0] = '\0';
    if (!d || !path)
        return FT_ERR_INVALID_ARG;
    st = ft__load_file(path, &c, detail, cap);
    if (st != FT_OK)
        return st;
    ft__cascade_free(&d->eye);
    d->eye = c;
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
    ft__free(d);
}

void ft_faces_free(ft_face *faces)
{
    ft__free(faces);
}

/* RGB -> gray with OpenCV's fixed-point BT.601 weights, then
 * cv::equalizeHist. */
static void ft__gray_equalize(const ft_image *img, uint8_t *g)
{
    int w = img->width, h = img->height, x, y, i;
    size_t total = (size_t)w * (size_t)h, hist[256] = {0}, sum = 0;
    uint8_t lut[256];
    for (y = 0; y < h; y++) {
        const uint8_t *p = img->data + (ptrdiff_t)y * img->stride;
        uint8_t *o = g + (size_t)y * (size_t)w;
        if (img->channels == 1) {
            memcpy(o, p, (size_t)w);
        } else {
            int c = img->channels;
            for (x = 0; x < w; x++, p += c)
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
                           gw, 1.1, mn, mn, mx, mx, &raw);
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

ft_status ft_detect(const ft_detector *d, const ft_image *img,
                    const ft_detect_opts *opts, ft_face **faces, int *n)
{
    ft_detect_opts o;
    ft__rectvec raw = {0};
    uint8_t *gray = NULL;
    int *wts = NULL;
    ft_face *res = NULL;
    ft_status st = FT_OK;
    size_t npix, i;
    int minw, minh, maxs;

    if (faces)
        *faces = NULL;
    if (n)
        *n = 0;
    if (!d || !img || !faces || !n || !img->data)
        return FT_ERR_INVALID_ARG;
    if (img->width < 1 || img->height < 1 || img->width > FT_MAX_DIM ||
        img->height > FT_MAX_DIM ||
        (img->channels != 1 && img->channels != 3 && img->channels != 4) ||
        img->stride < (ptrdiff_t)img->width * img->channels)
        return FT_ERR_INVALID_ARG;
    if (opts)
        o = *opts;
    else
        ft_detect_opts_init(&o);
    if (!(o.scale_factor > 1.001f && o.scale_factor <= 4.f) ||
        o.min_neighbors < 0 || o.min_neighbors > 1000 || o.min_size < 0 ||
        o.max_size < 0)
        return FT_ERR_INVALID_ARG;
    if (img->width < d->face.win_w || img->height < d->face.win_h)
        return FT_OK;
    if (!ft__mul_size((size_t)img->width, (size_t)img->height, &npix))
        return FT_ERR_TOO_LARGE;
    gray = ft__alloc_array(npix, 1);
    if (!gray)
        return FT_ERR_NOMEM;
    ft__gray_equalize(img, gray);

    minw = o.min_size > d->face.win_w ? o.min_size : d->face.win_w;
    minh = (int)lrint((double)minw * d->face.win_h / d->face.win_w);
    maxs = o.max_size;
    st = ft__cascade_scan(&d->face, gray, img->width, img->height, img->width,
                          o.scale_factor, minw, minh, maxs, maxs, &raw);
    if (st == FT_OK)
        st = ft__group_rects(&raw, o.min_neighbors, FT__GROUP_EPS, &wts);
    if (st != FT_OK || raw.n == 0)
        goto done;
    res = ft__calloc(raw.n, sizeof *res);
    if (!res) {
        st = FT_ERR_NOMEM;
        goto done;
    }
    for (i = 0; i < raw.n; i++) {
        ft_face *f = &res[i];
        f->box.x = (float)raw.v[i].x;
        f->box.y = (float)raw.v[i].y;
        f->box.w = (float)raw.v[i].w;
        f->box.h = (float)raw.v[i].h;
        f->neighbors = wts[i];
        f->score = (float)wts[i];
        if (o.find_eyes && d->eye.nstages > 0) {
            /* search each upper quadrant band of the face box */
            int bx = raw.v[i].x, by = raw.v[i].y, bw = raw.v[i].w, bh = raw.v[i].h;
            int y0 = by + bh / 8, y1 = by + bh * 3 / 5;
            int xm = bx + bw / 2;
            ft_point e0, e1;
            int ok0, ok1;
            if (y0 < 0)
                y0 = 0;
            if (y1 > img->height)
                y1 = img->height;
            bx = bx < 0 ? 0 : bx;
            ok0 = ft__find_eye(&d->eye, gray, img->width, bx, y0, xm - bx,
                               y1 - y0, (float)raw.v[i].w,
                               raw.v[i].x + 0.3f * raw.v[i].w, by + 0.38f * bh,
                               &e0, &st);
            if (st != FT_OK)
                goto done;
            {
                int xe = raw.v[i].x + bw;
                if (xe > img->width)
                    xe = img->width;
                ok1 = ft__find_eye(&d->eye, gray, img->width, xm, y0, xe - xm,
                                   y1 - y0, (float)raw.v[i].w,
                                   raw.v[i].x + 0.7f * raw.v[i].w,
                                   by + 0.38f * bh, &e1, &st);
            }
            if (st != FT_OK)
                goto done;
            if (ok0 && ok1) {
                f->has_eyes = 1;
                f->eye[0] = e0;
                f->eye[1] = e1;
            }
        }
    }
    qsort(res, raw.n, sizeof *res, ft__cmp_face);
    if (raw.n > (size_t)INT32_MAX) {
        st = FT_ERR_TOO_LARGE;
        goto done;
    }
    *faces = res;
    *n = (int)raw.n;
    res = NULL;
done:
    ft__free(res);
    ft__free(raw.v);
    ft__free(wts);
    ft__free(gray);
    return st;
}
