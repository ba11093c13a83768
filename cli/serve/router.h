/* facetoon serve: which route a method + path is. Pure string work. */
#ifndef FT_SERVE_ROUTER_H
#define FT_SERVE_ROUTER_H

#include "facetoon/encode.h"
#include "sessions.h"

typedef enum ft_srv_route_kind {
    FT_ROUTE_NONE = 0,      /* 404 */
    FT_ROUTE_ASSET,         /* GET a page asset: "/", "/studio.js", ... */
    FT_ROUTE_FACES,         /* POST /api/faces */
    FT_ROUTE_FACE,          /* GET (info) / DELETE /api/faces/{id} */
    FT_ROUTE_FRAME,         /* GET /api/faces/{id}/frame.jpg */
    FT_ROUTE_LANDMARKS,     /* PUT /api/faces/{id}/landmarks */
    FT_ROUTE_EXPORT         /* GET /api/faces/{id}/export.{gif|mp4|webm|webp} */
} ft_srv_route_kind;

typedef struct ft_srv_route {
    ft_srv_route_kind kind;
    int method_ok;              /* 0: the path exists, the method does not (405) */
    const char *allow;          /* the methods the path takes (Allow header) */
    char id[FT_SRV_ID_LEN + 1]; /* routes with {id}; "" when malformed */
    ft_anim_format format;      /* export */
} ft_srv_route;

/* Match method (GET, POST, PUT, DELETE, HEAD = GET) and the path (without
 * its query). An {id} that is not 32 lowercase hex digits gives kind
 * FT_ROUTE_NONE (404: no such session). */
void ft_srv_route_match(const char *method, const char *path, ft_srv_route *r);

#endif
