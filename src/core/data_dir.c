/* Files of the data folder (the default shape model, the compiled
 * cascades): FACETOON_DATA_DIR alone when set, else share/facetoon beside
 * the executable or the library, else the installed FT_DATADIR. */
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "core/ft_internal.h"

/* out = a + b + c, readable; a path that does not fit in cap is not the
 * file (a cut path could name another one). */
static int ft__data_try(char *out, size_t cap, const char *a, const char *b,
                        const char *c)
{
    int n;
    if (!out || cap == 0)
        return 0;
    n = snprintf(out, cap, "%s%s%s", a, b, c);
    return n >= 0 && (size_t)n < cap && access(out, R_OK) == 0;
}

int ft__data_file(const char *rel, char *out, size_t cap)
{
    char dir[4096];
    const char *env = getenv("FACETOON_DATA_DIR");
    const char *sub[] = {"/share/facetoon", "/" FT_BIN_TO_DATA "/facetoon",
                         "/" FT_LIB_TO_DATA "/facetoon"};
    size_t i;
    if (env && *env)
        return ft__data_try(out, cap, env, "", rel);
    if (ft__self_dir(dir, sizeof dir))
        for (i = 0; i < sizeof sub / sizeof sub[0]; i++)
            if (ft__data_try(out, cap, dir, sub[i], rel))
                return 1;
    return ft__data_try(out, cap, FT_DATADIR, "", rel);
}
