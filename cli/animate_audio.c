/* facetoon animate --audio: lip-sync a portrait to a voice recording. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "animate_audio.h"
#include "progress.h"
#include "safety.h"
#include "av/av_decode.h"
#include "facetoon/driver.h"
#include "facetoon/pipeline.h"

/* WAV (and whatever libsndfile reads); other formats through libavformat. */
static int ft__load_audio(const char *path, ft_audio *a)
{
    char detail[256] = "";
    ft_status st = ft_audio_load(path, a);
    if (st != FT_OK)
        snprintf(detail, sizeof detail, "%s", ft_last_error());
    /* not a sound file libsndfile reads, or a sample rate it is not given
     * at (FFmpeg resamples it) */
    if (st == FT_ERR_FORMAT || st == FT_ERR_UNSUPPORTED) {
        st = ft_av_read_audio(path, a);
        if (st == FT_OK && a->frames == 0) {
            ft_audio_free(a);
            return ft_cli_fail(path, "no sound in it");
        }
        if (st == FT_ERR_FORMAT)
            return ft_cli_fail(path, "not a sound file libsndfile or FFmpeg reads");
        if (st != FT_OK)   /* FFmpeg reads it, but it will not do (too long, ...) */
            return ft_cli_fail(path, "%s", ft_last_error());
    }
    if (st != FT_OK)
        return ft_cli_fail(path, "%s", detail[0] ? detail : ft_strerror(st));
    return FT_EXIT_OK;
}

int ft_cli_animate_audio(const char *cmd, const char *in, const char *out,
                         const ft_cli_anim_opts *o)
{
    ft_audio a;
    float *mono = NULL;
    ft_lipsync *ls = NULL;
    ft_timeline *tl = NULL;
    ft_image *photo = NULL, *frame = NULL;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_landmarks given;
    ft_anim_writer *w = NULL;
    ft_anim_opts ao;
    ft_progress *prog = NULL;
    ft_status st;
    double dur;
    int rc = FT_EXIT_FAIL, nf, i, fps = o->fps;

    memset(&a, 0, sizeof a);
    {
        const char *ins[] = {in, o->audio, o->points, o->model, o->timeline};
        rc = ft_cli_check_output(cmd, out, ins, 5);
        if (rc != FT_EXIT_OK)
            return rc;
        rc = FT_EXIT_FAIL;
    }
    if (ft__load_audio(o->audio, &a) != FT_EXIT_OK)
        return FT_EXIT_FAIL;
    dur = (double)a.frames / a.sample_rate;
    if (dur > 600.0) {
        rc = ft_cli_fail(o->audio, "longer than 600 s");
        goto done;
    }
    if (a.channels > 2) {
        /* the file's track keeps at most two channels: mix down */
        float *m2;
        if (ft_audio_mono(&a, &m2) != FT_OK) {
            rc = ft_cli_fail(o->audio, "out of memory");
            goto done;
        }
        free(a.samples);
        a.samples = m2;
        a.channels = 1;
    }
    if (ft_audio_mono(&a, &mono) != FT_OK || ft_lipsync_create(a.sample_rate, (float)fps, NULL, &ls) != FT_OK ||
        ft_lipsync_feed(ls, mono, a.frames) != FT_OK) {
        rc = ft_cli_fail(o->audio, "cannot analyse the audio");
        goto done;
    }
    ft_lipsync_flush(ls);
    nf = (int)ceil(dur * fps - 1e-6);
    if (nf < 1)
        nf = 1;
    st = ft_timeline_create_default(&o->mix, (float)((double)nf / fps), fps, 0, o->blink, &tl);
    if (st != FT_OK) {
        rc = ft_cli_fail(cmd, "cannot make the timeline: %s", ft_strerror(st));
        goto done;
    }
    ft_timeline_set_seed(tl, o->seed);
    st = ft_image_load(in, NULL, &photo);
    if (st != FT_OK) {
        rc = ft_cli_fail_status(in, st);
        goto done;
    }
    ft_pipeline_opts_init(&po);
    if (o->points) {
        st = ft_landmarks_load(o->points, o->face_index, &given, NULL);
        if (st != FT_OK) {
            rc = ft_cli_fail_status(o->points, st);
            goto done;
        }
        po.landmarks = &given;
    }
    po.face_index = o->face_index;
    po.model_path = o->model;
    po.model = o->shared_model;
    po.detector = o->shared_detector;
    po.size = o->size;
    po.caricature = o->style.caricature;
    po.style = o->style.name;
    po.threads = o->threads;
    st = ft_pipeline_create(photo, &po, &pl);
    if (st != FT_OK) {
        const char *msg = ft_last_error();
        rc = ft_cli_fail(in, "%s", msg && *msg ? msg : ft_strerror(st));
        goto done;
    }
    ft_anim_opts_init(&ao);
    ao.format = o->format ? (ft_anim_format)o->format : ft_anim_format_from_path(out);
    if (ao.format == FT_ANIM_UNKNOWN)
        ao.format = FT_ANIM_PNG_FRAMES;
    st = ft_anim_writer_create(ft_pipeline_width(pl), ft_pipeline_height(pl), &ao, &w);
    if (st != FT_OK) {
        rc = ft_cli_fail(out, "cannot start the animation: %s", ft_last_error());
        goto done;
    }
    if (ao.format == FT_ANIM_MP4 || ao.format == FT_ANIM_WEBM) {
        st = ft_anim_writer_set_audio(w, a.samples, a.frames, a.channels, a.sample_rate);
        if (st != FT_OK) {
            rc = ft_cli_fail(out, "audio: %s", ft_last_error());
            goto done;
        }
    }
    prog = ft_progress_start(in, nf, o->quiet);
    for (i = 0; i < nf; i++) {
        ft_rig_params p, m;
        ft_timeline_eval(tl, ft_timeline_frame_time(tl, i), &p);
        ft_rig_params_apply_controls(&p, o->eyes, o->mouth, o->brows);
        if (ft_lipsync_next(ls, &m, NULL)) {
            p.mouth_open += m.mouth_open;
            p.mouth_width += m.mouth_width;
            p.upper_lip += m.upper_lip;
            if (m.teeth > p.teeth)
                p.teeth = m.teeth;
            ft_rig_params_clamp(&p);
        }
        st = ft_pipeline_render(pl, &p, &frame, NULL);
        if (st != FT_OK) {
            rc = ft_cli_fail(in, "frame %d: %s", i, ft_last_error());
            goto done;
        }
        st = ft_anim_writer_add(w, frame, (int)((long)i * 1000 / fps));
        ft_image_destroy(frame);
        frame = NULL;
        if (st != FT_OK) {
            /* an output failure names its file, which need not be this
             * frame's (see src/pipeline/run.c) */
            if (st == FT_ERR_IO)
                rc = ft_cli_fail(out, "%s", ft_last_error());
            else
                rc = ft_cli_fail(out, "frame %d: %s", i, ft_last_error());
            goto done;
        }
        ft_progress_step(prog, 1);
    }
    {
        /* the video ends with the audio (within a frame: the last frame
         * lasts until the sound stops) */
        int end = (int)lround(dur * 1000.0);
        int last = (int)((long)(nf - 1) * 1000 / fps);
        if (end <= last)
            end = last + 1;
        st = ft_anim_writer_finish(w, out, end);
    }
    if (st != FT_OK) {
        rc = ft_cli_fail(out, "%s", ft_last_error());
        goto done;
    }
    rc = FT_EXIT_OK;
done:
    ft_progress_end(prog, rc == FT_EXIT_OK);
    ft_anim_writer_destroy(w);
    ft_pipeline_destroy(pl);
    ft_image_destroy(photo);
    ft_timeline_destroy(tl);
    ft_lipsync_destroy(ls);
    free(mono);
    ft_audio_free(&a);
    return rc;
}
