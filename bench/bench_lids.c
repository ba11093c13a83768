/* bench_lids: does the landmark fit follow closed eyes?
 *
 *   bench_lids --data DIR [--model M] [--levels 1,0.75,0.5,0.25,0] [--max N]
 *              [--only NAME,...] [--size N] [--method auto|ert|asm] [--dump FILE]
 *              [--chain] [--lower] [--draw DIR] [--draw-max K]
 *
 * DIR is a 300-W style folder (index.csv, NAME.jpg + NAME.pts). Public API
 * only: what `facetoon landmarks` and `render --style photo` do.
 *
 * 1. Synthetic closures with exact truth. For every face the rig is built
 *    from the ANNOTATED points (ft_rig_from_landmarks), and for each level
 *    c the photo is rendered with both eye_open = c (every other parameter
 *    neutral: the photo style is the warp alone); the truth of that frame
 *    is ft_animator_landmarks. On each frame the detector runs and the
 *    detection nearest the truth is fitted as `landmarks` fits
 *    (ft_shape_fit_face, default options; "fit" rows), and the driver's
 *    path is measured too: ft_shape_track from the open frame's (c = 1)
 *    fit ("track" rows; --chain: from the previous level's tracked points
 *    instead, levels in the order given, as a blink's frames come).
 *    The rig's closed eye (eye_open 0) has its upper margin on the corner
 *    line and the lower lid where it was: an eye whose lower lid lies well
 *    below the corners still shows a band of eyeball (the true opening at
 *    c = 0 is about a third of the open one on the held-out faces).
 *    --lower moves the lower lid too (lower_lid = c: at 0 both margins on
 *    the corner line, a fully shut eye).
 *    A face the rig refuses or the detector misses on any frame is left
 *    out of every level (counted), so every level has the same faces.
 * 2. Real narrow eyes: the fit on the un-rendered photo against the
 *    annotation, all faces, and the faces whose narrower annotated eye
 *    opening is below 0.2.
 *
 * Eye opening (per eye): (|37-41| + |38-40|) / 2 / |36-39| (the other eye
 * 43-47, 44-46, 42-45). Eye NME: mean error of points 36-47 over the
 * truth's |36-45|; the same of the upper-lid points (37, 38, 43, 44), the
 * lower lid's (40, 41, 46, 47) and the corners (36, 39, 42, 45). A fit
 * whose eye NME exceeds 0.10 is a failure: counted, kept in the eye NME
 * mean, left out of the opening figures (as /tmp/l12/opening.py). Per
 * level: eye NME (mean, median, by part), failures, mean true and fitted
 * opening (both eyes), their ratio, and "followed": the drop of the
 * fitted opening from the open frame's fit over the drop of the true one
 * (1 = the fit closes as far as the lid, 0 = not at all); per path the
 * slope and Pearson r of the fitted opening against the true one over
 * every level, face and eye (and each eye alone).
 *
 * --dump FILE: one line per face and row, for comparing two models face
 * by face (bench/lids_paired.py A B):
 *   NAME PATH LEVEL eye_nme nme true_open0 true_open1 fit_open0 fit_open1
 *   conf x36 y36 ... x47 y47 tx36 ty36 ... tx47 ty47
 * PATH is photo (LEVEL 1), fit or track; conf is ft_shape_track's on
 * track lines, else -1; x, y the fitted eye points, tx, ty the truth's
 * (the annotation on photo lines).
 * --method sets ft_fit_opts.method of the fit and the track (default auto,
 * the product's). --only runs only the faces named (index.csv names). --size N first
 * resizes each photo and its annotation so the longer side is N (as
 * `render --size N`, ft_image_resize; default: the photo's own size).
 * --draw DIR writes for the first K (--draw-max, default 6) faces a PNG
 * of the eye region at every level (5x, nearest, the levels top to
 * bottom): truth green +, fit red x, track blue x. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "facetoon/facetoon.h"
#include "bench_common.h"
#include "bench_faces.h"

#define MAXL 16
enum { P_FIT = 0, P_TRACK, NPATH };

typedef struct {
    double eye_nme, nme, topen[2], fopen[2];
    double part[3];          /* eye NME of the upper lids, lower lids, corners */
    float conf;
    ft_landmarks fit, truth;
} rec_t;

typedef struct {
    char name[128];
    int part1;               /* rendered at every level and found */
    double narrow;           /* min annotated opening */
    int photo_ok;
    rec_t photo;
    rec_t open;              /* the open frame's fit (the track's start) */
    rec_t lv[NPATH][MAXL];
} face_t;

static double dist(const ft_landmarks *l, int a, int b)
{
    return hypot(l->pt[a].x - l->pt[b].x, l->pt[a].y - l->pt[b].y);
}

static double opening(const ft_landmarks *l, int eye)
{
    int a = 36 + 6 * eye;
    double w = dist(l, a, a + 3);
    return w > 0 ? (dist(l, a + 1, a + 5) + dist(l, a + 2, a + 4)) / 2 / w : 0;
}

static void score(const ft_landmarks *fit, const ft_landmarks *truth, float conf, rec_t *r)
{
    double io = dist(truth, 36, 45), se = 0, sa = 0;
    int i;
    r->part[0] = r->part[1] = r->part[2] = 0;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double d = hypot(fit->pt[i].x - truth->pt[i].x, fit->pt[i].y - truth->pt[i].y);
        sa += d;
        if (i >= 36 && i <= 47) {
            int k = (i - 36) % 6;   /* 0, 3 corners; 1, 2 upper; 4, 5 lower */
            se += d;
            r->part[k == 0 || k == 3 ? 2 : k < 3 ? 0 : 1] += d / 4 / io;
        }
    }
    r->eye_nme = se / 12 / io;
    r->truth = *truth;
    r->nme = sa / FT_NLANDMARKS / io;
    for (i = 0; i < 2; i++) {
        r->topen[i] = opening(truth, i);
        r->fopen[i] = opening(fit, i);
    }
    r->conf = conf;
    r->fit = *fit;
}

/* Detect on img, take the detection nearest `near` (bench_faces.h), fit
 * it as `landmarks` does. 0 when no detection qualifies or the fit fails. */
static ft_fit_method g_method = FT_FIT_AUTO;   /* --method */

static int detect_fit(const ft_shape_model *m, const ft_detector *det, const ft_image *img,
                      const ft_landmarks *near, ft_landmarks *out)
{
    ft_detect_opts dop;
    ft_fit_opts fo;
    ft_face *faces = NULL;
    int n = 0, pick, ok = 0;
    ft_fit_opts_init(&fo);
    fo.box_kind = FT_BOX_DETECTOR;
    fo.method = g_method;
    ft_detect_opts_init(&dop);
    /* the eyes are for the ASM's start; the cascade starts from the box */
    dop.find_eyes = ft_shape_fit_method(m, &fo) == FT_FIT_ASM;
    if (ft_detect(det, img, &dop, &faces, &n) != FT_OK) {
        faces = NULL;
        n = 0;
    }
    pick = ft_bench_pick_face(faces, n, near);
    if (pick >= 0)
        ok = ft_shape_fit_face(m, det, img, &faces[pick], &fo, out, NULL) == FT_OK;
    if (faces)
        ft_faces_free(faces);
    return ok;
}

/* ---- figures -------------------------------------------------------- */

typedef struct {
    double sx, sy, sxx, syy, sxy;
    long n;
} lin_t;

static void lin_add(lin_t *l, double x, double y)
{
    l->sx += x;
    l->sy += y;
    l->sxx += x * x;
    l->syy += y * y;
    l->sxy += x * y;
    l->n++;
}

static void lin_get(const lin_t *l, double *slope, double *r)
{
    double n = (double)l->n, cxx, cyy, cxy;
    *slope = *r = NAN;
    if (l->n < 3)
        return;
    cxx = l->sxx - l->sx * l->sx / n;
    cyy = l->syy - l->sy * l->sy / n;
    cxy = l->sxy - l->sx * l->sy / n;
    if (cxx > 0)
        *slope = cxy / cxx;
    if (cxx > 0 && cyy > 0)
        *r = cxy / sqrt(cxx * cyy);
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static int failed(const rec_t *r)
{
    return !(r->eye_nme <= 0.10);
}

static void report_path(const char *title, face_t *fs, int nf, int path, const float *lv,
                        int nl)
{
    lin_t all, eye[2];
    double slope, r, s0, r0, s1, r1, *med = malloc((size_t)(nf ? nf : 1) * sizeof *med);
    int l, i, k;
    if (!med)
        return;
    memset(&all, 0, sizeof all);
    memset(eye, 0, sizeof eye);
    printf("\n%s\n", title);
    printf("| level | faces | eye NME | median | upper / lower / corners | failures | true opening | fitted opening | fitted / true | followed |%s\n",
           path == P_TRACK ? " conf < 0.5 |" : "");
    printf("|---|---|---|---|---|---|---|---|---|---|%s\n", path == P_TRACK ? "---|" : "");
    for (l = 0; l < nl; l++) {
        double en = 0, to = 0, fo = 0, dt = 0, df = 0, pt[3] = {0, 0, 0};
        int n = 0, fail = 0, ne = 0, low = 0;
        for (i = 0; i < nf; i++) {
            const rec_t *q = &fs[i].lv[path][l], *o = &fs[i].open;
            if (!fs[i].part1)
                continue;
            med[n++] = q->eye_nme;
            en += q->eye_nme;
            for (k = 0; k < 3; k++)
                pt[k] += q->part[k];
            if (path == P_TRACK && q->conf < FT_TRACK_REDETECT)
                low++;
            if (failed(q) || failed(o)) {
                fail += failed(q);
                continue;
            }
            for (k = 0; k < 2; k++) {
                to += q->topen[k];
                fo += q->fopen[k];
                dt += o->topen[k] - q->topen[k];
                df += o->fopen[k] - q->fopen[k];
                lin_add(&all, q->topen[k], q->fopen[k]);
                lin_add(&eye[k], q->topen[k], q->fopen[k]);
                ne++;
            }
        }
        if (!n)
            continue;
        qsort(med, (size_t)n, sizeof *med, cmpd);
        printf("| %.2f | %d | %.4f | %.4f | %.4f / %.4f / %.4f | %d | %.3f | %.3f | %.2f |",
               lv[l], n, en / n, n % 2 ? med[n / 2] : 0.5 * (med[n / 2 - 1] + med[n / 2]),
               pt[0] / n, pt[1] / n, pt[2] / n, fail,
               ne ? to / ne : NAN, ne ? fo / ne : NAN, to > 0 ? fo / to : NAN);
        if (fabs(dt) > 1e-3 * (ne ? ne : 1))
            printf(" %.2f |", df / dt);
        else
            printf(" - |");
        if (path == P_TRACK)
            printf(" %d |", low);
        printf("\n");
    }
    lin_get(&all, &slope, &r);
    lin_get(&eye[0], &s0, &r0);
    lin_get(&eye[1], &s1, &r1);
    printf("fitted opening against the true one, every level, face and eye (%ld eyes): "
           "slope %.3f, r %.3f; image-left eye %.3f / %.3f, image-right eye %.3f / %.3f\n",
           all.n, slope, r, s0, r0, s1, r1);
    free(med);
}

static void report_photo(face_t *fs, int nf)
{
    lin_t all;
    double slope, r, en_all = 0, en_n = 0, en_o = 0, t_n = 0, f_n = 0;
    int i, k, n = 0, fail = 0, nn = 0, no = 0, ne_n = 0, missed = 0;
    memset(&all, 0, sizeof all);
    for (i = 0; i < nf; i++) {
        const rec_t *q = &fs[i].photo;
        if (!fs[i].photo_ok) {
            missed++;
            continue;
        }
        n++;
        en_all += q->eye_nme;
        if (failed(q)) {
            fail++;
            continue;
        }
        for (k = 0; k < 2; k++) {
            lin_add(&all, q->topen[k], q->fopen[k]);
            if (q->topen[k] < 0.2) {
                t_n += q->topen[k];
                f_n += q->fopen[k];
                ne_n++;
            }
        }
        if (fs[i].narrow < 0.2) {
            en_n += q->eye_nme;
            nn++;
        } else {
            en_o += q->eye_nme;
            no++;
        }
    }
    lin_get(&all, &slope, &r);
    printf("\nReal photos (un-rendered, against the annotation): %d faces fitted, %d missed "
           "by the detector (left out)\n", n, missed);
    printf("  eye NME %.4f (all %d), failures (eye NME > 0.10) %d\n", n ? en_all / n : NAN, n,
           fail);
    printf("  fitted opening against the annotated one (%ld eyes of the %d faces that did not "
           "fail): slope %.3f, r %.3f\n", all.n, n - fail, slope, r);
    printf("  faces with an annotated eye opening below 0.2: %d, eye NME %.4f; the others %d, "
           "eye NME %.4f (failures left out)\n", nn, nn ? en_n / nn : NAN, no,
           no ? en_o / no : NAN);
    printf("  eyes annotated below 0.2: %d, mean annotated opening %.3f, fitted %.3f\n", ne_n,
           ne_n ? t_n / ne_n : NAN, ne_n ? f_n / ne_n : NAN);
}

static void dump_rec(FILE *df, const char *name, const char *path, double level,
                     const rec_t *q)
{
    int i;
    fprintf(df, "%s %s %.4g %.6f %.6f %.6f %.6f %.6f %.6f %.4f", name, path, level, q->eye_nme,
            q->nme, q->topen[0], q->topen[1], q->fopen[0], q->fopen[1], q->conf);
    for (i = 36; i <= 47; i++)
        fprintf(df, " %.2f %.2f", q->fit.pt[i].x, q->fit.pt[i].y);
    for (i = 36; i <= 47; i++)
        fprintf(df, " %.2f %.2f", q->truth.pt[i].x, q->truth.pt[i].y);
    fprintf(df, "\n");
}

/* ---- pictures ------------------------------------------------------- */

#define ZOOM 5

/* A plus (cross 0) or an x (cross 1) at image point (x, y) of a tile whose
 * top-left pixel is (x0, y0). */
static void mark(ft_image *im, double x, double y, int x0, int y0, const uint8_t *rgb,
                 int cross)
{
    int cx = (int)lrint((x - x0 + 0.5) * ZOOM - 0.5), cy = (int)lrint((y - y0 + 0.5) * ZOOM - 0.5);
    int d, c;
    for (d = -4; d <= 4; d++) {
        int px[2] = {cx + d, cross ? cx + d : cx}, py[2] = {cross ? cy + d : cy, cross ? cy - d : cy + d};
        for (c = 0; c < 2; c++)
            if (px[c] >= 0 && py[c] >= 0 && px[c] < im->width && py[c] < im->height)
                memcpy(ft_image_px(im, px[c], py[c]), rgb, 3);
    }
}

/* One tile: the eye region of frame (rectangle x0, y0, w, h), zoomed, with
 * the points of the three sets marked. */
static void tile(ft_image *sheet, int oy, const ft_image *frame, int x0, int y0, int w, int h,
                 const ft_landmarks *truth, const ft_landmarks *fit, const ft_landmarks *trk)
{
    static const uint8_t green[3] = {0, 255, 0}, red[3] = {255, 0, 0}, blue[3] = {40, 120, 255};
    ft_image t = ft_image_view(sheet, 0, oy, w * ZOOM, h * ZOOM);
    int x, y, i;
    for (y = 0; y < h * ZOOM; y++)
        for (x = 0; x < w * ZOOM; x++) {
            int sx = x0 + x / ZOOM, sy = y0 + y / ZOOM;
            uint8_t *q = ft_image_px(&t, x, y);
            if (sx < 0 || sy < 0 || sx >= frame->width || sy >= frame->height)
                q[0] = q[1] = q[2] = 0;
            else
                memcpy(q, ft_image_px(frame, sx, sy), 3);
        }
    for (i = 36; i <= 47; i++) {
        if (trk)
            mark(&t, trk->pt[i].x, trk->pt[i].y, x0, y0, blue, 1);
        if (fit)
            mark(&t, fit->pt[i].x, fit->pt[i].y, x0, y0, red, 1);
        mark(&t, truth->pt[i].x, truth->pt[i].y, x0, y0, green, 0);
    }
}

/* ---- main ----------------------------------------------------------- */

static void usage(void)
{
    fprintf(stderr, "usage: bench_lids --data DIR [--model M] [--levels 1,0.75,0.5,0.25,0] "
                    "[--max N] [--only NAME,...] [--size N] [--method auto|ert|asm] [--dump FILE] "
                    "[--chain] [--lower] [--draw DIR] "
                    "[--draw-max K]\n");
}

int main(int argc, char **argv)
{
    const char *dir = NULL, *model = NULL, *levels = "1,0.75,0.5,0.25,0", *dump = NULL;
    const char *draw = NULL, *only = NULL;
    int max = 0, chain = 0, lower = 0, size = 0, draw_max = 6, nl = 0, nf = 0, cap = 0, i, j, l;
    int moved_faces = 0, rig_refused = 0, det_missed = 0, drawn = 0, same_photo = 0, n_open_frames = 0;
    double worst_truth = 0, worst_other = 0, sum_dev = 0, t0 = ft_bench_now_ms(), c0 = ft_bench_cpu_ms();
    long frames = 0;
    float lv[MAXL];
    char path[4096], line[1024];
    FILE *idx, *df = NULL;
    ft_shape_model *m = NULL;
    ft_detector *det = NULL;
    face_t *fs = NULL;

    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--data") && i + 1 < argc) dir = argv[++i];
        else if (!strcmp(argv[i], "--model") && i + 1 < argc) model = argv[++i];
        else if (!strcmp(argv[i], "--levels") && i + 1 < argc) levels = argv[++i];
        else if (!strcmp(argv[i], "--max") && i + 1 < argc) max = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--dump") && i + 1 < argc) dump = argv[++i];
        else if (!strcmp(argv[i], "--chain")) chain = 1;
        else if (!strcmp(argv[i], "--lower")) lower = 1;
        else if (!strcmp(argv[i], "--method") && i + 1 < argc) {
            i++;
            if (!strcmp(argv[i], "auto")) g_method = FT_FIT_AUTO;
            else if (!strcmp(argv[i], "ert")) g_method = FT_FIT_ERT;
            else if (!strcmp(argv[i], "asm")) g_method = FT_FIT_ASM;
            else {
                usage();
                return 2;
            }
        }
        else if (!strcmp(argv[i], "--size") && i + 1 < argc) size = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--draw") && i + 1 < argc) draw = argv[++i];
        else if (!strcmp(argv[i], "--draw-max") && i + 1 < argc) draw_max = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
        else {
            usage();
            return 2;
        }
    }
    if (!dir) {
        usage();
        return 2;
    }
    {
        const char *s = levels;
        char *e;
        while (*s && nl < MAXL) {
            double v = strtod(s, &e);
            if (e == s || !(v >= 0 && v <= 2)) {
                fprintf(stderr, "bench_lids: bad --levels %s (numbers 0..2)\n", levels);
                return 2;
            }
            lv[nl++] = (float)v;
            s = *e == ',' ? e + 1 : e;
            if (*e && *e != ',') {
                fprintf(stderr, "bench_lids: bad --levels %s\n", levels);
                return 2;
            }
        }
        if (!nl || *s) {
            fprintf(stderr, "bench_lids: bad --levels %s (at most %d)\n", levels, MAXL);
            return 2;
        }
    }
    if (ft_shape_model_load(model, &m) != FT_OK) {
        fprintf(stderr, "bench_lids: model: %s\n", ft_last_error());
        return 1;
    }
    if (ft_detector_load(NULL, &det) != FT_OK) {
        fprintf(stderr, "bench_lids: detector: %s\n", ft_last_error());
        return 1;
    }
    if (dump && !(df = fopen(dump, "w"))) {
        fprintf(stderr, "bench_lids: cannot write %s\n", dump);
        return 1;
    }
    snprintf(path, sizeof path, "%s/index.csv", dir);
    idx = fopen(path, "r");
    if (!idx) {
        printf("SKIP: %s is absent\n", path);
        return 0;
    }
    while (fgets(line, sizeof line, idx)) {
        char *f[32];
        int nfld = ft_bench_csv_fields(line, f, 32), ok = 1;
        ft_image *img = NULL, *rgb = NULL, *frame[MAXL + 1] = {NULL};
        ft_landmarks gt, truth[MAXL + 1], fit[MAXL + 1], trk[MAXL], open_fit, from;
        ft_rig rig;
        ft_animator *an = NULL;
        face_t *F;
        if (nfld < 2 || !strcmp(f[0], "name"))
            continue;
        if (only) {   /* f[0] as a whole item of the comma list */
            const char *q = only;
            size_t len = strlen(f[0]);
            while ((q = strstr(q, f[0])) && ((q != only && q[-1] != ',') ||
                                            (q[len] && q[len] != ',')))
                q++;
            if (!q)
                continue;
        }
        if (max && nf >= max)
            break;
        if (!ft_bench_load_face(dir, f[0], &gt, &img))
            continue;
        if (size > 0) {   /* as render --size: the photo and its points */
            ft_image *sized = NULL;
            if (ft_image_resize(img, size, &sized, &gt) != FT_OK) {
                fprintf(stderr, "bench_lids: %s: %s\n", f[0], ft_last_error());
                return 1;
            }
            ft_image_destroy(img);
            img = sized;
        }
        if (nf == cap) {
            face_t *g = realloc(fs, (size_t)(cap = cap ? 2 * cap : 512) * sizeof *fs);
            if (!g) {
                fprintf(stderr, "bench_lids: out of memory\n");
                return 1;
            }
            fs = g;
        }
        F = &fs[nf++];
        memset(F, 0, sizeof *F);
        snprintf(F->name, sizeof F->name, "%s", f[0]);
        F->narrow = fmin(opening(&gt, 0), opening(&gt, 1));

        /* 2: the photo as it is */
        {
            ft_landmarks p;
            if (detect_fit(m, det, img, &gt, &p)) {
                F->photo_ok = 1;
                score(&p, &gt, -1, &F->photo);
                if (df)
                    dump_rec(df, F->name, "photo", 1, &F->photo);
            }
        }

        /* 1: the rendered closures; frame[nl] is the open frame */
        if (ft_image_convert(img, 3, &rgb) != FT_OK) {
            fprintf(stderr, "bench_lids: %s: %s\n", F->name, ft_last_error());
            return 1;
        }
        if (ft_rig_from_landmarks(&gt, rgb->width, rgb->height, &rig) != FT_OK ||
            ft_animator_create(&rig, rgb->width, rgb->height, &an) != FT_OK) {
            rig_refused++;
            ok = 0;
        }
        for (j = 0; ok && j <= nl; j++) {
            ft_rig_params p;
            l = j == 0 ? nl : j - 1;   /* the open frame first */
            ft_rig_params_neutral(&p);
            p.eye_open[0] = p.eye_open[1] = l < nl ? lv[l] : 1.0f;
            if (lower)
                p.lower_lid[0] = p.lower_lid[1] = p.eye_open[0];
            if (ft_image_create(rgb->width, rgb->height, 3, &frame[l]) != FT_OK) {
                fprintf(stderr, "bench_lids: out of memory\n");
                return 1;
            }
            if (l < nl && lv[l] == 1.0f) {  /* the open frame again: the same fit */
                if (ft_image_copy_pixels(frame[nl], frame[l]) != FT_OK)
                    return 1;
                truth[l] = truth[nl];
                fit[l] = fit[nl];
                continue;
            }
            if (ft_animator_render(an, rgb, &p, NULL, frame[l]) != FT_OK) {
                fprintf(stderr, "bench_lids: %s: render: %s\n", F->name, ft_last_error());
                return 1;
            }
            ft_animator_landmarks(an, &p, &truth[l]);
            frames++;
            if (!detect_fit(m, det, frame[l], &truth[l], &fit[l])) {
                det_missed++;
                ok = 0;
            }
        }
        if (ok) {
            int y, same = 1;
            double dt = 0;
            for (y = 0; y < rgb->height && same; y++)
                same = !memcmp(ft_image_px(rgb, 0, y), ft_image_px(frame[nl], 0, y),
                               (size_t)rgb->width * 3);
            same_photo += same;
            n_open_frames++;
            for (i = 0; i < FT_NLANDMARKS; i++) {
                double d = hypot(truth[nl].pt[i].x - gt.pt[i].x, truth[nl].pt[i].y - gt.pt[i].y);
                if (i >= 36 && i <= 47)
                    dt = fmax(dt, d);
                else
                    worst_other = fmax(worst_other, d);
                if (i >= 36 && i <= 47)
                    sum_dev += d / dist(&gt, 36, 45) / 12;
            }
            moved_faces += dt > 1.0;
            worst_truth = fmax(worst_truth, dt);
            open_fit = fit[nl];
            score(&open_fit, &truth[nl], -1, &F->open);
            from = open_fit;
            for (l = 0; l < nl; l++) {
                ft_fit_opts fo;
                float conf = 0;
                ft_fit_opts_init(&fo);
                fo.method = g_method;
                if (ft_shape_track(m, frame[l], &from, &fo, &trk[l], &conf) != FT_OK) {
                    /* the driver would re-detect: the fit from the box */
                    trk[l] = fit[l];
                    conf = 0;
                }
                score(&fit[l], &truth[l], -1, &F->lv[P_FIT][l]);
                score(&trk[l], &truth[l], conf, &F->lv[P_TRACK][l]);
                if (chain)
                    from = trk[l];
                if (df) {
                    dump_rec(df, F->name, "fit", lv[l], &F->lv[P_FIT][l]);
                    dump_rec(df, F->name, "track", lv[l], &F->lv[P_TRACK][l]);
                }
            }
            F->part1 = 1;
        }
        if (ok && draw && drawn < draw_max) {
            /* the eyes of the open frame's truth, a third of their width
             * around them; the levels stacked top to bottom */
            float bx0 = 1e9f, by0 = 1e9f, bx1 = -1e9f, by1 = -1e9f, mx;
            int x0, y0, w, h;
            ft_image *sheet = NULL;
            for (i = 36; i <= 47; i++) {
                bx0 = fminf(bx0, truth[nl].pt[i].x);
                by0 = fminf(by0, truth[nl].pt[i].y);
                bx1 = fmaxf(bx1, truth[nl].pt[i].x);
                by1 = fmaxf(by1, truth[nl].pt[i].y);
            }
            mx = (bx1 - bx0) / 6;
            x0 = (int)floorf(bx0 - mx);
            w = (int)ceilf(bx1 + mx) - x0 + 1;
            h = (int)ceilf(fmaxf(by1 - by0 + 2 * mx, 0.3f * (float)w));
            y0 = (int)floorf(0.5f * (by0 + by1) - 0.5f * (float)h);
            if (ft_image_create(w * ZOOM, (h * ZOOM + 4) * nl - 4, 3, &sheet) == FT_OK) {
                for (l = 0; l < nl; l++)
                    tile(sheet, l * (h * ZOOM + 4), frame[l], x0, y0, w, h, &truth[l], &fit[l],
                         &trk[l]);
                snprintf(path, sizeof path, "%s/%s.png", draw, F->name);
                if (ft_image_save_png(sheet, path) != FT_OK)
                    fprintf(stderr, "bench_lids: %s: %s\n", path, ft_last_error());
                ft_image_destroy(sheet);
                drawn++;
            }
        }
        for (l = 0; l <= nl; l++)
            ft_image_destroy(frame[l]);
        ft_animator_destroy(an);
        ft_image_destroy(rgb);
        ft_image_destroy(img);
    }
    fclose(idx);
    if (df)
        fclose(df);
    {
        int used = 0;
        for (i = 0; i < nf; i++)
            used += fs[i].part1;
        printf("bench_lids: %d faces from %s, model %s; levels %s; method %s", nf, dir,
               model ? model : "(shipped)", levels,
               g_method == FT_FIT_ERT ? "ert" : g_method == FT_FIT_ASM ? "asm" : "auto");
        if (size > 0)
            printf("; photos resized to %d px (longer side)", size);
        printf("\n");
        printf("Rendered closures (rig from the annotation, photo style, both eyes at each level%s; "
               "the fit as `landmarks`, the track %s): %d faces used, %d refused by the rig, "
               "%d missed by the detector on a frame (left out of every level)\n",
               lower ? ", the lower lids too (--lower)" : "",
               chain ? "from the previous level's track (--chain)" : "from the open frame's fit",
               used, rig_refused, det_missed);
        printf("open frame (eyes 1): identical to the photo on %d of %d faces; its truth's eye "
               "points (the rig's lid margins) %.4f of |36-45| from the annotation on average, "
               "up to %.2g px (%d faces above 1 px; the other points up to %.2g px)\n",
               same_photo, n_open_frames, n_open_frames ? sum_dev / n_open_frames : 0,
               worst_truth, moved_faces, worst_other);
    }
    report_path("Fit on the rendered frame (ft_shape_fit_face from the frame's detection), "
                "against the rig's truth:", fs, nf, P_FIT, lv, nl);
    report_path(chain ? "Track (ft_shape_track from the previous level's track, the open frame's "
                        "fit first):"
                      : "Track (ft_shape_track from the open frame's fit, as the driver's next "
                        "frame):", fs, nf, P_TRACK, lv, nl);
    report_photo(fs, nf);
    printf("\n%ld frames rendered, detected and fitted; %.1f s wall, %.1f ms CPU per frame\n",
           frames, (ft_bench_now_ms() - t0) / 1e3, frames ? (ft_bench_cpu_ms() - c0) / frames : 0);
    free(fs);
    ft_detector_destroy(det);
    ft_shape_model_destroy(m);
    return 0;
}
