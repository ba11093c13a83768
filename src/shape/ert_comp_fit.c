/* The component cascades at fit time (ert_comp.h): each refines its part
 * of a whole-face fit, on the image and, for a twin, on the mirrored image
 * for the mirror partners' points. */
#include <string.h>

#include "ert_comp.h"

const ft__ertc *ft__model_ertc(const ft_shape_model *m)
{
    return m ? m->comp : NULL;
}

/* the part's cascade from start (image coordinates) on the mirrored image:
 * the result in image coordinates */
static void ft__ertc_run_mirrored(const ft_shape_model *m, const ft__ertc_part *p,
                                  const ft_image *img, const double *start,
                                  double *out)
{
    double t[FT__SM_DIM];
    int org = p->flags & FT__ERTC_PTS1 ? 1 : 0;
    ft__ert_flip(start, img->width, org, t);
    ft__ert_run(m, p->e, img, 1, p->e->n_stages, t);
    ft__ert_flip(t, img->width, org, out);
}

void ft__ertc_apply(const ft_shape_model *m, const ft__ertc *c,
                    const ft_image *img, double *shape)
{
    ft__ertc_apply_flags(m, c, img, 0, shape);
}

void ft__ertc_apply_flags(const ft_shape_model *m, const ft__ertc *c,
                          const ft_image *img, unsigned skip, double *shape)
{
    double in[FT__SM_DIM], s[FT__SM_DIM], u[FT__SM_DIM];
    int k, i;
    if (!c)
        return;
    memcpy(in, shape, sizeof in);
    for (k = 0; k < c->n; k++) {
        const ft__ertc_part *p = &c->p[k];
        const ft__ert *e = p->e;
        unsigned fl = p->flags & ~skip;
        memcpy(s, in, sizeof s);
        ft__ert_run(m, e, img, 0, e->n_stages, s);
        if (fl & FT__ERTC_AVG) {
            ft__ertc_run_mirrored(m, p, img, in, u);
            for (i = 0; i < FT__SM_DIM; i++)
                s[i] = 0.5 * (s[i] + u[i]);
        }
        for (i = 0; i < FT__SM_NPTS; i++)
            if (e->part[i]) {
                shape[2 * i] = s[2 * i];
                shape[2 * i + 1] = s[2 * i + 1];
            }
        if (fl & FT__ERTC_TWIN) {
            /* the mirror partners' points are the part's points in the
             * mirrored image */
            ft__ertc_run_mirrored(m, p, img, in, u);
            for (i = 0; i < FT__SM_NPTS; i++)
                if (e->part[i]) {
                    int j = ft_shape_mirror_index(i);
                    shape[2 * j] = u[2 * j];
                    shape[2 * j + 1] = u[2 * j + 1];
                }
        }
    }
}
