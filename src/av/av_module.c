/* The video support module's entry point (see av_module.h): checks that
 * the host comes from the same build and hands it the operations. */
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>

#include "av/av_module.h"

#define FT__AV_STR2(x) #x
#define FT__AV_STR(x) FT__AV_STR2(x)

const ft_av_host *ft__av_host;

static ft_av_module ft__av_table;

__attribute__((visibility("default"))) const ft_av_module *
ft_av_module_entry(const ft_av_host *host);

const ft_av_module *ft_av_module_entry(const ft_av_host *host)
{
    if (!host || host->abi != FT_AV_MODULE_ABI ||
        host->size != sizeof(ft_av_host) ||
        host->writer_size != sizeof(ft_anim_writer))
        return NULL;
    ft__av_host = host;
    ft__av_table.abi = FT_AV_MODULE_ABI;
    ft__av_table.size = sizeof ft__av_table;
    ft__av_table.libav_version =
        "libavcodec " FT__AV_STR(LIBAVCODEC_VERSION_MAJOR) "." FT__AV_STR(
            LIBAVCODEC_VERSION_MINOR) "." FT__AV_STR(LIBAVCODEC_VERSION_MICRO);
    ft__av_table.mp4 = ft__av_enc_mp4;
    ft__av_table.webm = ft__av_enc_webm;
    /* av_decode.c's functions */
    ft__av_table.video_open = ft__avm_video_open;
    ft__av_table.video_read = ft__avm_video_read;
    ft__av_table.video_fps = ft__avm_video_fps;
    ft__av_table.video_frame_count = ft__avm_video_frame_count;
    ft__av_table.video_duration = ft__avm_video_duration;
    ft__av_table.video_close = ft__avm_video_close;
    ft__av_table.read_audio = ft__avm_read_audio;
    ft__av_table.video_set_stop = ft__avm_video_set_stop;
    ft__av_table.video_skipped = ft__avm_video_skipped;
    ft__av_table.read_audio_max = ft__avm_read_audio_max;
    return &ft__av_table;
}
