/* Stage 4: the caricature map and the rig built on its landmarks. */
#include "pipeline_internal.h"

int ft__caricature_needs_mean(const ft_caricature_opts *c)
{
    return c->exaggerate != 1.0f;
}

int ft__caricature_active(const ft_caricature_opts *c)
{
    return ft__caricature_needs_mean(c) ||
           (c->trapezoid != FT_TRAPEZOID_NONE && c->trapezoid_amount > 0.0f);
}

/* The caricature's backward map for the face lm on pl's photo and the
 * landmarks' output positions. */
static ft_status ft__caricature_map(ft_pipeline *pl, const ft_landmarks *lm,
                                    const ft_caricature_opts *c, ft_map **map,
                                    ft_landmarks *face)
{
    ft_landmarks mean;
    ft_status st;
    if (ft__caricature_needs_mean(c)) {
        st = ft__pipeline_model(pl);
        if (st != FT_OK)
            return st;
        ft_shape_align_mean(pl->model, lm, &mean);
    }
    st = ft_map_create(pl->img->width, pl->img->height, map);
    if (st == FT_OK)
        st = ft_caricature_build(lm, ft__caricature_needs_mean(c) ? &mean : NULL, c,
                                 *map, face);
    if (st != FT_OK) {
        ft_map_destroy(*map);
        *map = NULL;
        return ft__pipeline_fail(pl, st, "cannot build the caricature: %s",
                                 ft_last_error());
    }
    return FT_OK;
}

ft_status ft__pipeline_build(ft_pipeline *pl, const ft_landmarks *lm,
                             const ft_caricature_opts *c)
{
    ft_landmarks face = *lm;
    ft_map *car = NULL;
    ft_animator *an = NULL;
    ft_status st;
    ft_rig rig;

    if (ft__caricature_active(c)) {
        st = ft__caricature_map(pl, lm, c, &car, &face);
        if (st != FT_OK)
            return st;
    }
    st = ft_rig_from_landmarks(&face, pl->img->width, pl->img->height, &rig);
    if (st != FT_OK) {
        ft_map_destroy(car);
        return ft__pipeline_fail(pl, st, "cannot rig the face: %s", ft_last_error());
    }
    st = ft_animator_create(&rig, pl->img->width, pl->img->height, &an);
    if (st != FT_OK) {
        ft_map_destroy(car);
        return ft__pipeline_fail(pl, st, "%s", ft_strerror(st));
    }
    ft_map_destroy(pl->car);
    ft_animator_destroy(pl->an);
    pl->car = car;
    pl->an = an;
    pl->face = face;
    pl->caricature = *c;
    return FT_OK;
}
