/* Loading the video support module (src/av/, see av/av_module.h) on first
 * use, and the MP4 / WebM writer backends that forward to it. libfacetoon
 * itself links no libav* library: a program that never asks for a video
 * format never maps FFmpeg. */
#include <dlfcn.h>
#include <pthread.h>
#include <stddef.h>

#include "av/av_module.h"
#include "core/ft_internal.h"
#include "core/module.h"
#include "encode_internal.h"
#include "facetoon/output.h"
#include "io/output_internal.h"

/* The host table's scratch opener: the module gets the detail in its
 * buffer (the call runs on the caller's thread, like every module call). */
static ft_status ft__host_open_scratch(ft_output **out, char *detail, size_t cap)
{
    ft_status st = ft_output_open_scratch(out);
    if (st != FT_OK)
        ft__set_detail(detail, cap, "%s", ft_last_error());
    return st;
}

static const ft_av_host ft__av_host_table = {
    FT_AV_MODULE_ABI, sizeof(ft_av_host), sizeof(ft_anim_writer),
    ft__enc_pack,     ft__enc_threads,    ft_read_file,
    ft_write_file_atomic, ft_image_create, ft_image_destroy, ft_image_convert,
    ft_image_load,    ft_audio_free,      ft_strerror,
    ft__enc_write,    ft__host_open_scratch, ft_output_temp_path,
    ft_output_is_direct, ft_output_abort, ft__output_create_begin,
    ft__output_create_end,
};

/* Loaded once and kept; a failed search is retried on the next call (the
 * environment or the files may have changed), all under ft__av_mu. */
static pthread_mutex_t ft__av_mu = PTHREAD_MUTEX_INITIALIZER;
static const ft_av_module *_Atomic ft__av_mod;
static char ft__av_why[1024]; /* why it could not be loaded */

static void ft__av_load(void)
{
    ft_av_module_entry_fn entry;
    const ft_av_module *m;
    void *h = ft__module_open(FT_AV_MODULE_FILE, "FT_AV_MODULE",
                              "video support module", ft__av_why,
                              sizeof ft__av_why);
    if (!h)
        return;
    *(void **)&entry = dlsym(h, FT_AV_MODULE_ENTRY);
    m = entry ? entry(&ft__av_host_table) : NULL;
    if (!m || m->abi != FT_AV_MODULE_ABI ||
        m->size < offsetof(ft_av_module, read_audio) + sizeof m->read_audio) {
        ft__set_detail(ft__av_why, sizeof ft__av_why,
                       "video support module is from another build of "
                       "facetoon");
        dlclose(h);
        return;
    }
    ft__av_mod = m; /* stays loaded */
}

const ft_av_module *ft__av_module_get(char *detail, size_t cap)
{
    const ft_av_module *m = ft__av_mod;
    if (m)
        return m;
    pthread_mutex_lock(&ft__av_mu);
    if (!ft__av_mod)
        ft__av_load();
    m = ft__av_mod;
    if (!m)
        ft__set_detail(detail, cap, "%s", ft__av_why);
    pthread_mutex_unlock(&ft__av_mu);
    return m;
}

/* ---- the MP4 / WebM backends: forwarded to the module ----------------- */

static ft_status ft__mp4_create(ft_anim_writer *w, void **state)
{
    const ft_av_module *m = ft__av_module_get(w->detail, sizeof w->detail);
    return m ? m->mp4.create(w, state) : FT_ERR_UNSUPPORTED;
}

static ft_status ft__webm_create(ft_anim_writer *w, void **state)
{
    const ft_av_module *m = ft__av_module_get(w->detail, sizeof w->detail);
    return m ? m->webm.create(w, state) : FT_ERR_UNSUPPORTED;
}

/* start / add / finish / destroy run only after a successful create */
#define FT__AV_FORWARD(fmt)                                                   \
    static ft_status ft__##fmt##_start(ft_anim_writer *w, void *state)        \
    {                                                                         \
        return ft__av_mod->fmt.start ? ft__av_mod->fmt.start(w, state)        \
                                     : FT_OK;                                 \
    }                                                                         \
    static ft_status ft__##fmt##_add(ft_anim_writer *w, void *state,          \
                                     const ft_image *frame, int ts)           \
    {                                                                         \
        return ft__av_mod->fmt.add(w, state, frame, ts);                      \
    }                                                                         \
    static ft_status ft__##fmt##_finish(ft_anim_writer *w, void *state,       \
                                        const int *ts, int n, int end)        \
    {                                                                         \
        return ft__av_mod->fmt.finish(w, state, ts, n, end);                  \
    }                                                                         \
    static void ft__##fmt##_destroy(void *state)                              \
    {                                                                         \
        if (state && ft__av_mod)                                              \
            ft__av_mod->fmt.destroy(state);                                   \
    }                                                                         \
    const ft__enc_backend ft__enc_##fmt = {                                   \
        ft__##fmt##_create, ft__##fmt##_start,  ft__##fmt##_add, NULL,        \
        ft__##fmt##_finish, ft__##fmt##_destroy};

FT__AV_FORWARD(mp4)
FT__AV_FORWARD(webm)
