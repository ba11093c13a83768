/* ft_pipeline: options, create / destroy, accessors, set_*, last error. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "core/ft_internal.h"
#include "pipeline_internal.h"
#include "toon/cairo_api.h"

ft_status ft__pipeline_fail(ft_pipeline *pl, ft_status st, const char *fmt, ...)
{
    char buf[FT__PIPELINE_ERR];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (pl)
        memcpy(pl->err, buf, sizeof buf);
    return ft__fail_detail(st, buf);
}

float ft__pipeline_margin(int width, int height)
{
    return 0.25f * (float)(width + height);
}

void ft_pipeline_opts_init(ft_pipeline_opts *o)
{
    if (!o)
        return;
    memset(o, 0, sizeof *o);
    ft_caricature_opts_init(&o->caricature);
    o->style = "toon";
    o->eyes = 1.0f;
}

/* Parse a style name into pl (unchanged on failure). */
static ft_status ft__pipeline_style_name(ft_pipeline *pl, const char *style)
{
    ft_toon_opts to;
    ft_toon *r = NULL;
    int toon = strcmp(style, "photo") != 0;
    ft_status st;
    if (strlen(style) >= sizeof pl->style)
        return ft__pipeline_fail(pl, FT_ERR_INVALID_ARG, "unknown style '%.32s'", style);
    ft_toon_opts_init(&to);
    if (toon && ft_toon_preset(style, &to) != FT_OK)
        return ft__pipeline_fail(pl, FT_ERR_INVALID_ARG, "unknown style '%s'", style);
    if (toon) {
        st = ft_toon_create(&to, &r);
        if (st != FT_OK)
            return ft__pipeline_fail(pl, st, "cannot set up the style: %s",
                                     ft_last_error());
        /* its face strokes are drawn by Cairo, in a module loaded on first
         * use: a missing module is reported here, before any frame */
        if (to.stroke_width > 0.0f) {
            char why[1024];
            if (ft__cairo_load(why, sizeof why) != FT_OK) {
                ft_toon_destroy(r);
                return ft__pipeline_fail(pl, FT_ERR_UNSUPPORTED, "%s", why);
            }
        }
    }
    ft_toon_destroy(pl->toon_r);
    pl->toon_r = r;
    pl->toon = toon;
    pl->toon_opts = to;
    snprintf(pl->style, sizeof pl->style, "%s", style);
    return FT_OK;
}

ft_status ft__pipeline_model(ft_pipeline *pl)
{
    ft_status st;
    if (pl->model)
        return FT_OK;
    st = ft_shape_model_load(pl->model_path, &pl->own_model);
    if (st != FT_OK)
        return ft__pipeline_fail(pl, st, "%s: %s",
                                 pl->model_path ? pl->model_path : "model",
                                 ft_last_error());
    pl->model = pl->own_model;
    return FT_OK;
}

/* Stages 1-3: RGB copy of img, its landmarks, the working size. */
static ft_status ft__pipeline_photo(ft_pipeline *pl, const ft_image *img,
                                    const ft_pipeline_opts *o)
{
    ft_image *rgb = NULL, *sized = NULL;
    ft_landmarks lm;
    ft_rect box;
    ft_status st;
    int longer = img->width >= img->height ? img->width : img->height;

    if (o->landmarks) {
        lm = *o->landmarks;
        if (ft_landmarks_check(&lm, img->width, img->height,
                               ft__pipeline_margin(img->width, img->height)) != FT_OK)
            return ft__pipeline_fail(pl, FT_ERR_RANGE,
                                     "the points lie outside the %dx%d image",
                                     img->width, img->height);
        box = ft_landmarks_bbox(&lm);
    }
    st = ft_image_convert(img, 3, &rgb);
    if (st != FT_OK)
        return ft__pipeline_fail(pl, st, "%s", ft_last_error());
    if (!o->landmarks) {
        st = ft__pipeline_find(pl, rgb, o->detector, o->face_index, &lm, &box);
        if (st != FT_OK) {
            ft_image_destroy(rgb);
            return st;
        }
    }
    if (o->size > 0 && o->size != longer) {
        double s;
        st = ft_image_resize(rgb, o->size, &sized, &lm);
        if (st != FT_OK) {
            ft_image_destroy(rgb);
            return ft__pipeline_fail(pl, st, "cannot resize: %s", ft_last_error());
        }
        s = (double)o->size / (double)longer;
        box.x = (float)(box.x * s);
        box.y = (float)(box.y * s);
        box.w = (float)(box.w * s);
        box.h = (float)(box.h * s);
        ft_image_destroy(rgb);
        rgb = sized;
    }
    pl->img = rgb;
    pl->lm = lm;
    pl->box = box;
    return FT_OK;
}

static ft_status ft__pipeline_create_impl(const ft_image *img, const ft_pipeline_opts *opts,
                             ft_pipeline **out)
{
    ft_pipeline_opts def;
    ft_pipeline *pl;
    ft_status st;

    if (out)
        *out = NULL;
    if (!opts) {
        ft_pipeline_opts_init(&def);
        opts = &def;
    }
    if (!img || !img->data || !out)
        return ft__pipeline_fail(NULL, FT_ERR_INVALID_ARG, "no image or no output");
    if (ft__image_check(img) != FT_OK)   /* its detail says what */
        return FT_ERR_INVALID_ARG;
    if (opts->face_index < 0)
        return ft__pipeline_fail(NULL, FT_ERR_INVALID_ARG,
                                 "face index %d is negative", opts->face_index);
    if (opts->size < 0 || opts->size > FT_MAX_DIM)
        return ft__pipeline_fail(NULL, FT_ERR_INVALID_ARG,
                                 "working size %d outside 0..%d", opts->size, FT_MAX_DIM);
    pl = ft__calloc(1, sizeof *pl);
    if (!pl)
        return ft__pipeline_fail(NULL, FT_ERR_NOMEM, "out of memory");
    pl->model = opts->model;
    pl->threads = opts->threads;
    pl->fit_method = opts->fit_method;
    pl->eyes = opts->eyes;
    pl->mouth = opts->mouth;
    pl->brows = opts->brows;
    if (opts->model_path) {
        pl->model_path = ft__strdup(opts->model_path);
        if (!pl->model_path) {
            st = ft__pipeline_fail(pl, FT_ERR_NOMEM, "out of memory");
            goto fail;
        }
    }
    st = ft__pipeline_style_name(pl, opts->style ? opts->style : "toon");
    if (st == FT_OK)
        st = ft__pipeline_photo(pl, img, opts);
    if (st == FT_OK)
        st = ft__pipeline_build(pl, &pl->lm, &opts->caricature);
    if (st == FT_OK) {
        st = ft_image_create(pl->img->width, pl->img->height, 3, &pl->frame);
        if (st != FT_OK)
            ft__pipeline_fail(pl, st, "%s", ft_last_error());
    }
    if (st != FT_OK)
        goto fail;
    pl->err[0] = '\0';
    *out = pl;
    return FT_OK;
fail:
    ft__pipeline_fail(NULL, st, "%s", pl->err[0] ? pl->err : ft_strerror(st));
    ft_pipeline_destroy(pl);
    return st;
}

ft_status ft_pipeline_create(const ft_image *img, const ft_pipeline_opts *opts,
                             ft_pipeline **out)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__pipeline_create_impl(img, opts, out), seq);
}

void ft_pipeline_destroy(ft_pipeline *pl)
{
    if (!pl)
        return;
    ft_image_destroy(pl->img);
    ft_image_destroy(pl->frame);
    ft_map_destroy(pl->car);
    ft_animator_destroy(pl->an);
    ft_toon_destroy(pl->toon_r);
    ft_shape_model_destroy(pl->own_model);
    ft__free(pl->model_path);
    ft__free(pl);
}

int ft_pipeline_width(const ft_pipeline *pl)
{
    return pl ? pl->img->width : 0;
}

int ft_pipeline_height(const ft_pipeline *pl)
{
    return pl ? pl->img->height : 0;
}

void ft_pipeline_landmarks(const ft_pipeline *pl, ft_landmarks *out)
{
    if (pl && out)
        *out = pl->lm;
}

void ft_pipeline_box(const ft_pipeline *pl, ft_rect *out)
{
    if (pl && out)
        *out = pl->box;
}

const ft_image *ft_pipeline_image(const ft_pipeline *pl)
{
    return pl ? pl->img : NULL;
}

static ft_status ft__pipeline_set_landmarks_impl(ft_pipeline *pl, const ft_landmarks *lm)
{
    ft_status st;
    if (!pl || !lm)
        return pl ? ft__pipeline_fail(pl, FT_ERR_INVALID_ARG, "no landmarks")
                  : ft__fail_status(FT_ERR_INVALID_ARG);
    if (ft_landmarks_check(lm, pl->img->width, pl->img->height,
                           ft__pipeline_margin(pl->img->width, pl->img->height)) != FT_OK)
        return ft__pipeline_fail(pl, FT_ERR_RANGE,
                                 "the points lie outside the %dx%d image",
                                 pl->img->width, pl->img->height);
    st = ft__pipeline_build(pl, lm, &pl->caricature);
    if (st != FT_OK)
        return st;
    pl->lm = *lm;
    pl->box = ft_landmarks_bbox(lm);
    ft_toon_reset(pl->toon_r);
    pl->err[0] = '\0';
    return FT_OK;
}

ft_status ft_pipeline_set_landmarks(ft_pipeline *pl, const ft_landmarks *lm)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__pipeline_set_landmarks_impl(pl, lm), seq);
}

static ft_status ft__pipeline_set_caricature_impl(ft_pipeline *pl, const ft_caricature_opts *c)
{
    ft_status st;
    if (!pl || !c)
        return pl ? ft__pipeline_fail(pl, FT_ERR_INVALID_ARG, "no caricature options")
                  : ft__fail_status(FT_ERR_INVALID_ARG);
    st = ft__pipeline_build(pl, &pl->lm, c);
    if (st != FT_OK)
        return st;
    ft_toon_reset(pl->toon_r);
    pl->err[0] = '\0';
    return FT_OK;
}

ft_status ft_pipeline_set_caricature(ft_pipeline *pl, const ft_caricature_opts *c)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__pipeline_set_caricature_impl(pl, c), seq);
}

static ft_status ft__pipeline_set_style_impl(ft_pipeline *pl, const char *style)
{
    ft_status st;
    if (!pl)
        return ft__fail_status(FT_ERR_INVALID_ARG);
    if (!style)
        return FT_OK;
    st = ft__pipeline_style_name(pl, style);
    if (st == FT_OK)
        pl->err[0] = '\0';
    return st;
}

ft_status ft_pipeline_set_style(ft_pipeline *pl, const char *style)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__pipeline_set_style_impl(pl, style), seq);
}
