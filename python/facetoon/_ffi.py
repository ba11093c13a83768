"""The C declarations facetoon uses (cffi ABI mode) and how libfacetoon is found.

Only public ``ft_*`` functions of the installed headers are declared. cffi's
ABI mode lays the structs out from these declarations, so they are copied
field for field (reserved fields included) from include/facetoon/*.h; the
test suite compares every size and offset with what the C compiler gives
(tests/py_abi_layout.c), so a header change that is not mirrored here fails
the tests instead of corrupting memory.

Finding the shared library, first match wins:
  1. the environment variable FACETOON_LIBRARY (a path to libfacetoon.so*);
  2. the build tree, when the package is imported from a source checkout
     (``<checkout>/build/libfacetoon.so`` next to ``<checkout>/python/``);
  3. pkg-config: ``pkg-config --variable=libdir facetoon`` (honours
     PKG_CONFIG_PATH), then libfacetoon.so.2 / libfacetoon.so in that folder;
  4. the system loader: ``libfacetoon.so.2`` by name (LD_LIBRARY_PATH,
     ld.so.cache), then ctypes.util.find_library("facetoon").
"""
import ctypes.util
import os
import subprocess

from cffi import FFI

CDEF = r"""
typedef int ft_status;       /* enum ft_status */

const char *ft_strerror(ft_status st);
const char *ft_last_error(void);
const char *ft_version(void);

typedef struct ft_point { float x, y; } ft_point;
typedef struct ft_rect { float x, y, w, h; } ft_rect;
typedef struct ft_landmarks { ft_point pt[68]; } ft_landmarks;

typedef struct ft_image {
    int width, height;
    int channels;
    ptrdiff_t stride;
    uint8_t *data;
    int owns;
} ft_image;
void ft_image_destroy(ft_image *img);
ft_status ft_image_convert(const ft_image *src, int channels, ft_image **out);
typedef struct ft_load_opts {
    uint64_t max_pixels;
    int no_orientation;
    int reserved[6];
} ft_load_opts;
void ft_load_opts_init(ft_load_opts *o);
ft_status ft_image_load(const char *path, const ft_load_opts *opts,
                        ft_image **out);
ft_status ft_image_save_png(const ft_image *img, const char *path);
ft_status ft_image_save_jpeg(const ft_image *img, int quality, const char *path);

/* detect.h */
typedef struct ft_detector ft_detector;
ft_status ft_detector_load(const char *path, ft_detector **out);
void ft_detector_destroy(ft_detector *d);

/* shape.h */
typedef struct ft_shape_model ft_shape_model;
ft_status ft_shape_model_load(const char *path, ft_shape_model **out);
void ft_shape_model_destroy(ft_shape_model *m);

/* rig.h / expr.h */
typedef struct ft_rig_params {
    float eye_open[2];
    float lower_lid[2];
    float brow_raise[2];
    float brow_head[2];
    float brow_tail[2];
    float brow_in[2];
    float mouth_open;
    float mouth_width;
    float corner_lift;
    float upper_lip;
    float lower_lip;
    float teeth;
    float roll;
    float reserved[7];
} ft_rig_params;
typedef struct ft_expr_mix { float w[6]; } ft_expr_mix;
const char *ft_expr_name(int e);
int ft_expr_from_name(const char *name);
void ft_expr_mix_zero(ft_expr_mix *m);
void ft_expr_to_params(const ft_expr_mix *mix, ft_rig_params *out);
void ft_rig_params_apply_controls(ft_rig_params *p, float eyes, float mouth,
                                  float brows);

typedef int ft_ease;         /* enum ft_ease */
typedef struct ft_keyframe {
    float t;
    ft_expr_mix mix;
    float eyes, mouth, brows;
    ft_ease ease;
    float roll;
} ft_keyframe;
typedef struct ft_timeline ft_timeline;
ft_status ft_timeline_create(float duration, int fps, int loop, int blink,
                             ft_timeline **out);
ft_status ft_timeline_add_key(ft_timeline *tl, const ft_keyframe *k);
ft_status ft_timeline_create_default(const ft_expr_mix *mix, float duration,
                                     int fps, int loop, int blink,
                                     ft_timeline **out);
ft_status ft_timeline_parse_json(const char *json, size_t len,
                                 ft_timeline **out);
void ft_timeline_destroy(ft_timeline *tl);
void ft_timeline_set_seed(ft_timeline *tl, unsigned seed);
void ft_timeline_set_blink(ft_timeline *tl, int blink);
int ft_timeline_frames(const ft_timeline *tl);

/* caricature.h */
typedef int ft_trapezoid_mode;   /* enum ft_trapezoid_mode */
typedef struct ft_caricature_opts {
    float exaggerate;
    ft_trapezoid_mode trapezoid;
    float trapezoid_amount;
    int trapezoid_shrink;
    float falloff;
    int reserved[6];
} ft_caricature_opts;
void ft_caricature_opts_init(ft_caricature_opts *o);

/* toon.h */
const char *ft_toon_preset_name(int i);

/* encode.h */
typedef int ft_anim_format;      /* enum ft_anim_format */
typedef struct ft_anim_opts {
    ft_anim_format format;
    int loop_count;
    int quality;
    int threads;
    int gif_palette;
    int reserved[7];
} ft_anim_opts;
void ft_anim_opts_init(ft_anim_opts *o);
ft_anim_format ft_anim_format_from_path(const char *path);
ft_anim_format ft_anim_format_from_name(const char *name);

/* pipeline.h */
typedef struct ft_pipeline ft_pipeline;
typedef enum ft_fit_method {
    FT_FIT_AUTO = 0, FT_FIT_ERT = 1, FT_FIT_ASM = 2
} ft_fit_method;
typedef struct ft_pipeline_opts {
    const ft_landmarks *landmarks;
    int face_index;
    const ft_shape_model *model;
    const char *model_path;
    const ft_detector *detector;
    int size;
    ft_caricature_opts caricature;
    const char *style;
    int threads;
    float eyes, mouth, brows;
    ft_fit_method fit_method;
    int reserved[7];
} ft_pipeline_opts;
void ft_pipeline_opts_init(ft_pipeline_opts *o);
ft_status ft_pipeline_create(const ft_image *img, const ft_pipeline_opts *opts,
                             ft_pipeline **out);
void ft_pipeline_destroy(ft_pipeline *pl);

int ft_pipeline_width(const ft_pipeline *pl);
int ft_pipeline_height(const ft_pipeline *pl);
void ft_pipeline_landmarks(const ft_pipeline *pl, ft_landmarks *out);
void ft_pipeline_box(const ft_pipeline *pl, ft_rect *out);
const ft_image *ft_pipeline_image(const ft_pipeline *pl);
ft_status ft_pipeline_set_caricature(ft_pipeline *pl,
                                     const ft_caricature_opts *c);
ft_status ft_pipeline_set_style(ft_pipeline *pl, const char *style);
ft_status ft_pipeline_render(ft_pipeline *pl, const ft_rig_params *p,
                             ft_image **out, ft_landmarks *moved);
typedef int (*ft_progress_fn)(void *user, int done, int total);
ft_status ft_pipeline_run(ft_pipeline *pl, const ft_timeline *tl,
                          const ft_anim_opts *ao, const char *path,
                          ft_progress_fn progress, void *user);
"""

# Status codes, in the order of FT_STATUS_LIST (include/facetoon/core.h).
STATUS_NAMES = (
    "FT_OK", "FT_ERR_NOMEM", "FT_ERR_INVALID_ARG", "FT_ERR_IO", "FT_ERR_EMPTY",
    "FT_ERR_FORMAT", "FT_ERR_TRUNCATED", "FT_ERR_CORRUPT", "FT_ERR_TOO_LARGE",
    "FT_ERR_UNSUPPORTED", "FT_ERR_VERSION", "FT_ERR_RANGE", "FT_ERR_NO_FACE",
    "FT_ERR_ENCODE", "FT_ERR_INTERNAL", "FT_ERR_CANCELLED",
)

# The structs the layout test checks against the C compiler.
CHECKED_STRUCTS = (
    "ft_point", "ft_rect", "ft_landmarks", "ft_image", "ft_load_opts",
    "ft_rig_params", "ft_expr_mix",
    "ft_keyframe", "ft_caricature_opts", "ft_anim_opts", "ft_pipeline_opts",
)

ffi = FFI()
ffi.cdef(CDEF)


def _pkg_config_libdir():
    try:
        out = subprocess.run(["pkg-config", "--variable=libdir", "facetoon"],
                             capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    d = out.stdout.strip()
    return d if out.returncode == 0 and d else None


def candidates():
    """The places searched for libfacetoon, in order, as (how, path) pairs."""
    found = []
    env = os.environ.get("FACETOON_LIBRARY")
    if env:
        return [("FACETOON_LIBRARY", env)]
    here = os.path.dirname(os.path.abspath(__file__))
    checkout = os.path.dirname(os.path.dirname(here))
    if os.path.isfile(os.path.join(checkout, "include", "facetoon", "core.h")):
        found.append(("build tree",
                      os.path.join(checkout, "build", "libfacetoon.so")))
    libdir = _pkg_config_libdir()
    if libdir:
        for name in ("libfacetoon.so.2", "libfacetoon.so"):
            found.append(("pkg-config", os.path.join(libdir, name)))
    found.append(("system loader", "libfacetoon.so.2"))
    name = ctypes.util.find_library("facetoon")
    if name:
        found.append(("system loader", name))
    return found


def load():
    """dlopen libfacetoon; OSError naming every place tried when none loads."""
    tried = []
    for how, path in candidates():
        if os.sep in path and not os.path.exists(path):
            tried.append("%s: %s (absent)" % (how, path))
            if how == "FACETOON_LIBRARY":
                break
            continue
        try:
            return ffi.dlopen(path), path
        except OSError as e:
            tried.append("%s: %s (%s)" % (how, path, e))
            if how == "FACETOON_LIBRARY":
                break
    raise OSError("facetoon: cannot load libfacetoon.so; tried " + "; ".join(tried) +
                  ". Set FACETOON_LIBRARY to the library's path "
                  "(e.g. build/libfacetoon.so) or install it (cmake --install).")
