/* Stage 2: the landmarks of one face from the detector and the shape model. */
#include <math.h>

#include "pipeline_internal.h"

ft_status ft__pipeline_find(ft_pipeline *pl, const ft_image *img,
                            const ft_detector *det, int face_index,
                            ft_landmarks *lm, ft_rect *box)
{
    ft_detector *own = NULL;
    ft_detect_opts dop;
    ft_fit_opts fo;
    ft_face *faces = NULL;
    ft_status st;
    int nf = 0;

    st = ft__pipeline_model(pl);
    if (st != FT_OK)
        return st;
    if (!det) {
        st = ft_detector_load(NULL, &own);
        if (st != FT_OK)
            return ft__pipeline_fail(pl, st, "detector: %s",
                                     ft_last_error());
        det = own;
    }
    ft_fit_opts_init(&fo);
    fo.box_kind = FT_BOX_DETECTOR;
    fo.method = pl->fit_method;
    ft_detect_opts_init(&dop);
    /* the eyes are for the ASM's start; the cascade starts from the box */
    dop.find_eyes = ft_shape_fit_method(pl->model, &fo) == FT_FIT_ASM;
    if (face_index > 0) {
        /* Not the largest face: search every size (the automatic minimum
         * would leave small faces out next to a large one). */
        int side = img->width < img->height ? img->width : img->height;
        dop.min_size = (int)lrintf(FT_DETECT_AUTO_MIN_FRAC2 * (float)side);
        if (dop.min_size < 1)
            dop.min_size = 1;
    }
    st = ft_detect(det, img, &dop, &faces, &nf);
    if (st != FT_OK) {
        ft__pipeline_fail(pl, st, "%s", ft_last_error());
    } else if (nf == 0) {
        st = ft__pipeline_fail(pl, FT_ERR_NO_FACE, "no face found");
    } else if (face_index >= nf) {
        st = ft__pipeline_fail(pl, FT_ERR_NO_FACE, "only %d face%s found", nf,
                               nf == 1 ? "" : "s");
    } else {
        ft_face used;
        /* the detector's other boxes of the face where the fit is unsure */
        st = ft_shape_fit_face(pl->model, det, img, &faces[face_index], &fo, lm, &used);
        if (st != FT_OK)
            ft__pipeline_fail(pl, st, "cannot locate the landmarks: %s", ft_last_error());
        else
            *box = used.box;
    }
    ft_faces_free(faces);
    ft_detector_destroy(own);
    return st;
}
