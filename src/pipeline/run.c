/* ft_pipeline_run: every frame of a timeline into an animation writer. */
#include <stdint.h>

#include "pipeline_internal.h"

/* The writer's message, or the status's. */
static const char *ft__writer_msg(const ft_anim_writer *w, ft_status st)
{
    const char *m = w ? ft_anim_writer_last_error(w) : NULL;
    return m && *m ? m : ft_strerror(st);
}

ft_status ft_pipeline_run(ft_pipeline *pl, const ft_timeline *tl,
                          const ft_anim_opts *ao, const char *path,
                          ft_progress_fn progress, void *user)
{
    ft_anim_writer *w = NULL;
    ft_status st;
    int i, n, fps;

    if (!pl)
        return FT_ERR_INVALID_ARG;
    if (!tl || !ao || !path)
        return ft__pipeline_fail(pl, FT_ERR_INVALID_ARG,
                                 "no timeline, writer options or path");
    st = ft_anim_writer_create(pl->img->width, pl->img->height, ao, &w);
    if (st != FT_OK) {
        /* a format this installation cannot write says why (e.g. "video
         * support module not found: ...") */
        char why[512] = "";
        if (st == FT_ERR_UNSUPPORTED &&
            ft_anim_format_check(ao->format, why, sizeof why) == FT_ERR_UNSUPPORTED &&
            why[0])
            return ft__pipeline_fail(pl, st, "cannot start the animation: %s", why);
        return ft__pipeline_fail(pl, st, "cannot start the animation: %s",
                                 ft_strerror(st));
    }
    n = ft_timeline_frames(tl);
    fps = ft_timeline_fps(tl);
    for (i = 0; i < n; i++) {
        ft_rig_params p;
        ft_image *styled = NULL;
        ft_timeline_eval(tl, ft_timeline_frame_time(tl, i), &p);
        if (pl->eyes != 1.0f || pl->mouth != 0.0f || pl->brows != 0.0f)
            ft_rig_params_apply_controls(&p, pl->eyes, pl->mouth, pl->brows);
        st = ft_pipeline_render(pl, &p, &styled, NULL);
        if (st == FT_OK)
            st = ft_anim_writer_add(w, styled, (int)((int64_t)i * 1000 / fps));
        ft_image_destroy(styled);
        if (st != FT_OK) {
            ft__pipeline_fail(pl, st, "frame %d: %s", i, ft__writer_msg(w, st));
            goto done;
        }
        if (progress && progress(user, i + 1, n)) {
            st = ft__pipeline_fail(pl, FT_ERR_CANCELLED, "cancelled after frame %d of %d",
                                   i + 1, n);
            goto done;
        }
    }
    st = ft_anim_writer_finish(w, path, (int)((int64_t)n * 1000 / fps));
    if (st != FT_OK)
        ft__pipeline_fail(pl, st, "%s", ft__writer_msg(w, st));
    else
        pl->err[0] = '\0';
done:
    ft_anim_writer_destroy(w);
    return st;
}
