#define _GNU_SOURCE /* dladdr */
/* Where libfacetoon lives: the folder of the shared library, or of the
 * program linked with the static one. Data and the video module are found
 * relative to it, so an installed tree works wherever its prefix is. */
#include <dlfcn.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/ft_internal.h"

int ft__self_dir(char *buf, size_t cap)
{
    Dl_info info;
    char *real, *slash;
    if (!buf || cap == 0)
        return 0;
    buf[0] = '\0';
    if (!dladdr((void *)&ft__self_dir, &info) || !info.dli_fname ||
        !strchr(info.dli_fname, '/'))
        return 0;
    real = realpath(info.dli_fname, NULL);
    snprintf(buf, cap, "%s", real ? real : info.dli_fname);
    free(real);
    slash = strrchr(buf, '/');
    if (!slash)
        return 0;
    *slash = '\0';
    return 1;
}
