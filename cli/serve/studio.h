/* facetoon serve: one face being edited (a session's object), over the
 * library's pipeline API: created from the uploaded bytes, rendered to
 * JPEG frames, given corrected landmarks, exported as an animation. Every
 * failure comes back as an HTTP status and a one-line message. One face
 * is used by one thread at a time (the session lock). */
#ifndef FT_SERVE_STUDIO_H
#define FT_SERVE_STUDIO_H

#include <stddef.h>
#include <stdint.h>

#include "facetoon/pipeline.h"
#include "params.h"

typedef struct ft_srv_face ft_srv_face;

/* Shared, read-only resources and limits (loaded once per server). */
typedef struct ft_srv_env {
    const ft_shape_model *model;
    const ft_detector *detector;
    uint64_t max_pixels;     /* decoded photos over this are refused (413) */
    int max_side;            /* working size: longer side at most this */
    int decode_side;         /* photos are decoded shrunk to at most this
                                (where the face is found), as the CLI does */
    const char *tmpdir;      /* private folder for export files */
    double export_seconds;   /* export time limit */
} ft_srv_env;

/* An outcome: HTTP status and message (err) on failure. */
typedef struct ft_srv_result {
    int status;              /* 0 = success */
    char err[256];
} ft_srv_result;

/* Decode the image bytes (PNG or JPEG), find the face and its 68 points.
 * Failures: 415 not an image / undecodable, 413 over max_pixels, 422 no
 * face, 500 otherwise. */
int ft_srv_face_create(const ft_srv_env *env, const uint8_t *buf, size_t len,
                       ft_srv_face **out, ft_srv_result *r);
void ft_srv_face_destroy(void *face);

/* {"id", "width", "height", "box": [x, y, w, h], "landmarks": [[x, y] x 68]}
 * as malloc'ed text (NULL when out of memory). */
char *ft_srv_face_json(const ft_srv_face *f, const char *id);

/* Parse {"landmarks": [[x, y] x 68]} and give them to the pipeline.
 * Failures: 400 (named), 500. */
int ft_srv_face_put_landmarks(ft_srv_face *f, const char *json, size_t len,
                              ft_srv_result *r);

/* The frame of look as JPEG (malloc'ed, free()). Failures: 400 (a
 * caricature the face cannot take), 500. */
int ft_srv_face_frame(ft_srv_face *f, const ft_srv_look *look, uint8_t **jpeg,
                      size_t *len, ft_srv_result *r);

/* Exports run on a pipeline of their own, so the face stays free for
 * frames meanwhile: ft_srv_face_fork (under the session lock) makes one
 * from the face's working photo and current landmarks with the export's
 * style and caricature; ft_srv_export_run (no lock needed) renders and
 * encodes it in format fmt into a malloc'ed buffer and destroys the
 * pipeline. cancelled (may be NULL) is polled after each frame and
 * says why to stop, if it should.
 * Failures: 400, 404 (the session went away), 503 (over the time limit,
 * the server stopping or the client gone, out of memory), 500. */
typedef enum ft_srv_cancel {
    FT_SRV_GO_ON = 0,
    FT_SRV_CANCEL_DELETED,   /* the face was deleted or evicted */
    FT_SRV_CANCEL_STOPPING,  /* the server is stopping */
    FT_SRV_CANCEL_GONE       /* the client closed its connection */
} ft_srv_cancel;
typedef ft_srv_cancel (*ft_srv_cancel_fn)(void *user);
int ft_srv_face_fork(const ft_srv_face *f, const ft_srv_env *env,
                     const ft_srv_look *look, ft_pipeline **out,
                     ft_srv_result *r);
int ft_srv_export_run(ft_pipeline *pl, const ft_srv_env *env,
                      const ft_srv_export *ex, ft_anim_format fmt,
                      ft_srv_cancel_fn cancelled, void *user, uint8_t **buf,
                      size_t *len, ft_srv_result *r);

#endif
