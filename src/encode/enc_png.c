/* PNG frame folders: frame_00000.png ... written into a temporary folder
 * next to the destination that is renamed into place at the end. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../core/ft_internal.h"
#include "encode_internal.h"
#include "core/parallel.h"

/* Frames are PNG-encoded as they come, `threads` at a time: copies wait
 * in pend[] until there is one per thread, then all are encoded at once
 * (PNG encoding is most of this format's time). */
typedef struct {
    uint8_t **buf;        /* encoded frames */
    size_t *len;
    int n, cap;
    int threads;
    ft_image **pend;      /* copies waiting to be encoded */
    int npend;
} ft__png_state;

typedef struct {
    const ft_image *img;
    uint8_t *buf;
    size_t len;
    ft_status st;
} ft__png_job;

static void *ft__png_job_run(void *arg)
{
    ft__png_job *j = arg;
    j->st = ft_image_encode_png(j->img, &j->buf, &j->len);
    return NULL;
}

static void ft__png_task(void *ctx, int i)
{
    ft__png_job_run((ft__png_job *)ctx + i);
}

static ft_status ft__png_create(ft_anim_writer *w, void **state)
{
    ft__png_state *s = ft__calloc(1, sizeof *s);
    if (!s)
        return FT_ERR_NOMEM;
    s->threads = ft__enc_threads(w->opts.threads);
    s->pend = ft__calloc((size_t)s->threads, sizeof *s->pend);
    if (!s->pend) {
        ft__free(s);
        return FT_ERR_NOMEM;
    }
    *state = s;
    return FT_OK;
}

/* Encode the waiting copies (in parallel) and append them in order. */
static ft_status ft__png_flush(ft_anim_writer *w, ft__png_state *s)
{
    ft__png_job job[16];
    int i;
    ft_status st = FT_OK;

    if (s->npend == 0)
        return FT_OK;
    if (s->n + s->npend > s->cap) {
        int ncap = s->cap ? s->cap * 2 : 64;
        uint8_t **nb;
        size_t *nl;
        while (ncap < s->n + s->npend)
            ncap *= 2;
        nb = ft__realloc(s->buf, (size_t)ncap * sizeof *nb);
        if (!nb)
            return FT_ERR_NOMEM;
        s->buf = nb;
        nl = ft__realloc(s->len, (size_t)ncap * sizeof *nl);
        if (!nl)
            return FT_ERR_NOMEM;
        s->len = nl;
        s->cap = ncap;
    }
    for (i = 0; i < s->npend; i++) {
        job[i].img = s->pend[i];
        job[i].buf = NULL;
        job[i].len = 0;
        job[i].st = FT_ERR_INTERNAL;
    }
    ft__parallel_for(s->npend, s->npend, ft__png_task, job);
    for (i = 0; i < s->npend; i++) {
        if (job[i].st != FT_OK && st == FT_OK) {
            st = job[i].st;
            ft__set_detail(w->detail, sizeof w->detail, "PNG encoding: %s",
                           ft_strerror(st));
        }
        if (st == FT_OK) {
            s->buf[s->n] = job[i].buf;
            s->len[s->n] = job[i].len;
            s->n++;
        } else {
            free(job[i].buf);
        }
        ft_image_destroy(s->pend[i]);
        s->pend[i] = NULL;
    }
    s->npend = 0;
    return st;
}

static ft_status ft__png_add(ft_anim_writer *w, void *state,
                             const ft_image *frame, int ts)
{
    ft__png_state *s = state;
    ft_image *copy = NULL;
    ft_status st;
    (void)ts;
    st = ft_image_create(frame->width, frame->height, frame->channels, &copy);
    if (st != FT_OK)
        return st;
    st = ft_image_copy_pixels(frame, copy);
    if (st != FT_OK) {
        ft_image_destroy(copy);
        return st;
    }
    s->pend[s->npend++] = copy;
    return s->npend == s->threads ? ft__png_flush(w, s) : FT_OK;
}

static int ft__is_frame_name(const char *n)
{
    int i;
    if (strncmp(n, "frame_", 6) != 0)
        return 0;
    for (i = 6; i < 11; i++)
        if (n[i] < '0' || n[i] > '9')
            return 0;
    return strcmp(n + 11, ".png") == 0;
}

/* Remove a folder holding only frame files (and nothing else). With
 * check_only, only say whether it holds nothing but frame files (1). */
static int ft__frames_dir(const char *dir, int check_only)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int ok = 1;
    size_t dl = strlen(dir);
    if (!d)
        return 0;
    while ((e = readdir(d)) != NULL) {
        char *p;
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (!ft__is_frame_name(e->d_name)) {
            ok = 0;
            continue;
        }
        if (check_only)
            continue;
        p = ft__malloc(dl + strlen(e->d_name) + 2);
        if (!p) {
            ok = 0;
            continue;
        }
        sprintf(p, "%s/%s", dir, e->d_name);
        unlink(p);
        ft__free(p);
    }
    closedir(d);
    if (!check_only && ok)
        ok = rmdir(dir) == 0;
    return ok;
}

static int ft__write_file(const char *path, const uint8_t *p, size_t len)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0)
        return 0;
    while (len) {
        ssize_t k = write(fd, p, len);
        if (k < 0) {
            if (errno == EINTR)
                continue;
            close(fd);
            return 0;
        }
        p += k;
        len -= (size_t)k;
    }
    if (fsync(fd) != 0) {
        close(fd);
        return 0;
    }
    return close(fd) == 0;
}

static ft_status ft__png_finish(ft_anim_writer *w, void *state,
                                const char *path, const int *ts, int n,
                                int end)
{
    ft__png_state *s = state;
    char *dir = NULL, *tmp = NULL, *old = NULL, *file = NULL;
    size_t dl;
    struct stat sb;
    ft_status st = FT_ERR_IO;
    int i, have_old = 0;
    (void)ts;
    (void)end;

    st = ft__png_flush(w, s);
    if (st != FT_OK)
        return st;
    st = FT_ERR_IO;
    dl = strlen(path);
    while (dl > 1 && path[dl - 1] == '/')
        dl--;
    dir = ft__malloc(dl + 1);
    tmp = ft__malloc(dl + 32);
    old = ft__malloc(dl + 32);
    file = ft__malloc(dl + 64);
    if (!dir || !tmp || !old || !file) {
        st = FT_ERR_NOMEM;
        goto out;
    }
    memcpy(dir, path, dl);
    dir[dl] = 0;
    tmp[0] = 0; /* no temporary folder yet */
    if (stat(dir, &sb) == 0) {
        if (!S_ISDIR(sb.st_mode)) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "%s exists and is not a folder", dir);
            goto out;
        }
        if (!ft__frames_dir(dir, 1)) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "folder %s holds files other than frame_NNNNN.png",
                           dir);
            goto out;
        }
        have_old = 1;
    }
    sprintf(tmp, "%s.facetoon-XXXXXX", dir);
    if (!mkdtemp(tmp)) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "cannot create a folder next to %s: %s", dir,
                       strerror(errno));
        tmp[0] = 0;
        goto out;
    }
    for (i = 0; i < s->n; i++) {
        sprintf(file, "%s/frame_%05d.png", tmp, i);
        if (!ft__write_file(file, s->buf[i], s->len[i])) {
            ft__set_detail(w->detail, sizeof w->detail, "cannot write %s: %s",
                           file, strerror(errno));
            goto out;
        }
    }
    chmod(tmp, 0755);
    if (have_old) {
        /* Move the earlier frame set aside, put the new one in, drop it. */
        sprintf(old, "%s.facetoon-XXXXXX", dir);
        if (!mkdtemp(old) || rmdir(old) != 0 || rename(dir, old) != 0) {
            ft__set_detail(w->detail, sizeof w->detail,
                           "cannot replace folder %s: %s", dir,
                           strerror(errno));
            goto out;
        }
    }
    if (rename(tmp, dir) != 0) {
        ft__set_detail(w->detail, sizeof w->detail, "cannot rename to %s: %s",
                       dir, strerror(errno));
        if (have_old)
            rename(old, dir);
        goto out;
    }
    tmp[0] = 0;
    if (have_old)
        ft__frames_dir(old, 0);
    st = FT_OK;
out:
    if (tmp && tmp[0])
        ft__frames_dir(tmp, 0);
    ft__free(dir);
    ft__free(tmp);
    ft__free(old);
    ft__free(file);
    return st;
}

static void ft__png_destroy(void *state)
{
    ft__png_state *s = state;
    int i;
    for (i = 0; i < s->n; i++)
        free(s->buf[i]); /* from ft_image_encode_png: plain malloc */
    for (i = 0; i < s->npend; i++)
        ft_image_destroy(s->pend[i]);
    ft__free(s->pend);
    ft__free(s->buf);
    ft__free(s->len);
    ft__free(s);
}

const ft__enc_backend ft__enc_png = {ft__png_create, ft__png_add,
                                     ft__png_finish, ft__png_destroy};
