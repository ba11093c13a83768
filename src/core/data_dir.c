/* Files of the data folder: the search of ft_shape_default_model_path
 * (shape/model.c), for any file below the folder. */
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "core/ft_internal.h"

int ft__data_file(const char *rel, char *out, size_t cap)
{
    char dir[4096];
    const char *env = getenv("FACETOON_DATA_DIR");
    const char *sub[] = {"/share/facetoon", "/" FT_BIN_TO_DATA "/facetoon",
                         "/" FT_LIB_TO_DATA "/facetoon"};
    size_t i;
    if (env && *env) {
        snprintf(out, cap, "%s%s", env, rel);
        return access(out, R_OK) == 0;
    }
    if (ft__self_dir(dir, sizeof dir))
        for (i = 0; i < sizeof sub / sizeof sub[0]; i++) {
            snprintf(out, cap, "%s%s%s", dir, sub[i], rel);
            if (access(out, R_OK) == 0)
                return 1;
        }
    snprintf(out, cap, "%s%s", FT_DATADIR, rel);
    return access(out, R_OK) == 0;
}
