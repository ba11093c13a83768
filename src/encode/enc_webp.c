/* Animated WebP through libwebp's WebPAnimEncoder (libwebpmux). */
#include <string.h>

#include <webp/encode.h>
#include <webp/mux.h>

#include "../core/ft_internal.h"
#include "encode_internal.h"

typedef struct {
    WebPAnimEncoder *enc;
    WebPConfig config;
} ft__webp_state;

static ft_status ft__webp_create(ft_anim_writer *w, void **state)
{
    ft__webp_state *s;
    WebPAnimEncoderOptions eo;
    int q = w->opts.quality;

    s = ft__calloc(1, sizeof *s);
    if (!s)
        return FT_ERR_NOMEM;
    if (!WebPAnimEncoderOptionsInit(&eo) || !WebPConfigInit(&s->config)) {
        ft__free(s);
        return FT_ERR_INTERNAL;
    }
    eo.anim_params.loop_count = w->opts.loop_count;
    eo.anim_params.bgcolor = 0xFFFFFFFFu;
    eo.allow_mixed = 0;
    if (q >= 100) {
        /* Lossless at a moderate effort. */
        WebPConfigLosslessPreset(&s->config, 4);
    } else {
        if (!WebPConfigPreset(&s->config, WEBP_PRESET_DRAWING, (float)q)) {
            ft__free(s);
            return FT_ERR_INTERNAL;
        }
        s->config.method = 4;
    }
    s->config.thread_level = ft__enc_threads(w->opts.threads) > 1;
    if (!WebPValidateConfig(&s->config)) {
        ft__free(s);
        return FT_ERR_INTERNAL;
    }
    s->enc = WebPAnimEncoderNew(w->width, w->height, &eo);
    if (!s->enc) {
        ft__free(s);
        return FT_ERR_NOMEM;
    }
    *state = s;
    return FT_OK;
}

static ft_status ft__webp_add(ft_anim_writer *w, void *state,
                              const ft_image *frame, int ts)
{
    ft__webp_state *s = state;
    WebPPicture pic;
    int ok;

    if (!WebPPictureInit(&pic))
        return FT_ERR_INTERNAL;
    pic.width = frame->width;
    pic.height = frame->height;
    pic.use_argb = 1;
    if (frame->stride > (ptrdiff_t)0x7fffffff)
        return FT_ERR_TOO_LARGE;
    ok = frame->channels == 4
             ? WebPPictureImportRGBA(&pic, frame->data, (int)frame->stride)
             : WebPPictureImportRGB(&pic, frame->data, (int)frame->stride);
    if (!ok) {
        WebPPictureFree(&pic);
        return FT_ERR_NOMEM;
    }
    ok = WebPAnimEncoderAdd(s->enc, &pic, ts, &s->config);
    WebPPictureFree(&pic);
    if (!ok) {
        ft__set_detail(w->detail, sizeof w->detail, "WebP: %s",
                       WebPAnimEncoderGetError(s->enc));
        return FT_ERR_ENCODE;
    }
    return FT_OK;
}

static ft_status ft__webp_finish(ft_anim_writer *w, void *state,
                                 const int *ts, int n, int end)
{
    ft__webp_state *s = state;
    WebPData data;
    ft_status st;
    (void)ts;
    (void)n;

    WebPDataInit(&data);
    if (!WebPAnimEncoderAdd(s->enc, NULL, end, NULL) ||
        !WebPAnimEncoderAssemble(s->enc, &data)) {
        ft__set_detail(w->detail, sizeof w->detail, "WebP: %s",
                       WebPAnimEncoderGetError(s->enc));
        WebPDataClear(&data);
        return FT_ERR_ENCODE;
    }
    st = ft__enc_write(w, data.bytes, data.size);
    WebPDataClear(&data);
    return st;
}

static void ft__webp_destroy(void *state)
{
    ft__webp_state *s = state;
    WebPAnimEncoderDelete(s->enc);
    ft__free(s);
}

const ft__enc_backend ft__enc_webp = {ft__webp_create, NULL, ft__webp_add,
                                      NULL, ft__webp_finish, ft__webp_destroy};
