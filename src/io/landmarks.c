/* .pts and JSON landmark files. JSON goes through cJSON. */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "facetoon/image.h"
#include "facetoon/landmarks.h"
#include "../core/ft_internal.h"

#define FT__COORD_MAX 1e6

static int ft__coord_ok(double v)
{
    return isfinite(v) && fabs(v) <= FT__COORD_MAX;
}

/* A box may span two extreme points: width and height up to 2e6. */
static int ft__box_ok(double v)
{
    return isfinite(v) && fabs(v) <= 2.0 * FT__COORD_MAX;
}

ft_rect ft_landmarks_bbox(const ft_landmarks *lm)
{
    ft_rect r = {0, 0, 0, 0};
    float x0, y0, x1, y1;
    int i;
    if (!lm)
        return r;
    x0 = x1 = lm->pt[0].x;
    y0 = y1 = lm->pt[0].y;
    for (i = 1; i < FT_NLANDMARKS; i++) {
        if (lm->pt[i].x < x0) x0 = lm->pt[i].x;
        if (lm->pt[i].x > x1) x1 = lm->pt[i].x;
        if (lm->pt[i].y < y0) y0 = lm->pt[i].y;
        if (lm->pt[i].y > y1) y1 = lm->pt[i].y;
    }
    r.x = x0;
    r.y = y0;
    r.w = x1 - x0;
    r.h = y1 - y0;
    return r;
}

void ft_landmarks_eye_centres(const ft_landmarks *lm, ft_point eye[2])
{
    int i, k;
    if (!lm || !eye)
        return;
    for (k = 0; k < 2; k++) {
        double sx = 0.0, sy = 0.0;
        for (i = 0; i < 6; i++) {
            sx += lm->pt[36 + 6 * k + i].x;
            sy += lm->pt[36 + 6 * k + i].y;
        }
        eye[k].x = (float)(sx / 6.0);
        eye[k].y = (float)(sy / 6.0);
    }
}

/* .pts: a header of "key: value" lines, "{", 68 pairs, "}". Parsed from a
 * NUL-terminated copy with strtod; every token is checked. */
static ft_status ft__parse_pts(const char *text, ft_landmarks *out)
{
    const char *p = text, *brace;
    int i, npoints = -1;
    char *end;

    brace = strchr(p, '{');
    if (!brace)
        return ft__fail(FT_ERR_CORRUPT, "not a .pts file: no '{' before the points");
    /* header */
    {
        const char *np = strstr(p, "n_points:");
        if (np && np < brace) {
            long v = strtol(np + 9, &end, 10);
            if (end == np + 9 || v < 0 || v > 100000)
                return ft__fail(FT_ERR_CORRUPT, "bad n_points line");
            npoints = (int)v;
        }
    }
    if (npoints != -1 && npoints != FT_NLANDMARKS)
        return ft__fail(FT_ERR_CORRUPT, "n_points is %d: facetoon reads the %d-point "
                        "iBUG layout", npoints, FT_NLANDMARKS);
    p = brace + 1;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double x, y;
        x = strtod(p, &end);
        if (end != p) {
            p = end;
            y = strtod(p, &end);
        }
        if (end == p)
            return ft__fail(FT_ERR_CORRUPT, "point %d of %d: not two numbers", i + 1,
                            FT_NLANDMARKS);
        p = end;
        if (!ft__coord_ok(x) || !ft__coord_ok(y))
            return ft__fail(FT_ERR_RANGE, "point %d of %d: not a finite coordinate "
                            "within +-%.0f", i + 1, FT_NLANDMARKS, (double)FT__COORD_MAX);
        out->pt[i].x = (float)x;
        out->pt[i].y = (float)y;
    }
    while (*p && isspace((unsigned char)*p))
        p++;
    if (*p != '}')
        return ft__fail(FT_ERR_CORRUPT, "no '}' after %d points (more points, or "
                        "text after them)", FT_NLANDMARKS);
    return FT_OK;
}

static ft_status ft__parse_json(const char *text, int face_index,
                                ft_landmarks *out, ft_rect *box)
{
    cJSON *root = cJSON_Parse(text), *faces, *face, *pts, *b;
    ft_status st = FT_ERR_CORRUPT;
    int i;

    if (!root)
        return ft__fail(FT_ERR_CORRUPT, "not valid JSON");
    faces = cJSON_GetObjectItemCaseSensitive(root, "faces");
    if (!cJSON_IsArray(faces)) {
        st = ft__fail(FT_ERR_CORRUPT, "no \"faces\" array");
        goto done;
    }
    if (face_index < 0 || face_index >= cJSON_GetArraySize(faces)) {
        st = ft__fail(FT_ERR_RANGE, "no face %d: the file has %d", face_index,
                      cJSON_GetArraySize(faces));
        goto done;
    }
    face = cJSON_GetArrayItem(faces, face_index);
    pts = cJSON_GetObjectItemCaseSensitive(face, "points");
    if (!cJSON_IsArray(pts) || cJSON_GetArraySize(pts) != FT_NLANDMARKS) {
        st = ft__fail(FT_ERR_CORRUPT, "face %d: \"points\" is not %d [x, y] pairs",
                      face_index, FT_NLANDMARKS);
        goto done;
    }
    for (i = 0; i < FT_NLANDMARKS; i++) {
        cJSON *pt = cJSON_GetArrayItem(pts, i), *x, *y;
        x = cJSON_IsArray(pt) && cJSON_GetArraySize(pt) == 2 ? cJSON_GetArrayItem(pt, 0)
                                                               : NULL;
        y = x ? cJSON_GetArrayItem(pt, 1) : NULL;
        if (!cJSON_IsNumber(x) || !cJSON_IsNumber(y)) {
            st = ft__fail(FT_ERR_CORRUPT, "face %d, point %d of %d: not [x, y] numbers",
                          face_index, i + 1, FT_NLANDMARKS);
            goto done;
        }
        if (!ft__coord_ok(x->valuedouble) || !ft__coord_ok(y->valuedouble)) {
            st = ft__fail(FT_ERR_RANGE, "face %d, point %d of %d: not a finite "
                          "coordinate within +-%.0f", face_index, i + 1, FT_NLANDMARKS,
                          (double)FT__COORD_MAX);
            goto done;
        }
        out->pt[i].x = (float)x->valuedouble;
        out->pt[i].y = (float)y->valuedouble;
    }
    b = cJSON_GetObjectItemCaseSensitive(face, "box");
    if (box && cJSON_IsArray(b) && cJSON_GetArraySize(b) == 4) {
        double v[4];
        for (i = 0; i < 4; i++) {
            cJSON *e = cJSON_GetArrayItem(b, i);
            if (!cJSON_IsNumber(e) || !ft__box_ok(e->valuedouble)) {
                st = ft__fail(FT_ERR_RANGE, "face %d: \"box\" value %d is not a "
                              "finite number within +-%.0f", face_index, i + 1,
                              2.0 * FT__COORD_MAX);
                goto done;
            }
            v[i] = e->valuedouble;
        }
        box->x = (float)v[0];
        box->y = (float)v[1];
        box->w = (float)v[2];
        box->h = (float)v[3];
    } else if (box) {
        *box = ft_landmarks_bbox(out);
    }
    st = FT_OK;
done:
    cJSON_Delete(root);
    return st;
}

static ft_status ft__landmarks_parse_impl(const char *buf, size_t len, int face_index,
                             ft_landmarks *out, ft_rect *box)
{
    char *text;
    const char *p;
    ft_landmarks tmp;
    ft_status st;

    if (!out || (!buf && len))
        return FT_ERR_INVALID_ARG;
    if (len == 0)
        return FT_ERR_EMPTY;
    if (len > FT_LANDMARKS_MAX_BYTES)
        return FT_ERR_TOO_LARGE;
    if (memchr(buf, '\0', len))
        return ft__fail(FT_ERR_CORRUPT, "not a text file (a NUL byte)");
    text = ft__malloc(len + 1);
    if (!text)
        return FT_ERR_NOMEM;
    memcpy(text, buf, len);
    text[len] = '\0';
    for (p = text; *p && isspace((unsigned char)*p); p++)
        ;
    if (*p == '{' || *p == '[') {
        st = ft__parse_json(text, face_index, &tmp, box);
    } else {
        st = face_index == 0 ? ft__parse_pts(text, &tmp)
                             : ft__fail(FT_ERR_RANGE, "no face %d: a .pts file holds "
                                        "one face", face_index);
        if (st == FT_OK && box)
            *box = ft_landmarks_bbox(&tmp);
    }
    ft__free(text);
    if (st == FT_OK)
        *out = tmp;
    return st;
}

ft_status ft_landmarks_parse(const char *buf, size_t len, int face_index,
                             ft_landmarks *out, ft_rect *box)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__landmarks_parse_impl(buf, len, face_index, out, box), seq);
}

static ft_status ft__landmarks_load_impl(const char *path, int face_index,
                            ft_landmarks *out, ft_rect *box)
{
    uint8_t *buf;
    size_t len;
    ft_status st = ft_read_file(path, FT_LANDMARKS_MAX_BYTES, &buf, &len);
    if (st != FT_OK)
        return st;
    st = ft_landmarks_parse((const char *)buf, len, face_index, out, box);
    ft__free(buf);
    return st;
}

ft_status ft_landmarks_load(const char *path, int face_index,
                            ft_landmarks *out, ft_rect *box)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__landmarks_load_impl(path, face_index, out, box), seq);
}

static ft_status ft__landmarks_check_impl(const ft_landmarks *lm, int width, int height,
                             float margin)
{
    int i;
    if (!lm)
        return FT_ERR_INVALID_ARG;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        float x = lm->pt[i].x, y = lm->pt[i].y;
        if (!isfinite(x) || !isfinite(y) || x < -margin || y < -margin ||
            x > (float)width - 1 + margin || y > (float)height - 1 + margin)
            return FT_ERR_RANGE;
    }
    return FT_OK;
}

ft_status ft_landmarks_check(const ft_landmarks *lm, int width, int height,
                             float margin)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__landmarks_check_impl(lm, width, height, margin), seq);
}

/* A point the files can hold: finite, within FT__COORD_MAX (what the
 * parsers read back; it also bounds the text each number takes). */
static int ft__writable(double v)
{
    return v >= -FT__COORD_MAX && v <= FT__COORD_MAX;
}

static ft_status ft__points_writable(const ft_landmarks *lm)
{
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++)
        if (!ft__writable(lm->pt[i].x) || !ft__writable(lm->pt[i].y))
            return ft__fail(FT_ERR_RANGE, "point %d of %d (%g, %g) is not a coordinate "
                            "a landmark file holds (finite, within %g)", i + 1,
                            FT_NLANDMARKS, (double)lm->pt[i].x, (double)lm->pt[i].y,
                            FT__COORD_MAX);
    return FT_OK;
}

static ft_status ft__landmarks_format_pts_impl(const ft_landmarks *lm, char **out)
{
    size_t cap = 64 + (size_t)FT_NLANDMARKS * 40, len = 0;
    char *s;
    int i;
    if (!lm || !out)
        return FT_ERR_INVALID_ARG;
    if (ft__points_writable(lm) != FT_OK)
        return FT_ERR_RANGE;
    s = malloc(cap);
    if (!s)
        return FT_ERR_NOMEM;
    len += (size_t)snprintf(s + len, cap - len, "version: 1\nn_points: %d\n{\n",
                            FT_NLANDMARKS);
    for (i = 0; i < FT_NLANDMARKS; i++)
        len += (size_t)snprintf(s + len, cap - len, "%.3f %.3f\n",
                                (double)lm->pt[i].x, (double)lm->pt[i].y);
    snprintf(s + len, cap - len, "}\n");
    *out = s;
    return FT_OK;
}

ft_status ft_landmarks_format_pts(const ft_landmarks *lm, char **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__landmarks_format_pts_impl(lm, out), seq);
}

static ft_status ft__landmarks_format_json_impl(const ft_landmarks *lms, const ft_rect *boxes,
                                   int n, char **out)
{
    size_t cap, len = 0;
    char *s;
    int f, i;
    if (!out || n < 0 || (n > 0 && !lms))
        return FT_ERR_INVALID_ARG;
    for (f = 0; f < n; f++) {
        if (ft__points_writable(&lms[f]) != FT_OK)
            return FT_ERR_RANGE;
        if (boxes && !(ft__writable(boxes[f].x) && ft__writable(boxes[f].y) &&
                       ft__writable(boxes[f].w) && ft__writable(boxes[f].h)))
            return ft__fail(FT_ERR_RANGE, "box %d is not finite or past %g", f + 1,
                            FT__COORD_MAX);
    }
    cap = 32 + (size_t)n * (128 + (size_t)FT_NLANDMARKS * 40);
    s = malloc(cap);
    if (!s)
        return FT_ERR_NOMEM;
    len += (size_t)snprintf(s + len, cap - len, "{\"faces\":[");
    for (f = 0; f < n; f++) {
        ft_rect b = boxes ? boxes[f] : ft_landmarks_bbox(&lms[f]);
        len += (size_t)snprintf(s + len, cap - len,
                                "%s{\"box\":[%.2f,%.2f,%.2f,%.2f],\"points\":[",
                                f ? "," : "", (double)b.x, (double)b.y,
                                (double)b.w, (double)b.h);
        for (i = 0; i < FT_NLANDMARKS; i++)
            len += (size_t)snprintf(s + len, cap - len, "%s[%.3f,%.3f]",
                                    i ? "," : "", (double)lms[f].pt[i].x,
                                    (double)lms[f].pt[i].y);
        len += (size_t)snprintf(s + len, cap - len, "]}");
    }
    snprintf(s + len, cap - len, "]}\n");
    *out = s;
    return FT_OK;
}

ft_status ft_landmarks_format_json(const ft_landmarks *lms, const ft_rect *boxes,
                                   int n, char **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__landmarks_format_json_impl(lms, boxes, n, out), seq);
}
