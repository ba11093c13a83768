/* A fake V4L2 webcam for the tests (never installed, never linked into the
 * product): LD_PRELOAD=ft_fakecam.so makes the one path FT_FAKECAM_PATH (a
 * real file, so that stat() and open() work on it) a video capture device
 * for the process, with libc's open/close/ioctl/mmap/munmap interposed for
 * that descriptor only. It serves the streaming (mmap) capture protocol that
 * FFmpeg's libavdevice v4l2 input uses: QUERYCAP, G/S_INPUT, ENUMINPUT,
 * ENUM_FMT, G/S/TRY_FMT, ENUM_FRAMESIZES, G/S_PARM, REQBUFS, QUERYBUF, mmap,
 * QBUF, DQBUF, STREAMON, STREAMOFF; G_STD and the other ioctls fail with
 * ENOTTY as on a USB webcam.
 *
 * The camera is a clock: frame k (k = 0, 1, ...) ends its exposure at
 * STREAMON + (k + 1) / fps and is written into the oldest queued buffer,
 * with a CLOCK_MONOTONIC timestamp (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) and
 * sequence number k; when no buffer is queued the frame is dropped, as a
 * driver does. DQBUF blocks until a frame is ready (a signal interrupts it
 * with EINTR), or fails with EAGAIN on a descriptor opened O_NONBLOCK.
 * Frame k's pixels are frame k mod N of FT_FAKECAM_FRAMES, raw frames of
 * FT_FAKECAM_SIZE (WxH) in FT_FAKECAM_FOURCC (default YUYV, 2 bytes a
 * pixel) one after the other; for MJPG (a compressed camera) each frame is
 * a 4-byte little-endian length and that many bytes of JPEG. The test
 * writes them.
 *
 * Environment:
 *   FT_FAKECAM_PATH    the device path (required; nothing is faked without)
 *   FT_FAKECAM_FRAMES  the raw frames file (default: grey frames)
 *   FT_FAKECAM_SIZE    WxH (default 320x240)
 *   FT_FAKECAM_FPS     frames per second (default 25)
 *   FT_FAKECAM_FOURCC  the only pixel format offered (default YUYV)
 *   FT_FAKECAM_FAIL    "streamon": STREAMON fails with ENOSPC (the USB
 *                      bandwidth error); "querycap": not a capture device;
 *                      "busy": open fails with EBUSY (another program has it)
 *   FT_FAKECAM_STOP_AFTER N, FT_FAKECAM_STOP eio | enodev | stall: after N
 *                      frames DQBUF fails with EIO or ENODEV (unplugged),
 *                      or no frame comes any more (a frozen camera)
 *   FT_FAKECAM_BAD_EVERY N  every Nth frame (sequence % N == N - 1) comes
 *                      damaged: V4L2_BUF_FLAG_ERROR and half its bytes (a
 *                      USB transfer that lost packets, as uvcvideo flags it)
 *   FT_FAKECAM_LOG     a file that gets one line per event (open, ioctls,
 *                      each frame delivered, mmap/munmap, close)
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define FC_API __attribute__((visibility("default")))
#define FC_MAXBUF 8

typedef int (*fc_open_fn)(const char *, int, ...);
typedef int (*fc_openat_fn)(int, const char *, int, ...);
typedef int (*fc_close_fn)(int);
typedef int (*fc_ioctl_fn)(int, unsigned long, ...);
typedef void *(*fc_mmap_fn)(void *, size_t, int, int, int, off_t);
typedef int (*fc_munmap_fn)(void *, size_t);

enum { FC_FREE, FC_QUEUED, FC_DONE, FC_USER };

typedef struct {
    int state;
    uint8_t *map;           /* the mmap()ed memory, NULL when not mapped */
    uint32_t seq, bytes;
    int damaged;
    struct timeval ts;
    int order;              /* position in the queue (FIFO) */
} fc_buffer;

static struct {
    pthread_mutex_t mu;
    int fd;                 /* the open fake device, -1 when none */
    int nonblock;
    int w, h, fps;
    uint32_t fourcc;
    size_t frame_bytes, buf_bytes;
    uint8_t *frames;        /* the raw frames file */
    size_t nframes;
    size_t *frame_off, *frame_len; /* MJPG: each frame in frames */
    int nbuf, streaming;
    fc_buffer buf[FC_MAXBUF];
    int order_next;
    struct timespec t0;     /* STREAMON */
    long next_frame;        /* the next frame of the clock not yet captured */
    long delivered;         /* frames handed out by DQBUF */
    long stop_after;        /* -1: never */
    int stop_errno;         /* 0: stall */
    int fail_streamon, fail_querycap;
    int bad_every;
    FILE *log;
} fc = {.mu = PTHREAD_RECURSIVE_MUTEX_INITIALIZER_NP, .fd = -1};

static void *fc_next(const char *name)
{
    return dlsym(RTLD_NEXT, name);
}

static void fc_log(const char *fmt, ...)
{
    va_list ap;
    if (!fc.log)
        return;
    va_start(ap, fmt);
    vfprintf(fc.log, fmt, ap);
    va_end(ap);
    fputc('\n', fc.log);
    fflush(fc.log);
}

static int fc_is_device(const char *path)
{
    const char *dev = getenv("FT_FAKECAM_PATH");
    return dev && *dev && path && strcmp(path, dev) == 0;
}

static int fc_env_int(const char *name, int def)
{
    const char *v = getenv(name);
    return v && *v ? atoi(v) : def;
}

/* Read the camera's settings and frames when the device is opened. */
static int fc_setup(void)
{
    const char *size = getenv("FT_FAKECAM_SIZE"), *four = getenv("FT_FAKECAM_FOURCC");
    const char *frames = getenv("FT_FAKECAM_FRAMES"), *fail = getenv("FT_FAKECAM_FAIL");
    const char *stop = getenv("FT_FAKECAM_STOP"), *logp = getenv("FT_FAKECAM_LOG");
    long page = sysconf(_SC_PAGESIZE);
    if (logp && *logp && !fc.log)
        fc.log = fopen(logp, "a");
    fc.w = 320;
    fc.h = 240;
    if (size && sscanf(size, "%dx%d", &fc.w, &fc.h) != 2)
        return -1;
    if (fc.w < 2 || fc.h < 2 || fc.w > 4096 || fc.h > 4096 || (fc.w & 1))
        return -1;
    fc.fps = fc_env_int("FT_FAKECAM_FPS", 25);
    if (fc.fps < 1 || fc.fps > 240)
        return -1;
    fc.fourcc = V4L2_PIX_FMT_YUYV;
    if (four && strlen(four) == 4)
        fc.fourcc = v4l2_fourcc(four[0], four[1], four[2], four[3]);
    fc.frame_bytes = (size_t)fc.w * (size_t)fc.h * 2;
    fc.buf_bytes = (fc.frame_bytes + (size_t)page - 1) / (size_t)page * (size_t)page;
    fc.fail_streamon = fail && strcmp(fail, "streamon") == 0;
    fc.fail_querycap = fail && strcmp(fail, "querycap") == 0;
    fc.stop_after = fc_env_int("FT_FAKECAM_STOP_AFTER", -1);
    fc.bad_every = fc_env_int("FT_FAKECAM_BAD_EVERY", 0);
    fc.stop_errno = !stop || strcmp(stop, "eio") == 0 ? EIO
                    : strcmp(stop, "enodev") == 0     ? ENODEV
                                                      : 0;
    free(fc.frames);
    free(fc.frame_off);
    free(fc.frame_len);
    fc.frames = NULL;
    fc.frame_off = fc.frame_len = NULL;
    fc.nframes = 0;
    if (frames && *frames) {
        FILE *f = fopen(frames, "rb");
        long len;
        size_t got;
        if (!f)
            return -1;
        fseek(f, 0, SEEK_END);
        len = ftell(f);
        fseek(f, 0, SEEK_SET);
        fc.frames = len > 0 ? malloc((size_t)len) : NULL;
        got = fc.frames ? fread(fc.frames, 1, (size_t)len, f) : 0;
        fclose(f);
        if (!fc.frames || got != (size_t)len)
            return -1;
        if (fc.fourcc == V4L2_PIX_FMT_MJPEG) {
            size_t pos = 0, cap = 0;
            while (pos + 4 <= got) {
                size_t n = fc.frames[pos] | (size_t)fc.frames[pos + 1] << 8 |
                           (size_t)fc.frames[pos + 2] << 16 | (size_t)fc.frames[pos + 3] << 24;
                if (n == 0 || n > got - pos - 4)
                    return -1;
                if (fc.nframes == cap) {
                    cap = cap ? cap * 2 : 64;
                    fc.frame_off = realloc(fc.frame_off, cap * sizeof *fc.frame_off);
                    fc.frame_len = realloc(fc.frame_len, cap * sizeof *fc.frame_len);
                    if (!fc.frame_off || !fc.frame_len)
                        return -1;
                }
                fc.frame_off[fc.nframes] = pos + 4;
                fc.frame_len[fc.nframes++] = n;
                if (n > fc.frame_bytes)
                    return -1; /* over the buffer size */
                pos += 4 + n;
            }
        } else {
            fc.nframes = got / fc.frame_bytes;
        }
        if (fc.nframes == 0)
            return -1;
    }
    fc.nbuf = 0;
    fc.streaming = 0;
    fc.delivered = 0;
    memset(fc.buf, 0, sizeof fc.buf);
    return 0;
}

static int fc_open_common(int fd, int flags)
{
    if (fd < 0)
        return fd;
    pthread_mutex_lock(&fc.mu);
    if (fc.fd < 0 && getenv("FT_FAKECAM_FAIL") && !strcmp(getenv("FT_FAKECAM_FAIL"), "busy")) {
        fc_setup();
        fc_log("busy");
        pthread_mutex_unlock(&fc.mu);
        ((fc_close_fn)fc_next("close"))(fd);
        errno = EBUSY;
        return -1;
    }
    if (fc.fd >= 0 || fc_setup() != 0) {
        /* one open at a time (a webcam is busy); a bad FT_FAKECAM_* */
        int err = fc.fd >= 0 ? EBUSY : EINVAL;
        fc_log("open failed: %s", fc.fd >= 0 ? "busy" : "bad FT_FAKECAM_* settings or frames");
        pthread_mutex_unlock(&fc.mu);
        ((fc_close_fn)fc_next("close"))(fd);
        errno = err;
        return -1;
    }
    fc.fd = fd;
    fc.nonblock = (flags & O_NONBLOCK) != 0;
    fc_log("open %s%s", getenv("FT_FAKECAM_PATH"), fc.nonblock ? " nonblock" : "");
    pthread_mutex_unlock(&fc.mu);
    return fd;
}

/* The device node is the real file: opened read-only so that any file
 * will do; the descriptor is then the camera's. */
static int fc_open_path(const char *path, int flags, mode_t mode, int at, int dirfd)
{
    int fd;
    if (at) {
        fc_openat_fn real = (fc_openat_fn)fc_next("openat");
        if (!fc_is_device(path))
            return real(dirfd, path, flags, mode);
        fd = real(dirfd, path, O_RDONLY | O_CLOEXEC);
    } else {
        fc_open_fn real = (fc_open_fn)fc_next("open");
        if (!fc_is_device(path))
            return real(path, flags, mode);
        fd = real(path, O_RDONLY | O_CLOEXEC);
    }
    return fc_open_common(fd, flags);
}

static mode_t fc_mode(int flags, va_list ap)
{
    return (flags & (O_CREAT | O_TMPFILE)) ? (mode_t)va_arg(ap, int) : 0;
}

FC_API int open(const char *path, int flags, ...)
{
    va_list ap;
    mode_t mode;
    va_start(ap, flags);
    mode = fc_mode(flags, ap);
    va_end(ap);
    return fc_open_path(path, flags, mode, 0, AT_FDCWD);
}

FC_API int openat(int dirfd, const char *path, int flags, ...)
{
    va_list ap;
    mode_t mode;
    va_start(ap, flags);
    mode = fc_mode(flags, ap);
    va_end(ap);
    return fc_open_path(path, flags, mode, 1, dirfd);
}

/* _FORTIFY_SOURCE's checked forms */
FC_API int __open_2(const char *path, int flags)
{
    return fc_open_path(path, flags, 0, 0, AT_FDCWD);
}

/* the 64-bit offset names: the same calls on a 64-bit system */
FC_API int open64(const char *path, int flags, ...) __attribute__((alias("open")));
FC_API int openat64(int dirfd, const char *path, int flags, ...)
    __attribute__((alias("openat")));
FC_API int __open64_2(const char *path, int flags) __attribute__((alias("__open_2")));

static void fc_unmap_all(void)
{
    fc_munmap_fn real = (fc_munmap_fn)fc_next("munmap");
    int i;
    for (i = 0; i < FC_MAXBUF; i++) {
        if (fc.buf[i].map) {
            real(fc.buf[i].map, fc.buf_bytes);
            fc.buf[i].map = NULL;
        }
    }
}

FC_API int close(int fd)
{
    fc_close_fn real = (fc_close_fn)fc_next("close");
    pthread_mutex_lock(&fc.mu);
    if (fd >= 0 && fd == fc.fd) {
        int mapped = 0, i;
        for (i = 0; i < FC_MAXBUF; i++)
            mapped += fc.buf[i].map != NULL;
        fc_log("close delivered=%ld streaming=%d mapped=%d", fc.delivered, fc.streaming,
               mapped);
        /* as the kernel does: the mappings of a closed device stay valid
         * until munmap; here they are dropped only if never unmapped */
        fc.fd = -1;
        fc.streaming = 0;
    }
    pthread_mutex_unlock(&fc.mu);
    return real(fd);
}

static double fc_now(struct timespec *ts)
{
    clock_gettime(CLOCK_MONOTONIC, ts);
    return (double)ts->tv_sec + ts->tv_nsec * 1e-9;
}

static double fc_t0(void)
{
    return (double)fc.t0.tv_sec + fc.t0.tv_nsec * 1e-9;
}

/* The time frame k's exposure ends. */
static double fc_frame_time(long k)
{
    return fc_t0() + (double)(k + 1) / fc.fps;
}

static int fc_frozen(void)
{
    return fc.stop_after >= 0 && fc.stop_errno == 0 && fc.next_frame >= fc.stop_after;
}

/* Capture every frame of the clock up to now into the queued buffers. */
static void fc_advance(void)
{
    struct timespec ts;
    double now = fc_now(&ts);
    while (!fc_frozen() && fc_frame_time(fc.next_frame) <= now) {
        double t = fc_frame_time(fc.next_frame);
        int i, pick = -1;
        for (i = 0; i < fc.nbuf; i++)
            if (fc.buf[i].state == FC_QUEUED && (pick < 0 || fc.buf[i].order < fc.buf[pick].order))
                pick = i;
        if (pick >= 0) {
            fc_buffer *b = &fc.buf[pick];
            size_t k = fc.nframes ? (size_t)(fc.next_frame % (long)fc.nframes) : 0;
            size_t off = fc.frame_off ? fc.frame_off[k] : k * fc.frame_bytes;
            size_t len = fc.frame_len ? fc.frame_len[k] : fc.frame_bytes;
            if (b->map) {
                if (fc.nframes)
                    memcpy(b->map, fc.frames + off, len);
                else
                    memset(b->map, 128, len);
            }
            b->state = FC_DONE;
            b->seq = (uint32_t)fc.next_frame;
            b->damaged = fc.bad_every > 0 && fc.next_frame % fc.bad_every == fc.bad_every - 1;
            b->bytes = (uint32_t)(b->damaged ? len / 2 : len);
            b->ts.tv_sec = (time_t)t;
            b->ts.tv_usec = (suseconds_t)((t - (double)b->ts.tv_sec) * 1e6);
            b->order = fc.order_next++;
        } else {
            fc_log("drop seq=%ld", fc.next_frame);
        }
        fc.next_frame++;
    }
}

static void fc_fill_buffer(struct v4l2_buffer *vb, int i)
{
    fc_buffer *b = &fc.buf[i];
    memset(vb, 0, sizeof *vb);
    vb->index = (uint32_t)i;
    vb->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    vb->memory = V4L2_MEMORY_MMAP;
    vb->m.offset = (uint32_t)((size_t)i * fc.buf_bytes);
    vb->length = (uint32_t)fc.buf_bytes;
    vb->field = V4L2_FIELD_NONE;
    vb->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
    if (b->map)
        vb->flags |= V4L2_BUF_FLAG_MAPPED;
    if (b->state == FC_QUEUED)
        vb->flags |= V4L2_BUF_FLAG_QUEUED;
    if (b->state == FC_DONE)
        vb->flags |= V4L2_BUF_FLAG_DONE;
    if (b->state == FC_DONE || b->state == FC_USER) {
        if (b->damaged)
            vb->flags |= V4L2_BUF_FLAG_ERROR;
        vb->bytesused = b->bytes;
        vb->sequence = b->seq;
        vb->timestamp = b->ts;
    }
}

static void fc_set_pix(struct v4l2_pix_format *p)
{
    memset(p, 0, sizeof *p);
    p->width = (uint32_t)fc.w;
    p->height = (uint32_t)fc.h;
    p->pixelformat = fc.fourcc;
    p->field = V4L2_FIELD_NONE;
    p->bytesperline = fc.fourcc == V4L2_PIX_FMT_MJPEG ? 0 : (uint32_t)fc.w * 2;
    p->sizeimage = (uint32_t)fc.frame_bytes;
    p->colorspace = V4L2_COLORSPACE_SRGB;
}

/* DQBUF: the oldest filled buffer; waits for the clock (the lock is not
 * held while sleeping). */
static int fc_dqbuf(struct v4l2_buffer *vb)
{
    for (;;) {
        int i, pick = -1, any_queued = 0;
        struct timespec until;
        double t;
        if (!fc.streaming)
            return EINVAL;
        if (fc.stop_after >= 0 && fc.stop_errno && fc.delivered >= fc.stop_after) {
            fc_log("dqbuf error %s", fc.stop_errno == EIO ? "EIO" : "ENODEV");
            return fc.stop_errno;
        }
        fc_advance();
        for (i = 0; i < fc.nbuf; i++) {
            any_queued |= fc.buf[i].state == FC_QUEUED;
            if (fc.buf[i].state == FC_DONE && (pick < 0 || fc.buf[i].order < fc.buf[pick].order))
                pick = i;
        }
        if (pick >= 0) {
            fc.buf[pick].state = FC_USER;
            fc_fill_buffer(vb, pick);
            fc.delivered++;
            fc_log("dqbuf seq=%u index=%d t=%ld.%06ld%s", fc.buf[pick].seq, pick,
                   (long)fc.buf[pick].ts.tv_sec, (long)fc.buf[pick].ts.tv_usec,
                   fc.buf[pick].damaged ? " damaged" : "");
            return 0;
        }
        if (fc.nonblock)
            return EAGAIN;
        if (!any_queued)
            return EINVAL; /* would wait forever: vb2 returns EINVAL too */
        /* wait for the next frame, or for a long time when frozen */
        t = fc_frozen() ? fc_frame_time(fc.next_frame) + 3600.0 : fc_frame_time(fc.next_frame);
        until.tv_sec = (time_t)t;
        until.tv_nsec = (long)((t - (double)until.tv_sec) * 1e9);
        pthread_mutex_unlock(&fc.mu);
        i = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, NULL);
        pthread_mutex_lock(&fc.mu);
        if (i == EINTR) {
            fc_log("dqbuf EINTR");
            return EINTR;
        }
    }
}

static int fc_ioctl(unsigned long req, void *arg)
{
    switch (req) {
    case VIDIOC_QUERYCAP: {
        struct v4l2_capability *c = arg;
        memset(c, 0, sizeof *c);
        snprintf((char *)c->driver, sizeof c->driver, "fakecam");
        snprintf((char *)c->card, sizeof c->card, "facetoon test camera");
        snprintf((char *)c->bus_info, sizeof c->bus_info, "platform:fakecam");
        c->version = 0x050a00;
        c->device_caps = fc.fail_querycap ? V4L2_CAP_VIDEO_OUTPUT
                                          : V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        c->capabilities = c->device_caps | V4L2_CAP_DEVICE_CAPS;
        return 0;
    }
    case VIDIOC_G_INPUT:
        *(int *)arg = 0;
        return 0;
    case VIDIOC_S_INPUT:
        return *(int *)arg == 0 ? 0 : EINVAL;
    case VIDIOC_ENUMINPUT: {
        struct v4l2_input *in = arg;
        uint32_t index = in->index;
        if (index != 0)
            return EINVAL;
        memset(in, 0, sizeof *in);
        snprintf((char *)in->name, sizeof in->name, "Camera 1");
        in->type = V4L2_INPUT_TYPE_CAMERA;
        return 0;
    }
    case VIDIOC_ENUM_FMT: {
        struct v4l2_fmtdesc *d = arg;
        if (d->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || d->index != 0)
            return EINVAL;
        d->flags = fc.fourcc == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0;
        d->pixelformat = fc.fourcc;
        snprintf((char *)d->description, sizeof d->description, "fake camera format");
        return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
        struct v4l2_frmsizeenum *s = arg;
        if (s->index != 0 || s->pixel_format != fc.fourcc)
            return EINVAL;
        s->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        s->discrete.width = (uint32_t)fc.w;
        s->discrete.height = (uint32_t)fc.h;
        return 0;
    }
    case VIDIOC_G_FMT:
    case VIDIOC_S_FMT:
    case VIDIOC_TRY_FMT: {
        struct v4l2_format *f = arg;
        uint32_t asked = f->fmt.pix.pixelformat;
        if (f->type != V4L2_BUF_TYPE_VIDEO_CAPTURE)
            return EINVAL;
        if (req == VIDIOC_S_FMT && fc.nbuf > 0)
            return EBUSY;
        /* the one format and size: a driver answers any request with the
         * nearest it has */
        fc_set_pix(&f->fmt.pix);
        if (req != VIDIOC_G_FMT)
            fc_log("%s %.4s -> %.4s %dx%d", req == VIDIOC_S_FMT ? "s_fmt" : "try_fmt",
                   (const char *)&asked, (const char *)&fc.fourcc, fc.w, fc.h);
        return 0;
    }
    case VIDIOC_G_PARM:
    case VIDIOC_S_PARM: {
        struct v4l2_streamparm *p = arg;
        if (p->type != V4L2_BUF_TYPE_VIDEO_CAPTURE)
            return EINVAL;
        memset(&p->parm, 0, sizeof p->parm);
        p->parm.capture.capability = V4L2_CAP_TIMEPERFRAME;
        p->parm.capture.timeperframe.numerator = 1;
        p->parm.capture.timeperframe.denominator = (uint32_t)fc.fps;
        p->parm.capture.readbuffers = 0;
        return 0;
    }
    case VIDIOC_REQBUFS: {
        struct v4l2_requestbuffers *r = arg;
        uint32_t asked = r->count;
        int i;
        if (r->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || r->memory != V4L2_MEMORY_MMAP)
            return EINVAL;
        if (fc.streaming)
            return EBUSY;
        for (i = 0; i < fc.nbuf; i++)
            if (fc.buf[i].map)
                return EBUSY;
        fc.nbuf = asked > FC_MAXBUF ? FC_MAXBUF : (int)asked;
        for (i = 0; i < FC_MAXBUF; i++)
            fc.buf[i].state = FC_FREE;
        r->count = (uint32_t)fc.nbuf;
        fc_log("reqbufs %u -> %d", asked, fc.nbuf);
        return 0;
    }
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF: {
        struct v4l2_buffer *vb = arg;
        if (vb->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || vb->memory != V4L2_MEMORY_MMAP ||
            vb->index >= (uint32_t)fc.nbuf)
            return EINVAL;
        if (req == VIDIOC_QBUF) {
            fc_buffer *b = &fc.buf[vb->index];
            if (b->state == FC_QUEUED || b->state == FC_DONE)
                return EINVAL;
            b->state = FC_QUEUED;
            b->order = fc.order_next++;
            if (fc.streaming)
                fc_advance();
        }
        fc_fill_buffer(vb, (int)vb->index);
        return 0;
    }
    case VIDIOC_DQBUF: {
        struct v4l2_buffer *vb = arg;
        if (vb->type != V4L2_BUF_TYPE_VIDEO_CAPTURE || vb->memory != V4L2_MEMORY_MMAP)
            return EINVAL;
        return fc_dqbuf(vb);
    }
    case VIDIOC_STREAMON:
        if (*(int *)arg != V4L2_BUF_TYPE_VIDEO_CAPTURE || fc.nbuf == 0)
            return EINVAL;
        if (fc.fail_streamon) {
            fc_log("streamon ENOSPC");
            return ENOSPC;
        }
        if (!fc.streaming) {
            struct timespec ts;
            fc_now(&ts);
            fc.t0 = ts;
            fc.next_frame = 0;
            fc.streaming = 1;
        }
        fc_log("streamon %dx%d %.4s %d fps", fc.w, fc.h, (const char *)&fc.fourcc, fc.fps);
        return 0;
    case VIDIOC_STREAMOFF: {
        int i;
        if (*(int *)arg != V4L2_BUF_TYPE_VIDEO_CAPTURE)
            return EINVAL;
        fc.streaming = 0;
        for (i = 0; i < fc.nbuf; i++)
            fc.buf[i].state = FC_FREE;
        fc_log("streamoff delivered=%ld", fc.delivered);
        return 0;
    }
    default:
        fc_log("ioctl 0x%lx ENOTTY", req);
        return ENOTTY;
    }
}

FC_API int ioctl(int fd, unsigned long req, ...)
{
    va_list ap;
    void *arg;
    int err;
    va_start(ap, req);
    arg = va_arg(ap, void *);
    va_end(ap);
    pthread_mutex_lock(&fc.mu);
    if (fd < 0 || fd != fc.fd) {
        pthread_mutex_unlock(&fc.mu);
        return ((fc_ioctl_fn)fc_next("ioctl"))(fd, req, arg);
    }
    err = arg ? fc_ioctl(req, arg) : EFAULT;
    pthread_mutex_unlock(&fc.mu);
    if (err) {
        errno = err;
        return -1;
    }
    return 0;
}

static void *fc_mmap_common(void *addr, size_t len, int prot, int flags, int fd, off_t off,
                            const char *name)
{
    fc_mmap_fn real = (fc_mmap_fn)fc_next(name);
    void *p;
    size_t i;
    pthread_mutex_lock(&fc.mu);
    if (fd < 0 || fd != fc.fd) {
        pthread_mutex_unlock(&fc.mu);
        return real(addr, len, prot, flags, fd, off);
    }
    i = fc.buf_bytes ? (size_t)off / fc.buf_bytes : 0;
    if (off < 0 || (size_t)off % fc.buf_bytes || i >= (size_t)fc.nbuf || len != fc.buf_bytes ||
        !(flags & MAP_SHARED) || fc.buf[i].map) {
        pthread_mutex_unlock(&fc.mu);
        errno = EINVAL;
        return MAP_FAILED;
    }
    p = real(addr, len, prot, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (p != MAP_FAILED) {
        fc.buf[i].map = p;
        fc_log("mmap %zu", i);
    }
    pthread_mutex_unlock(&fc.mu);
    return p;
}

FC_API void *mmap(void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
    return fc_mmap_common(addr, len, prot, flags, fd, off, "mmap");
}

FC_API void *mmap64(void *addr, size_t len, int prot, int flags, int fd, off_t off)
{
    return fc_mmap_common(addr, len, prot, flags, fd, off, "mmap64");
}

FC_API int munmap(void *addr, size_t len)
{
    int i;
    pthread_mutex_lock(&fc.mu);
    for (i = 0; i < FC_MAXBUF; i++) {
        if (addr && fc.buf[i].map == addr) {
            fc.buf[i].map = NULL;
            fc_log("munmap %d", i);
        }
    }
    pthread_mutex_unlock(&fc.mu);
    return ((fc_munmap_fn)fc_next("munmap"))(addr, len);
}

/* Leave nothing mapped at exit (for the leak checkers). */
__attribute__((destructor)) static void fc_fini(void)
{
    fc_unmap_all();
    free(fc.frames);
    free(fc.frame_off);
    free(fc.frame_len);
    fc.frames = NULL;
    if (fc.log)
        fclose(fc.log);
    fc.log = NULL;
}
