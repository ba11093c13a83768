/* facetoon serve: request handling for the API routes and the page. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "assets.h"
#include "router.h"

void ft_srv_response_free(ft_srv_response *res)
{
    if (!res->body_static)
        free(res->body);
    res->body = NULL;
    res->len = 0;
}

static void ft__set_body(ft_srv_response *res, int status, const char *type,
                         uint8_t *body, size_t len)
{
    ft_srv_response_free(res);
    res->status = status;
    res->content_type = type;
    res->body = body;
    res->len = len;
    res->body_static = 0;
}

void ft_srv_error(ft_srv_response *res, int status, const char *msg)
{
    static const char fallback[] = "{\"error\":\"out of memory\"}";
    cJSON *o = cJSON_CreateObject();
    char *text = NULL;
    if (o && cJSON_AddStringToObject(o, "error", msg))
        text = cJSON_PrintUnformatted(o);
    cJSON_Delete(o);
    if (!text) {
        ft_srv_response_free(res);
        res->status = status;
        res->content_type = "application/json";
        res->body = (uint8_t *)fallback;
        res->len = sizeof fallback - 1;
        res->body_static = 1;
        return;
    }
    ft__set_body(res, status, "application/json", (uint8_t *)text, strlen(text));
}

static void ft__json(ft_srv_response *res, int status, char *text)
{
    if (!text) {
        ft_srv_error(res, 503, "out of memory");
        return;
    }
    ft__set_body(res, status, "application/json", (uint8_t *)text, strlen(text));
}

size_t ft_srv_body_limit(const char *method, const char *path, size_t max_upload)
{
    ft_srv_route r;
    ft_srv_route_match(method, path, &r);
    if (r.kind == FT_ROUTE_FACES && r.method_ok)
        return max_upload;
    /* The landmarks' JSON; other routes ignore a small body (their answer,
     * 404 or 405, does not depend on it). */
    return 64 * 1024;
}

int ft_srv_body_read(const char *method, const char *path)
{
    ft_srv_route r;
    ft_srv_route_match(method, path, &r);
    return r.method_ok && (r.kind == FT_ROUTE_FACES || r.kind == FT_ROUTE_LANDMARKS);
}

static void ft__upload(ft_srv_app *app, const ft_srv_request *req, ft_srv_response *res)
{
    ft_srv_face *f = NULL;
    ft_srv_session *held = NULL;
    ft_srv_result r;
    char id[FT_SRV_ID_LEN + 1];
    int rc;
    if (ft_srv_face_create(&app->env, req->body, req->body_len, &f, &r) != 0) {
        ft_srv_error(res, r.status, r.err);
        return;
    }
    rc = ft_srv_store_add(app->store, f, id, NULL, &held);
    if (rc == FT_SRV_ADD_BUSY) {
        ft_srv_face_destroy(f);
        ft_srv_error(res, 503, "too many sessions, all in use: try again later");
        return;
    }
    if (rc != FT_SRV_ADD_OK) {
        ft_srv_face_destroy(f);
        ft_srv_error(res, 503, "out of memory");
        return;
    }
    /* Held, so no upload evicts it meanwhile; no other request knows the
     * id yet, so nobody else uses f. */
    ft__json(res, 201, ft_srv_face_json(f, id));
    ft_srv_store_release(app->store, held);
}

/* What an export polls after each frame. */
typedef struct ft__export_ctx {
    ft_srv_app *app;
    ft_srv_session *s;
    const ft_srv_request *req;
} ft__export_ctx;

static ft_srv_cancel ft__cancelled(void *user)
{
    const ft__export_ctx *x = user;
    if (ft_srv_session_cancelled(x->s))
        return FT_SRV_CANCEL_DELETED;
    if (atomic_load(&x->app->stopping))
        return FT_SRV_CANCEL_STOPPING;
    if (x->req->client_gone && x->req->client_gone(x->req->client_ctx))
        return FT_SRV_CANCEL_GONE;
    return FT_SRV_GO_ON;
}

static void ft__with_session(ft_srv_app *app, const ft_srv_route *rt,
                             const ft_srv_request *req, ft_srv_response *res)
{
    ft_srv_session *s = ft_srv_store_acquire(app->store, rt->id);
    ft_srv_face *f;
    ft_srv_result r;
    ft_srv_look look;
    ft_srv_export ex;
    uint8_t *buf = NULL;
    size_t len = 0;
    char err[256];
    int exporting = 0;

    if (!s) {
        ft_srv_error(res, 404, "no such face (deleted, evicted or never uploaded)");
        return;
    }
    /* Parameters are checked before waiting for the session. */
    if (rt->kind == FT_ROUTE_FRAME && ft_srv_parse_frame(req->query, &look, err, sizeof err)) {
        ft_srv_error(res, 400, err);
        goto out;
    }
    if (rt->kind == FT_ROUTE_EXPORT) {
        if (ft_srv_parse_export(req->query, &ex, err, sizeof err)) {
            ft_srv_error(res, 400, err);
            goto out;
        }
        if (atomic_fetch_add(&app->exports, 1) >= app->max_exports) {
            atomic_fetch_sub(&app->exports, 1);
            snprintf(err, sizeof err, "busy: %d export%s already running, try again later",
                     app->max_exports, app->max_exports == 1 ? "" : "s");
            ft_srv_error(res, 503, err);
            goto out;
        }
        exporting = 1;
    }
    if (rt->kind != FT_ROUTE_FACE || strcmp(req->method, "DELETE") != 0) {
        if (ft_srv_session_lock(s, app->lock_wait_ms) != 0) {
            ft_srv_error(res, 503, "busy: the face is in use by another request");
            goto out;
        }
        if (ft_srv_session_cancelled(s)) {
            ft_srv_session_unlock(s);
            ft_srv_error(res, 404, "no such face (deleted or evicted)");
            goto out;
        }
    }
    f = ft_srv_session_data(s);
    r.status = 0;
    switch (rt->kind) {
    case FT_ROUTE_FACE:
        if (strcmp(req->method, "DELETE") == 0) {
            /* of two DELETEs at once, the one that removed it says so */
            if (ft_srv_store_remove(app->store, rt->id) == 0)
                ft__set_body(res, 204, NULL, NULL, 0);
            else
                ft_srv_error(res, 404, "no such face (deleted or evicted)");
            goto out;
        }
        ft__json(res, 200, ft_srv_face_json(f, rt->id));
        break;
    case FT_ROUTE_LANDMARKS:
        if (ft_srv_face_put_landmarks(f, (const char *)req->body, req->body_len, &r) == 0)
            ft__json(res, 200, ft_srv_face_json(f, rt->id));
        break;
    case FT_ROUTE_FRAME:
        if (ft_srv_face_frame(f, &look, &buf, &len, &r) == 0)
            ft__set_body(res, 200, "image/jpeg", buf, len);
        break;
    case FT_ROUTE_EXPORT: {
        ft_pipeline *pl = NULL;
        ft__export_ctx x = {app, s, req};
        if (ft_srv_face_fork(f, &app->env, &ex.look, &pl, &r) != 0)
            break;
        ft_srv_session_unlock(s);   /* frames go on meanwhile */
        if (ft_srv_export_run(pl, &app->env, &ex, rt->format, ft__cancelled, &x, &buf,
                              &len, &r) == 0) {
            static const char *const types[] = {
                [FT_ANIM_GIF] = "image/gif", [FT_ANIM_MP4] = "video/mp4",
                [FT_ANIM_WEBM] = "video/webm", [FT_ANIM_WEBP] = "image/webp"};
            ft__set_body(res, 200, types[rt->format], buf, len);
            snprintf(res->disposition, sizeof res->disposition,
                     "attachment; filename=\"facetoon%s\"",
                     ft_anim_format_extension(rt->format));
        }
        if (r.status)
            ft_srv_error(res, r.status, r.err);
        goto out;
    }
    default:
        break;
    }
    ft_srv_session_unlock(s);
    if (r.status)
        ft_srv_error(res, r.status, r.err);
out:
    if (exporting)
        atomic_fetch_sub(&app->exports, 1);
    ft_srv_store_release(app->store, s);
}

void ft_srv_handle(ft_srv_app *app, const ft_srv_request *req, ft_srv_response *res)
{
    ft_srv_route rt;
    char msg[160];

    memset(res, 0, sizeof *res);
    ft_srv_route_match(req->method, req->path, &rt);
    /* a path that is no asset is not found, whatever the method */
    if (rt.kind == FT_ROUTE_NONE ||
        (rt.kind == FT_ROUTE_ASSET && !ft_srv_asset_find(req->path))) {
        snprintf(msg, sizeof msg, "not found: %.100s", req->path);
        ft_srv_error(res, 404, msg);
        return;
    }
    if (!rt.method_ok) {
        snprintf(msg, sizeof msg, "method %.16s not allowed here (allowed: %s)",
                 req->method, rt.allow);
        ft_srv_error(res, 405, msg);
        res->allow = rt.allow;
        return;
    }
    if (rt.kind == FT_ROUTE_ASSET) {
        const ft_srv_asset *a = ft_srv_asset_find(req->path);
        res->status = 200;
        res->content_type = a->content_type;
        res->body = (uint8_t *)a->data;
        res->len = a->len;
        res->body_static = 1;
        return;
    }
    if (rt.kind != FT_ROUTE_FRAME && rt.kind != FT_ROUTE_EXPORT && req->query->n > 0) {
        snprintf(msg, sizeof msg, "bad parameter '%.60s': unknown parameter",
                 req->query->kv[0].key);
        ft_srv_error(res, 400, msg);
        return;
    }
    if (rt.kind == FT_ROUTE_FACES) {
        ft__upload(app, req, res);
        return;
    }
    ft__with_session(app, &rt, req, res);
}
