/* The options render, animate, demo and caricature share, and the per-photo
 * job on top of the library's pipeline (facetoon/pipeline.h): the CLI loads
 * the photo, the model, the cascades and --points itself (so that their
 * errors name the file), the pipeline does the rest. Batch mode and demo
 * call ft_cli_animate_one. */
#ifndef FT_CLI_FACE_H
#define FT_CLI_FACE_H

#include "facetoon/facetoon.h"
#include "facetoon/rig.h"
#include "facetoon/expr.h"
#include "facetoon/pipeline.h"
#include "cli.h"
#include "style_opts.h"

typedef struct ft_cli_anim_opts {
    const char *points;       /* --points FILE, or NULL: detect */
    int face_index;           /* which detected face (0 = largest) */
    const char *model;        /* shape model path, NULL = shipped */
    int method;               /* --method: ft_fit_method (FT_FIT_AUTO) */
    ft_expr_mix mix;          /* --expr */
    float eyes, mouth, brows; /* --eyes (1), --mouth (0), --brows (0) */
    float duration;           /* --duration seconds (3) */
    int fps;                  /* --fps (25) */
    int size;                 /* --size: longer side of the output, 0 = as the photo */
    int full_size;            /* --full-size: no FT_CLI_WORK_SIZE cap */
    int loop;                 /* --loop: the animation returns to its start */
    int blink;                /* automatic blinks (1; --no-blink = 0) */
    unsigned seed;            /* blink schedule seed */
    const char *timeline;     /* --timeline FILE.json, or NULL */
    int threads;              /* remap threads (1) */
    int threads_given;        /* --threads was given (a batch caps its workers by it) */
    int quiet;                /* no progress on stderr */
    ft_cli_style style;       /* --exaggerate / --trapezoid / --style */
    const char *points_out;   /* render: write the frame's landmarks (.pts) */
    int format;               /* animate: ft_anim_format; 0 = from the path */
    const ft_timeline *timeline_obj; /* a timeline made by the caller (demo), or NULL */
    /* Loaded once for a batch and shared by its workers (both are immutable
     * and thread-safe), or NULL: each photo loads its own. */
    const ft_shape_model *shared_model;
    const ft_detector *shared_detector;
    const char *audio;        /* animate --audio SPEECH, or NULL */
} ft_cli_anim_opts;

void ft_cli_anim_opts_init(ft_cli_anim_opts *o, const char *style);

/* getopt_long codes of the options render and animate share. */
enum {
    FT_CLI_OPT_EXPR = 0x1200,
    FT_CLI_OPT_EYES,
    FT_CLI_OPT_MOUTH,
    FT_CLI_OPT_BROWS,
    FT_CLI_OPT_POINTS,
    FT_CLI_OPT_FACE,
    FT_CLI_OPT_MODEL,
    FT_CLI_OPT_SIZE,
    FT_CLI_OPT_THREADS,
    FT_CLI_OPT_METHOD,
    FT_CLI_OPT_FULL_SIZE
};

/* The working size's cap (longer side) unless --full-size: faces do not
 * need 40 MP, and memory stays bounded (README, --help). */
#define FT_CLI_WORK_SIZE 2048
#define FT_CLI_WORK_SIZE_HELP                                                 \
    "      --full-size     work on the photo's full size (default: a photo\n"  \
    "                      larger than 2048 px is scaled to 2048 px first)\n"

/* Memory a job needs per pixel of its working size (the photo, its frames,
 * the warp maps and the style's buffers; measured in doc/bench-memory.md). */
#define FT_CLI_BYTES_PER_PIXEL 64
/* The memory check before anything is allocated: when the working size is
 * the photo's own (--full-size), lower lo->max_pixels to what the memory
 * there is (MemAvailable, RLIMIT_AS / RLIMIT_DATA) can hold, so that the
 * decoder refuses a photo too large from its header. Returns the limit in
 * MB that was applied, 0 when none. */
long ft_cli_memory_limit(ft_load_opts *lo);
/* The memory there is for a job in bytes (the least of MemAvailable,
 * RLIMIT_AS and RLIMIT_DATA), 0 when it cannot be told. */
unsigned long long ft_cli_memory_available(void);

#define FT_CLI_FACE_LONGOPTS                                                  \
    {"expr", required_argument, NULL, FT_CLI_OPT_EXPR},                       \
    {"eyes", required_argument, NULL, FT_CLI_OPT_EYES},                       \
    {"mouth", required_argument, NULL, FT_CLI_OPT_MOUTH},                     \
    {"brows", required_argument, NULL, FT_CLI_OPT_BROWS},                     \
    {"points", required_argument, NULL, FT_CLI_OPT_POINTS},                   \
    {"face", required_argument, NULL, FT_CLI_OPT_FACE},                       \
    {"model", required_argument, NULL, FT_CLI_OPT_MODEL},                     \
    {"size", required_argument, NULL, FT_CLI_OPT_SIZE},                       \
    {"threads", required_argument, NULL, FT_CLI_OPT_THREADS},                 \
    {"method", required_argument, NULL, FT_CLI_OPT_METHOD},                   \
    {"full-size", no_argument, NULL, FT_CLI_OPT_FULL_SIZE}

/* Handle one of FT_CLI_FACE_LONGOPTS for cmd: 1 when it was one (stored in
 * o), 0 when opt is not one of them, -1 after printing a usage error. */
int ft_cli_face_option(ft_cli_anim_opts *o, const char *cmd, int opt,
                       const char *arg);

/* The same for FT_CLI_FACE_LONGOPTS and FT_CLI_STYLE_LONGOPTS together
 * (render and animate take both). */
int ft_cli_face_style_option(ft_cli_anim_opts *o, const char *cmd, int opt,
                             const char *arg);

/* A photo's pipeline and the model it reads (when the CLI loaded one). */
typedef struct ft_cli_face {
    ft_pipeline *pl;
    ft_shape_model *model;
} ft_cli_face;

/* Load `in` and make its pipeline from the options (landmarks from
 * o->points or the detector, o->size, o->style, o->shared_model /
 * o->shared_detector when set). Returns an exit code (messages printed);
 * on success free f with ft_cli_face_free. */
int ft_cli_face_create(const char *in, const ft_cli_anim_opts *o, ft_cli_face *f);
void ft_cli_face_free(ft_cli_face *f);

/* One still of `in` with the options' expression, eyes, mouth and brows
 * written to `out` (.png or .jpg). Returns an exit code (messages printed). */
int ft_cli_render_one(const char *cmd, const char *in, const char *out,
                      const ft_cli_anim_opts *o);

/* The animation of `in` written to `out` (.gif .mp4 .webm .webp, or a
 * folder of PNG frames for a path ending in '/' or an existing folder).
 * Returns an exit code (messages printed). */
int ft_cli_animate_one(const char *cmd, const char *in, const char *out,
                       const ft_cli_anim_opts *o);

/* Parse a --expr value into o->mix; 1 on success, else prints a usage
 * message for cmd and returns 0. */
int ft_cli_parse_expr(const char *cmd, const char *arg, ft_expr_mix *mix);

#endif
