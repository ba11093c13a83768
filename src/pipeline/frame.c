/* ft_pipeline_render: one frame (expression map o caricature map, one
 * remap, then the style). */
#include "core/ft_internal.h"
#include "pipeline_internal.h"

static ft_status ft__pipeline_render_into_impl(ft_pipeline *pl, const ft_rig_params *p,
                                               ft_image *dst, ft_landmarks *moved)
{
    ft_render_opts ro;
    ft_rig_params neutral;
    ft_landmarks mv;
    ft_status st;

    if (!pl)
        return FT_ERR_INVALID_ARG;
    if (!dst || !dst->data || dst->width != pl->img->width ||
        dst->height != pl->img->height || dst->channels != 3 ||
        dst->data == pl->frame->data)
        return ft__pipeline_fail(pl, FT_ERR_INVALID_ARG,
                                 "the output image is not a %dx%d RGB image",
                                 pl->img->width, pl->img->height);
    if (!p) {
        ft_rig_params_neutral(&neutral);
        p = &neutral;
    }
    ft_render_opts_init(&ro);
    ro.threads = pl->threads;
    st = ft_animator_render_with(pl->an, pl->img, p, pl->car, &ro, pl->frame);
    if (st != FT_OK)
        return ft__pipeline_fail(pl, st, "%s", ft_last_error());
    ft_animator_landmarks(pl->an, p, &mv);
    st = ft__pipeline_style(pl, pl->frame, &mv, p, dst);
    if (st != FT_OK)
        return ft__pipeline_fail(pl, st, "%s", ft_strerror(st));
    if (moved)
        *moved = mv;
    return FT_OK;
}

static ft_status ft__pipeline_render_impl(ft_pipeline *pl, const ft_rig_params *p,
                                          ft_image **out, ft_landmarks *moved)
{
    ft_image *im = NULL;
    ft_status st;

    if (out)
        *out = NULL;
    if (!pl || !out)
        return pl ? ft__pipeline_fail(pl, FT_ERR_INVALID_ARG, "no output image")
                  : FT_ERR_INVALID_ARG;
    st = ft_image_create(pl->img->width, pl->img->height, 3, &im);
    if (st != FT_OK)
        return ft__pipeline_fail(pl, st, "%s", ft_strerror(st));
    st = ft__pipeline_render_into_impl(pl, p, im, moved);
    if (st != FT_OK) {
        ft_image_destroy(im);
        return st;
    }
    *out = im;
    return FT_OK;
}

ft_status ft_pipeline_render_into(ft_pipeline *pl, const ft_rig_params *p, ft_image *dst,
                                  ft_landmarks *moved)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__pipeline_render_into_impl(pl, p, dst, moved), seq);
}

ft_status ft_pipeline_render(ft_pipeline *pl, const ft_rig_params *p,
                             ft_image **out, ft_landmarks *moved)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__pipeline_render_impl(pl, p, out, moved), seq);
}
