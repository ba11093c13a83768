/* The fit of a detected face, with the detector's other boxes of that face
 * tried where the fit ends unsure of it and its eyes are not the ones the
 * detector finds in its box (ft_shape_fit_face). */
#include <math.h>

#include "core/ft_internal.h"
#include "ert_internal.h"
#include "facetoon/landmarks.h"
#include "fit_face.h"

/* The first fit's disagreement above which the other boxes are tried: the
 * fit's own "lost" bound (FT__ERT_LOST, after its re-fits and other
 * scales). Held-out training faces: one fit in twenty. */
#define FT__FACE_DOUBT FT__ERT_LOST
/* A candidate box is kept when its fit's disagreement is below this x the
 * first's (0.8: 24 of the 1710 training faces fail against 25 at 1.0 and
 * 33 without the check; held-out 9 against 10). */
#define FT__FACE_GAIN 0.8
/* Boxes overlapping a box already fitted (same angle) by more than this
 * intersection over union are not fitted again. */
#define FT__FACE_DUP_IOU 0.5
/* The candidates' scan reaches down to this x the face's size, with this
 * pyramid step (1.1, the detector's: training faces 25 failures, held-out
 * 9, 12.9 ms per scan; 1.2: 25 / 9 for about half the time; 1.3: 26 / 10;
 * 1.4: 29 / 9). */
#define FT__FACE_MIN_FRAC 0.7f
#define FT__FACE_SCALE 1.2f

/* An unsure first fit whose eyes agree with the eyes detected in its box
 * (ft__fit_face_eye_off at most this) is on the face: the other boxes are
 * not tried. The eye search's error is about 0.06 of the eyes' distance
 * per eye (ft_detect_opts.find_eyes). On the 1710 training faces of the
 * held-out split (the model trained on them) 9 fits changed: one NME
 * 1.88 -> 0.034 (the other boxes' pick had been a neighbour's box that
 * barely overlaps, its fit's mirrored runs agreeing better), two worse
 * by 0.03 and 0.01 (another box had helped them), six within 0.004;
 * failures 26 -> 25. The 302 held-out faces: one 0.087 -> 0.074, no other
 * change; 11% fewer instructions per ft_shape_fit_face (the passes skipped
 * cost more than the eye searches added). doc/bench-shape.md, sixteenth
 * session. */
#define FT__FACE_EYES_AGREE 0.3

double ft__fit_face_eye_off(const ft_landmarks *lm, const ft_point *eyes)
{
    ft_point c[2];
    double d;
    if (!eyes)
        return -1;
    ft_landmarks_eye_centres(lm, c);
    d = hypot(eyes[1].x - eyes[0].x, eyes[1].y - eyes[0].y);
    if (!(d > 0))
        return -1;
    return (hypot(c[0].x - eyes[0].x, c[0].y - eyes[0].y) +
            hypot(c[1].x - eyes[1].x, c[1].y - eyes[1].y)) / d;
}

int ft__fit_face_settled(const ft_landmarks *first, const ft_point *eyes)
{
    double off = ft__fit_face_eye_off(first, eyes);
    return off >= 0 && off <= FT__FACE_EYES_AGREE;
}

ft_status ft__fit_face_pick(const ft_shape_model *m, const ft_image *img,
                            const ft_face *face, double spread,
                            const ft_face *cand, int n, const ft_fit_opts *opts,
                            ft_landmarks *out, ft_face *used)
{
    const ft_face *tried[FT__FACE_MAX_TRIES];
    double best = spread;
    int ntried = 0, k, j;
    ft_face kept = *face;
    tried[ntried++] = face;
    for (k = 0; k < n && ntried < FT__FACE_MAX_TRIES; k++) {
        const ft_face *c = &cand[k];
        ft_fit_opts o = *opts;
        ft_landmarks lm;
        double sp;
        ft_status st;
        if (ft__rect_iou(&c->box, &face->box) <= 0)
            continue; /* another face */
        for (j = 0; j < ntried; j++)
            if (tried[j]->angle == c->angle &&
                ft__rect_iou(&tried[j]->box, &c->box) > FT__FACE_DUP_IOU)
                break;
        if (j < ntried)
            continue;
        tried[ntried++] = c;
        o.angle = c->angle;
        st = ft__shape_fit_spread(m, img, &c->box, NULL, &o, &lm, &sp);
        if (st == FT_ERR_NOMEM)
            return st;
        if (st != FT_OK) /* a box mostly outside the image */
            continue;
        if (sp >= 0 && sp < FT__FACE_GAIN * spread && sp < best) {
            best = sp;
            *out = lm;
            kept = *c;
        }
    }
    if (used)
        *used = kept;
    return FT_OK;
}

static ft_status ft__fit_face_impl(const ft_shape_model *m, const ft_detector *det,
                                   const ft_image *img, const ft_face *face,
                                   const ft_fit_opts *opts, ft_landmarks *out,
                                   ft_face *used)
{
    ft_fit_opts o;
    ft_detect_opts dop;
    ft_face *cand = NULL, ef;
    double sp = -1;
    ft_status st;
    int n = 0, side, lo;
    if (!face || !out)
        return FT_ERR_INVALID_ARG;
    if (opts)
        o = *opts;
    else
        ft_fit_opts_init(&o);
    o.box_kind = FT_BOX_DETECTOR;
    o.angle = face->angle;
    st = ft__shape_fit_spread(m, img, &face->box, face->has_eyes ? face->eye : NULL,
                              &o, out, &sp);
    if (used)
        *used = *face;
    if (st != FT_OK || !det || o.method != FT_FIT_AUTO || sp <= FT__FACE_DOUBT)
        return st;
    /* the eyes in the face's box: where the fit agrees with them, its box
     * is on the face */
    ef = *face;
    /* a box the search refuses leaves no eyes: only memory is an error */
    if (!ef.has_eyes && ft_detect_eyes(det, img, &ef) == FT_ERR_NOMEM)
        return FT_ERR_NOMEM;
    if (ef.has_eyes && ft__fit_face_settled(out, ef.eye))
        return FT_OK;
    ft_detect_opts_init(&dop);
    dop.every_pass = 1;
    dop.scale_factor = FT__FACE_SCALE;
    side = img->width < img->height ? img->width : img->height;
    lo = (int)lrintf(FT_DETECT_AUTO_MIN_FRAC * (float)side);
    if (FT__FACE_MIN_FRAC * face->box.w < (float)lo)
        lo = (int)lrintf(FT__FACE_MIN_FRAC * face->box.w);
    dop.min_size = lo > 1 ? lo : 1;
    st = ft_detect(det, img, &dop, &cand, &n);
    if (st == FT_OK)
        st = ft__fit_face_pick(m, img, face, sp, cand, n, &o, out, used);
    ft_faces_free(cand);
    return st;
}

ft_status ft_shape_fit_face(const ft_shape_model *m, const ft_detector *det,
                            const ft_image *img, const ft_face *face,
                            const ft_fit_opts *opts, ft_landmarks *out, ft_face *used)
{
    unsigned seq = ft__error_seq();
    if (ft__image_check(img) != FT_OK)
        return FT_ERR_INVALID_ARG;
    return ft__fail_new(ft__fit_face_impl(m, det, img, face, opts, out, used), seq);
}
