/* Private to the animator's files (src/anim/fields.c, map_grid.c,
 * cavity.c, animator.c): the resolved frame, the animator object and the
 * functions one of them gives the others. */
#ifndef FT_ANIM_RENDER_INTERNAL_H
#define FT_ANIM_RENDER_INTERNAL_H

#include "anim_internal.h"

typedef struct ft__eye_res {
    float c1, d1;
    int active;            /* differs from the photo */
} ft__eye_res;

typedef struct ft__brow_res {
    float phi_head, phi_tail;  /* signed rotation angles about p1 */
    float sx, sy;              /* whole-brow raise (pixels) */
    float ix, iy;              /* pull towards the nose (pixels) */
    float mx, my, ox, oy, hd;  /* midline point, outward unit, head distance */
    float dhx, dhy;            /* unit p1 -> p2 */
    float L, iL;               /* mean arm length, its reciprocal */
    float ihd, iout;           /* 1 / hd, 1 / the widening length */
    float lh, lt;              /* head and tail arm lengths */
    float x0, y0, x1, y1;      /* box of the influence region */
    int active;
} ft__brow_res;

typedef struct ft__mouth_res {
    float du, dl;              /* upper lip up, lower lip down (pixels) */
    float cu[2], cv[2];        /* corner displacement (frame: x out, y up) */
    float rc;                  /* corner bump radius */
    /* the field's constants, reciprocals taken once per frame: [0] upper,
     * [1] lower side */
    float rho0[2], irho[2], iN[2], in[2], ireach[2], ireach_x, irc2, im;
    float x0, y0, x1, y1;      /* box of the influence region */
    float gx0, gy0, gx1, gy1;  /* ... grown by every field's largest move:
                                  outside it no pre-image lies in the box */
    int active, opening;
} ft__mouth_res;

typedef struct ft__frame {
    ft__eye_res eye[2];
    ft__brow_res brow[2];
    ft__mouth_res mouth;
    float teeth;
} ft__frame;

/* The head's roll resolved (roll.c): the head's in-plane rotation (ft_rig_params.roll) */
typedef struct ft__roll_res {
    float theta;               /* radians, + clockwise on screen */
    float px, py;              /* pivot (on the neck) */
    float cx, cy;              /* centre of the head's ellipse */
    float dx, dy;              /* the face's down (unit) */
    float iax, iay;            /* 1 / the inner ellipse's half-axes */
    float iedge;               /* 1 / the fade's width at the frame's edges */
    int w, h;                  /* frame size */
    int x0, y0, x1, y1;        /* box where the field is not the identity */
    int active;
} ft__roll_res;

struct ft_animator {
    ft_rig rig;
    int width, height;
    ft_map *map;
    ft_map *tmp;            /* composition target for render_with */
    uint8_t *cav;           /* cavity flags over the ROI */
    float *alpha;           /* cavity coverage over the ROI */
    size_t cav_cap;
    float *nodes;           /* coarse grid of the map */
    uint8_t *flags;         /* per cell: exact (two planes of gw x gh), then
                               per node: how it was resolved (FT__PX_*) */
    size_t nodes_cap;
    int cx0, cy0, cx1, cy1; /* box of cavity pixels (empty when none) */
    ft__frame fr;
    /* head roll (only when a frame has one): the composed map, the frame
     * unrotated (for the cavity, painted there and carried over) */
    ft_map *rmap;
    ft_image *unrot;
    ft__roll_res roll;
};

/* fields.c: parameters -> amplitudes, the forward fields, the inversion */
void ft__resolve(const ft_rig *rig, const ft_rig_params *p, ft__frame *f);
void ft__resolve_eye(const ft_eye_rig *e, float open, float lower,
                     ft__eye_res *r);
/* the eyelid field at (x, y) of the eye's frame */
void ft__lid_field(float a, float b, float c, float k, float x, float y,
                   float *u, float *v);
/* forward displacement (mouth side `side`) at (px, py) */
void ft__fwd(const ft_rig *rig, const ft__frame *f, float px, float py,
             int side, float *dx, float *dy);
/* side of the lip line of an image point (0 upper, 1 lower) */
int ft__mouth_side(const ft_mouth_rig *m, float px, float py);
/* Y = Z + D(Z) inverted with the mouth side fixed, from Y + guess (guess
 * may be NULL); returns the final residual (see fields.c) */
float ft__invert(const ft_rig *rig, const ft__frame *f, float yx, float yy,
                 int side, int iters, const float *guess, float *zx, float *zy);
/* eye stage: (px, py) in, source position out; 1 if the point lies in
 * this eye's region */
int ft__eye_back(const ft_eye_rig *e, const ft__eye_res *r, float px, float py,
                 int iters, float *sx, float *sy);

/* roll.c */

void ft__roll_resolve(const ft_rig *rig, float deg, ft__roll_res *r);
/* backward: frame pixel -> point of the unrotated frame (an ft__back_fn) */
void ft__roll_back(const void *ctx, double x, double y, double *sx, double *sy);
/* forward: point of the unrotated frame -> frame point */
void ft__roll_fwd(const ft__roll_res *r, float x, float y, float *ox, float *oy);
/* out = second o the rotation (one map; out must be the identity outside
 * second's ROI and the rotation's box): the rotation on a 4-px grid,
 * bilinear between its nodes. Errors: FT_ERR_INVALID_ARG, FT_ERR_NOMEM. */
ft_status ft__roll_compose(const ft__roll_res *r, const ft_map *second, ft_map *out);

/* cavity.c */
void ft__cavity_alpha(ft_animator *an);
void ft__paint_cavity(ft_animator *an, ft_image *dst);

#endif
