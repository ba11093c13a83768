/* The component cascades at fit time (ert_comp.h): each refines its part
 * of a whole-face fit, on the image and, for a twin, on the mirrored image
 * for the mirror partners' points; the cascades with a second run
 * (ft__ert.n_again) then run their last stages again. */
#include <string.h>

#include "ert_comp.h"

const ft__ertc *ft__model_ertc(const ft_shape_model *m)
{
    return m ? m->comp : NULL;
}

void ft__ertc_apply(const ft_shape_model *m, const ft__ertc *c,
                    const ft_image *img, double *shape)
{
    ft__ertc_apply_flags(m, c, img, 0, shape);
}

/* part p of c from `in` (image coordinates, the whole shape) into shape:
 * its cascade's last n stages (all: n_stages) on the image, averaged with
 * the mirrored run (FT__ERTC_AVG), and its mirror partners' points from
 * the mirrored run (FT__ERTC_TWIN) */
static void ft__ertc_part_run(const ft_shape_model *m, const ft__ertc_part *p,
                              const ft_image *img, unsigned fl, int n,
                              const double *in, double *shape)
{
    const ft__ert *e = p->e;
    double s[FT__SM_DIM], u[FT__SM_DIM], t[FT__SM_DIM];
    int org = p->flags & FT__ERTC_PTS1 ? 1 : 0, i;
    memcpy(s, in, sizeof s);
    ft__ert_run_last(m, e, img, 0, n, s);
    if (fl & (FT__ERTC_AVG | FT__ERTC_TWIN)) {
        ft__ert_flip(in, img->width, org, t);
        ft__ert_run_last(m, e, img, 1, n, t);
        ft__ert_flip(t, img->width, org, u);
    }
    if (fl & FT__ERTC_AVG)
        for (i = 0; i < FT__SM_DIM; i++)
            s[i] = 0.5 * (s[i] + u[i]);
    for (i = 0; i < FT__SM_NPTS; i++)
        if (e->part[i]) {
            shape[2 * i] = s[2 * i];
            shape[2 * i + 1] = s[2 * i + 1];
        }
    /* the mirror partners' points are the part's points in the mirrored
     * image */
    if (fl & FT__ERTC_TWIN)
        for (i = 0; i < FT__SM_NPTS; i++)
            if (e->part[i]) {
                int j = ft_shape_mirror_index(i);
                shape[2 * j] = u[2 * j];
                shape[2 * j + 1] = u[2 * j + 1];
            }
}

void ft__ertc_apply_flags(const ft_shape_model *m, const ft__ertc *c,
                          const ft_image *img, unsigned skip, double *shape)
{
    double in[FT__SM_DIM];
    int k, again = !(skip & FT__ERTC_SKIP_AGAIN);
    if (!c)
        return;
    /* the face's cascade once more from the fit (its last stages only) */
    if (again && m->ert && m->ert->n_again)
        ft__ert_run_last(m, m->ert, img, 0, m->ert->n_again, shape);
    /* every part from the same whole-face shape, then the parts that run
     * again from the shape their first runs gave */
    memcpy(in, shape, sizeof in);
    for (k = 0; k < c->n; k++)
        ft__ertc_part_run(m, &c->p[k], img, c->p[k].flags & ~skip, c->p[k].e->n_stages,
                          in, shape);
    memcpy(in, shape, sizeof in);
    for (k = 0; again && k < c->n; k++)
        if (c->p[k].e->n_again)
            ft__ertc_part_run(m, &c->p[k], img, c->p[k].flags & ~skip,
                              c->p[k].e->n_again, in, shape);
}
