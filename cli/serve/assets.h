/* facetoon serve: the studio page's files (web/), compiled into the binary
 * by cmake/embed.cmake at build time. */
#ifndef FT_SERVE_ASSETS_H
#define FT_SERVE_ASSETS_H

#include <stddef.h>

typedef struct ft_srv_asset {
    const char *path;          /* "/", "/studio.js", ... */
    const char *content_type;
    const unsigned char *data;
    size_t len;
} ft_srv_asset;

/* The asset served at path, NULL when none. */
const ft_srv_asset *ft_srv_asset_find(const char *path);

#endif
