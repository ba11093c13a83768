/* Cairo, which draws the face strokes (strokes.c), lives in the module
 * facetoon-cairo.so (src/ext/cairo.c, found as core/module.h says;
 * FT_CAIRO_MODULE names it), loaded on the first stroke drawn: a program
 * that draws none never maps Cairo and its X11 / fontconfig / freetype /
 * pixman set. strokes.c includes this header instead of <cairo.h>: its
 * cairo_* calls go through the module's table. */
#ifndef FT_TOON_CAIRO_API_H
#define FT_TOON_CAIRO_API_H

#include <cairo.h>
#include <stdint.h>

#include "core/module.h"
#include "facetoon/core.h"

#define FT__CAIRO_ABI 1u

/* every function of the library the code calls */
#define FT__CAIRO_FNS(X) \
    X(cairo_arc) \
    X(cairo_clip) \
    X(cairo_close_path) \
    X(cairo_create) \
    X(cairo_destroy) \
    X(cairo_fill) \
    X(cairo_fill_preserve) \
    X(cairo_image_surface_create) \
    X(cairo_image_surface_get_data) \
    X(cairo_image_surface_get_height) \
    X(cairo_image_surface_get_stride) \
    X(cairo_image_surface_get_width) \
    X(cairo_line_to) \
    X(cairo_move_to) \
    X(cairo_new_path) \
    X(cairo_new_sub_path) \
    X(cairo_restore) \
    X(cairo_save) \
    X(cairo_set_antialias) \
    X(cairo_set_fill_rule) \
    X(cairo_set_line_join) \
    X(cairo_set_line_width) \
    X(cairo_set_source_rgba) \
    X(cairo_status) \
    X(cairo_stroke) \
    X(cairo_surface_destroy) \
    X(cairo_surface_flush) \
    X(cairo_surface_status)

typedef struct ft__cairo_api {
    ft__ext_head head;
#define FT__CAIRO_FIELD(f) __typeof__(f) *f;
    FT__CAIRO_FNS(FT__CAIRO_FIELD)
#undef FT__CAIRO_FIELD
} ft__cairo_api;

#ifndef FT__CAIRO_MODULE
extern ft__ext ft__cairo_ext;
/* FT_OK once the module is loaded; FT_ERR_UNSUPPORTED with a one-line
 * reason in detail (may be NULL) when it cannot be. */
ft_status ft__cairo_load(char *detail, size_t cap);
/* the loaded table: only after ft__cairo_load returned FT_OK */
static inline const ft__cairo_api *ft__cairo(void)
{
    return (const ft__cairo_api *)ft__cairo_ext.table;
}
#define cairo_arc(...) (ft__cairo()->cairo_arc(__VA_ARGS__))
#define cairo_clip(...) (ft__cairo()->cairo_clip(__VA_ARGS__))
#define cairo_close_path(...) (ft__cairo()->cairo_close_path(__VA_ARGS__))
#define cairo_create(...) (ft__cairo()->cairo_create(__VA_ARGS__))
#define cairo_destroy(...) (ft__cairo()->cairo_destroy(__VA_ARGS__))
#define cairo_fill(...) (ft__cairo()->cairo_fill(__VA_ARGS__))
#define cairo_fill_preserve(...) (ft__cairo()->cairo_fill_preserve(__VA_ARGS__))
#define cairo_image_surface_create(...) (ft__cairo()->cairo_image_surface_create(__VA_ARGS__))
#define cairo_image_surface_get_data(...) (ft__cairo()->cairo_image_surface_get_data(__VA_ARGS__))
#define cairo_image_surface_get_height(...) (ft__cairo()->cairo_image_surface_get_height(__VA_ARGS__))
#define cairo_image_surface_get_stride(...) (ft__cairo()->cairo_image_surface_get_stride(__VA_ARGS__))
#define cairo_image_surface_get_width(...) (ft__cairo()->cairo_image_surface_get_width(__VA_ARGS__))
#define cairo_line_to(...) (ft__cairo()->cairo_line_to(__VA_ARGS__))
#define cairo_move_to(...) (ft__cairo()->cairo_move_to(__VA_ARGS__))
#define cairo_new_path(...) (ft__cairo()->cairo_new_path(__VA_ARGS__))
#define cairo_new_sub_path(...) (ft__cairo()->cairo_new_sub_path(__VA_ARGS__))
#define cairo_restore(...) (ft__cairo()->cairo_restore(__VA_ARGS__))
#define cairo_save(...) (ft__cairo()->cairo_save(__VA_ARGS__))
#define cairo_set_antialias(...) (ft__cairo()->cairo_set_antialias(__VA_ARGS__))
#define cairo_set_fill_rule(...) (ft__cairo()->cairo_set_fill_rule(__VA_ARGS__))
#define cairo_set_line_join(...) (ft__cairo()->cairo_set_line_join(__VA_ARGS__))
#define cairo_set_line_width(...) (ft__cairo()->cairo_set_line_width(__VA_ARGS__))
#define cairo_set_source_rgba(...) (ft__cairo()->cairo_set_source_rgba(__VA_ARGS__))
#define cairo_status(...) (ft__cairo()->cairo_status(__VA_ARGS__))
#define cairo_stroke(...) (ft__cairo()->cairo_stroke(__VA_ARGS__))
#define cairo_surface_destroy(...) (ft__cairo()->cairo_surface_destroy(__VA_ARGS__))
#define cairo_surface_flush(...) (ft__cairo()->cairo_surface_flush(__VA_ARGS__))
#define cairo_surface_status(...) (ft__cairo()->cairo_surface_status(__VA_ARGS__))
#endif

#endif
