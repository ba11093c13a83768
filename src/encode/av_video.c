/* Reading videos, frame folders, cameras and media audio (av/av_decode.h):
 * forwarded to the video module (src/av/av_decode.c), loaded on first use
 * like the video writers (av_load.c); the module's reason for a failure
 * becomes the calling thread's ft_last_error(). Without the module every
 * opener fails with FT_ERR_UNSUPPORTED and the reason. */
#include "av/av_module.h"
#include "core/ft_internal.h"

ft_status ft_video_open(const char *path, ft_video_source src, double fps,
                        ft_video_reader **out)
{
    char detail[FT__ERR_CAP] = "";
    const ft_av_module *m = ft__av_module_get(detail, sizeof detail);
    if (out)
        *out = NULL;
    if (!m)
        return ft__fail_detail(FT_ERR_UNSUPPORTED, detail);
    return ft__fail_detail(m->video_open(path, src, fps, out, detail, sizeof detail),
                           detail);
}

/* a reader exists only once the module is loaded */
ft_status ft_video_read(ft_video_reader *r, const ft_image **frame, double *t)
{
    char detail[FT__ERR_CAP] = "";
    const ft_av_module *m = r ? ft__av_module_get(NULL, 0) : NULL;
    if (!m)
        return ft__fail_status(FT_ERR_INVALID_ARG);
    return ft__fail_detail(m->video_read(r, frame, t, detail, sizeof detail), detail);
}

double ft_video_fps(const ft_video_reader *r)
{
    const ft_av_module *m = r ? ft__av_module_get(NULL, 0) : NULL;
    return m ? m->video_fps(r) : 0.0;
}

long ft_video_frame_count(const ft_video_reader *r)
{
    const ft_av_module *m = r ? ft__av_module_get(NULL, 0) : NULL;
    return m ? m->video_frame_count(r) : 0;
}

double ft_video_duration(const ft_video_reader *r)
{
    const ft_av_module *m = r ? ft__av_module_get(NULL, 0) : NULL;
    return m ? m->video_duration(r) : 0.0;
}

void ft_video_close(ft_video_reader *r)
{
    const ft_av_module *m = r ? ft__av_module_get(NULL, 0) : NULL;
    if (m)
        m->video_close(r);
}

void ft_video_set_stop(ft_video_reader *r, int (*stop)(void *), void *arg)
{
    const ft_av_module *m = r ? ft__av_module_get(NULL, 0) : NULL;
    if (m && m->size > offsetof(ft_av_module, video_set_stop) && m->video_set_stop)
        m->video_set_stop(r, stop, arg);
}

long ft_video_skipped(const ft_video_reader *r)
{
    const ft_av_module *m = r ? ft__av_module_get(NULL, 0) : NULL;
    if (m && m->size > offsetof(ft_av_module, video_skipped) && m->video_skipped)
        return m->video_skipped(r);
    return 0;
}

ft_status ft_av_read_audio(const char *path, ft_audio *out)
{
    char detail[FT__ERR_CAP] = "";
    const ft_av_module *m = ft__av_module_get(detail, sizeof detail);
    if (!m)
        return ft__fail_detail(FT_ERR_UNSUPPORTED, detail);
    return ft__fail_detail(m->read_audio(path, out, detail, sizeof detail), detail);
}

ft_status ft_av_read_audio_max(const char *path, double max_s, ft_audio *out)
{
    char detail[FT__ERR_CAP] = "";
    const ft_av_module *m = ft__av_module_get(detail, sizeof detail);
    if (!m)
        return ft__fail_detail(FT_ERR_UNSUPPORTED, detail);
    if (m->size <= offsetof(ft_av_module, read_audio_max) || !m->read_audio_max)
        return ft__fail_detail(m->read_audio(path, out, detail, sizeof detail), detail);
    return ft__fail_detail(m->read_audio_max(path, max_s, out, detail, sizeof detail), detail);
}
