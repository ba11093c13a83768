/* libfacetoon's loadable modules (facetoon-*.so, module.c): the optional
 * features whose libraries would otherwise be mapped by every program at
 * start-up (libav* for video: src/av/, av/av_module.h; Cairo for the toon
 * face strokes, libsndfile for sound files, libmicrohttpd for the web
 * studio: src/ext/). Each is dlopen()ed on its first use.
 *
 * A module is searched, in order: the file named by its environment
 * variable (only there, when set), next to the object holding libfacetoon
 * (the shared library, or a program linked with the static one: the build
 * tree), in that folder's facetoon/ subfolder (an installed LIBDIR), in
 * ../LIBDIR/facetoon relative to it (a program in an installed BINDIR), in
 * the configured LIBDIR/facetoon, and last in the build tree. */
#ifndef FT_CORE_MODULE_H
#define FT_CORE_MODULE_H

#include <pthread.h>
#include <stddef.h>
#include <stdint.h>

/* dlopen()s the first existing candidate for file (e.g. "facetoon-av.so";
 * env: its environment variable, e.g. "FT_AV_MODULE"). NULL when none
 * exists ("<what> not found: tried A, B, ...") or the one found cannot be
 * loaded ("cannot load the <what>: <dlerror>"), with that one-line reason
 * in why (cap bytes). The handle is never closed by the caller on success
 * (modules stay loaded). */
void *ft__module_open(const char *file, const char *env, const char *what,
                      char *why, size_t cap);

/* A thin module over one system library (src/ext/): it exports one
 * function, `entry`, returning its table of that library's functions,
 * which begins with the two members below; NULL when abi does not match. */
typedef struct ft__ext_head {
    uint32_t abi;  /* the table's ABI number */
    uint32_t size; /* sizeof the module's table */
} ft__ext_head;
typedef const void *(*ft__ext_entry_fn)(uint32_t abi);

/* Host side of one thin module: define one per module with
 * FT__EXT_INIT, then ft__ext_get() returns its table (loaded on the first
 * call, thread-safe; a failed search is retried on the next call), or NULL
 * with the one-line reason in detail (the status to report is then
 * FT_ERR_UNSUPPORTED). */
typedef struct ft__ext {
    const char *file, *env, *entry, *what;
    uint32_t abi, size;
    pthread_mutex_t mu;
    const void *_Atomic table;
    char why[1024];
} ft__ext;
#define FT__EXT_INIT(file, env, entry, what, abi, size)                       \
    {file, env, entry, what, abi, size, PTHREAD_MUTEX_INITIALIZER, NULL, ""}
const void *ft__ext_get(ft__ext *e, char *detail, size_t cap);

#endif
