/* Inside the video module: the libfacetoon functions the decoder calls,
 * through the host table (the module links no part of libfacetoon). The
 * names below are renamed ft__avh_* in the module by CMake, so the
 * decoder's calls land here. */
#include "av/av_module.h"

ft_status ft_image_create(int w, int h, int channels, ft_image **out)
{
    return ft__av_host->image_create(w, h, channels, out);
}

void ft_image_destroy(ft_image *img)
{
    ft__av_host->image_destroy(img);
}

ft_status ft_image_convert(const ft_image *src, int channels, ft_image **out)
{
    return ft__av_host->image_convert(src, channels, out);
}

ft_status ft_image_load(const char *path, const ft_load_opts *opts,
                        ft_image **out)
{
    return ft__av_host->image_load(path, opts, out);
}

void ft_audio_free(ft_audio *a)
{
    ft__av_host->audio_free(a);
}

const char *ft_strerror(ft_status st)
{
    return ft__av_host->strerror(st);
}

ft_status ft__enc_write(ft_anim_writer *w, const void *buf, size_t len)
{
    return ft__av_host->enc_write(w, buf, len);
}

ft_status ft__avh_output_open_scratch(ft_output **out, char *detail, size_t cap)
{
    return ft__av_host->output_open_scratch(out, detail, cap);
}

void ft__avh_output_create_begin(void)
{
    ft__av_host->output_create_begin();
}

void ft__avh_output_create_end(void)
{
    ft__av_host->output_create_end();
}

const char *ft_output_temp_path(const ft_output *o)
{
    return ft__av_host->output_temp_path(o);
}

int ft_output_is_direct(const ft_output *o)
{
    return ft__av_host->output_is_direct(o);
}

void ft_output_abort(ft_output *o)
{
    ft__av_host->output_abort(o);
}
