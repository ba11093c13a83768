/* Safe output files: temporary file or folder + rename, direct writes to
 * stdout / devices / FIFOs, a signal-safe table of the temporaries. */
#define _GNU_SOURCE /* renameat2 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "facetoon/output.h"
#include "../core/ft_internal.h"
#include "output_internal.h"

#define FT__TMP_PREFIX ".facetoon-"
#define FT__SLOTS 64
#define FT__SLOT_PATH 4096

/* The registry: state 0 = free, 1 = being filled, 2 = live (the signal
 * handler only reads live slots). */
typedef struct {
    atomic_int state;
    atomic_int nframes;   /* FOLDER: frame files that may exist */
    int folder;
    char path[FT__SLOT_PATH];
} ft__slot;

static ft__slot ft__slots[FT__SLOTS];

/* ft_output_stop against the writers: making a temporary (and recording
 * it), making a file in one and renaming one into place happen under this
 * lock, which ft_output_stop takes for good, so no file is made in a
 * temporary after its sweep began and none is left out of it. */
static pthread_mutex_t ft__create_mu = PTHREAD_MUTEX_INITIALIZER;
static atomic_int ft__stopped;
static pthread_t ft__stop_thread; /* the one that holds the lock, then */

struct ft_output {
    ft_output_kind kind;
    int fd;               /* FILE: the descriptor; -1 for a folder */
    int direct;           /* stdout, device or FIFO */
    int is_stdout;
    int replace;          /* the path exists (regular file / folder) */
    mode_t mode;          /* of the replaced file */
    uid_t uid;
    gid_t gid;
    int slot;             /* registry slot, -1 when none */
    int nframes;
    char *path;           /* the destination as named (messages) */
    char *dest;           /* a symlink's resolved target, renamed over in
                             its place (the link is kept); NULL: path */
    char *tmp;            /* temporary file / folder, NULL when direct */
};

/* The path renamed over: a symlink's target, else the path itself. */
static const char *ft__dest(const ft_output *o)
{
    return o->dest ? o->dest : o->path;
}

static void ft__detail(char *d, size_t cap, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void ft__detail(char *d, size_t cap, const char *fmt, ...)
{
    va_list ap;
    if (!d || !cap)
        return;
    va_start(ap, fmt);
    vsnprintf(d, cap, fmt, ap);
    va_end(ap);
}

static int ft__register(const char *path, int folder)
{
    int i;
    if (strlen(path) >= FT__SLOT_PATH)
        return -1;
    for (i = 0; i < FT__SLOTS; i++) {
        int expect = 0;
        if (atomic_compare_exchange_strong(&ft__slots[i].state, &expect, 1)) {
            strcpy(ft__slots[i].path, path);
            ft__slots[i].folder = folder;
            atomic_store(&ft__slots[i].nframes, 0);
            atomic_store(&ft__slots[i].state, 2);
            return i;
        }
    }
    return -1; /* table full: still written safely, only not signal-cleaned */
}

static void ft__unregister(int slot)
{
    if (slot >= 0)
        atomic_store(&ft__slots[slot].state, 0);
}

/* "frame_%05d.png" appended to dir without stdio (signal-safe). */
static void ft__frame_name(char *buf, size_t cap, const char *dir, int i)
{
    size_t n = strlen(dir), k;
    static const char tail[] = ".png";
    if (n + 1 + 6 + 10 + sizeof tail > cap) {
        buf[0] = 0;
        return;
    }
    memcpy(buf, dir, n);
    memcpy(buf + n, "/frame_", 7);
    n += 7;
    {
        char dig[12];
        int d = 0, v = i;
        do {
            dig[d++] = (char)('0' + v % 10);
            v /= 10;
        } while (v > 0);
        while (d < 5)
            dig[d++] = '0';
        for (k = 0; k < (size_t)d; k++)
            buf[n + k] = dig[d - 1 - (int)k];
        n += (size_t)d;
    }
    memcpy(buf + n, tail, sizeof tail);
}

/* Remove a folder of frame files 0..n-1 (signal-safe). */
static void ft__remove_frames_n(const char *dir, int n)
{
    char name[FT__SLOT_PATH + 32];
    int i;
    for (i = 0; i < n; i++) {
        ft__frame_name(name, sizeof name, dir, i);
        if (name[0])
            unlink(name);
    }
    rmdir(dir);
}

void ft_output_remove_temps(void)
{
    int i;
    for (i = 0; i < FT__SLOTS; i++) {
        ft__slot *s = &ft__slots[i];
        if (atomic_load(&s->state) != 2)
            continue;
        if (s->folder)
            ft__remove_frames_n(s->path, atomic_load(&s->nframes) + 1);
        else
            unlink(s->path);
    }
}

void ft__output_create_begin(void)
{
    pthread_mutex_lock(&ft__create_mu);
}

void ft__output_create_end(void)
{
    int e = errno; /* the caller's reason, if any, is kept */
    pthread_mutex_unlock(&ft__create_mu);
    errno = e;
}

void ft_output_stop(void)
{
    if (atomic_load(&ft__stopped) && pthread_equal(ft__stop_thread, pthread_self()))
        return; /* again on the thread that stopped: done already */
    pthread_mutex_lock(&ft__create_mu); /* never unlocked */
    ft__stop_thread = pthread_self();
    atomic_store(&ft__stopped, 1);
    ft_output_remove_temps();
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

/* Remove the frame_NNNNN.png files of dir and dir itself (not signal-safe:
 * any count of frames). */
static void ft__remove_frames_dir(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    size_t dl = strlen(dir);
    if (!d) {
        rmdir(dir);
        return;
    }
    while ((e = readdir(d)) != NULL) {
        char *p;
        if (!ft__is_frame_name(e->d_name))
            continue;
        p = ft__malloc(dl + strlen(e->d_name) + 2);
        if (!p)
            continue;
        sprintf(p, "%s/%s", dir, e->d_name);
        unlink(p);
        ft__free(p);
    }
    closedir(d);
    rmdir(dir);
}

/* 1 + the highest frame_NNNNN.png number in dir (0: none, or unreadable). */
static int ft__frames_in(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d)
        return 0;
    while ((e = readdir(d)) != NULL)
        if (ft__is_frame_name(e->d_name)) {
            int k = atoi(e->d_name + 6);
            if (k >= n)
                n = k + 1;
        }
    closedir(d);
    return n;
}

/* How many of the frame files 0..n-1 are not in dir. */
static int ft__frames_missing(const char *dir, int n)
{
    char *name = ft__malloc(strlen(dir) + 32);
    struct stat sb;
    int i, missing = 0;
    if (!name)
        return 0; /* not checked */
    for (i = 0; i < n; i++) {
        ft__frame_name(name, strlen(dir) + 32, dir, i);
        missing += name[0] && lstat(name, &sb) != 0;
    }
    ft__free(name);
    return missing;
}

/* The folder part of path ("." when none), newly allocated. */
static char *ft__dirname(const char *path)
{
    const char *slash = strrchr(path, '/');
    char *d;
    size_t n;
    if (!slash)
        return ft__strdup(".");
    n = slash == path ? 1 : (size_t)(slash - path);
    d = ft__malloc(n + 1);
    if (!d)
        return NULL;
    memcpy(d, path, n);
    d[n] = 0;
    return d;
}

/* The temporaries' name suffixes: a counter shared by every thread (batch
 * workers and server threads open outputs at once), stepped atomically so
 * that two calls never start from the same state, mixed with the clock. */
static atomic_ulong ft__rand_state;

static unsigned long ft__next_rand(void)
{
    struct timespec ts;
    unsigned long x;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    x = atomic_fetch_add_explicit(&ft__rand_state, 0x9E3779B97F4A7C15ul,
                                  memory_order_relaxed);
    x ^= (unsigned long)ts.tv_nsec ^ ((unsigned long)ts.tv_sec << 20) ^
         (unsigned long)(uintptr_t)&ts;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
}

/* Create a temporary file (O_EXCL, 0666 & ~umask) or folder in dir. */
static int ft__make_temp(const char *dir, int folder, char **tmpp, int *fdp)
{
    static const char al[] = "abcdefghijklmnopqrstuvwxyz0123456789";
    size_t dl = strlen(dir), cap = dl + 48;
    char *t = ft__malloc(cap);
    int tries;
    if (!t) {
        errno = ENOMEM;
        return 0;
    }
    for (tries = 0; tries < 100; tries++) {
        unsigned long r = ft__next_rand();
        char suf[7];
        int k;
        for (k = 0; k < 6; k++, r /= 36)
            suf[k] = al[r % 36];
        suf[6] = 0;
        snprintf(t, cap, "%s/" FT__TMP_PREFIX "%ld-%s", dir, (long)getpid(),
                 suf);
        if (folder) {
            if (mkdir(t, 0777) == 0) {
                *tmpp = t;
                return 1;
            }
        } else {
            int fd = open(t, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
            if (fd >= 0 && (fd = ft__fd_above_std(fd)) < 0) {
                unlink(t);
                break;
            }
            if (fd >= 0) {
                *fdp = fd;
                *tmpp = t;
                return 1;
            }
        }
        if (errno != EEXIST)
            break;
    }
    ft__free(t);
    return 0;
}

/* ft__make_temp for o (o->tmp, o->fd) and its record in the table, as one
 * step for ft_output_stop: a sweep removes the temporary or finds none
 * made. 0 with errno on failure. */
static int ft__make_temp_registered(const char *dir, int folder, ft_output *o)
{
    int ok;
    ft__output_create_begin();
    ok = ft__make_temp(dir, folder, &o->tmp, &o->fd);
    if (ok)
        o->slot = ft__register(o->tmp, folder);
    ft__output_create_end();
    return ok;
}

static void ft__free_output(ft_output *o)
{
    ft__free(o->path);
    ft__free(o->dest);
    ft__free(o->tmp);
    ft__free(o);
}

static ft_status ft__output_open_d(const char *path, ft_output_kind kind,
                         ft_output **out, char *detail, size_t cap)
{
    ft_output *o;
    struct stat sb, lsb;
    char *dir;
    int folder = kind == FT_OUTPUT_FOLDER;

    if (detail && cap)
        detail[0] = 0;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!path || !*path || (kind != FT_OUTPUT_FILE && kind != FT_OUTPUT_FOLDER))
        return FT_ERR_INVALID_ARG;
    if (folder && strcmp(path, "-") == 0) {
        ft__detail(detail, cap, "a frame folder cannot go to stdout");
        return FT_ERR_INVALID_ARG;
    }
    o = ft__calloc(1, sizeof *o);
    if (!o)
        return FT_ERR_NOMEM;
    o->kind = kind;
    o->fd = -1;
    o->slot = -1;
    o->path = ft__strdup(path);
    if (!o->path) {
        ft__free(o);
        return FT_ERR_NOMEM;
    }
    if (folder) { /* no trailing slashes */
        size_t n = strlen(o->path);
        while (n > 1 && o->path[n - 1] == '/')
            o->path[--n] = 0;
    }
    if (strcmp(path, "-") == 0) {
        o->direct = o->is_stdout = 1;
        o->fd = STDOUT_FILENO;
        fflush(stdout);
        *out = o;
        return FT_OK;
    }
    if (stat(o->path, &sb) == 0) {
        if (folder) {
            if (!S_ISDIR(sb.st_mode)) {
                ft__detail(detail, cap, "%s exists and is not a folder", o->path);
                ft__free_output(o);
                return FT_ERR_IO;
            }
            o->replace = 1;
        } else if (S_ISREG(sb.st_mode)) {
            o->replace = 1;
        } else if (S_ISCHR(sb.st_mode) || S_ISFIFO(sb.st_mode)) {
            int fd = ft__fd_above_std(open(o->path, O_WRONLY | O_CLOEXEC | O_NOCTTY));
            if (fd < 0) {
                ft__detail(detail, cap, "cannot open %s: %s", o->path,
                           strerror(errno));
                ft__free_output(o);
                return FT_ERR_IO;
            }
            o->direct = 1;
            o->fd = fd;
            *out = o;
            return FT_OK;
        } else {
            ft__detail(detail, cap, "%s %s", o->path,
                       S_ISDIR(sb.st_mode)
                           ? "is a folder (give a file name)"
                           : "is not a regular file, a character device or a FIFO");
            ft__free_output(o);
            return FT_ERR_IO;
        }
        o->mode = sb.st_mode & 07777;
        o->uid = sb.st_uid;
        o->gid = sb.st_gid;
        /* a symlink to the file (or folder): its target is replaced, the
         * link stays (the temporary goes next to the target, for the
         * rename) */
        if (lstat(o->path, &lsb) == 0 && S_ISLNK(lsb.st_mode)) {
            char *real = realpath(o->path, NULL);
            if (!real) {
                int e = errno;
                ft__free_output(o);
                if (e == ENOMEM)
                    return FT_ERR_NOMEM;
                ft__detail(detail, cap, "cannot resolve the link %s: %s", path,
                           strerror(e));
                return FT_ERR_IO;
            }
            o->dest = ft__strdup(real); /* ft__free's, like the other fields */
            free(real);
            if (!o->dest) {
                ft__free_output(o);
                return FT_ERR_NOMEM;
            }
        }
    }
    dir = ft__dirname(ft__dest(o));
    if (!dir) {
        ft__free_output(o);
        return FT_ERR_NOMEM;
    }
    if (!ft__make_temp_registered(dir, folder, o)) {
        int e = errno;
        if (e == ENOMEM) {
            ft__free(dir);
            ft__free_output(o);
            return FT_ERR_NOMEM;
        }
        ft__detail(detail, cap, "cannot create a %s in %s: %s",
                   folder ? "folder" : "file", dir, strerror(e));
        ft__free(dir);
        ft__free_output(o);
        return FT_ERR_IO;
    }
    ft__free(dir);
    *out = o;
    return FT_OK;
}

ft_status ft_output_open(const char *path, ft_output_kind kind,
                         ft_output **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__output_open_d(path, kind, out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

static ft_status ft__output_open_scratch_d(ft_output **out, char *detail, size_t cap)
{
    ft_output *o;
    const char *td = getenv("TMPDIR");
    if (detail && cap)
        detail[0] = 0;
    if (!out)
        return FT_ERR_INVALID_ARG;
    *out = NULL;
    if (!td || !*td)
        td = "/tmp";
    o = ft__calloc(1, sizeof *o);
    if (!o)
        return FT_ERR_NOMEM;
    o->fd = -1;
    o->slot = -1;
    o->path = ft__strdup(td);
    if (!o->path) {
        ft__free(o);
        return FT_ERR_NOMEM;
    }
    if (!ft__make_temp_registered(td, 0, o)) {
        ft__detail(detail, cap, "cannot create a file in %s: %s", td,
                   strerror(errno));
        ft__free_output(o);
        return FT_ERR_IO;
    }
    *out = o;
    return FT_OK;
}

ft_status ft_output_open_scratch(ft_output **out)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__output_open_scratch_d(out, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

int ft_output_fd(const ft_output *o)
{
    return o ? o->fd : -1;
}

const char *ft_output_temp_path(const ft_output *o)
{
    return o ? o->tmp : NULL;
}

int ft_output_is_direct(const ft_output *o)
{
    return o ? o->direct : 0;
}

static ft_status ft__output_write_impl(ft_output *o, const void *buf, size_t len)
{
    const uint8_t *p = buf;
    if (!o || o->fd < 0 || (!buf && len))
        return FT_ERR_INVALID_ARG;
    while (len) {
        ssize_t n = write(o->fd, p, len);
        if (n < 0) {
            char detail[FT__ERR_CAP];
            int e = errno;
            if (e == EINTR)
                continue;
            /* the destination's name, not the temporary one's */
            ft__detail(detail, sizeof detail, "cannot write %s: %s",
                       o->is_stdout ? "standard output" : o->path, strerror(e));
            ft__fail_detail(FT_ERR_IO, detail);
            errno = e; /* kept for the caller */
            return FT_ERR_IO;
        }
        p += n;
        len -= (size_t)n;
    }
    return FT_OK;
}

ft_status ft_output_write(ft_output *o, const void *buf, size_t len)
{
    unsigned seq = ft__error_seq();
    return ft__fail_new(ft__output_write_impl(o, buf, len), seq);
}

void ft_output_set_frames(ft_output *o, int n)
{
    if (!o)
        return;
    o->nframes = n;
    if (o->slot >= 0)
        atomic_store(&ft__slots[o->slot].nframes, n);
}

int ft__output_create_frame(ft_output *o, int i)
{
    char *name;
    size_t cap;
    int fd, e;
    if (!o || o->kind != FT_OUTPUT_FOLDER || !o->tmp || i < 0) {
        errno = EINVAL;
        return -1;
    }
    cap = strlen(o->tmp) + 32;
    name = ft__malloc(cap);
    if (!name) {
        errno = ENOMEM;
        return -1;
    }
    ft__frame_name(name, cap, o->tmp, i);
    /* recorded before the file exists: a sweep then removes it too */
    if (i + 1 > o->nframes)
        ft_output_set_frames(o, i + 1);
    ft__output_create_begin();
    fd = ft__fd_above_std(open(name, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666));
    ft__output_create_end();
    e = errno;
    ft__free(name);
    errno = e;
    return fd;
}

void ft_output_abort(ft_output *o)
{
    if (!o)
        return;
    if (o->fd >= 0 && !o->is_stdout)
        close(o->fd);
    if (o->tmp) {
        if (o->kind == FT_OUTPUT_FOLDER)
            ft__remove_frames_dir(o->tmp);
        else
            unlink(o->tmp);
    }
    ft__unregister(o->slot);
    ft__free_output(o);
}

static ft_status ft__output_commit_d(ft_output *o, char *detail, size_t cap)
{
    char *aside = NULL;
    int e, had = 0, aside_slot = -1;
    if (detail && cap)
        detail[0] = 0;
    if (!o)
        return FT_ERR_INVALID_ARG;
    if (o->direct) {
        int bad = 0;
        if (!o->is_stdout)
            bad = close(o->fd) != 0;
        o->fd = -1;
        if (bad)
            ft__detail(detail, cap, "cannot write %s: %s", o->path,
                       strerror(errno));
        ft__free_output(o);
        return bad ? FT_ERR_IO : FT_OK;
    }
    if (o->kind == FT_OUTPUT_FILE) {
        if (o->replace) {
            /* keep the replaced file's mode (and owner when we may) */
            if (fchown(o->fd, o->uid, o->gid) != 0) {
                /* not permitted: the file becomes ours, mode kept */
            }
            fchmod(o->fd, o->mode);
        }
        if (fsync(o->fd) != 0 || close(o->fd) != 0) {
            e = errno;
            o->fd = -1;
            ft__detail(detail, cap, "cannot write %s: %s", o->path,
                       strerror(e));
            ft_output_abort(o);
            return FT_ERR_IO;
        }
        o->fd = -1;
    } else if (o->nframes > 0 && (e = ft__frames_missing(o->tmp, o->nframes)) > 0) {
        /* frames written and gone (the temporary folder, or the folder
         * around it, removed while they were written): not a frame set */
        ft__detail(detail, cap, "cannot write %s: %d of its %d frames were removed "
                   "while it was written", o->path, e, o->nframes);
        ft_output_abort(o);
        return FT_ERR_IO;
    }
    if (o->kind == FT_OUTPUT_FOLDER && o->replace)
        had = ft__frames_in(ft__dest(o)); /* before the lock: a readdir */
    /* From here to the rename into place, one step for ft_output_stop: a
     * sweep finds the temporary in the table, or the final file out of it. */
    ft__output_create_begin();
    if (o->kind == FT_OUTPUT_FOLDER && o->replace) {
        /* The folder found at the open, as it is now: gone (deleted
         * meanwhile), the new one is simply renamed in; anything but a
         * folder is refused, not moved aside (its name would be a
         * temporary one's, and the new folder would take its mode). */
        struct stat sb;
        if (lstat(ft__dest(o), &sb) != 0) {
            e = errno;
            if (e != ENOENT) {
                ft__output_create_end();
                ft__detail(detail, cap, "cannot replace folder %s: %s", o->path,
                           strerror(e));
                ft_output_abort(o);
                return FT_ERR_IO;
            }
        } else if (!S_ISDIR(sb.st_mode)) {
            ft__output_create_end();
            ft__detail(detail, cap, "%s exists and is not a folder", o->path);
            ft_output_abort(o);
            return FT_ERR_IO;
        } else {
            chmod(o->tmp, sb.st_mode & 07777);
#ifdef RENAME_EXCHANGE
            /* One step: the new folder takes the name, the earlier frames
             * the temporary one (still in the table: a sweep from here
             * on removes them, never the new folder, and no moment
             * leaves the name empty). */
            if (o->slot >= 0 && had > o->nframes) /* all of them, then */
                atomic_store(&ft__slots[o->slot].nframes, had);
            if (renameat2(AT_FDCWD, o->tmp, AT_FDCWD, ft__dest(o),
                          RENAME_EXCHANGE) == 0) {
                ft__output_create_end();
                ft__remove_frames_dir(o->tmp);
                ft__unregister(o->slot);
                o->slot = -1;
                ft__free_output(o);
                return FT_OK;
            }
            /* not supported here (EINVAL, ENOSYS): moved aside below */
#endif
            /* move the earlier frame set aside */
            char *dir = ft__dirname(ft__dest(o));
            int fd = -1;
            if (!dir || !ft__make_temp(dir, 1, &aside, &fd) || rmdir(aside) != 0 ||
                rename(ft__dest(o), aside) != 0) {
                e = errno;
                ft__output_create_end();
                ft__detail(detail, cap, "cannot replace folder %s: %s", o->path,
                           strerror(e));
                ft__free(dir);
                ft__free(aside);
                ft_output_abort(o);
                return FT_ERR_IO;
            }
            ft__free(dir);
            /* in the table until it is removed below */
            aside_slot = ft__register(aside, 1);
            if (aside_slot >= 0)
                atomic_store(&ft__slots[aside_slot].nframes, had);
        }
    }
    /* Out of the table before the rename (the lock makes the two one
     * step): a sweep never removes the final file. */
    ft__unregister(o->slot);
    o->slot = -1;
    if (rename(o->tmp, ft__dest(o)) != 0) {
        e = errno;
        if (aside)
            rename(aside, ft__dest(o));
        ft__unregister(aside_slot);
        ft__output_create_end();
        ft__detail(detail, cap, "cannot rename to %s: %s", o->path,
                   strerror(e));
        ft__free(aside);
        ft_output_abort(o);
        return FT_ERR_IO;
    }
    ft__output_create_end();
    if (aside) {
        ft__remove_frames_dir(aside);
        ft__unregister(aside_slot);
    }
    ft__free(aside);
    ft__free_output(o);
    return FT_OK;
}

ft_status ft_output_commit(ft_output *o)
{
    char detail[FT__ERR_CAP] = "";
    ft_status st = ft__output_commit_d(o, detail, sizeof detail);
    return ft__fail_detail(st, detail);
}

/* ".facetoon-<pid>-xxxxxx": the pid, or -1 when the name is not ours. */
static long ft__temp_pid(const char *name)
{
    const char *p;
    char *end;
    long pid;
    size_t n = sizeof FT__TMP_PREFIX - 1;
    if (strncmp(name, FT__TMP_PREFIX, n) != 0)
        return -1;
    p = name + n;
    if (*p < '0' || *p > '9')
        return -1;
    pid = strtol(p, &end, 10);
    if (*end != '-' || strlen(end + 1) != 6 || pid <= 0)
        return -1;
    return pid;
}

int ft_output_remove_stale(const char *path)
{
    char *dir;
    DIR *d;
    struct dirent *e;
    int removed = 0;
    if (!path || !*path)
        return 0;
    if (strcmp(path, "-") == 0) {
        const char *td = getenv("TMPDIR");
        dir = ft__strdup(td && *td ? td : "/tmp");
    } else {
        char *p = ft__strdup(path);
        size_t n;
        if (!p)
            return 0;
        n = strlen(p);
        while (n > 1 && p[n - 1] == '/')
            p[--n] = 0;
        dir = ft__dirname(p);
        ft__free(p);
    }
    if (!dir)
        return 0;
    d = opendir(dir);
    if (!d) {
        ft__free(dir);
        return 0;
    }
    while ((e = readdir(d)) != NULL) {
        long pid = ft__temp_pid(e->d_name);
        struct stat sb;
        char *full;
        if (pid < 0 || pid == (long)getpid())
            continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH)
            continue; /* alive (or not ours to ask) */
        full = ft__malloc(strlen(dir) + strlen(e->d_name) + 2);
        if (!full)
            break;
        sprintf(full, "%s/%s", dir, e->d_name);
        if (lstat(full, &sb) == 0 && sb.st_uid == geteuid()) {
            if (S_ISREG(sb.st_mode) && unlink(full) == 0)
                removed++;
            else if (S_ISDIR(sb.st_mode)) {
                ft__remove_frames_dir(full);
                removed += access(full, F_OK) != 0;
            }
        }
        ft__free(full);
    }
    closedir(d);
    ft__free(dir);
    return removed;
}
