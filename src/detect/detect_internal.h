/* Private to the detect module: the in-memory form of an OpenCV cascade.
 *
 * A cascade is a list of stages; a stage is a list of weak classifiers (small
 * decision trees) and a threshold; a tree node tests one feature. Nodes,
 * leaves and (LBP) subsets of all trees live in flat arrays, as in OpenCV's
 * CascadeClassifierImpl::Data. Everything here is read-only after loading,
 * which is what makes ft_detect thread-safe on one detector. */
#ifndef FT_DETECT_INTERNAL_H
#define FT_DETECT_INTERNAL_H

#include <pthread.h>
#include <stdint.h>

#include "facetoon/detect.h"

enum { FT__FEAT_HAAR = 1, FT__FEAT_LBP = 2 };

/* Loader limits (a real cascade is far below all of them). */
#define FT__CASCADE_MAX_BYTES ((size_t)64 << 20)
#define FT__CASCADE_MAX_WIN 256 /* window sq-sums then fit uint32 exactly */
#define FT__CASCADE_MAX_STAGES 4096
#define FT__CASCADE_MAX_WEAKS 1000000
#define FT__CASCADE_MAX_TREE_NODES 1024
#define FT__CASCADE_MAX_FEATURES 1000000
#define FT__LBP_SUBSET_WORDS 8 /* (256 categories + 31) / 32 */

typedef struct ft__dnode {
    int32_t left, right;   /* > 0: node index in the same tree; <= 0: -leaf */
    int32_t feature;       /* index into the feature array */
    float threshold;       /* HAAR: go left when value < threshold */
} ft__dnode;

typedef struct ft__weak {
    int32_t node0, nnodes; /* nodes[node0 .. node0+nnodes) */
    int32_t leaf0;         /* leaves[leaf0 .. leaf0+nnodes] */
} ft__weak;

typedef struct ft__stage {
    int32_t weak0, nweak;
    float threshold;       /* already lowered by OpenCV's 1e-5 epsilon */
} ft__stage;

typedef struct ft__haar_rect {
    int x, y, w, h;
    float weight;
} ft__haar_rect;

typedef struct ft__haar_feat {
    ft__haar_rect r[3];
    int nrects;
    int tilted;
} ft__haar_feat;

typedef struct ft__lbp_feat {
    int x, y, w, h;        /* one cell of the 3x3 grid */
} ft__lbp_feat;

typedef struct ft__cascade {
    int type;              /* FT__FEAT_HAAR or FT__FEAT_LBP */
    int win_w, win_h;
    int nstages, nweaks, nnodes, nleaves, nfeatures;
    int has_tilted;        /* any tilted Haar feature: tilted integral needed */
    int stumps;            /* every tree is one node with leaves (0, -1) */
    ft__stage *stages;
    ft__weak *weaks;
    ft__dnode *nodes;
    float *leaves;
    int32_t *subsets;      /* LBP: FT__LBP_SUBSET_WORDS words per node */
    ft__haar_feat *haar;
    ft__lbp_feat *lbp;
    float *rest_max;       /* per weak: sum of the largest leaf of every later
                            * weak of its stage (exact early rejection) */
} ft__cascade;

struct ft_detector {
    ft__cascade face;
    ft__cascade eye;       /* eye.nstages == 0 when no eye cascade loaded */
    ft__cascade second;    /* fallback face cascade (default detector only);
                            * second.nstages == 0 when absent */
    /* second's boxes -> the primary's box geometry: centre shift (x, y) and
     * width factor, in units of the second's box width */
    float second_dx, second_dy, second_scale;
    /* The default detector loads its second and eye cascades on first use
     * (ft__detector_second / ft__detector_eye), under mu: a detection that
     * finds a face with the primary cascade and asks for no eyes never
     * parses them. Every detector hands its eye cascade out under mu and
     * sets eye_used then: ft_detector_load_eyes, which frees the cascade it
     * replaces, refuses once it is set (a detection may be using it). */
    int lazy_default;      /* created by ft_detector_load(NULL) */
    int second_tried, eye_tried;
    int eye_used;          /* a detection searched for eyes (under mu) */
    pthread_mutex_t mu;
};

/* Parse an OpenCV "new format" cascade XML document into *c (zeroed by the
 * caller). Errors: FT_ERR_CORRUPT (with detail), FT_ERR_UNSUPPORTED,
 * FT_ERR_TOO_LARGE, FT_ERR_NOMEM. On error *c is released. */
ft_status ft__cascade_parse(const char *xml, size_t len, ft__cascade *c,
                            char *detail, size_t cap);
void ft__cascade_free(ft__cascade *c);
/* Fills c->rest_max (allocated, nweaks floats) from the stages' leaves. */
void ft__cascade_rest_max(ft__cascade *c);

/* The compiled form of a cascade XML (cascade_bin.c): the arrays of
 * ft__cascade as they are in memory after ft__cascade_parse, written at
 * build time into the data folder's cascades/ by ft_cascade_compile, with
 * the XML's path, size and modification time. ft__cascade_load_compiled
 * fills *c (zeroed by the caller) from it when it exists and was made from
 * the file at xml_path as it is now, checking every count and index as the
 * XML parser does; else it returns non-FT_OK and the caller parses the XML. */
ft_status ft__cascade_load_compiled(const char *xml_path, ft__cascade *c);
/* Serialises c (parsed from xml_path) into a malloc()ed buffer. */
ft_status ft__cascade_encode(const ft__cascade *c, const char *xml_path,
                             uint8_t **buf, size_t *len);
/* Decodes buf as ft__cascade_load_compiled does (xml_path NULL: no check
 * of the source file). */
ft_status ft__cascade_decode(const uint8_t *buf, size_t len,
                             const char *xml_path, ft__cascade *c);
/* The compiled file's name for xml_path: <data folder>/cascades/<base>.ftc
 * (0 when there is no data folder). */
int ft__cascade_compiled_path(const char *xml_path, char *out, size_t cap);

/* Raw (ungrouped) detection of one cascade on an 8-bit gray image (already
 * equalised). Appends windows to *rects (x, y, w, h as ints), growing it. */
typedef struct ft__irect {
    int x, y, w, h;
} ft__irect;

typedef struct ft__rectvec {
    ft__irect *v;
    size_t n, cap;
} ft__rectvec;

ft_status ft__cascade_scan(const ft__cascade *c, const uint8_t *gray, int w,
                           int h, ptrdiff_t stride, double scale_factor,
                           int min_w, int min_h, int max_w, int max_h,
                           ft__rectvec *out);

/* OpenCV groupRectangles(rects, min_neighbors, eps): merge similar windows,
 * drop groups with <= min_neighbors members and small groups inside large
 * ones. Replaces the content of *r; weights[i] (allocated, caller frees with
 * ft__free) receives each group's size. */
ft_status ft__group_rects(ft__rectvec *r, int min_neighbors, double eps,
                          int **weights);

/* CLAHE (contrast.c): the w x h gray image g (row stride w) equalised in
 * tiles x tiles tiles, each tile's histogram clipped at clip x its mean
 * bin count, the maps of the four nearest tile centres blended; into out
 * (w x h). Errors: FT_ERR_INVALID_ARG, FT_ERR_NOMEM. */
ft_status ft__clahe(const uint8_t *g, int w, int h, int tiles, float clip, uint8_t *out);

/* Tilted integral image as OpenCV defines it:
 * T(X,Y) = sum over y < Y, |x - X + 1| <= Y - y - 1 of I(x,y), for X in
 * [0,w], Y in [0,h]; out has (w+1)*(h+1) entries, row stride w+1. Modular
 * (uint32) arithmetic: differences of 4 entries are exact. */
void ft__tilted_integral(const uint8_t *img, int w, int h, ptrdiff_t stride,
                         uint32_t *out, uint32_t *scratch /* 2*(w+2) */);

#endif
