/* bench_shape_fit: variants of the regression cascade's fit on one set of
 * faces, from facetoon's own detector boxes, in one run.
 *
 *   bench_shape_fit [--data DIR] [--model FILE] [--cache FILE] [--limit N]
 *                   [--variants LIST] [--worst] [--dump FILE] [--300w]
 *
 * For every face of DIR/index.csv (NAME.jpg + NAME.pts) the detector runs
 * once (with eyes; --cache FILE keeps its boxes between runs: written when
 * absent, read when present), the detection nearest the annotated face is
 * kept as bench_shape picks it (a missed face is a failure of every
 * variant), and every variant of LIST (comma separated) fits from it:
 *
 *   default   ft_shape_fit as shipped (FT_FIT_AUTO, detector box, eyes)
 *   face      ft_shape_fit_face from the same detection without its eyes:
 *             what `landmarks` does (the detector's other boxes of the
 *             face tried where the fit ends unsure; the dump's
 *             disagreement is -1)
 *   ert       ft_shape_fit with FT_FIT_ERT
 *   asm       ft_shape_fit with FT_FIT_ASM (box and eyes)
 *   pN        the cascade, N passes (each after the first from the mean in
 *             the pose found), the image only
 *   pNm       ... the last pass on the mirrored image too, averaged
 *   pNM       ... every pass mirrored and averaged
 *   V:rT      with mirroring: a disagreement above T (x eye-corner
 *             distance) re-fits from the starts the following add, and
 *             the fit that disagrees least is kept:
 *   V:RD      ... the start turned by +-D degrees,  V:SF scaled by F and
 *             1/F,  V:UF scaled by F,  V:XF / V:YF shifted by +-F x the
 *             start's RMS radius
 *   V:aN      restart between passes aligned to points 0: all, 1: 17-67,
 *             2: 27-47;  V:cB  components refined from their own pose
 *             (bits: 1 eyes, 2 mouth, 4 brows, 8 nose);  V:KN  the
 *             model's component cascades (ert_comp.h) N times after the
 *             fit;  V:VB  ... their part flags B ignored (2: no mirrored
 *             average)
 *   V:AT      when the mirrored runs disagree by more than T: the ASM
 *             and one mirrored pass from it too, the fit that disagrees
 *             less kept;  V:BT  ... the ASM-started one kept;  V:CT  ...
 *             the two averaged;  V:PN  N
 *             passes after the ASM;  V:FT  below the B/A/C threshold and
 *             above T the ASM refines the cascade's points
 *             (ft_shape_fit_from) instead of fitting from the box;  V:uB
 *             that ASM without component weights (bits: 1 refining,
 *             2 from the box);  V:LN  the refinement from pyramid level N;
 *             V:G1  ... with the ASM's global search there;  V:ZT:zS:zS
 *             above T also from the box start scaled by each S, re-fitted,
 *             the lowest ASM match cost kept;  V:q1  T judged on the
 *             disagreement before the re-fit;  V:IN  the re-fit's ASM N
 *             iterations per level at most;  V:wF:kB  the kept ASM-started fit's
 *             points of the components B (bits FT_COMP_*; default 1, the
 *             eyes) moved F of the way to the ASM's
 *   asm+V     variant V started from the ASM's fit (the mean aligned to
 *             it); the time includes the ASM's
 *   asmL+V    ... from the ASM's coarse levels down to level L only, no
 *             re-tries;  asmLiN+V  ... N iterations per level
 *
 * Per variant: NME mean and median (mean point error over the outer eye
 * corner distance), failures (NME > 0.10 or missed), per-component NME
 * (eyes, mouth, brows, nose, jaw; means over the found faces) and thread
 * CPU ms per fit (mean and 95th percentile), as a markdown table row. For mirrored variants the
 * failures among the faces whose mirrored/unmirrored disagreement exceeds
 * a few thresholds (what a retry rule would catch). --worst names each
 * variant's failed faces; --dump FILE writes one line per face and variant
 * (name, variant, NME, disagreement (default: the fit's final one, -1
 * for the ASM), the five component NMEs, then the
 * 136 point coordinates in C99 hex floats: an exact record for comparing
 * two builds' fits). --300w fits
 * from the 300-W detector boxes of index.csv instead (FT_BOX_300W, no
 * eyes; "default" is then the ASM). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "facetoon/facetoon.h"
#include "bench_common.h"
#include "bench_faces.h"
#include "shape/ert_comp.h"

#define MAXF 4096
#define MAXV 32

typedef struct {
    char name[64];
    int asm_start;      /* start from the ASM's fit */
    int asm_level;      /* ... its levels down to this one - 1 (> 0: no cache) */
    int asm_iters;      /* ... with this many iterations per level (0: default) */
    int shipped;        /* ft_shape_fit default / asm */
    int asm_only;
    ft__ert_cfg cfg;
    double *nme, *spread, *t;
    double comp[5];
    int n, fail, missed;
    double ms;
} variant_t;

typedef struct {
    int found, has_eyes;
    ft_rect box;
    float angle;
    ft_point eye[2];
} det_t;

static int cmpd(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double nme_of(const double *p, const ft_landmarks *g, double *comp)
{
    static const int lo[5] = {36, 48, 17, 27, 0}, hi[5] = {47, 67, 26, 35, 16};
    double s = 0, io = hypot(g->pt[36].x - g->pt[45].x, g->pt[36].y - g->pt[45].y);
    int i, k;
    for (i = 0; i < FT_NLANDMARKS; i++)
        s += hypot(p[2 * i] - g->pt[i].x, p[2 * i + 1] - g->pt[i].y);
    for (k = 0; k < 5; k++) {
        double c = 0;
        for (i = lo[k]; i <= hi[k]; i++)
            c += hypot(p[2 * i] - g->pt[i].x, p[2 * i + 1] - g->pt[i].y);
        comp[k] = c / (hi[k] - lo[k] + 1) / io;
    }
    return s / FT_NLANDMARKS / io;
}

static int parse_variant(const char *s, variant_t *v)
{
    memset(v, 0, sizeof *v);
    snprintf(v->name, sizeof v->name, "%s", s);
    ft__ert_cfg_init(&v->cfg);
    v->cfg.mirror = 0;
    v->cfg.asm_blend = 0;
    if (!strcmp(s, "default")) {
        v->shipped = 1;
        return 0;
    }
    if (!strcmp(s, "ert")) {
        v->shipped = 2;
        return 0;
    }
    if (!strcmp(s, "face")) {
        v->shipped = 3;
        return 0;
    }
    if (!strcmp(s, "asm")) {
        v->asm_only = 1;
        return 0;
    }
    if (!strncmp(s, "asm+", 4)) {
        v->asm_start = 1;
        s += 4;
    } else if (!strncmp(s, "asm", 3) && s[3] >= '0' && s[3] <= '3') {
        v->asm_level = s[3] - '0' + 1;
        s += 4;
        if (*s == 'i') {        /* iterations per level */
            v->asm_iters = (int)strtol(s + 1, (char **)&s, 10);
        }
        if (*s != '+')
            return -1;
        s++;
    }
    if (s[0] != 'p' || s[1] < '1' || s[1] > '9')
        return -1;
    v->cfg.passes = s[1] - '0';
    s += 2;
    for (; *s && *s != ':'; s++) {
        if (*s == 'm')
            v->cfg.mirror = 1;
        else if (*s == 'M')
            v->cfg.mirror = 2;
        else
            return -1;
    }
    while (*s == ':') {
        char kind = s[1];
        double x = strtod(s + 2, (char **)&s);
        float(*a)[4] = v->cfg.alt;
        int n = v->cfg.n_alt;
        if (kind == 'r') {
            v->cfg.retry = (float)x;
            continue;
        }
        if (kind == 'A' || kind == 'B' || kind == 'C') { /* the ASM when disagreeing */
            v->cfg.asm_retry = (float)x;
            v->cfg.asm_pick = kind - 'A';
            v->cfg.asm_passes = 1;
            continue;
        }
        if (kind == 'w') {          /* blend towards the ASM's points */
            v->cfg.asm_blend = (float)x;
            continue;
        }
        if (kind == 'k') {          /* ... of these components (bits FT_COMP_*) */
            v->cfg.asm_blend_mask = (unsigned)x;
            continue;
        }
        if (kind == 'F') {          /* the ASM from the cascade's points */
            v->cfg.asm_refine = (float)x;
            if (!v->cfg.asm_passes)
                v->cfg.asm_passes = 1;
            continue;
        }
        if (kind == 'L') {          /* the refinement's first level */
            v->cfg.asm_refine_level = (int)x;
            continue;
        }
        if (kind == 'Z') {          /* lost above x: other scales */
            v->cfg.lost = (float)x;
            continue;
        }
        if (kind == 'I') {          /* the re-fit's ASM iterations */
            v->cfg.asm_iters = (int)x;
            continue;
        }
        if (kind == 'q') {          /* lost judged before the re-fit */
            v->cfg.lost_first = (int)x;
            continue;
        }
        if (kind == 'z') {          /* ... this scale too */
            if (v->cfg.n_lost < 4)
                v->cfg.lost_scale[v->cfg.n_lost++] = (float)x;
            continue;
        }
        if (kind == 'G') {          /* ... with the global search */
            v->cfg.asm_refine_global = (int)x;
            continue;
        }
        if (kind == 'u') {          /* the re-fits' ASM unweighted (bits) */
            v->cfg.asm_unweighted = (unsigned)x;
            continue;
        }
        if (kind == 'P') {          /* passes after the ASM */
            v->cfg.asm_passes = (int)x;
            continue;
        }
        if (kind == 'a') {          /* restart aligned to part of the points */
            v->cfg.realign = (int)x;
            continue;
        }
        if (kind == 'K') {          /* the model's component cascades */
            v->cfg.comp = (int)x;
            continue;
        }
        if (kind == 'V') {          /* ... their part flags ignored (bits) */
            v->cfg.comp_skip = (unsigned)x;
            continue;
        }
        if (kind == 'c') {          /* components refined (bit mask) */
            v->cfg.refine = (unsigned)x;
            continue;
        }
        if (n + 2 > FT__ERT_MAX_ALT)
            return -1;
        a[n][0] = a[n + 1][0] = 0;
        a[n][1] = a[n + 1][1] = 1;
        a[n][2] = a[n + 1][2] = a[n][3] = a[n + 1][3] = 0;
        if (kind == 'R') {          /* turned by +-x degrees */
            a[n][0] = (float)x;
            a[n + 1][0] = (float)-x;
        } else if (kind == 'S') {   /* scaled by x and 1/x */
            a[n][1] = (float)x;
            a[n + 1][1] = (float)(1 / x);
        } else if (kind == 'U') {   /* scaled by x only */
            a[n][1] = (float)x;
            n--;
        } else if (kind == 'X') {   /* shifted by +-x */
            a[n][2] = (float)x;
            a[n + 1][2] = (float)-x;
        } else if (kind == 'Y') {
            a[n][3] = (float)x;
            a[n + 1][3] = (float)-x;
        } else {
            return -1;
        }
        v->cfg.n_alt = n + 2;
    }
    return *s ? -1 : 0;
}

static void to_d(const ft_landmarks *l, double *s)
{
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        s[2 * i] = l->pt[i].x;
        s[2 * i + 1] = l->pt[i].y;
    }
}

int main(int argc, char **argv)
{
    const char *dir = FT_SHARED_DIR "/faces300w/val", *model = NULL, *cache = NULL;
    const char *list = "default,p2,p2m", *dump = NULL;
    FILE *df = NULL;
    int limit = 0, worst = 0, box300 = 0, i, nv = 0, nfaces = 0, k;
    char path[4096], line[1024], buf[1024];
    FILE *idx, *cf = NULL;
    int cache_write = 0, need_det = 0;
    ft_shape_model *m;
    ft_detector *det = NULL;
    static variant_t vs[MAXV];
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--data") && i + 1 < argc) dir = argv[++i];
        else if (!strcmp(argv[i], "--model") && i + 1 < argc) model = argv[++i];
        else if (!strcmp(argv[i], "--cache") && i + 1 < argc) cache = argv[++i];
        else if (!strcmp(argv[i], "--limit") && i + 1 < argc) limit = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--variants") && i + 1 < argc) list = argv[++i];
        else if (!strcmp(argv[i], "--worst")) worst = 1;
        else if (!strcmp(argv[i], "--300w")) box300 = 1;
        else if (!strcmp(argv[i], "--dump") && i + 1 < argc) dump = argv[++i];
        else {
            fprintf(stderr, "usage: bench_shape_fit [--data DIR] [--model FILE] [--cache FILE] "
                            "[--limit N] [--variants LIST] [--worst] [--dump FILE] [--300w]\n");
            return 2;
        }
    }
    {
        char *tmp = strdup(list), *tok, *save = NULL;
        for (tok = strtok_r(tmp, ",", &save); tok && nv < MAXV;
             tok = strtok_r(NULL, ",", &save)) {
            if (parse_variant(tok, &vs[nv]) != 0) {
                fprintf(stderr, "bench_shape_fit: unknown variant %s\n", tok);
                return 2;
            }
            vs[nv].nme = calloc(MAXF, sizeof(double));
            vs[nv].spread = calloc(MAXF, sizeof(double));
            vs[nv].t = calloc(MAXF, sizeof(double));
            nv++;
        }
        free(tmp);
    }
    if (ft_shape_model_load(model, &m) != FT_OK) {
        fprintf(stderr, "bench_shape_fit: model: %s\n", ft_last_error());
        return 1;
    }
    if (!ft__model_ert(m)) {
        fprintf(stderr, "bench_shape_fit: the model has no cascade\n");
        return 1;
    }
    if (cache) {
        cf = fopen(cache, "r");
        if (!cf) {
            cf = fopen(cache, "w");
            cache_write = 1;
        }
    }
    for (i = 0; i < nv; i++)
        need_det |= vs[i].shipped == 3;
    if ((!cf || cache_write || need_det) && ft_detector_load(NULL, &det) != FT_OK) {
        fprintf(stderr, "bench_shape_fit: detector: %s\n", ft_last_error());
        return 1;
    }
    if (dump && !(df = fopen(dump, "w"))) {
        fprintf(stderr, "bench_shape_fit: cannot write %s\n", dump);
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
        int nf = 0, v;
        ft_image *img = NULL;
        ft_landmarks gt;
        det_t d;
        double asm_pts[FT__SM_DIM], asm_ms = 0;
        int asm_done = 0;
        nf = ft_bench_csv_fields(line, f, 32);
        if (nf < 14 || !strcmp(f[0], "name"))
            continue;
        if (limit && nfaces >= limit)
            break;
        if (!ft_bench_load_face(dir, f[0], &gt, &img))
            continue;
        nfaces++;
        memset(&d, 0, sizeof d);
        if (cf && !cache_write) {
            char name[512];
            if (!fgets(buf, sizeof buf, cf) ||
                sscanf(buf, "%511s %d %f %f %f %f %f %d %f %f %f %f", name, &d.found,
                       &d.box.x, &d.box.y, &d.box.w, &d.box.h, &d.angle, &d.has_eyes,
                       &d.eye[0].x, &d.eye[0].y, &d.eye[1].x, &d.eye[1].y) != 12 ||
                strcmp(name, f[0]) != 0) {
                fprintf(stderr, "bench_shape_fit: cache %s does not match %s\n", cache, f[0]);
                return 1;
            }
        } else {
            ft_detect_opts dop;
            ft_face *faces = NULL;
            int n = 0, pick;
            ft_detect_opts_init(&dop);
            dop.find_eyes = 1;
            if (ft_detect(det, img, &dop, &faces, &n) != FT_OK)
                n = 0;
            pick = ft_bench_pick_face(faces, n, &gt);
            if (pick >= 0) {
                d.found = 1;
                d.box = faces[pick].box;
                d.angle = faces[pick].angle;
                d.has_eyes = faces[pick].has_eyes;
                d.eye[0] = faces[pick].eye[0];
                d.eye[1] = faces[pick].eye[1];
            }
            ft_faces_free(faces);
            if (cf)
                fprintf(cf, "%s %d %.9g %.9g %.9g %.9g %.9g %d %.9g %.9g %.9g %.9g\n", f[0],
                        d.found, d.box.x, d.box.y, d.box.w, d.box.h, d.angle, d.has_eyes,
                        d.eye[0].x, d.eye[0].y, d.eye[1].x, d.eye[1].y);
        }
        if (box300) {
            /* the 300-W detector box of index.csv instead, no eyes */
            d.found = 1;
            d.box.x = (float)atof(f[nf - 4]);
            d.box.y = (float)atof(f[nf - 3]);
            d.box.w = (float)atof(f[nf - 2]) - d.box.x;
            d.box.h = (float)atof(f[nf - 1]) - d.box.y;
            d.angle = 0;
            d.has_eyes = 0;
        }
        for (v = 0; v < nv; v++) {
            variant_t *V = &vs[v];
            double res[FT__SM_DIM], comp[5], e, t0, sp = 0;
            ft_fit_opts fo;
            ft_landmarks lm;
            if (!d.found) {
                V->missed++;
                continue;
            }
            ft_fit_opts_init(&fo);
            fo.box_kind = box300 ? FT_BOX_300W : FT_BOX_DETECTOR;
            fo.angle = d.angle;
            if ((V->asm_only || V->asm_start) && !asm_done) {
                fo.method = FT_FIT_ASM;
                t0 = ft_bench_cpu_ms();
                if (ft_shape_fit(m, img, &d.box, d.has_eyes ? d.eye : NULL, &fo, &lm) !=
                    FT_OK) {
                    fprintf(stderr, "bench_shape_fit: ASM fit: %s\n", ft_last_error());
                    return 1;
                }
                asm_ms = ft_bench_cpu_ms() - t0;
                to_d(&lm, asm_pts);
                asm_done = 1;
            }
            t0 = ft_bench_cpu_ms();
            if (V->shipped == 3) {
                ft_face fc;
                /* no eyes: `landmarks` searches for none with the cascade */
                memset(&fc, 0, sizeof fc);
                fc.box = d.box;
                fc.angle = d.angle;
                if (ft_shape_fit_face(m, det, img, &fc, &fo, &lm, NULL) != FT_OK) {
                    fprintf(stderr, "bench_shape_fit: face fit: %s\n", ft_last_error());
                    return 1;
                }
                to_d(&lm, res);
                sp = -1;
            } else if (V->shipped) {
                fo.method = V->shipped == 2 ? FT_FIT_ERT : FT_FIT_AUTO;
                /* ft_shape_fit, with its final disagreement for the dump */
                if (ft__shape_fit_spread(m, img, &d.box, d.has_eyes ? d.eye : NULL, &fo,
                                         &lm, &sp) != FT_OK) {
                    fprintf(stderr, "bench_shape_fit: fit: %s\n", ft_last_error());
                    return 1;
                }
                to_d(&lm, res);
            } else if (V->asm_only) {
                memcpy(res, asm_pts, sizeof res);
            } else {
                double start[FT__SM_DIM];
                if (V->asm_start) {
                    memcpy(start, asm_pts, sizeof start);
                    ft__ert_realign(m, start);
                } else if (V->asm_level) {
                    fo.method = FT_FIT_ASM;
                    if (V->asm_iters > 0)
                        fo.max_iters = V->asm_iters;
                    if (ft__asm_fit_levels(m, img, &d.box, d.has_eyes ? d.eye : NULL, &fo,
                                           V->asm_level - 1, &lm) != FT_OK) {
                        fprintf(stderr, "bench_shape_fit: ASM levels: %s\n", ft_last_error());
                        return 1;
                    }
                    to_d(&lm, start);
                    ft__ert_realign(m, start);
                } else {
                    ft__ert_box_start(m, &d.box, fo.box_kind, d.angle, start);
                }
                if (V->cfg.asm_retry > 0 || V->cfg.asm_refine > 0 || V->cfg.lost > 0) {
                    if (ft__ert_fit_box_cfg(m, img, &d.box, d.has_eyes ? d.eye : NULL, &fo,
                                            &V->cfg, res, &sp) != FT_OK) {
                        fprintf(stderr, "bench_shape_fit: fit: %s\n", ft_last_error());
                        return 1;
                    }
                } else {
                    ft__ert_fit_cfg(m, ft__model_ert(m), img, start, &V->cfg, res, &sp);
                    for (k = 0; k < V->cfg.comp && ft__model_ertc(m); k++)
                        ft__ertc_apply_flags(m, ft__model_ertc(m), img, V->cfg.comp_skip,
                                             res);
                }
            }
            {
                double dt = ft_bench_cpu_ms() - t0 + (V->asm_only || V->asm_start ? asm_ms : 0);
                V->ms += dt;
                V->t[V->n] = dt;
            }
            e = nme_of(res, &gt, comp);
            for (k = 0; k < 5; k++)
                V->comp[k] += comp[k];
            if (e > 0.10) {
                V->fail++;
                if (worst)
                    printf("%s: %s NME %.3f spread %.4f\n", V->name, f[0], e, sp);
            }
            if (df) {
                fprintf(df, "%s %s %.5f %.5f %.5f %.5f %.5f %.5f %.5f", f[0], V->name, e,
                        sp, comp[0], comp[1], comp[2], comp[3], comp[4]);
                for (k = 0; k < FT__SM_DIM; k++) /* the points, exactly */
                    fprintf(df, " %a", res[k]);
                fputc('\n', df);
            }
            V->spread[V->n] = sp;
            V->nme[V->n++] = e;
        }
        ft_image_destroy(img);
    }
    fclose(idx);
    if (cf)
        fclose(cf);
    if (df)
        fclose(df);
    printf("%d faces from %s\n\n", nfaces, dir);
    printf("| variant | NME mean | median | failures | eyes | mouth | brows | nose | jaw | ms CPU/fit | p95 ms |\n");
    printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for (i = 0; i < nv; i++) {
        variant_t *V = &vs[i];
        double mean = 0, med, *srt = malloc((size_t)(V->n ? V->n : 1) * sizeof *srt);
        int tot = V->n + V->missed, nfl = V->fail + V->missed;
        for (k = 0; k < V->n; k++)
            mean += V->nme[k];
        mean = V->n ? mean / V->n : 0;
        memcpy(srt, V->nme, (size_t)V->n * sizeof *srt);
        qsort(srt, (size_t)V->n, sizeof *srt, cmpd);
        med = V->n ? srt[V->n / 2] : 0;
        memcpy(srt, V->t, (size_t)V->n * sizeof *srt);
        qsort(srt, (size_t)V->n, sizeof *srt, cmpd);
        printf("| %s | %.4f | %.4f | %d (%.1f%%) | %.4f | %.4f | %.4f | %.4f | %.4f | %.3f | %.3f |\n",
               V->name, mean, med, nfl, 100.0 * nfl / (tot ? tot : 1),
               V->comp[0] / (V->n ? V->n : 1), V->comp[1] / (V->n ? V->n : 1),
               V->comp[2] / (V->n ? V->n : 1), V->comp[3] / (V->n ? V->n : 1),
               V->comp[4] / (V->n ? V->n : 1), V->n ? V->ms / V->n : 0,
               V->n ? srt[(V->n * 95) / 100] : 0);
        free(srt);
    }
    for (i = 0; i < nv; i++) {
        static const double th[] = {0.01, 0.015, 0.02, 0.03, 0.05};
        variant_t *V = &vs[i];
        size_t t;
        if (!V->cfg.mirror || V->shipped || V->asm_only)
            continue;
        printf("\n%s: faces (failures) with the mirror disagreement above", V->name);
        for (t = 0; t < sizeof th / sizeof th[0]; t++) {
            int n = 0, nf = 0;
            for (k = 0; k < V->n; k++)
                if (V->spread[k] > th[t]) {
                    n++;
                    nf += V->nme[k] > 0.10;
                }
            printf("  %.3f: %d (%d)", th[t], n, nf);
        }
        printf("\n");
    }
    ft_detector_destroy(det);
    ft_shape_model_destroy(m);
    return 0;
}
