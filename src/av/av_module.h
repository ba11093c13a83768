/* The video support module (facetoon-av.so): everything that needs FFmpeg's
 * libav* lives in src/av/ and is built as a loadable module, so that a
 * program using libfacetoon maps libavcodec and its codec libraries only
 * when it asks for a video format. libfacetoon dlopen()s the module on first
 * use (src/encode/av_load.c) and talks to it through the two structures
 * below: the host services it hands to the module and the module's table of
 * operations. Not installed: the module and the library come from the same
 * build, which the ABI number and the structure sizes check.
 *
 * Extending it (video decoding, audio muxing, ...): append members at the
 * END of ft_av_module (never reorder or remove), fill them in the module,
 * and on the host side test `m->size > offsetof(ft_av_module, member)`
 * before using a new member; bump FT_AV_MODULE_ABI only for an incompatible
 * change (the loader then refuses an old module with a clear message). */
#ifndef FT_AV_MODULE_H
#define FT_AV_MODULE_H

#include <stddef.h>
#include <stdint.h>

#include "encode/encode_internal.h"
#include "facetoon/driver.h"
#include "facetoon/output.h"
#include "av/av_decode.h"

#define FT_AV_MODULE_ABI 3u

/* Name of the module's only exported function. */
#define FT_AV_MODULE_ENTRY "ft_av_module_entry"
/* File name of the module (in FT_AV_MODULE's folder / next to the library /
 * in the installed LIBDIR/facetoon). */
#define FT_AV_MODULE_FILE "facetoon-av.so"

/* Services of libfacetoon the module uses (the module links no part of
 * libfacetoon but the allocation helpers of src/core/alloc.c). */
typedef struct ft_av_host {
    uint32_t abi;          /* FT_AV_MODULE_ABI of the host */
    uint32_t size;         /* sizeof(ft_av_host) */
    uint32_t writer_size;  /* sizeof(ft_anim_writer): same build */
    void (*enc_pack)(const ft_image *src, uint8_t *dst, int dst_channels,
                     int dst_w, int dst_h);
    int (*enc_threads)(int requested);
    ft_status (*read_file)(const char *path, size_t max_bytes, uint8_t **bufp,
                           size_t *lenp);
    ft_status (*write_file_atomic)(const char *path, const void *buf,
                                   size_t len);
    /* for the decoder (av_decode.c, through av_host_calls.c) */
    ft_status (*image_create)(int w, int h, int channels, ft_image **out);
    void (*image_destroy)(ft_image *img);
    ft_status (*image_convert)(const ft_image *src, int channels, ft_image **out);
    ft_status (*image_load)(const char *path, const ft_load_opts *opts,
                            ft_image **out);
    void (*audio_free)(ft_audio *a);
    const char *(*strerror)(ft_status st);
    /* for the streaming encoders (av_encode.c, through av_host_calls.c):
     * writing to the writer's output and the scratch file of a pipe */
    ft_status (*enc_write)(ft_anim_writer *w, const void *buf, size_t len);
    ft_status (*output_open_scratch)(ft_output **out, char *detail,
                                     size_t cap);
    const char *(*output_temp_path)(const ft_output *o);
    int (*output_is_direct)(const ft_output *o);
    void (*output_abort)(ft_output *o);
    /* around the muxer's open of the temporary file (it creates the file
     * again when a sweep removed it): io/output_internal.h */
    void (*output_create_begin)(void);
    void (*output_create_end)(void);
} ft_av_host;

/* The module's operations. */
typedef struct ft_av_module {
    uint32_t abi;          /* FT_AV_MODULE_ABI of the module */
    uint32_t size;         /* sizeof(ft_av_module) of the module */
    const char *libav_version; /* e.g. "libavcodec 59.37.100" */
    /* encoders (src/av/av_encode.c), the writer backends of FT_ANIM_MP4
     * and FT_ANIM_WEBM */
    ft__enc_backend mp4;
    ft__enc_backend webm;
    /* decoding (src/av/av_decode.c): the functions of av/av_decode.h,
     * which libfacetoon forwards here (src/encode/av_video.c) */
    ft_status (*video_open)(const char *path, ft_video_source src, double fps,
                            ft_video_reader **out, char *detail, size_t cap);
    ft_status (*video_read)(ft_video_reader *r, const ft_image **frame,
                            double *t, char *detail, size_t cap);
    double (*video_fps)(const ft_video_reader *r);
    long (*video_frame_count)(const ft_video_reader *r);
    double (*video_duration)(const ft_video_reader *r);
    void (*video_close)(ft_video_reader *r);
    ft_status (*read_audio)(const char *path, ft_audio *out, char *detail,
                            size_t cap);
    void (*video_set_stop)(ft_video_reader *r, int (*stop)(void *), void *arg);
    long (*video_skipped)(const ft_video_reader *r);
    /* read_audio keeping at most max_s seconds from the video's start
     * (ft_av_read_audio_max) */
    ft_status (*read_audio_max)(const char *path, double max_s, ft_audio *out,
                                char *detail, size_t cap);
    /* new members go here */
} ft_av_module;

/* The entry point: checks the host (NULL when it does not match this
 * module's ABI) and returns the module's table, valid until unload (never:
 * the module stays loaded). host must outlive the module. */
typedef const ft_av_module *(*ft_av_module_entry_fn)(const ft_av_host *host);

/* Inside the module: the host given to the entry point, and the encoders
 * of av_encode.c. */
extern const ft_av_host *ft__av_host;
/* Inside the module: the host's output_open_scratch (av_host_calls.c). The
 * module reports through detail buffers (the writer's, or the caller's);
 * the library's public functions, on the calling thread, hand them to
 * ft_last_error(). */
ft_status ft__avh_output_open_scratch(ft_output **out, char *detail, size_t cap);
/* Inside the module: the host's output_create_begin / _end. */
void ft__avh_output_create_begin(void);
void ft__avh_output_create_end(void);
extern const ft__enc_backend ft__av_enc_mp4;
extern const ft__enc_backend ft__av_enc_webm;
/* Inside the module: the decoder (av_decode.c), the table's decoding
 * members: av/av_decode.h's functions with the reason of a failure in
 * detail (cap bytes; "" when there is none to add to the status). */
ft_status ft__avm_video_open(const char *path, ft_video_source src, double fps,
                             ft_video_reader **out, char *detail, size_t cap);
ft_status ft__avm_video_read(ft_video_reader *r, const ft_image **frame,
                             double *t, char *detail, size_t cap);
double ft__avm_video_fps(const ft_video_reader *r);
long ft__avm_video_frame_count(const ft_video_reader *r);
double ft__avm_video_duration(const ft_video_reader *r);
void ft__avm_video_close(ft_video_reader *r);
void ft__avm_video_set_stop(ft_video_reader *r, int (*stop)(void *), void *arg);
long ft__avm_video_skipped(const ft_video_reader *r);
ft_status ft__avm_read_audio(const char *path, ft_audio *out, char *detail,
                             size_t cap);
ft_status ft__avm_read_audio_max(const char *path, double max_s, ft_audio *out,
                                 char *detail, size_t cap);

/* Host side (src/encode/av_load.c): the module, loaded on first call
 * (thread-safe). On failure returns NULL with a one-line reason in detail,
 * e.g. "video support module not found: tried ..."; the status to report is
 * then FT_ERR_UNSUPPORTED. */
const ft_av_module *ft__av_module_get(char *detail, size_t cap);

#endif
