/* facetoon serve: lookup in the generated asset table. */
#include <string.h>

#include "assets.h"

/* Generated at build time by cmake/embed.cmake from web/. */
extern const ft_srv_asset ft_srv_assets[];

const ft_srv_asset *ft_srv_asset_find(const char *path)
{
    const ft_srv_asset *a;
    for (a = ft_srv_assets; a->path; a++)
        if (strcmp(a->path, path) == 0)
            return a;
    return NULL;
}
