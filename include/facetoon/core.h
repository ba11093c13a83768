/*
 * facetoon/core.h - status codes, version, geometry primitives.
 *
 * Usage:
 *     ft_status st = ft_image_load("in.jpg", NULL, &img);
 *     if (st != FT_OK) fprintf(stderr, "%s\n", ft_last_error());
 *
 * Errors: every public function that can fail returns an ft_status; FT_OK
 * (0) is success. On failure it also sets a one-line English detail for
 * the calling thread ("cannot open x.jpg: No such file or directory",
 * "unknown expression 'hapy'", ...), read with ft_last_error(), like
 * dlerror() or libvips' error buffer: it is the only way the library
 * reports detail (no function takes a detail buffer, no object has its own
 * error getter). Where a failure has nothing to add, the detail is the
 * status's ft_strerror() text. The detail is per thread: a failure on one
 * thread never changes another's, and work the library does on its own
 * threads (remap workers, encoder helpers, the video module) is reported
 * on the thread that made the call. The library never prints, never exits
 * and keeps no other global mutable state.
 */
#ifndef FACETOON_CORE_H
#define FACETOON_CORE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FT_VERSION_MAJOR 0
#define FT_VERSION_MINOR 2
#define FT_VERSION_PATCH 0
#define FT_VERSION_STRING "0.2.0"

#if defined(__GNUC__) || defined(__clang__)
#define FT_NODISCARD __attribute__((warn_unused_result))
#else
#define FT_NODISCARD
#endif

/* Marks the library's public functions: libfacetoon is built with
 * -fvisibility=hidden, so only what carries FT_API is exported from the
 * shared library (internal ft__ helpers are not). */
#if defined(__GNUC__) || defined(__clang__)
#define FT_API __attribute__((visibility("default")))
#else
#define FT_API
#endif

/* X-macro list of every status code: (name, message). The enum and the
 * string table of ft_strerror() are both generated from it. */
#define FT_STATUS_LIST(X)                                                     \
    X(FT_OK, "success")                                                       \
    X(FT_ERR_NOMEM, "out of memory")                                          \
    X(FT_ERR_INVALID_ARG, "invalid argument")                                 \
    X(FT_ERR_IO, "cannot read or write file")                                 \
    X(FT_ERR_EMPTY, "empty file")                                             \
    X(FT_ERR_FORMAT, "unrecognised file format")                              \
    X(FT_ERR_TRUNCATED, "truncated file")                                     \
    X(FT_ERR_CORRUPT, "corrupt data")                                         \
    X(FT_ERR_TOO_LARGE, "image exceeds the pixel limit")                      \
    X(FT_ERR_UNSUPPORTED, "unsupported feature")                              \
    X(FT_ERR_VERSION, "unsupported model version")                            \
    X(FT_ERR_RANGE, "value out of range")                                     \
    X(FT_ERR_NO_FACE, "no face found")                                        \
    X(FT_ERR_ENCODE, "encoding failed")                                       \
    X(FT_ERR_INTERNAL, "internal error")                                      \
    X(FT_ERR_CANCELLED, "cancelled")

typedef enum ft_status {
#define FT__STATUS_ENUM(name, msg) name,
    FT_STATUS_LIST(FT__STATUS_ENUM)
#undef FT__STATUS_ENUM
    FT_STATUS_COUNT
} ft_status;

/* Static English message for a status; never NULL (unknown codes give
 * "unknown error"). */
FT_API const char *ft_strerror(ft_status st);

/* The calling thread's detail of its last failed call into the library:
 * a one-line message, never NULL, "" when no call has failed on this
 * thread yet. Valid until the next failing call on the same thread (a
 * successful call does not change it: test the status, then read this).
 * Thread-safe. */
FT_API const char *ft_last_error(void);

/* Release a buffer the library returned to the caller (ft_read_file,
 * ft_image_encode_png / _jpeg, ft_landmarks_format_pts / _json,
 * ft_shape_model_encode, ...). NULL is a no-op. Objects have their own
 * destroy functions (ft_image_destroy, ft_faces_free, ...). */
FT_API void ft_free(void *p);

/* Runtime version, "MAJOR.MINOR.PATCH". */
FT_API const char *ft_version(void);

/* A point in image coordinates. Convention throughout facetoon: 0-based,
 * the centre of the top-left pixel is (0, 0), x to the right, y down. */
typedef struct ft_point {
    float x, y;
} ft_point;

/* An axis-aligned rectangle, same coordinate convention. */
typedef struct ft_rect {
    float x, y, w, h;
} ft_rect;

/* The 68-point iBUG landmark scheme: jaw 0-16, brows 17-26, nose 27-35,
 * eyes 36-47, mouth 48-67 (outer lip 48-59, inner lip 60-67). */
#define FT_NLANDMARKS 68

typedef struct ft_landmarks {
    ft_point pt[FT_NLANDMARKS];
} ft_landmarks;

/* Limits applied by loaders unless the caller overrides them. */
#define FT_MAX_DIM 65535
#define FT_DEFAULT_MAX_PIXELS ((uint64_t)100000000) /* 100 MP */

#ifdef __cplusplus
}
#endif
#endif
