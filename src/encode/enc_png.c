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
#include "io/output_internal.h"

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
    int written;          /* streaming: frames already in the folder (no
                             encoded frame is kept) */
} ft__png_state;

typedef struct {
    const ft_image *img;
    uint8_t *buf;
    size_t len;
    ft_status st;
} ft__png_job;

static ft_status ft__png_write_frame(ft_anim_writer *w, int i, const uint8_t *p,
                                     size_t len);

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
    if (!w->streaming && s->n + s->npend > s->cap) {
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
        if (st == FT_OK && w->streaming) {
            /* written now; nothing kept */
            st = ft__png_write_frame(w, s->written++, job[i].buf, job[i].len);
            free(job[i].buf);
        } else if (st == FT_OK) {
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

/* "frame_NNNNN.png": five digits, more from frame 100000 on. */
static int ft__is_frame_name(const char *n)
{
    int i;
    if (strncmp(n, "frame_", 6) != 0)
        return 0;
    for (i = 6; n[i] >= '0' && n[i] <= '9'; i++)
        ;
    return i >= 11 && i <= 16 && strcmp(n + i, ".png") == 0;
}

int ft__enc_png_folder_ok(ft_anim_writer *w, const char *path)
{
    struct stat sb;
    DIR *d;
    struct dirent *e;
    int ok = 1;
    if (stat(path, &sb) != 0)
        return 1; /* absent: made */
    if (!S_ISDIR(sb.st_mode)) {
        ft__set_detail(w->detail, sizeof w->detail,
                       "%s exists and is not a folder", path);
        return 0;
    }
    d = opendir(path);
    if (!d) {
        ft__set_detail(w->detail, sizeof w->detail, "cannot read folder %s: %s",
                       path, strerror(errno));
        return 0;
    }
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0 &&
            !ft__is_frame_name(e->d_name))
            ok = 0;
    closedir(d);
    if (!ok)
        ft__set_detail(w->detail, sizeof w->detail,
                       "folder %s holds files other than frame_NNNNN.png", path);
    return ok;
}

/* Write one encoded frame file into the temporary folder (0666 & ~umask). */
static ft_status ft__png_write_frame(ft_anim_writer *w, int i, const uint8_t *p,
                                     size_t len)
{
    const char *dir = ft_output_temp_path(w->out);
    ft_status st = FT_ERR_IO;
    /* recorded before it is made, and not made once ft_output_stop ran */
    int fd = ft__output_create_frame(w->out, i);
    if (fd < 0 && errno == ENOMEM)
        return FT_ERR_NOMEM;
    if (fd >= 0) {
        size_t left = len;
        st = FT_OK;
        while (left) {
            ssize_t k = write(fd, p, left);
            if (k < 0) {
                if (errno == EINTR)
                    continue;
                st = FT_ERR_IO;
                break;
            }
            p += k;
            left -= (size_t)k;
        }
        if (st == FT_OK && fsync(fd) != 0)
            st = FT_ERR_IO;
        if (close(fd) != 0)
            st = FT_ERR_IO;
    }
    if (st != FT_OK) {
        /* the frame's name in the folder asked for, not in the temporary
         * one (gone once the writer is aborted) */
        const char *d = w->path ? w->path : dir;
        size_t dl = strlen(d);
        ft__set_detail(w->detail, sizeof w->detail, "cannot write %s%sframe_%05d.png: %s",
                       d, dl && d[dl - 1] == '/' ? "" : "/", i, strerror(errno));
    }
    return st;
}

static ft_status ft__png_finish(ft_anim_writer *w, void *state, const int *ts,
                                int n, int end)
{
    ft__png_state *s = state;
    ft_status st;
    int i;
    (void)ts;
    (void)n;
    (void)end;

    st = ft__png_flush(w, s);
    if (st != FT_OK)
        return st;
    for (i = 0; i < s->n; i++) {
        st = ft__png_write_frame(w, i, s->buf[i], s->len[i]);
        if (st != FT_OK)
            return st;
    }
    return FT_OK;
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

const ft__enc_backend ft__enc_png = {ft__png_create, NULL, ft__png_add, NULL,
                                     ft__png_finish, ft__png_destroy};
