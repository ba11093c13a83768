/* ft_pipeline_run: every frame of a timeline into an animation writer. */
#include <stdint.h>
#include <string.h>

#include "core/ft_internal.h"
#include "pipeline_internal.h"

/* Palette samples rendered ahead of a long GIF. */
#define FT__RUN_SAMPLES 32

/* The message of the writer call that just failed with st (every failing
 * writer call sets ft_last_error(), on this thread). */
static const char *ft__writer_msg(const ft_anim_writer *w, ft_status st)
{
    const char *m = w ? ft_last_error() : NULL;
    return m && *m ? m : ft_strerror(st);
}

static ft_status ft__pipeline_run_impl(ft_pipeline *pl, const ft_timeline *tl,
                          const ft_anim_opts *ao, const char *path,
                          ft_progress_fn progress, void *user)
{
    ft_anim_writer *w = NULL;
    ft_status st;
    int i, n, fps;

    if (!pl)
        return ft__fail_status(FT_ERR_INVALID_ARG);
    if (!tl || !ao || !path)
        return ft__pipeline_fail(pl, FT_ERR_INVALID_ARG,
                                 "no timeline, writer options or path");
    st = ft_anim_writer_create(pl->img->width, pl->img->height, ao, &w);
    if (st != FT_OK) {
        /* the writer says why (e.g. "video support module not found: ...",
         * "cannot open the video encoder: ...") */
        return ft__pipeline_fail(pl, st, "cannot start the animation: %s",
                                 ft_last_error());
    }
    n = ft_timeline_frames(tl);
    fps = ft_timeline_fps(tl);
    /* Streaming: the destination is opened now and frames are written as
     * they come, so memory does not grow with the clip. A long GIF first
     * sees frames spread over the clip for its global palette (rendering
     * twice costs a few ms a frame; only 32 are rendered ahead). */
    st = ft_anim_writer_start(w, path);
    if (st != FT_OK) {
        ft__pipeline_fail(pl, st, "%s", ft__writer_msg(w, st));
        goto done;
    }
    if (ao->format == FT_ANIM_GIF && n > 250) {
        int k;
        for (k = 0; k < FT__RUN_SAMPLES; k++) {
            ft_rig_params p;
            ft_image *styled = NULL;
            ft_timeline_eval(tl, ft_timeline_frame_time(tl, (int)((int64_t)k * n / FT__RUN_SAMPLES)), &p);
            if (pl->eyes != 1.0f || pl->mouth != 0.0f || pl->brows != 0.0f)
                ft_rig_params_apply_controls(&p, pl->eyes, pl->mouth, pl->brows);
            st = ft_pipeline_render(pl, &p, &styled, NULL);
            if (st == FT_OK)
                st = ft_anim_writer_add_sample(w, styled);
            ft_image_destroy(styled);
            if (st != FT_OK) {
                ft__pipeline_fail(pl, st, "palette sample: %s", ft_strerror(st));
                goto done;
            }
        }
    }
    for (i = 0; i < n; i++) {
        ft_rig_params p;
        ft_image *styled = NULL;
        ft_timeline_eval(tl, ft_timeline_frame_time(tl, i), &p);
        if (pl->eyes != 1.0f || pl->mouth != 0.0f || pl->brows != 0.0f)
            ft_rig_params_apply_controls(&p, pl->eyes, pl->mouth, pl->brows);
        st = ft_pipeline_render(pl, &p, &styled, NULL);
        if (st != FT_OK) { /* the render failed, not the writer */
            ft__pipeline_fail(pl, st, "cannot render frame %d: %s", i, ft_strerror(st));
            goto done;
        }
        st = ft_anim_writer_add(w, styled, (int)((int64_t)i * 1000 / fps));
        ft_image_destroy(styled);
        if (st == FT_ERR_IO) {
            /* the output failed: the writer names the file ("cannot write
             * DIR/frame_00000.png: ..."); the frame being added is not
             * the one being written (PNG and GIF frames are written a
             * batch at a time, after later frames came), so no number */
            ft__pipeline_fail(pl, st, "%s", ft__writer_msg(w, st));
            goto done;
        }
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
    st = ft_anim_writer_close(w, (int)((int64_t)n * 1000 / fps));
    if (st != FT_OK)
        ft__pipeline_fail(pl, st, "%s", ft__writer_msg(w, st));
    else
        pl->err[0] = '\0';
done:
    ft_anim_writer_destroy(w);
    return st;
}

ft_status ft_pipeline_run(ft_pipeline *pl, const ft_timeline *tl,
                          const ft_anim_opts *ao, const char *path,
                          ft_progress_fn progress, void *user)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__pipeline_run_impl(pl, tl, ao, path, progress, user), seq);
}
