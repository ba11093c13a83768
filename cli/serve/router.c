/* facetoon serve: route matching. */
#include <string.h>

#include "router.h"

static int ft__is_id(const char *s, size_t n)
{
    size_t i;
    if (n != FT_SRV_ID_LEN)
        return 0;
    for (i = 0; i < n; i++)
        if (!((s[i] >= '0' && s[i] <= '9') || (s[i] >= 'a' && s[i] <= 'f')))
            return 0;
    return 1;
}

static void ft__set(ft_srv_route *r, ft_srv_route_kind k, int ok, const char *allow)
{
    r->kind = k;
    r->method_ok = ok;
    r->allow = allow;
}

void ft_srv_route_match(const char *method, const char *path, ft_srv_route *r)
{
    static const char prefix[] = "/api/faces";
    const size_t plen = sizeof prefix - 1;
    int get = strcmp(method, "GET") == 0 || strcmp(method, "HEAD") == 0;
    const char *rest, *slash;
    size_t idlen;

    memset(r, 0, sizeof r[0]);
    r->format = FT_ANIM_UNKNOWN;
    if (strncmp(path, "/api/", 5) != 0 && strcmp(path, "/api") != 0) {
        ft__set(r, FT_ROUTE_ASSET, get, "GET, HEAD");
        return;
    }
    if (strncmp(path, prefix, plen) != 0)
        return;
    rest = path + plen;
    if (*rest == '\0' || strcmp(rest, "/") == 0) {
        ft__set(r, FT_ROUTE_FACES, strcmp(method, "POST") == 0, "POST");
        return;
    }
    if (*rest != '/')
        return;
    rest++;
    slash = strchr(rest, '/');
    idlen = slash ? (size_t)(slash - rest) : strlen(rest);
    if (!ft__is_id(rest, idlen))
        return;
    memcpy(r->id, rest, FT_SRV_ID_LEN);
    r->id[FT_SRV_ID_LEN] = '\0';
    if (!slash) {
        ft__set(r, FT_ROUTE_FACE, get || strcmp(method, "DELETE") == 0, "GET, HEAD, DELETE");
        return;
    }
    rest = slash + 1;
    if (strcmp(rest, "frame.jpg") == 0) {
        ft__set(r, FT_ROUTE_FRAME, get, "GET, HEAD");
    } else if (strcmp(rest, "landmarks") == 0) {
        ft__set(r, FT_ROUTE_LANDMARKS, strcmp(method, "PUT") == 0, "PUT");
    } else if (strncmp(rest, "export.", 7) == 0) {
        static const char *const names[] = {"gif", "mp4", "webm", "webp"};
        static const ft_anim_format fmts[] = {FT_ANIM_GIF, FT_ANIM_MP4, FT_ANIM_WEBM,
                                              FT_ANIM_WEBP};
        int i;
        for (i = 0; i < 4; i++)
            if (strcmp(rest + 7, names[i]) == 0) {
                ft__set(r, FT_ROUTE_EXPORT, get, "GET, HEAD");
                r->format = fmts[i];
                return;
            }
        memset(r->id, 0, sizeof r->id);
    } else {
        memset(r->id, 0, sizeof r->id);
    }
}
