/* The pipeline object and the steps its files share. Not installed.
 *
 *   pipeline.c   options, create / destroy, accessors, set_*, last error
 *   find.c       landmarks: detector + shape model (stage 2)
 *   rig.c        caricature map + rig + animator from landmarks (stage 4)
 *   style.c      the style of one warped frame (stage 5, second half)
 *   frame.c      ft_pipeline_render: one frame
 *   run.c        ft_pipeline_run: a timeline into a writer
 *   resize.c     ft_image_resize (stage 3)
 */
#ifndef FT_PIPELINE_INTERNAL_H
#define FT_PIPELINE_INTERNAL_H

#include "facetoon/pipeline.h"
#include "facetoon/warp.h"

#define FT__PIPELINE_ERR 256

struct ft_pipeline {
    ft_image *img;                 /* working-size RGB photo */
    ft_landmarks lm;               /* the face on img */
    ft_rect box;                   /* its box on img */
    /* The model, for the caricature's mean face: borrowed from the options
     * or loaded (own_model) when first needed. */
    const ft_shape_model *model;
    ft_shape_model *own_model;
    char *model_path;              /* copy of opts->model_path, or NULL */
    ft_fit_method fit_method;      /* opts->fit_method */
    /* Stage 4: the caricature and the rig built on its landmarks. */
    ft_caricature_opts caricature;
    ft_map *car;                   /* backward caricature map, NULL = none */
    ft_landmarks face;             /* the rig's landmarks (caricatured) */
    ft_animator *an;
    ft_image *frame;               /* the warped frame before the style */
    /* Stage 5: the style. */
    char style[16];                /* "photo" or a toon preset name */
    int toon;                      /* 0: "photo" */
    ft_toon_opts toon_opts;
    ft_toon *toon_r;               /* renderer with the frame cache */
    /* Per frame. */
    int threads;
    float eyes, mouth, brows;      /* run controls */
    char err[FT__PIPELINE_ERR];
};

/* Record a failure's detail on pl, or for pl NULL on the calling thread's
 * create error; returns st. */
ft_status ft__pipeline_fail(ft_pipeline *pl, ft_status st, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The margin outside the image within which given landmarks are accepted. */
float ft__pipeline_margin(int width, int height);

/* 1 when the caricature options move anything; 1 when they need the
 * model's mean face. */
int ft__caricature_active(const ft_caricature_opts *c);
int ft__caricature_needs_mean(const ft_caricature_opts *c);

/* pl->model, loading it (pl->model_path or the shipped model) the first
 * time; the detail is recorded on pl on failure. (A pipeline under
 * creation keeps its details in pl->err too: ft_pipeline_create copies
 * them to the thread's create error when it fails.) */
ft_status ft__pipeline_model(ft_pipeline *pl);

/* Stage 2: face `face_index` of img (RGB) located by the detector and the
 * shape model. det NULL = the default cascades. */
ft_status ft__pipeline_find(ft_pipeline *pl, const ft_image *img,
                            const ft_detector *det, int face_index,
                            ft_landmarks *lm, ft_rect *box);

/* Stage 4 for landmarks lm and caricature c: builds the caricature map, the
 * rig and the animator, and installs them in pl only when all succeed (pl
 * keeps its previous state on failure). */
ft_status ft__pipeline_build(ft_pipeline *pl, const ft_landmarks *lm,
                             const ft_caricature_opts *c);

/* Stage 5b, the style step: the warped frame `frame` (pl's size, RGB),
 * whose landmarks are `moved` (the rig's landmarks as parameters p move
 * them), into out (the same size, RGB; every pixel written). The only
 * place the style is applied. */
ft_status ft__pipeline_style(ft_pipeline *pl, const ft_image *frame,
                             const ft_landmarks *moved, const ft_rig_params *p,
                             ft_image *out);

#endif
