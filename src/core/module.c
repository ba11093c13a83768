/* Finding and loading libfacetoon's modules: see module.h. */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "core/ft_internal.h"
#include "core/module.h"

#define FT__MOD_NCAND 5

void *ft__module_open(const char *file, const char *env_name, const char *what,
                      char *why, size_t cap)
{
    char dir[4096], cand[FT__MOD_NCAND][4200], tried[3000];
    const char *env = env_name ? getenv(env_name) : NULL;
    int n = 0, i;
    size_t len = 0;

    if (env && *env) {
        snprintf(cand[n++], sizeof cand[0], "%s", env);
    } else {
        if (ft__self_dir(dir, sizeof dir)) {
            snprintf(cand[n++], sizeof cand[0], "%s/%s", dir, file);
            snprintf(cand[n++], sizeof cand[0], "%s/facetoon/%s", dir, file);
            snprintf(cand[n++], sizeof cand[0], "%s/../" FT_LIBDIR_REL "/facetoon/%s",
                     dir, file);
        }
        snprintf(cand[n++], sizeof cand[0], FT_LIBDIR "/facetoon/%s", file);
        snprintf(cand[n++], sizeof cand[0], FT_BUILD_DIR "/%s", file);
    }
    for (i = 0; i < n; i++) {
        void *h;
        if (access(cand[i], F_OK) != 0)
            continue;
        h = dlopen(cand[i], RTLD_NOW | RTLD_LOCAL);
        if (!h) {
            const char *e = dlerror();
            struct rlimit rl;
            /* Out of address space (ulimit -v): the loader's mmap of the
             * module or of a library it needs failed, and dlerror says
             * only "failed to map segment from shared object" (no errno). */
            int nomem = e && strstr(e, "failed to map segment") &&
                        getrlimit(RLIMIT_AS, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY;
            ft__set_detail(why, cap, "cannot load the %s: %s%s%s", what,
                           nomem ? "out of memory (" : "", e ? e : cand[i],
                           nomem ? ")" : "");
        }
        return h; /* the first one found, usable or not */
    }
    tried[0] = '\0';
    for (i = 0; i < n && len + 3 < sizeof tried; i++) {
        int k = snprintf(tried + len, sizeof tried - len, "%s%s",
                         i ? ", " : "", cand[i]);
        if (k < 0)
            break;
        len += (size_t)k;
        if (len >= sizeof tried)
            len = sizeof tried - 1;
    }
    ft__set_detail(why, cap, "%s not found: %s%s%s%s", what, tried,
                   env && *env ? " (" : "", env && *env ? env_name : "",
                   env && *env ? ")" : "");
    return NULL;
}

static void ft__ext_load(ft__ext *e)
{
    void *h = ft__module_open(e->file, e->env, e->what, e->why, sizeof e->why);
    ft__ext_entry_fn entry;
    const ft__ext_head *t;
    if (!h)
        return;
    *(void **)&entry = dlsym(h, e->entry);
    t = entry ? entry(e->abi) : NULL;
    if (!t || t->abi != e->abi || t->size != e->size) {
        ft__set_detail(e->why, sizeof e->why, "the %s is from another build of "
                       "facetoon", e->what);
        dlclose(h);
        return;
    }
    e->table = t; /* stays loaded */
}

const void *ft__ext_get(ft__ext *e, char *detail, size_t cap)
{
    const void *t = e->table;
    if (t)
        return t;
    pthread_mutex_lock(&e->mu);
    if (!e->table)
        ft__ext_load(e);
    t = e->table;
    if (!t)
        ft__set_detail(detail, cap, "%s", e->why);
    pthread_mutex_unlock(&e->mu);
    return t;
}
