/* bench_shape: accuracy and speed of the ASM on ../shared/faces300w/val.
 *
 *   bench_shape [--data DIR] [--model FILE] [--limit N] [--repeat R] [--quick]
 *               [--worst]
 *
 * For every face (NAME.jpg + NAME.pts, index.csv for the 300-W detector
 * box) it fits the model (a) from the 300-W detector box, (b) from the box
 * of facetoon's own detector (ft_detect; a missed face is a failure), each
 * with the component weights and with all weights 1, and prints mean and
 * median NME (mean point error / |g36 - g45|), the failure rate (NME > 0.10)
 * and the mean CPU time per fit (ft_shape_fit only, thread CPU clock,
 * best of R repeats). (b) takes the detection nearest the annotated face;
 * the two "largest face" rows take what `landmarks` takes, the largest
 * detection wherever it lies, fitted from its box (ft_shape_fit) and as
 * `landmarks` fits it (ft_shape_fit_face: other boxes of the face tried
 * where the fit is unsure; its time includes their detection). --quick runs only the first row (300-W box, weights),
 * for tuning; --worst lists the faces with NME > 0.10 of the weighted rows. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "facetoon/facetoon.h"
#include "bench_common.h"
#include "bench_faces.h"

#define MAXF 4096

typedef struct {
    double nme[MAXF];
    double comp[5];     /* sums of the per-component NME */
    int n, fail, missed;
    double ms;
    long fits;
} run_t;

static double nme_of(const ft_landmarks *p, const ft_landmarks *g)
{
    double s = 0, io = hypot(g->pt[36].x - g->pt[45].x, g->pt[36].y - g->pt[45].y);
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++)
        s += hypot(p->pt[i].x - g->pt[i].x, p->pt[i].y - g->pt[i].y);
    return s / FT_NLANDMARKS / io;
}

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void report(const char *name, run_t *r)
{
    double mean = 0, med;
    int i;
    for (i = 0; i < r->n; i++)
        mean += r->nme[i];
    mean = r->n ? mean / r->n : 0;
    qsort(r->nme, (size_t)r->n, sizeof(double), cmpd);
    med = r->n ? r->nme[r->n / 2] : 0;
    printf("%-34s faces %3d  NME mean %.4f  median %.4f  failures %d (%.1f%%, %d missed)  %.2f ms CPU/fit\n",
           name, r->n + r->missed, mean, med, r->fail + r->missed,
           100.0 * (r->fail + r->missed) / (r->n + r->missed > 0 ? r->n + r->missed : 1),
           r->missed, r->fits ? r->ms / r->fits : 0);
    if (r->n)
        printf("%-34s   eyes %.4f  mouth %.4f  brows %.4f  nose %.4f  jaw %.4f\n", "",
               r->comp[0] / r->n, r->comp[1] / r->n, r->comp[2] / r->n,
               r->comp[3] / r->n, r->comp[4] / r->n);
}

/* NME of the points of each component: eyes, mouth, brows, nose, jaw */
static void comp_nme(const ft_landmarks *p, const ft_landmarks *g, double *c)
{
    static const int lo[5] = {36, 48, 17, 27, 0}, hi[5] = {47, 67, 26, 35, 16};
    double io = hypot(g->pt[36].x - g->pt[45].x, g->pt[36].y - g->pt[45].y);
    int k, i;
    for (k = 0; k < 5; k++) {
        double s = 0;
        for (i = lo[k]; i <= hi[k]; i++)
            s += hypot(p->pt[i].x - g->pt[i].x, p->pt[i].y - g->pt[i].y);
        c[k] = s / (hi[k] - lo[k] + 1) / io;
    }
}

static void add(run_t *r, double nme, double ms, const double *comp)
{
    int k;
    for (k = 0; k < 5; k++)
        r->comp[k] += comp[k];
    if (r->n < MAXF)
        r->nme[r->n++] = nme;
    if (nme > 0.10)
        r->fail++;
    r->ms += ms;
    r->fits++;
}

/* Fit `repeat` times, keep the least CPU time; add the NME to the run (or
 * count a miss), and name the face when label is set and it fails. With a
 * face: ft_shape_fit_face from it (det: the candidates' detector, NULL for
 * the plain fit from the face's box); else ft_shape_fit from box / eyes. */
static void timed_fit(const ft_shape_model *m, const ft_image *img, const ft_rect *box,
                      const ft_point *eyes, const ft_detector *det, const ft_face *face,
                      const ft_fit_opts *fo, int repeat, const ft_landmarks *gt,
                      run_t *run, const char *label, const char *name)
{
    ft_landmarks out;
    double best = 1e30;
    int r;
    for (r = 0; r < repeat; r++) {
        double t0 = ft_bench_cpu_ms(), dt;
        ft_status st = face ? ft_shape_fit_face(m, det, img, face, fo, &out, NULL)
                            : ft_shape_fit(m, img, box, eyes, fo, &out);
        if (st != FT_OK)
            break;
        dt = ft_bench_cpu_ms() - t0;
        if (dt < best)
            best = dt;
    }
    if (best < 1e30) {
        double e = nme_of(&out, gt), c[5];
        comp_nme(&out, gt, c);
        if (label && e > 0.10)
            printf("%s: %s NME %.3f\n", label, name, e);
        add(run, e, best, c);
    } else {
        run->missed++;
    }
}

int main(int argc, char **argv)
{
    const char *dir = FT_SHARED_DIR "/faces300w/val", *model = NULL;
    int limit = 0, repeat = 1, quick = 0, worst = 0, i, nfaces = 0, wi;
    int method = FT_FIT_AUTO;
    char path[4096], line[1024];
    FILE *idx;
    ft_shape_model *m;
    ft_detector *det = NULL;
    static run_t runs[7];
    const char *names[7] = {"300-W box, weights", "300-W box, all weights 1",
                            "facetoon detector, weights",
                            "facetoon detector, all weights 1",
                            "facetoon detector, no eyes",
                            "largest face, box fit",
                            "largest face, ft_shape_fit_face"};
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--data") && i + 1 < argc) dir = argv[++i];
        else if (!strcmp(argv[i], "--model") && i + 1 < argc) model = argv[++i];
        else if (!strcmp(argv[i], "--limit") && i + 1 < argc) limit = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--worst")) worst = 1;
        else if (!strcmp(argv[i], "--method") && i + 1 < argc) {
            i++;
            method = !strcmp(argv[i], "asm") ? FT_FIT_ASM
                     : !strcmp(argv[i], "ert") ? FT_FIT_ERT : FT_FIT_AUTO;
        } else {
            fprintf(stderr, "usage: bench_shape [--data DIR] [--model FILE] [--limit N] [--repeat R] [--quick] [--worst] [--method asm|ert|auto]\n");
            return 2;
        }
    }
    if (repeat < 1)
        repeat = 1;
    if (ft_shape_model_load(model, &m) != FT_OK) {
        fprintf(stderr, "bench_shape: model: %s\n", ft_last_error());
        return 1;
    }
    if (!quick && ft_detector_load(NULL, &det) != FT_OK) {
        printf("facetoon detector unavailable (%s): detector rows skipped\n", ft_last_error());
        det = NULL;
    }
    snprintf(path, sizeof path, "%s/index.csv", dir);
    idx = fopen(path, "r");
    if (!idx) {
        printf("SKIP: %s is absent\n", path);
        ft_shape_model_destroy(m);
        return 0;
    }
    while (fgets(line, sizeof line, idx)) {
        char *f[32];
        int nf = 0;
        ft_image *img = NULL;
        ft_landmarks gt;
        ft_rect box;
        nf = ft_bench_csv_fields(line, f, 32);
        if (nf < 14 || !strcmp(f[0], "name"))
            continue;
        if (limit && nfaces >= limit)
            break;
        if (!ft_bench_load_face(dir, f[0], &gt, &img))
            continue;
        nfaces++;
        box.x = (float)atof(f[nf - 4]);
        box.y = (float)atof(f[nf - 3]);
        box.w = (float)atof(f[nf - 2]) - box.x;
        box.h = (float)atof(f[nf - 1]) - box.y;
        for (wi = 0; wi < (quick ? 1 : 2); wi++) {
            ft_fit_opts fo;
            ft_fit_opts_init(&fo);
            fo.use_weights = wi == 0;
            fo.box_kind = FT_BOX_300W;
            fo.method = method;
            timed_fit(m, img, &box, NULL, NULL, NULL, &fo, repeat, &gt, &runs[wi],
                      worst && wi == 0 ? "worst" : NULL, f[0]);
        }
        if (det) {
            ft_detect_opts dop;
            ft_face *faces = NULL;
            int n = 0, pick;
            ft_detect_opts_init(&dop);
            dop.find_eyes = 1;
            if (ft_detect(det, img, &dop, &faces, &n) != FT_OK)
                n = 0;
            pick = ft_bench_pick_face(faces, n, &gt);
            for (wi = 0; wi < 3; wi++) {
                ft_fit_opts fo;
                if (pick < 0) {
                    runs[2 + wi].missed++;
                    continue;
                }
                ft_fit_opts_init(&fo);
                fo.use_weights = wi != 1;
                fo.box_kind = FT_BOX_DETECTOR;
                fo.method = method;
                fo.angle = faces[pick].angle;
                timed_fit(m, img, &faces[pick].box,
                          faces[pick].has_eyes && wi != 2 ? faces[pick].eye : NULL, NULL, NULL, &fo,
                          repeat, &gt, &runs[2 + wi],
                          worst && wi == 0 ? "worst (detector)" : NULL, f[0]);
            }
            ft_faces_free(faces);
            /* what `landmarks` and the pipeline give: the largest face of
             * the product's detection, wherever it is, fitted from its box
             * alone and with ft_shape_fit_face's check of other boxes */
            ft_detect_opts_init(&dop);
            for (wi = 0; wi < 2; wi++) {
                ft_fit_opts fo;
                ft_fit_opts_init(&fo);
                fo.method = method;
                dop.find_eyes = ft_shape_fit_method(m, &fo) == FT_FIT_ASM;
                if (wi == 0 && (ft_detect(det, img, &dop, &faces, &n) != FT_OK || n == 0)) {
                    runs[5].missed++;
                    runs[6].missed++;
                    break;
                }
                timed_fit(m, img, NULL, NULL, wi ? det : NULL, &faces[0], &fo, repeat, &gt,
                               &runs[5 + wi], worst ? names[5 + wi] : NULL, f[0]);
            }
            if (n > 0)
                ft_faces_free(faces);
            faces = NULL;
        }
        ft_image_destroy(img);
    }
    fclose(idx);
    {
        ft_shape_model_info info;
        ft_shape_model_get_info(m, &info);
        printf("model: %d modes (%.1f%% variance), %d levels, %d training shapes; "
               "%d faces from %s\n", info.n_modes, 100 * info.variance_kept,
               info.n_levels, info.n_train, nfaces, dir);
    }
    for (i = 0; i < (det ? 7 : quick ? 1 : 2); i++)
        report(names[i], &runs[i]);
    ft_detector_destroy(det);
    ft_shape_model_destroy(m);
    return 0;
}
