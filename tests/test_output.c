/* Safe output files (facetoon/output.h, ft_write_file_atomic): devices and
 * FIFOs are written, never renamed over; umask and kept modes; symlinks
 * kept, their targets replaced; 255-byte
 * names; the signal-safe removal of temporaries, and ft_output_stop
 * against writing threads; stale temporaries. */
#define _GNU_SOURCE
#include "ft_test.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <sys/syscall.h>
#include <sys/sysmacros.h>
#include <sys/wait.h>

/* rename and renameat2 of this program (the library is linked in
 * statically, so its calls land here): the system's, then, when armed
 * with a path, SIGTERM right after the first one that moved something to
 * or from it (a signal in the middle of a commit). */
static const char *volatile ft__arm;

static void ft__renamed(const char *from, const char *to)
{
    const char *a = ft__arm;
    if (a && (strcmp(from, a) == 0 || strcmp(to, a) == 0)) {
        ft__arm = NULL;
        raise(SIGTERM);
    }
}

int rename(const char *from, const char *to)
{
    int r = (int)syscall(SYS_renameat2, AT_FDCWD, from, AT_FDCWD, to, 0);
    if (r == 0)
        ft__renamed(from, to);
    return r;
}

int renameat2(int fromdir, const char *from, int todir, const char *to,
              unsigned int flags)
{
    int r = (int)syscall(SYS_renameat2, fromdir, from, todir, to, flags);
    if (r == 0)
        ft__renamed(from, to);
    return r;
}

static void test_new_file_honours_umask(void **state)
{
    char p[512];
    struct stat sb;
    mode_t old;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "umask077.bin");
    unlink(p);
    old = umask(077);
    assert_int_equal(ft_write_file_atomic(p, "abc", 3), FT_OK);
    umask(old);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0600);
    unlink(p);
    old = umask(022);
    assert_int_equal(ft_write_file_atomic(p, "abc", 3), FT_OK);
    umask(old);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0644);
    assert_int_equal(ft_test_temps_left(), 0);
}

static void test_replaced_file_keeps_mode(void **state)
{
    char p[512];
    struct stat sb;
    int fd;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "private.bin");
    unlink(p);
    fd = open(p, O_WRONLY | O_CREAT, 0600);
    assert_true(fd >= 0);
    close(fd);
    assert_int_equal(chmod(p, 0600), 0);
    assert_int_equal(ft_write_file_atomic(p, "secret", 6), FT_OK);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0600);
    assert_int_equal(sb.st_size, 6);
    assert_int_equal(chmod(p, 0640), 0);
    assert_int_equal(ft_write_file_atomic(p, "x", 1), FT_OK);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0640);
}

/* A symlink to an existing file or folder: the target is replaced, the
 * link stays a link (the temporary goes next to the target); a dangling
 * link is replaced by the file. */
static void test_symlink_target_replaced(void **state)
{
    char dir[512], target[600], link[512], fdir[600], flink[512], f0[700];
    char buf[16] = "";
    struct stat sb;
    ft_output *o = NULL;
    FILE *fp;
    (void)state;
    ft_test_tmp_path(dir, sizeof dir, "elsewhere");
    mkdir(dir, 0755);
    snprintf(target, sizeof target, "%s/real.txt", dir);
    ft_test_write_text(target, "old");
    assert_int_equal(chmod(target, 0640), 0);
    ft_test_tmp_path(link, sizeof link, "link.txt");
    unlink(link);
    assert_int_equal(symlink(target, link), 0);
    assert_int_equal(ft_write_file_atomic(link, "new", 3), FT_OK);
    assert_int_equal(lstat(link, &sb), 0);
    assert_true(S_ISLNK(sb.st_mode));
    assert_int_equal(stat(target, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0640);
    fp = fopen(target, "r");
    assert_non_null(fp);
    assert_non_null(fgets(buf, sizeof buf, fp));
    fclose(fp);
    assert_string_equal(buf, "new");
    /* a folder of frames behind a link */
    snprintf(fdir, sizeof fdir, "%s/frames", dir);
    mkdir(fdir, 0755);
    ft_test_tmp_path(flink, sizeof flink, "flink");
    unlink(flink);
    assert_int_equal(symlink(fdir, flink), 0);
    assert_int_equal(ft_output_open(flink, FT_OUTPUT_FOLDER, &o), FT_OK);
    snprintf(f0, sizeof f0, "%s/frame_00000.png", ft_output_temp_path(o));
    ft_test_write_text(f0, NULL);
    ft_output_set_frames(o, 1);
    assert_int_equal(ft_output_commit(o), FT_OK);
    assert_int_equal(lstat(flink, &sb), 0);
    assert_true(S_ISLNK(sb.st_mode));
    snprintf(f0, sizeof f0, "%s/frame_00000.png", fdir);
    assert_int_equal(access(f0, F_OK), 0);
    /* dangling: the path becomes the file */
    unlink(link);
    assert_int_equal(symlink("nowhere/x.txt", link), 0);
    assert_int_equal(ft_write_file_atomic(link, "n", 1), FT_OK);
    assert_int_equal(lstat(link, &sb), 0);
    assert_true(S_ISREG(sb.st_mode));
    unlink(link);
    unlink(flink);
    unlink(f0);
    rmdir(fdir);
    unlink(target);
    rmdir(dir);
    assert_int_equal(ft_test_temps_left(), 0);
}

static void test_long_name(void **state)
{
    char name[256], p[1024];
    struct stat sb;
    (void)state;
    /* 255 bytes: the longest name; the temporary must not add to it */
    memset(name, 'n', 251);
    memcpy(name + 251, ".gif", 5);
    assert_int_equal(strlen(name), 255);
    ft_test_tmp_path(p, sizeof p, name);
    assert_int_equal(ft_write_file_atomic(p, "GIF89a", 6), FT_OK);
    assert_int_equal(stat(p, &sb), 0);
    assert_int_equal(sb.st_size, 6);
    unlink(p);
    assert_int_equal(ft_test_temps_left(), 0);
}

static void *fifo_reader(void *arg)
{
    const char *p = arg;
    static char got[64];
    int fd = open(p, O_RDONLY);
    ssize_t n = fd >= 0 ? read(fd, got, sizeof got - 1) : -1;
    got[n > 0 ? n : 0] = 0;
    if (fd >= 0)
        close(fd);
    return got;
}

static void test_fifo_written_not_replaced(void **state)
{
    char p[512];
    struct stat sb;
    pthread_t t;
    void *got;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "pipe.gif");
    unlink(p);
    assert_int_equal(mkfifo(p, 0644), 0);
    assert_int_equal(pthread_create(&t, NULL, fifo_reader, p), 0);
    assert_int_equal(ft_write_file_atomic(p, "through the pipe", 16), FT_OK);
    pthread_join(t, &got);
    assert_string_equal((const char *)got, "through the pipe");
    assert_int_equal(lstat(p, &sb), 0);
    assert_true(S_ISFIFO(sb.st_mode)); /* still the FIFO */
    unlink(p);
    assert_int_equal(ft_test_temps_left(), 0);
}

static void test_device_written_not_replaced(void **state)
{
    char p[512];
    struct stat sb;
    ft_output *o = NULL;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "null.gif");
    unlink(p);
    /* a character device of our own: the null device (needs CAP_MKNOD) */
    if (mknod(p, S_IFCHR | 0666, makedev(1, 3)) != 0) {
        printf("# no mknod (%s): device case checked on /dev/null only\n",
               strerror(errno));
        assert_int_equal(ft_output_open("/dev/null", FT_OUTPUT_FILE, &o),
                         FT_OK);
        assert_true(ft_output_is_direct(o));
        ft_output_abort(o);
        return;
    }
    assert_int_equal(ft_write_file_atomic(p, "GIF89a", 6), FT_OK);
    assert_int_equal(lstat(p, &sb), 0);
    assert_true(S_ISCHR(sb.st_mode));
    assert_int_equal(major(sb.st_rdev), 1);
    assert_int_equal(minor(sb.st_rdev), 3);
    unlink(p);
    /* a block device is refused, with the reason */
    if (mknod(p, S_IFBLK | 0600, makedev(7, 200)) == 0) {
        assert_int_equal(ft_output_open(p, FT_OUTPUT_FILE, &o), FT_ERR_IO);
        assert_null(o);
        assert_non_null(strstr(ft_last_error(), "not a regular file"));
        assert_int_equal(lstat(p, &sb), 0);
        assert_true(S_ISBLK(sb.st_mode));
        unlink(p);
    }
    assert_int_equal(ft_test_temps_left(), 0);
}

/* A write that fails says which file and why (a full disk: the full
 * device, or mknod's copy of it), not only "cannot read or write file". */
static void test_write_failure_names_cause(void **state)
{
    char p[512];
    const char *path = "/dev/full";
    (void)state;
    ft_test_tmp_path(p, sizeof p, "full.png");
    unlink(p);
    if (mknod(p, S_IFCHR | 0666, makedev(1, 7)) == 0)
        path = p;
    if (access(path, W_OK) != 0) {
        printf("# no full device (%s): skipped\n", strerror(errno));
        skip();
    }
    assert_int_equal(ft_write_file_atomic(path, "\x89PNG", 4), FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "cannot write"));
    assert_non_null(strstr(ft_last_error(), path));
    assert_non_null(strstr(ft_last_error(), strerror(ENOSPC)));
    if (path == p)
        unlink(p);
    assert_int_equal(ft_test_temps_left(), 0);
}

static void test_folder_refused_for_file(void **state)
{
    char p[512];
    ft_output *o = NULL;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "adir");
    mkdir(p, 0755);
    assert_int_equal(ft_output_open(p, FT_OUTPUT_FILE, &o),
                     FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "is a folder"));
    rmdir(p);
}

/* What a signal handler does: the registered temporaries disappear. */
static void test_remove_temps(void **state)
{
    char p[512], q[512];
    ft_output *o = NULL, *f = NULL;
    const char *tmp, *dtmp;
    char frame[600];
    int fd;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "inflight.gif");
    ft_test_tmp_path(q, sizeof q, "inflight_frames");
    unlink(p);
    assert_int_equal(ft_output_open(p, FT_OUTPUT_FILE, &o), FT_OK);
    assert_int_equal(ft_output_write(o, "partial", 7), FT_OK);
    tmp = ft_output_temp_path(o);
    assert_non_null(tmp);
    assert_int_equal(access(tmp, F_OK), 0);
    /* short name: ".facetoon-<pid>-xxxxxx", not the output's name + 16 */
    assert_true(strlen(strrchr(tmp, '/') + 1) <= 30);
    assert_int_equal(ft_output_open(q, FT_OUTPUT_FOLDER, &f), FT_OK);
    dtmp = ft_output_temp_path(f);
    snprintf(frame, sizeof frame, "%s/frame_00000.png", dtmp);
    ft_output_set_frames(f, 1);
    fd = open(frame, O_WRONLY | O_CREAT, 0644);
    assert_true(fd >= 0);
    close(fd);
    assert_int_equal(ft_test_temps_left(), 2);
    ft_output_remove_temps();
    assert_int_equal(ft_test_temps_left(), 0);
    assert_int_not_equal(access(p, F_OK), 0); /* nothing under the name */
    ft_output_abort(o);
    ft_output_abort(f);
    assert_int_equal(ft_test_temps_left(), 0);
}

static void test_commit_unregisters(void **state)
{
    char p[512];
    ft_output *o = NULL;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "committed.bin");
    assert_int_equal(ft_output_open(p, FT_OUTPUT_FILE, &o), FT_OK);
    assert_int_equal(ft_output_write(o, "done", 4), FT_OK);
    assert_int_equal(ft_output_commit(o), FT_OK);
    ft_output_remove_temps(); /* must not touch the committed file */
    assert_int_equal(access(p, F_OK), 0);
    unlink(p);
}

static void test_stale_temps(void **state)
{
    char dead[512], live[512], other[512], out[512], frames[600];
    pid_t child;
    int fd, status;
    (void)state;
    /* a pid that certainly is gone: a child that exited and was reaped */
    child = fork();
    if (child == 0)
        _exit(0);
    assert_true(child > 0);
    waitpid(child, &status, 0);
    snprintf(dead, sizeof dead, "%s/.facetoon-%ld-abc123", ft_test_tmpdir(),
             (long)child);
    snprintf(live, sizeof live, "%s/.facetoon-%ld-abc123", ft_test_tmpdir(),
             (long)getppid());
    snprintf(other, sizeof other, "%s/.facetoon-%ld-abc123x", ft_test_tmpdir(),
             (long)child);
    fd = open(dead, O_WRONLY | O_CREAT, 0644);
    close(fd);
    fd = open(live, O_WRONLY | O_CREAT, 0644);
    close(fd);
    fd = open(other, O_WRONLY | O_CREAT, 0644);
    close(fd);
    snprintf(frames, sizeof frames, "%s/.facetoon-%ld-dir456", ft_test_tmpdir(),
             (long)child);
    assert_int_equal(mkdir(frames, 0755), 0);
    strcat(frames, "/frame_00003.png");
    fd = open(frames, O_WRONLY | O_CREAT, 0644);
    close(fd);
    ft_test_tmp_path(out, sizeof out, "next.gif");
    assert_int_equal(ft_output_remove_stale(out), 2);
    assert_int_not_equal(access(dead, F_OK), 0);
    assert_int_equal(access(live, F_OK), 0);  /* its process runs */
    assert_int_equal(access(other, F_OK), 0); /* not our naming */
    unlink(live);
    unlink(other);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* "frame_NNNNN.png" of dir holding text. */
static void put_frame(const char *dir, int i, const char *text)
{
    char f[700];
    snprintf(f, sizeof f, "%s/frame_%05d.png", dir, i);
    ft_test_write_text(f, text);
}

/* The text of dir's frame i ("" when there is none). */
static void read_frame(const char *dir, int i, char *buf, size_t cap)
{
    char f[700];
    FILE *fp;
    snprintf(f, sizeof f, "%s/frame_%05d.png", dir, i);
    buf[0] = 0;
    fp = fopen(f, "r");
    if (!fp)
        return;
    if (!fgets(buf, (int)cap, fp))
        buf[0] = 0;
    fclose(fp);
}

/* The frame folder being replaced was deleted while the frames were
 * written: the new one takes its place (it was refused: "cannot replace
 * folder: No such file or directory", the frames thrown away). */
static void test_folder_commit_dest_deleted(void **state)
{
    char p[512], buf[16];
    ft_output *o = NULL;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "gone_frames");
    ft_test_rm_tree(p, 0);
    assert_int_equal(mkdir(p, 0755), 0);
    put_frame(p, 0, "old");
    assert_int_equal(ft_output_open(p, FT_OUTPUT_FOLDER, &o), FT_OK);
    put_frame(ft_output_temp_path(o), 0, "new");
    ft_output_set_frames(o, 1);
    ft_test_rm_tree(p, 0);
    assert_int_equal(ft_output_commit(o), FT_OK);
    read_frame(p, 0, buf, sizeof buf);
    assert_string_equal(buf, "new");
    ft_test_rm_tree(p, 0);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* ... or replaced by a file: refused, the file kept under its name (it
 * was moved aside under a temporary name and left there, and the new
 * folder took the file's mode, 0644: not even listable). */
static void test_folder_commit_dest_became_file(void **state)
{
    char p[512], buf[16] = "";
    ft_output *o = NULL;
    FILE *fp;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "file_frames");
    ft_test_rm_tree(p, 0);
    unlink(p);
    assert_int_equal(mkdir(p, 0755), 0);
    assert_int_equal(ft_output_open(p, FT_OUTPUT_FOLDER, &o), FT_OK);
    put_frame(ft_output_temp_path(o), 0, "new");
    ft_output_set_frames(o, 1);
    assert_int_equal(rmdir(p), 0);
    ft_test_write_text(p, "mine");
    assert_int_equal(ft_output_commit(o), FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "not a folder"));
    fp = fopen(p, "r");
    assert_non_null(fp);
    assert_non_null(fgets(buf, sizeof buf, fp));
    fclose(fp);
    assert_string_equal(buf, "mine");
    unlink(p);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* Frames written into the temporary folder and removed before the commit
 * (the folder around it removed part way, as `rm -rf` does while the
 * frames come): refused, not renamed in as a set with holes (exit 0, the
 * frames that came after the removal alone). */
static void test_folder_commit_frames_removed(void **state)
{
    char p[512], f[700];
    ft_output *o = NULL;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "holed_frames");
    ft_test_rm_tree(p, 0);
    assert_int_equal(ft_output_open(p, FT_OUTPUT_FOLDER, &o), FT_OK);
    put_frame(ft_output_temp_path(o), 0, "a");
    put_frame(ft_output_temp_path(o), 1, "b");
    put_frame(ft_output_temp_path(o), 2, "c");
    ft_output_set_frames(o, 3);
    snprintf(f, sizeof f, "%s/frame_00000.png", ft_output_temp_path(o));
    assert_int_equal(unlink(f), 0);
    assert_int_equal(ft_output_commit(o), FT_ERR_IO);
    assert_non_null(strstr(ft_last_error(), "1 of its 3 frames were removed"));
    assert_int_not_equal(access(p, F_OK), 0);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* Frame 100000 on has six digits: still a frame file, removed with the
 * others (it kept the temporary folder from being removed). */
static void test_folder_six_digit_frames(void **state)
{
    char p[512];
    ft_output *o = NULL;
    (void)state;
    ft_test_tmp_path(p, sizeof p, "long_frames");
    ft_test_rm_tree(p, 0);
    assert_int_equal(ft_output_open(p, FT_OUTPUT_FOLDER, &o), FT_OK);
    put_frame(ft_output_temp_path(o), 0, "a");
    put_frame(ft_output_temp_path(o), 100000, "b");
    ft_output_abort(o);
    assert_int_equal(ft_test_temps_left(), 0);
}

static void on_term(int sig)
{
    (void)sig;
    ft_output_remove_temps(); /* what the tool's handler does */
    _exit(7);
}

/* A signal while a frame folder replaces an earlier one: the name holds
 * the old frames or the new ones, never nothing, and no temporary is left
 * (the old set was moved aside under a temporary name, then the new one
 * renamed in: a signal between the two removed the new frames and left
 * the old ones hidden, removed by the next run as stale). */
static void test_folder_commit_signal(void **state)
{
    char p[512], a[512], b[512], f0[16], f1[16];
    pid_t pid;
    int status;
    (void)state;
    /* the exchange this needs: skipped where the file system has none */
    ft_test_tmp_path(a, sizeof a, "xchg_a");
    ft_test_tmp_path(b, sizeof b, "xchg_b");
    rmdir(a);
    rmdir(b);
    assert_int_equal(mkdir(a, 0755), 0);
    assert_int_equal(mkdir(b, 0755), 0);
    status = (int)syscall(SYS_renameat2, AT_FDCWD, a, AT_FDCWD, b, 2 /* RENAME_EXCHANGE */);
    rmdir(a);
    rmdir(b);
    if (status != 0) {
        printf("# no RENAME_EXCHANGE in %s (%s): skipped\n", ft_test_tmpdir(),
               strerror(errno));
        skip();
    }
    ft_test_tmp_path(p, sizeof p, "signalled_frames");
    ft_test_rm_tree(p, 0);
    assert_int_equal(mkdir(p, 0755), 0);
    put_frame(p, 0, "old");
    put_frame(p, 1, "old");
    put_frame(p, 2, "old");
    fflush(stdout);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        ft_output *o = NULL;
        signal(SIGTERM, on_term);
        if (ft_output_open(p, FT_OUTPUT_FOLDER, &o) != FT_OK)
            _exit(3);
        put_frame(ft_output_temp_path(o), 0, "new");
        ft_output_set_frames(o, 1);
        ft__arm = p;
        if (ft_output_commit(o) != FT_OK)
            _exit(5);
        _exit(4); /* the signal did not come */
    }
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 7);
    read_frame(p, 0, f0, sizeof f0);
    read_frame(p, 1, f1, sizeof f1);
    /* the new set whole, or the old one whole */
    if (strcmp(f0, "new") == 0)
        assert_string_equal(f1, "");
    else {
        assert_string_equal(f0, "old");
        assert_string_equal(f1, "old");
    }
    ft_test_rm_tree(p, 0);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* Writers for test_stop_with_writers: a PNG frame folder written forever
 * (frames made in the temporary folder), and small files replaced over
 * and over (temporaries made and renamed into place). */
static void *stop_frames(void *arg)
{
    ft_anim_writer *w = NULL;
    ft_anim_opts ao;
    ft_image *im = NULL;
    int t = 0;
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_PNG_FRAMES;
    ao.threads = 2;
    if (ft_anim_writer_create(8, 8, &ao, &w) != FT_OK || ft_image_create(8, 8, 3, &im) != FT_OK ||
        ft_anim_writer_start(w, arg) != FT_OK)
        _exit(20);
    memset(im->data, 90, (size_t)im->stride * 8);
    for (;; t += 40)
        if (ft_anim_writer_add(w, im, t) != FT_OK)
            _exit(21); /* a writer never fails because of the stop */
    return NULL;
}

static void *stop_files(void *arg)
{
    for (;;)
        if (ft_write_file_atomic(arg, "data\n", 5) != FT_OK)
            _exit(22);
    return NULL;
}

/* 1 when a frame file is in a temporary folder in the test folder. */
static int stop_frame_made(void)
{
    DIR *d = opendir(ft_test_tmpdir());
    struct dirent *e;
    int found = 0;
    while (d && !found && (e = readdir(d)) != NULL) {
        char f[1024];
        if (strncmp(e->d_name, ".facetoon-", 10) != 0)
            continue;
        snprintf(f, sizeof f, "%s/%s/frame_00003.png", ft_test_tmpdir(), e->d_name);
        found = access(f, F_OK) == 0;
    }
    if (d)
        closedir(d);
    return found;
}

/* ft_output_stop while other threads make temporaries, frame files in
 * them and rename files into place: when it returns no temporary is left,
 * none comes after (the writers wait, never fail), and the replaced file
 * is whole. (ft_output_remove_temps in a handler left the frames made
 * while it ran, and their folders.) */
static void test_stop_with_writers(void **state)
{
    char frames[512], file[512];
    pid_t pid;
    int status, left;
    (void)state;
    ft_test_tmp_path(frames, sizeof frames, "stop_frames");
    ft_test_tmp_path(file, sizeof file, "stop_file.txt");
    ft_test_rm_tree(frames, 0);
    unlink(file);
    fflush(stdout);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        struct timespec ms = {0, 1000 * 1000};
        pthread_t a, b, c;
        int i;
        if (pthread_create(&a, NULL, stop_frames, frames) != 0 ||
            pthread_create(&b, NULL, stop_frames, frames) != 0 ||
            pthread_create(&c, NULL, stop_files, file) != 0)
            _exit(10);
        for (i = 0; i < 20000 && !stop_frame_made(); i++)
            nanosleep(&ms, NULL);
        if (!stop_frame_made())
            _exit(11);
        ft_output_stop();
        if (ft_test_temps_left() != 0)
            _exit(12);
        for (i = 0; i < 100; i++) /* and none comes later */
            nanosleep(&ms, NULL);
        ft_output_stop(); /* again on this thread: nothing */
        _exit(ft_test_temps_left() != 0 ? 13 : 0);
    }
    assert_int_equal(waitpid(pid, &status, 0), pid);
    left = ft_test_temps_left();
    ft_output_remove_stale(frames); /* a failed run's, not the next test's */
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    assert_int_equal(left, 0);
    {
        struct stat sb;
        if (stat(file, &sb) == 0) /* the file made before the stop, whole */
            assert_int_equal((int)sb.st_size, 5);
    }
    assert_int_equal(access(frames, F_OK), -1);
    unlink(file);
}

/* Outputs opened from several threads at once (batch workers, the
 * server's connection threads): every temporary gets its own name and
 * every output lands whole. The temporaries' names come from one shared
 * state, which a ThreadSanitizer build sees raced on when it is not
 * atomic. */
#define FT__PAR_WRITERS 4
#define FT__PAR_FILES 25

static void *parallel_writer(void *arg)
{
    long k = (long)(intptr_t)arg, bad = 0;
    int i;
    for (i = 0; i < FT__PAR_FILES; i++) {
        char p[512], name[64];
        ft_output *o = NULL;
        snprintf(name, sizeof name, "par_%ld_%d.bin", k, i);
        ft_test_tmp_path(p, sizeof p, name);
        if (ft_output_open(p, FT_OUTPUT_FILE, &o) != FT_OK) {
            bad++;
            continue;
        }
        if (ft_output_write(o, name, strlen(name)) != FT_OK) {
            ft_output_abort(o);
            bad++;
            continue;
        }
        if (ft_output_commit(o) != FT_OK)
            bad++;
    }
    return (void *)(intptr_t)bad;
}

static void test_parallel_opens(void **state)
{
    pthread_t t[FT__PAR_WRITERS];
    long k;
    int i;
    (void)state;
    for (k = 0; k < FT__PAR_WRITERS; k++)
        assert_int_equal(pthread_create(&t[k], NULL, parallel_writer, (void *)(intptr_t)k), 0);
    for (k = 0; k < FT__PAR_WRITERS; k++) {
        void *bad;
        pthread_join(t[k], &bad);
        assert_int_equal((intptr_t)bad, 0);
    }
    for (k = 0; k < FT__PAR_WRITERS; k++)
        for (i = 0; i < FT__PAR_FILES; i++) {
            char p[512], name[64], got[64] = "";
            FILE *f;
            size_t n;
            snprintf(name, sizeof name, "par_%ld_%d.bin", k, i);
            ft_test_tmp_path(p, sizeof p, name);
            f = fopen(p, "rb");
            assert_non_null(f);
            n = fread(got, 1, sizeof got - 1, f);
            fclose(f);
            got[n] = 0;
            assert_string_equal(got, name);
            unlink(p);
        }
    assert_int_equal(ft_test_temps_left(), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_new_file_honours_umask),
        cmocka_unit_test(test_replaced_file_keeps_mode),
        cmocka_unit_test(test_symlink_target_replaced),
        cmocka_unit_test(test_long_name),
        cmocka_unit_test(test_fifo_written_not_replaced),
        cmocka_unit_test(test_device_written_not_replaced),
        cmocka_unit_test(test_write_failure_names_cause),
        cmocka_unit_test(test_folder_refused_for_file),
        cmocka_unit_test(test_remove_temps),
        cmocka_unit_test(test_commit_unregisters),
        cmocka_unit_test(test_stale_temps),
        cmocka_unit_test(test_folder_commit_dest_deleted),
        cmocka_unit_test(test_folder_commit_dest_became_file),
        cmocka_unit_test(test_folder_commit_signal),
        cmocka_unit_test(test_folder_commit_frames_removed),
        cmocka_unit_test(test_folder_six_digit_frames),
        cmocka_unit_test(test_stop_with_writers),
        cmocka_unit_test(test_parallel_opens),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
