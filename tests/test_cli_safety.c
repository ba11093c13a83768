/* Output safety through the tool: an output that is an input is refused
 * (device + inode, exit 2); a device node and a FIFO are written, not
 * replaced; SIGINT / SIGTERM / SIGHUP mid-write leave no temporary and
 * nothing under the final name, nor a progress bar without its newline on
 * a terminal; the umask is honoured; a 255-byte name works. */
#define _GNU_SOURCE
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/sysmacros.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <termios.h>
#include <time.h>

#include "ft_test_cli.h"

#define ASTRONAUT FT_DATA_DIR "/astronaut.png"

static char g_photo[600];
static rlim_t g_as_limit; /* the child's RLIMIT_AS when non-zero */
static int g_lim_res = -1; /* another limit of the child (RLIMIT_*), or -1 */
static struct rlimit g_lim;

/* Run the tool (no shell); returns the wait status. umask_ >= 0 sets the
 * child's umask; stderr goes to errbuf. */
static int run(const char *const *args, int umask_, char *errbuf, size_t cap)
{
    char ef[600];
    const char *argv[40];
    int n = 0, status = 0;
    pid_t pid;
    ft_test_tmp_path(ef, sizeof ef, "stderr.txt");
    argv[n++] = FT_CLI;
    while (*args)
        argv[n++] = *args++;
    argv[n] = NULL;
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int fd = open(ef, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 2);
        if (umask_ >= 0)
            umask((mode_t)umask_);
        if (g_as_limit) {
            struct rlimit rl = {g_as_limit, g_as_limit};
            setrlimit(RLIMIT_AS, &rl);
            alarm(60); /* a hang is a failure (SIGALRM), not a stuck suite */
        }
        if (g_lim_res >= 0) {
            setrlimit(g_lim_res, &g_lim);
            alarm(60);
        }
        execv(FT_CLI, (char *const *)argv);
        _exit(127);
    }
    waitpid(pid, &status, 0);
    if (errbuf) {
        FILE *f = fopen(ef, "rb");
        size_t k = f ? fread(errbuf, 1, cap - 1, f) : 0;
        errbuf[k] = 0;
        if (f)
            fclose(f);
    }
    return status;
}

static long fsize(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0 ? (long)sb.st_size : -1;
}

/* the sample photo written as a PNG at path (whatever its name says) */
static void photo_as_png(const char *path)
{
    ft_image *im = NULL;
    assert_int_equal(ft_image_load(g_photo, NULL, &im), FT_OK);
    assert_int_equal(ft_image_save_png(im, path), FT_OK);
    ft_image_destroy(im);
}

static void test_output_is_input(void **state)
{
    char in[600], lnk[600], pts[600], err[4096];
    struct stat before, after;
    int st;
    (void)state;
    ft_test_tmp_path(in, sizeof in, "same.png");
    photo_as_png(in);
    assert_int_equal(stat(in, &before), 0);
    {
        const char *a[] = {"render", in, "-o", in, NULL};
        st = run(a, -1, err, sizeof err);
    }
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 2);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_non_null(strstr(err, "is the input"));
    /* another name for the same inode */
    ft_test_tmp_path(lnk, sizeof lnk, "same-link.png");
    unlink(lnk);
    assert_int_equal(link(in, lnk), 0);
    {
        const char *a[] = {"animate", in, "-o", lnk, "--format", "gif", "-q", NULL};
        st = run(a, -1, err, sizeof err);
    }
    assert_int_equal(WEXITSTATUS(st), 2);
    assert_int_equal(stat(in, &after), 0);
    assert_int_equal(after.st_size, before.st_size);
    assert_int_equal(after.st_mtime, before.st_mtime);
    /* the landmarks file as the output */
    ft_test_tmp_path(pts, sizeof pts, "p.pts");
    {
        FILE *f = fopen(pts, "w");
        int i;
        fprintf(f, "version: 1\nn_points: 68\n{\n");
        for (i = 0; i < 68; i++)
            fprintf(f, "%d %d\n", 200 + (i % 17) * 6, 150 + (i / 17) * 25);
        fprintf(f, "}\n");
        fclose(f);
    }
    {
        long sz = fsize(pts);
        const char *a[] = {"animate", in, "--points", pts, "-o", pts, "--format",
                           "gif", "-q", NULL};
        st = run(a, -1, err, sizeof err);
        assert_int_equal(WEXITSTATUS(st), 2);
        assert_int_equal(fsize(pts), sz);
    }
    unlink(lnk);
}

/* Every other command that reads one file and writes another refuses to
 * write over its input, and a command with two outputs refuses one file
 * for both: exit 2, one line, the file untouched. The refusal comes before
 * any input is read, so the voice and the video here are stand-ins. */
static void test_other_outputs_are_not_inputs(void **state)
{
    char ph[600], wav[600], vid[600], pts[600], r[600], err[4096];
    static const struct {
        const char *args[14];
        const char *victim;   /* "@PH", "@WAV", "@VID", "@PTS" or "@R" */
        const char *says;
    } rows[] = {
        {{"animate", "@PH", "--audio", "@WAV", "-o", "@WAV", "--format", "mp4", NULL}, "@WAV",
         "is the input"},
        {{"animate", "@PH", "--audio", "@WAV", "-o", "@PH", "--format", "mp4", NULL}, "@PH",
         "is the input"},
        {{"drive", "@PH", "--video", "@VID", "-o", "@VID", NULL}, "@VID", "is the input"},
        {{"drive", "@PH", "--video", "@VID", "-o", "@PH", "--format", "gif", NULL}, "@PH",
         "is the input"},
        {{"caricature", "@PH", "-o", "@PH", NULL}, "@PH", "is the input"},
        {{"caricature", "@PH", "-o", "@R", "--points", "@PTS", "--points-out", "@PTS", NULL},
         "@PTS", "is the input"},
        {{"landmarks", "@PH", "--draw", "@PH", NULL}, "@PH", "is the input"},
        {{"landmarks", "@PH", "--from", "@PTS", "-o", "@PTS", NULL}, "@PTS", "is the input"},
        {{"render", "@PH", "-o", "@R", "--points", "@PTS", "--points-out", "@PTS", NULL},
         "@PTS", "is the input"},
        {{"render", "@PH", "-o", "@R", "--points-out", "@R", NULL}, "@R", ".pts file"},
    };
    size_t i;
    int st;
    (void)state;
    ft_test_tmp_path(ph, sizeof ph, "in-photo.png");
    ft_test_tmp_path(wav, sizeof wav, "in-voice.wav");
    ft_test_tmp_path(vid, sizeof vid, "in-driver.mp4");
    ft_test_tmp_path(pts, sizeof pts, "in-points.pts");
    ft_test_tmp_path(r, sizeof r, "in-render.png");
    {
        ft_image *im = NULL;
        assert_int_equal(ft_image_load(g_photo, NULL, &im), FT_OK);
        assert_int_equal(ft_image_save_png(im, ph), FT_OK);
        assert_int_equal(ft_image_save_png(im, r), FT_OK);
        ft_image_destroy(im);
    }
    ft_test_write_text(wav, "RIFF stand-in for a voice");
    ft_test_write_text(vid, "stand-in for a driver video");
    ft_test_write_text(pts, "version: 1\nn_points: 68\n{\n}\n");
    for (i = 0; i < sizeof rows / sizeof rows[0]; i++) {
        const char *a[14], *victim;
        struct stat before, after;
        int k;
        for (k = 0; rows[i].args[k]; k++) {
            const char *x = rows[i].args[k];
            a[k] = strcmp(x, "@PH") == 0    ? ph
                   : strcmp(x, "@WAV") == 0 ? wav
                   : strcmp(x, "@VID") == 0 ? vid
                   : strcmp(x, "@PTS") == 0 ? pts
                   : strcmp(x, "@R") == 0   ? r
                                            : x;
        }
        a[k] = NULL;
        victim = strcmp(rows[i].victim, "@PH") == 0    ? ph
                 : strcmp(rows[i].victim, "@WAV") == 0 ? wav
                 : strcmp(rows[i].victim, "@VID") == 0 ? vid
                 : strcmp(rows[i].victim, "@PTS") == 0 ? pts
                                                       : r;
        assert_int_equal(stat(victim, &before), 0);
        st = run(a, -1, err, sizeof err);
        printf("  facetoon %s ... -> %d: %s", rows[i].args[0],
               WIFEXITED(st) ? WEXITSTATUS(st) : -1, err);
        assert_true(WIFEXITED(st));
        assert_int_equal(WEXITSTATUS(st), 2);
        assert_int_equal(ft_test_count_lines(err), 1);
        assert_non_null(strstr(err, rows[i].says));
        assert_int_equal(stat(victim, &after), 0);
        assert_int_equal(after.st_size, before.st_size);
        assert_int_equal(after.st_ino, before.st_ino);
        assert_int_equal(after.st_mtime, before.st_mtime);
    }
    /* a photo inside the frame folder that would be written */
    {
        char dir[600], inside[700], slash[700];
        struct stat before, after;
        ft_test_tmp_path(dir, sizeof dir, "frames-in");
        mkdir(dir, 0755);
        snprintf(inside, sizeof inside, "%s/frame_00000.png", dir);
        snprintf(slash, sizeof slash, "%s/", dir);
        photo_as_png(inside);
        assert_int_equal(stat(inside, &before), 0);
        {
            const char *a[] = {"animate", inside, "-o", slash, "--duration", "0.2", "-q", NULL};
            st = run(a, -1, err, sizeof err);
        }
        assert_int_equal(WEXITSTATUS(st), 2);
        assert_non_null(strstr(err, "in the output folder"));
        assert_int_equal(stat(inside, &after), 0);
        assert_int_equal(after.st_mtime, before.st_mtime);
        assert_int_equal(after.st_size, before.st_size);
    }
    /* a batch whose output name is another of its photos (a PNG named
     * .gif): that name is skipped */
    {
        char dir[600], a_png[700], a_gif[700], next[700];
        struct stat before, after;
        ft_test_tmp_path(dir, sizeof dir, "batch-out");
        mkdir(dir, 0755);
        snprintf(a_gif, sizeof a_gif, "%s/in-photo.gif", dir);
        snprintf(next, sizeof next, "%s/in-photo-2.gif", dir);
        snprintf(a_png, sizeof a_png, "%s/", dir);
        photo_as_png(a_gif);   /* a PNG named .gif */
        assert_int_equal(stat(a_gif, &before), 0);
        {
            const char *a[] = {"animate", ph, a_gif, "-o", a_png, "--duration", "0.2",
                               "--size", "128", "-q", NULL};
            st = run(a, -1, err, sizeof err);
        }
        assert_int_equal(WEXITSTATUS(st), 0);
        assert_int_equal(stat(a_gif, &after), 0);
        assert_int_equal(after.st_mtime, before.st_mtime);
        assert_int_equal(after.st_ino, before.st_ino);
        assert_true(fsize(next) > 0);
    }
    /* two outputs on one file that does not exist yet */
    {
        char both[600];
        const char *a[] = {"landmarks", ph, "-o", NULL, "--draw", NULL, NULL};
        ft_test_tmp_path(both, sizeof both, "both.pts");
        unlink(both);
        a[3] = a[5] = both;
        st = run(a, -1, err, sizeof err);
        assert_int_equal(WEXITSTATUS(st), 2);
        assert_non_null(strstr(err, "two outputs"));
        assert_int_equal(fsize(both), -1);
    }
}

/* Started with stdout closed, `-o -` fails (EBADF) for every format: the
 * scratch file an MP4 is assembled in must not become fd 1, where the
 * final copy to "stdout" went into the scratch file itself (exit 0, the
 * clip lost). */
static void test_closed_stdout(void **state)
{
    static const char *const fmts[] = {"mp4", "webm", "gif", "webp"};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof fmts / sizeof fmts[0]; i++) {
        int status = 0;
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            int null = open("/dev/null", O_WRONLY);
            dup2(null, 2);
            close(1);
            execl(FT_CLI, FT_CLI, "animate", g_photo, "-o", "-", "--format", fmts[i],
                  "--duration", "0.2", "--size", "128", "-q", (char *)NULL);
            _exit(127);
        }
        waitpid(pid, &status, 0);
        printf("  -o - --format %s, stdout closed: exit %d\n", fmts[i],
               WIFEXITED(status) ? WEXITSTATUS(status) : -1);
        assert_true(WIFEXITED(status));
        assert_int_equal(WEXITSTATUS(status), 1);
    }
    assert_int_equal(ft_test_temps_left(), 0);
}

/* `-o -` into a full stdout: one line that names standard output (it
 * said "cannot write -"), for every format. */
static void test_full_stdout(void **state)
{
    static const char *const fmts[] = {"mp4", "webm", "gif", "webp"};
    size_t i;
    (void)state;
    if (access("/dev/full", W_OK) != 0) {
        printf("# no /dev/full (%s): skipped\n", strerror(errno));
        skip();
    }
    for (i = 0; i < sizeof fmts / sizeof fmts[0]; i++) {
        char args[1024], out[64], err[4096];
        snprintf(args, sizeof args,
                 "animate '%s' -o - --format %s --duration 0.2 --size 128 -q >/dev/full",
                 g_photo, fmts[i]);
        assert_int_equal(ft_test_run_cli(args, out, sizeof out, err, sizeof err), 1);
        printf("  -o - --format %s, stdout full: %s", fmts[i], err);
        assert_string_equal(err, "facetoon: cannot write standard output: "
                                 "No space left on device\n");
    }
    assert_int_equal(ft_test_temps_left(), 0);
}

static void *drain(void *arg)
{
    static long total;
    char buf[65536];
    int fd = open((const char *)arg, O_RDONLY);
    ssize_t n;
    total = 0;
    if (fd < 0)
        return NULL;
    while ((n = read(fd, buf, sizeof buf)) > 0) {
        if (total == 0 && n >= 6 && memcmp(buf, "GIF89a", 6) != 0)
            total = -1000000000L;
        total += n;
    }
    close(fd);
    return &total;
}

static void test_device_and_fifo(void **state)
{
    char node[600], fifo[600], err[4096];
    struct stat sb;
    pthread_t t;
    void *got;
    int st;
    (void)state;
    ft_test_tmp_path(node, sizeof node, "nulldev");
    unlink(node);
    if (mknod(node, S_IFCHR | 0666, makedev(1, 3)) == 0) {
        const char *a[] = {"animate", g_photo, "-o", node, "--format", "gif",
                           "--duration", "0.5", "--size", "128", "-q", NULL};
        st = run(a, -1, err, sizeof err);
        assert_int_equal(WEXITSTATUS(st), 0);
        assert_int_equal(lstat(node, &sb), 0);
        assert_true(S_ISCHR(sb.st_mode)); /* still the device */
        unlink(node);
    } else {
        printf("# no mknod here (%s): the device row is skipped\n",
               strerror(errno));
    }
    ft_test_tmp_path(fifo, sizeof fifo, "pipe.gif");
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0644), 0);
    assert_int_equal(pthread_create(&t, NULL, drain, fifo), 0);
    {
        const char *a[] = {"animate", g_photo, "-o", fifo, "--duration", "0.5",
                           "--size", "128", "-q", NULL};
        st = run(a, -1, err, sizeof err);
    }
    pthread_join(t, &got);
    assert_int_equal(WEXITSTATUS(st), 0);
    assert_non_null(got);
    assert_true(*(long *)got > 1000); /* a GIF came through the pipe */
    assert_int_equal(lstat(fifo, &sb), 0);
    assert_true(S_ISFIFO(sb.st_mode));
    unlink(fifo);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* The child's stderr in spawn when >= 0 (a terminal), instead of the file. */
static int g_err_fd = -1;

/* Start the tool on argv (argv[0] = FT_CLI), its stderr into
 * "<tmpdir>/sig-stderr.txt" (or g_err_fd), and return its pid; a child
 * still running after 120 s ends by SIGALRM (a hang is a failure, not a
 * stuck suite). */
static pid_t spawn(const char *const *argv)
{
    char ef[600];
    pid_t pid;
    ft_test_tmp_path(ef, sizeof ef, "sig-stderr.txt");
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int fd = g_err_fd >= 0 ? g_err_fd : open(ef, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 2);
        alarm(120);
        execv(FT_CLI, (char *const *)argv);
        _exit(127);
    }
    return pid;
}

/* Start a long animation, wait until its temporary exists, send sig. */
static void interrupted(const char *fmt, const char *name, int sig)
{
    char out[600];
    const char *argv[] = {FT_CLI, "animate", g_photo, "-o", out, "--format", fmt,
                          "--duration", "600", "--size", "96", "-q", NULL};
    struct timespec ts = {0, 20 * 1000 * 1000};
    pid_t pid;
    int status = 0, i;
    ft_test_tmp_path(out, sizeof out, name);
    pid = spawn(argv);
    for (i = 0; i < 1500 && ft_test_temps_left() == 0; i++)
        nanosleep(&ts, NULL);
    assert_true(ft_test_temps_left() > 0);
    nanosleep(&ts, NULL); /* mid-write */
    kill(pid, sig);
    waitpid(pid, &status, 0);
    assert_true(WIFSIGNALED(status));
    assert_int_equal(WTERMSIG(status), sig);
    assert_int_equal(ft_test_temps_left(), 0);
    assert_int_equal(fsize(out), -1);
}

static void test_signal_removes_temporaries(void **state)
{
    (void)state;
    interrupted("gif", "int.gif", SIGINT);
    interrupted("png", "term_frames", SIGTERM);
    interrupted("mp4", "hup.mp4", SIGHUP);
}

/* A pseudo-terminal for the tool's stderr (its progress bar is drawn on a
 * terminal only): returns the master, non-blocking; *slave is the other
 * end, opened (kept open here, so what the tool wrote stays readable after
 * it died), with output processing off ("\n" is not made "\r\n"). */
static int open_pty(int *slave)
{
    struct termios t;
    int m = posix_openpt(O_RDWR | O_NOCTTY);
    assert_true(m >= 0);
    assert_int_equal(grantpt(m), 0);
    assert_int_equal(unlockpt(m), 0);
    *slave = open(ptsname(m), O_RDWR | O_NOCTTY);
    assert_true(*slave >= 0);
    assert_int_equal(tcgetattr(*slave, &t), 0);
    t.c_oflag &= ~(tcflag_t)OPOST;
    assert_int_equal(tcsetattr(*slave, TCSANOW, &t), 0);
    assert_int_equal(fcntl(m, F_SETFL, fcntl(m, F_GETFL) | O_NONBLOCK), 0);
    /* not the tool's but as its stderr (dup2 drops the flag there) */
    assert_int_equal(fcntl(m, F_SETFD, FD_CLOEXEC), 0);
    assert_int_equal(fcntl(*slave, F_SETFD, FD_CLOEXEC), 0);
    return m;
}

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec / 1e6;
}

/* Read the master into buf (holding *len bytes, NUL-terminated) for
 * total_ms at most: until quiet_ms pass without a byte, or stop is in it
 * (NULL: no stop). */
static void pty_read(int m, char *buf, size_t *len, size_t cap, int total_ms, int quiet_ms,
                     const char *stop)
{
    struct pollfd p = {m, POLLIN, 0};
    double end = now_ms() + total_ms;
    while (*len + 1 < cap && !(stop && strstr(buf, stop)) && now_ms() < end &&
           poll(&p, 1, quiet_ms) > 0) {
        ssize_t k = read(m, buf + *len, cap - 1 - *len);
        if (k <= 0)
            break;
        *len += (size_t)k;
        buf[*len] = 0;
    }
}

/* Run the tool (argv without FT_CLI) with stderr on a terminal; send sig
 * once the progress bar is drawn (bar 1), or after 1.5 s (bar 0: none is
 * wanted), the terminal's output stopped first where `stopped` (as Ctrl-S,
 * resumed once the run is gone); everything it wrote there into buf;
 * returns the wait status. A run still alive 30 s after the signal (2 s
 * with the output stopped) fails the test. */
static int signal_on_terminal(const char *const *args, int bar, int sig, int stopped,
                              char *buf, size_t cap)
{
    const char *argv[40];
    struct timespec later = {1, 500 * 1000 * 1000}, tick = {0, 10 * 1000 * 1000};
    size_t len = 0;
    int n = 0, status = 0, slave, m, i;
    pid_t pid, w = 0;
    argv[n++] = FT_CLI;
    while (*args)
        argv[n++] = *args++;
    argv[n] = NULL;
    m = open_pty(&slave);
    buf[0] = 0;
    g_err_fd = slave;
    pid = spawn(argv);
    g_err_fd = -1;
    if (bar) /* the bar: "\rfacetoon: LABEL [###...] 3/100 ..." after 1 s */
        pty_read(m, buf, &len, cap, 30000, 30000, "\r");
    else
        nanosleep(&later, NULL);
    if (bar && !strchr(buf, '\r')) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        fail_msg("no progress bar on the terminal after 30 s: \"%s\"", buf);
    }
    pty_read(m, buf, &len, cap, 250, 250, NULL); /* a redraw or two: mid-bar */
    if (stopped)
        assert_int_equal(tcflow(slave, TCOOFF), 0);
    kill(pid, sig);
    for (i = 0; i < (stopped ? 200 : 3000) && (w = waitpid(pid, &status, WNOHANG)) == 0; i++)
        nanosleep(&tick, NULL);
    if (stopped)
        assert_int_equal(tcflow(slave, TCOON), 0);
    if (w == 0) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
    }
    pty_read(m, buf, &len, cap, 5000, 300, NULL);
    close(slave);
    close(m);
    if (w == 0)
        fail_msg("signal %d%s: still running %d s after it", sig,
                 stopped ? " on a stopped terminal" : "", stopped ? 2 : 30);
    return status;
}

/* A run killed while its progress bar is drawn on a terminal ends the bar's
 * line first: the bytes after its last "\r" are the bar and one "\n" (the
 * shell's prompt, or "Terminated", used to follow on the bar's line); a
 * run with no bar shown writes nothing (no empty line). drive's Ctrl-C,
 * which ends the run with a message, puts that message on a line of its
 * own, after the bar's. */
static void test_signal_ends_progress_line(void **state)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGXCPU};
    char out[600], buf[65536];
    unsigned k;
    int st;
    (void)state;
    ft_test_tmp_path(out, sizeof out, "bar.gif");
    for (k = 0; k < sizeof sigs / sizeof sigs[0]; k++) {
        const char *a[] = {"animate", g_photo, "-o", out, "--duration", "600",
                           "--fps", "120", "--size", "96", NULL};
        const char *tail;
        st = signal_on_terminal(a, 1, sigs[k], 0, buf, sizeof buf);
        if (!WIFSIGNALED(st) || WTERMSIG(st) != sigs[k])
            fail_msg("signal %d: status %#x, stderr \"%s\"", sigs[k], st, buf);
        tail = strrchr(buf, '\r') + 1;
        if (strncmp(tail, "facetoon: ", 10) != 0 || !strchr(tail, '%') ||
            strchr(tail, '\n') != buf + strlen(buf) - 1)
            fail_msg("signal %d: after the bar's last \\r: \"%s\" (the bar and one \\n "
                     "expected)", sigs[k], tail);
        assert_int_equal(ft_test_temps_left(), 0);
    }
    {
        /* no bar drawn (-q): nothing at all */
        const char *a[] = {"animate", g_photo, "-o", out, "--duration", "600",
                           "--fps", "120", "--size", "96", "-q", NULL};
        st = signal_on_terminal(a, 0, SIGTERM, 0, buf, sizeof buf);
        if (!WIFSIGNALED(st) || WTERMSIG(st) != SIGTERM)
            fail_msg("-q, SIGTERM: status %#x, stderr \"%s\"", st, buf);
        if (buf[0])
            fail_msg("-q, SIGTERM: \"%s\" on the terminal (nothing expected)", buf);
    }
    {
        /* drive on a folder of 3000 frames (links to the photo), Ctrl-C */
        char dir[600], lnk[700], gif[600];
        const char *a[] = {"drive", g_photo, "--video", dir, "-o", gif, "--size", "96", NULL};
        const char *msg, *bol;
        int i;
        ft_test_tmp_path(dir, sizeof dir, "bar-frames");
        ft_test_tmp_path(gif, sizeof gif, "bar-drive.gif");
        ft_test_rm_tree(dir, 0);
        assert_int_equal(mkdir(dir, 0755), 0);
        for (i = 0; i < 3000; i++) {
            snprintf(lnk, sizeof lnk, "%s/f%05d.png", dir, i);
            assert_int_equal(symlink(g_photo, lnk), 0);
        }
        st = signal_on_terminal(a, 1, SIGINT, 0, buf, sizeof buf);
        ft_test_rm_tree(dir, 0);
        if (!WIFEXITED(st) || WEXITSTATUS(st) != 1)
            fail_msg("drive, SIGINT: status %#x, stderr \"%s\"", st, buf);
        msg = strstr(buf, ": interrupted\n");
        if (!msg)
            fail_msg("drive, SIGINT: no \"interrupted\" in \"%s\"", buf);
        for (bol = msg; bol > buf && bol[-1] != '\n' && bol[-1] != '\r'; bol--)
            ;
        if (bol == buf || bol[-1] != '\n' || strncmp(bol, "facetoon: ", 10) != 0)
            fail_msg("drive, SIGINT: the message is not on a line of its own: \"%s\"", buf);
        assert_int_equal(buf[strlen(buf) - 1], '\n');
        assert_int_equal(ft_test_temps_left(), 0);
    }
}

/* A terminal whose output is stopped (Ctrl-S, here tcflow TCOOFF) does not
 * keep a run from dying of its signal: the bar's newline is written only
 * where the terminal takes it at once (it used to block in that write
 * until the output was resumed). The run dies within 2 s, its temporaries
 * gone. */
static void test_signal_stopped_terminal(void **state)
{
    char out[600], buf[65536];
    const char *a[] = {"animate", g_photo, "-o", out, "--duration", "600",
                       "--fps", "120", "--size", "96", NULL};
    int st;
    (void)state;
    ft_test_tmp_path(out, sizeof out, "stopped.gif");
    st = signal_on_terminal(a, 1, SIGTERM, 1, buf, sizeof buf);
    if (!WIFSIGNALED(st) || WTERMSIG(st) != SIGTERM)
        fail_msg("SIGTERM on a stopped terminal: status %#x", st);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* Entries of dir whose name holds ".facetoon-"; -1 when dir is absent. */
static int temps_in(const char *dir)
{
    return ft_test_dir_entries(dir, ".facetoon-");
}

/* A batch killed before any photo is done: its temporaries go, and so
 * does the output folder it made, empty once they are gone; a folder that
 * was there stays. (PNG frame folders too: see test_signal_png_batch.) */
static void test_signal_removes_made_batch_folder(void **state)
{
    static const char *const fmts[] = {"gif", "png"};
    char dir[600], slash[610];
    struct timespec ts = {0, 20 * 1000 * 1000};
    unsigned k;
    int keep;
    (void)state;
    ft_test_tmp_path(dir, sizeof dir, "sigbatch");
    snprintf(slash, sizeof slash, "%s/", dir);
    for (keep = 0; keep < 2; keep++) {
        for (k = 0; k < sizeof fmts / sizeof fmts[0]; k++) {
            const char *argv[] = {FT_CLI, "animate", g_photo, g_photo, "-o", slash,
                                  "--format", fmts[k], "--duration", "600", "--size", "96",
                                  "-q", NULL};
            struct stat sb;
            pid_t pid;
            int status = 0, i;
            ft_test_rm_tree(dir, 0);
            if (keep)
                assert_int_equal(mkdir(dir, 0755), 0);
            pid = spawn(argv);
            /* both photos under way (a temporary each): a temporary a
             * worker made while the handler ran would be left */
            for (i = 0; i < 1500 && temps_in(dir) < 2; i++)
                nanosleep(&ts, NULL);
            assert_int_equal(temps_in(dir), 2);
            kill(pid, SIGTERM);
            waitpid(pid, &status, 0);
            assert_true(WIFSIGNALED(status));
            assert_int_equal(WTERMSIG(status), SIGTERM);
            if (keep) {
                if (temps_in(dir) != 0)
                    fail_msg("%s batch: %d temporaries left", fmts[k], temps_in(dir));
            } else if (stat(dir, &sb) == 0) {
                fail_msg("%s batch: the folder it made is left (%d temporaries in it)",
                         fmts[k], temps_in(dir));
            }
        }
    }
    ft_test_rm_tree(dir, 0);
}

/* Entries named ".facetoon-*" in dir and in the folders under it, at any
 * depth (symbolic links not followed). */
static int temps_under(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    if (!d)
        return 0;
    while ((e = readdir(d)) != NULL) {
        char p[1200];
        struct stat sb;
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
            continue;
        if (strstr(e->d_name, ".facetoon-"))
            n++;
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        if (lstat(p, &sb) == 0 && S_ISDIR(sb.st_mode))
            n += temps_under(p);
    }
    closedir(d);
    return n;
}

/* 1 when a temporary folder in dir holds its first frame file. */
static int frame_in_temp(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int found = 0;
    if (!d)
        return 0;
    while (!found && (e = readdir(d)) != NULL) {
        char p[1200];
        struct stat sb;
        if (strncmp(e->d_name, ".facetoon-", 10) != 0)
            continue;
        snprintf(p, sizeof p, "%s/%s/frame_00000.png", dir, e->d_name);
        found = lstat(p, &sb) == 0;
    }
    closedir(d);
    return found;
}

/* Run the tool (argv without FT_CLI) until a frame file is in a temporary
 * folder in watch (at most ~30 s), then delay_ms more, then send sig; it
 * must die of sig. */
static void kill_after_first_frame(const char *const *args, const char *watch,
                                   int delay_ms, int sig)
{
    char ef[600];
    const char *argv[40];
    struct timespec poll = {0, 2 * 1000 * 1000};
    struct timespec delay = {delay_ms / 1000, (long)(delay_ms % 1000) * 1000000L};
    int n = 0, status = 0, i;
    pid_t pid;
    ft_test_tmp_path(ef, sizeof ef, "sig-stderr.txt");
    argv[n++] = FT_CLI;
    while (*args)
        argv[n++] = *args++;
    argv[n] = NULL;
    pid = spawn(argv);
    for (i = 0; i < 15000 && !frame_in_temp(watch); i++)
        nanosleep(&poll, NULL);
    if (!frame_in_temp(watch)) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        fail_msg("no frame file in a temporary of %s after 30 s", watch);
    }
    if (delay_ms > 0)
        nanosleep(&delay, NULL);
    kill(pid, sig);
    waitpid(pid, &status, 0);
    if (!WIFSIGNALED(status) || WTERMSIG(status) != sig) {
        char err[2048] = "";
        FILE *f = fopen(ef, "rb");
        size_t k = f ? fread(err, 1, sizeof err - 1, f) : 0;
        err[k] = 0;
        if (f)
            fclose(f);
        fail_msg("signal %d after %d ms: %s %d (stderr: %s)", sig, delay_ms,
                 WIFSIGNALED(status) ? "killed by signal" : "exit",
                 WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status), err);
    }
}

/* A batch of PNG frame folders (each photo encoded and written by its own
 * worker thread, a batch of frames at a time, while the signal is taken)
 * killed right after its first frame file and at a few later points: no
 * ".facetoon-" temporary or frame file is left anywhere next to or in the
 * output folder, and the folder the run made is gone (no photo was
 * done); one that was there stays, empty. (The handler swept the
 * temporaries while the workers went on writing frames into them: 15 to
 * 200 frames and their folders stayed.) */
static void test_signal_png_batch(void **state)
{
    static const int delays[] = {0, 40, 150, 400};
    char base[600], dir[700], slash[710];
    unsigned k;
    int keep;
    (void)state;
    ft_test_tmp_path(base, sizeof base, "sigpng");
    snprintf(dir, sizeof dir, "%s/out", base);
    snprintf(slash, sizeof slash, "%s/", dir);
    for (keep = 0; keep < 2; keep++) {
        for (k = 0; k < sizeof delays / sizeof delays[0]; k++) {
            const char *a[] = {"animate", g_photo, g_photo, "-o", slash, "--format", "png",
                               "--duration", "600", "--size", "96", "-q", NULL};
            ft_test_rm_tree(base, 0);
            assert_int_equal(mkdir(base, 0755), 0);
            if (keep)
                assert_int_equal(mkdir(dir, 0755), 0);
            kill_after_first_frame(a, dir, delays[k], SIGTERM);
            if (temps_under(base) != 0)
                fail_msg("%s folder, SIGTERM %d ms after the first frame: %d temporaries "
                         "left", keep ? "an existing" : "a new", delays[k], temps_under(base));
            assert_int_equal(ft_test_dir_entries(dir, NULL), keep ? 0 : -1);
        }
    }
    {
        /* three photos on two threads (one waits for a worker), Ctrl-C */
        const char *a[] = {"animate", g_photo, g_photo, g_photo, "--threads", "2",
                           "-o", slash, "--format", "png", "--duration", "600",
                           "--size", "96", "-q", NULL};
        for (k = 0; k < 2; k++) {
            ft_test_rm_tree(base, 0);
            assert_int_equal(mkdir(base, 0755), 0);
            kill_after_first_frame(a, dir, k ? 200 : 0, SIGINT);
            assert_int_equal(temps_under(base), 0);
            assert_int_equal(ft_test_dir_entries(dir, NULL), -1);
        }
    }
    ft_test_rm_tree(base, 0);
}

/* One PNG frame folder on two threads (frames encoded on the library's
 * workers, written by the main thread), and demo's: killed after the first
 * frame file and later, no temporary is left and no folder is made. */
static void test_signal_png_threads(void **state)
{
    static const int delays[] = {0, 60, 300};
    char base[600], frames[700];
    unsigned k;
    (void)state;
    ft_test_tmp_path(base, sizeof base, "sigpng1");
    snprintf(frames, sizeof frames, "%s/frames/", base);
    for (k = 0; k < sizeof delays / sizeof delays[0] + 1; k++) {
        const char *anim[] = {"animate", g_photo, "-o", frames, "--format", "png",
                              "--threads", "2", "--duration", "600", "--size", "96",
                              "-q", NULL};
        const char *demo[] = {"demo", "-o", frames, "--size", "128", "--duration", "60",
                              "-q", NULL};
        int is_demo = k == sizeof delays / sizeof delays[0];
        ft_test_rm_tree(base, 0);
        assert_int_equal(mkdir(base, 0755), 0);
        kill_after_first_frame(is_demo ? demo : anim, base, is_demo ? 50 : delays[k],
                               SIGTERM);
        if (temps_under(base) != 0)
            fail_msg("%s: %d temporaries left", is_demo ? "demo" : "animate",
                     temps_under(base));
        assert_int_equal(ft_test_dir_entries(base, NULL), 0);
    }
    ft_test_rm_tree(base, 0);
}

/* Many short MP4 and GIF clips in a batch: temporaries are made, the
 * muxer opens them, finished clips are renamed into place all the time on
 * both workers; SIGTERM at a few points leaves no temporary, and every
 * file in the folder is a finished clip. */
static void test_signal_short_clips_batch(void **state)
{
    static const char *const fmts[] = {"mp4", "gif"};
    char base[600], dir[700], slash[710];
    unsigned k;
    (void)state;
    ft_test_tmp_path(base, sizeof base, "sigclips");
    snprintf(dir, sizeof dir, "%s/out", base);
    snprintf(slash, sizeof slash, "%s/", dir);
    for (k = 0; k < 4; k++) {
        const char *a[40];
        struct timespec poll = {0, 5 * 1000 * 1000};
        struct timespec later = {0, (long)(k / 2 + 1) * 120 * 1000000L};
        int n = 0, i, status = 0;
        pid_t pid;
        a[n++] = FT_CLI;
        a[n++] = "animate";
        for (i = 0; i < 24; i++)
            a[n++] = g_photo;
        a[n++] = "-o";
        a[n++] = slash;
        a[n++] = "--format";
        a[n++] = fmts[k % 2];
        a[n++] = "--duration";
        a[n++] = "0.2";
        a[n++] = "--size";
        a[n++] = "64";
        a[n++] = "-q";
        a[n] = NULL;
        ft_test_rm_tree(base, 0);
        assert_int_equal(mkdir(base, 0755), 0);
        pid = spawn(a);
        /* the first clip done (a file that is not a temporary), then on */
        for (i = 0; i < 6000 && ft_test_dir_entries(dir, NULL) - temps_under(dir) < 1; i++)
            nanosleep(&poll, NULL);
        nanosleep(&later, NULL);
        kill(pid, SIGTERM);
        waitpid(pid, &status, 0);
        if (!WIFSIGNALED(status) || WTERMSIG(status) != SIGTERM)
            fail_msg("%s clips: not killed by SIGTERM (status %#x); the batch ended before "
                     "it?", fmts[k % 2], (unsigned)status);
        if (temps_under(base) != 0)
            fail_msg("%s clips: %d temporaries left", fmts[k % 2], temps_under(base));
        {
            DIR *d = opendir(dir);
            struct dirent *e;
            int clips = 0;
            assert_non_null(d);
            while ((e = readdir(d)) != NULL) {
                char p[1200];
                if (e->d_name[0] == '.')
                    continue;
                snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
                assert_non_null(strstr(e->d_name, fmts[k % 2]));
                assert_true(fsize(p) > 100);
                clips++;
            }
            closedir(d);
            assert_true(clips >= 1);
        }
    }
    ft_test_rm_tree(base, 0);
}

/* A file size limit (ulimit -f) is reported like a full disk: exit 1, one
 * line "cannot write FILE: File too large", the file that was there kept,
 * no temporary left. (SIGXFSZ's default action killed the tool with no
 * message and left its temporary behind.) */
static void test_file_size_limit(void **state)
{
    static const char *const outs[] = {"fsize.gif", "fsize.png", "fsize.webp"};
    char out[600], err[4096];
    size_t i;
    int st;
    (void)state;
    for (i = 0; i < sizeof outs / sizeof outs[0]; i++) {
        const char *render = strstr(outs[i], ".png") ? "render" : "animate";
        const char *a[] = {render, g_photo, "-o", out, "-q", NULL};
        ft_test_tmp_path(out, sizeof out, outs[i]);
        ft_test_write_text(out, "keep me\n");
        if (strcmp(render, "render") == 0)
            a[4] = NULL; /* render has no -q */
        g_lim_res = RLIMIT_FSIZE;
        g_lim.rlim_cur = g_lim.rlim_max = 4096;
        st = run(a, -1, err, sizeof err);
        g_lim_res = -1;
        if (!WIFEXITED(st))
            fail_msg("%s: killed by signal %d (stderr: %s)", outs[i],
                     WIFSIGNALED(st) ? WTERMSIG(st) : 0, err);
        assert_int_equal(WEXITSTATUS(st), 1);
        assert_int_equal(ft_test_count_lines(err), 1);
        assert_non_null(strstr(err, "File too large"));
        assert_int_equal(fsize(out), 8);
        assert_int_equal(ft_test_temps_left(), 0);
        unlink(out);
    }
}

/* The same limit on a folder of PNG frames, which are encoded and written
 * a batch at a time (one per thread): the line names the frame file that
 * could not be written, with no other frame number beside it (it said
 * "frame 1: cannot write DIR/frame_00000.png", the frame being added when
 * the batch before it was written); no folder, no temporary is left. */
static void test_frames_size_limit(void **state)
{
    char dir[600], want[1400], err[4096];
    const char *a[] = {"animate", g_photo, "-o", dir, "--duration", "0.4", "-q", NULL};
    struct stat sb;
    int st;
    (void)state;
    ft_test_tmp_path(dir, sizeof dir, "fsize_frames/");
    ft_test_rm_tree(dir, 0);
    g_lim_res = RLIMIT_FSIZE;
    g_lim.rlim_cur = g_lim.rlim_max = 4096;
    st = run(a, -1, err, sizeof err);
    g_lim_res = -1;
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 1);
    snprintf(want, sizeof want, "facetoon: %s: cannot write %sframe_00000.png: %s\n", dir, dir,
             strerror(EFBIG));
    assert_string_equal(err, want);
    assert_int_equal(stat(dir, &sb), -1);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* A CPU time limit whose soft limit is under the hard one (SIGXCPU, then
 * SIGKILL at the hard one): the tool dies of SIGXCPU like of SIGTERM, its
 * temporary removed and the file that was there kept. */
static void test_cpu_limit_removes_temporaries(void **state)
{
    char out[600], err[4096];
    int st;
    (void)state;
    ft_test_tmp_path(out, sizeof out, "cpu.gif");
    ft_test_write_text(out, "keep me\n");
    {
        const char *a[] = {"animate", g_photo, "-o", out, "--duration", "60",
                           "--size", "1024", "--threads", "1", "-q", NULL};
        g_lim_res = RLIMIT_CPU;
        g_lim.rlim_cur = 1;
        g_lim.rlim_max = 30;
        st = run(a, -1, err, sizeof err);
        g_lim_res = -1;
    }
    assert_true(WIFSIGNALED(st));
    assert_int_equal(WTERMSIG(st), SIGXCPU);
    assert_int_equal(ft_test_temps_left(), 0);
    assert_int_equal(fsize(out), 8);
    unlink(out);
}

static void test_umask_and_long_name(void **state)
{
    char out[600], name[256], err[4096];
    struct stat sb;
    int st;
    (void)state;
    ft_test_tmp_path(out, sizeof out, "private.png");
    unlink(out);
    {
        const char *a[] = {"render", g_photo, "-o", out, "--size", "128", NULL};
        st = run(a, 077, err, sizeof err);
    }
    assert_int_equal(WEXITSTATUS(st), 0);
    assert_int_equal(stat(out, &sb), 0);
    assert_int_equal(sb.st_mode & 0777, 0600);
    memset(name, 'a', 251);
    memcpy(name + 251, ".gif", 5);
    ft_test_tmp_path(out, sizeof out, name);
    {
        const char *a[] = {"animate", g_photo, "-o", out, "--duration", "0.3",
                           "--size", "96", "-q", NULL};
        st = run(a, -1, err, sizeof err);
    }
    if (WEXITSTATUS(st) != 0)
        printf("# %s", err);
    assert_int_equal(WEXITSTATUS(st), 0);
    assert_true(fsize(out) > 100);
    unlink(out);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* Under an address-space limit anywhere from too small to load the tool's
 * libraries to enough, every run either succeeds silently or fails with
 * exactly one "facetoon: ..." line and no output file: libx264's own
 * "x264 [error]: malloc ... failed" (just under the limit a clip needs) is
 * folded into that line, and OpenBLAS, whose allocator spins when its
 * 128 MB buffer does not fit, is never reached then (out of memory
 * instead). Returns 1 when the run at `mb` succeeded. */
static int limited_run(int mb, const char *out)
{
    char err[4096];
    const char *a[] = {"animate", g_photo, "-o", out, "--duration", "0.5",
                       "--size", "256", "-q", NULL};
    int st;
    unlink(out);
    g_as_limit = (rlim_t)mb << 20;
    st = run(a, -1, err, sizeof err);
    g_as_limit = 0;
    if (!WIFEXITED(st))
        fail_msg("%d MB: killed by signal %d (a hang?)", mb, WTERMSIG(st));
    if (WEXITSTATUS(st) == 0) {
        assert_string_equal(err, "");
        assert_true(fsize(out) > 100);
        return 1;
    }
    if (WEXITSTATUS(st) != 1 || ft_test_count_lines(err) != 1 ||
        strncmp(err, "facetoon: ", 10) != 0)
        fail_msg("%d MB: exit %d, stderr:\n%s", mb, WEXITSTATUS(st), err);
    assert_int_equal(fsize(out), -1);
    return 0;
}

static void test_memory_limits_one_line(void **state)
{
    char out[600];
    int lo = 64, hi = 2048, mb;
    (void)state;
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    skip(); /* ASan and TSan reserve terabytes of address space up front */
#endif
    ft_test_tmp_path(out, sizeof out, "limited.mp4");
    assert_int_equal(limited_run(lo, out), 0);
    assert_int_equal(limited_run(hi, out), 1);
    while (hi - lo > 4) { /* the smallest limit that works, within 4 MB */
        int mid = (lo + hi) / 2;
        if (limited_run(mid, out))
            hi = mid;
        else
            lo = mid;
    }
    /* every stage's failure on the way up: loading, the fit, the encoder
     * opening, the encoder's buffers just below the limit */
    for (mb = hi - 60; mb < hi; mb += 3)
        limited_run(mb, out);
    for (mb = 100; mb < hi - 60; mb += 50)
        limited_run(mb, out);
    unlink(out);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* The cartoon's face strokes under a memory limit: Cairo 1.16's
 * rasterisers longjmp on a failed allocation, some to a jump buffer not set
 * (demo under 60 MB of address space died of SIGSEGV at its first frame,
 * leaving its temporary); the strokes ask for their memory first. Every
 * limit around the first frame's: one line and exit 1, or the clip. */
static void test_memory_limits_strokes(void **state)
{
    char out[600], err[4096];
    const char *a[] = {"demo", "-o", out, "--duration", "3.6", "-q", NULL};
    int kb, st, ok = 0, failed = 0;
    (void)state;
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    skip(); /* ASan and TSan reserve terabytes of address space up front */
#endif
    ft_test_tmp_path(out, sizeof out, "strokes.gif");
    for (kb = 56000; kb <= 72000; kb += 500) {
        unlink(out);
        g_as_limit = (rlim_t)kb << 10;
        st = run(a, -1, err, sizeof err);
        g_as_limit = 0;
        if (!WIFEXITED(st))
            fail_msg("%d KB: killed by signal %d, stderr:\n%s", kb, WTERMSIG(st), err);
        if (WEXITSTATUS(st) == 0) {
            ok++;
            continue;
        }
        failed++;
        if (WEXITSTATUS(st) != 1 || ft_test_count_lines(err) != 1)
            fail_msg("%d KB: exit %d, stderr:\n%s", kb, WEXITSTATUS(st), err);
        assert_int_equal(fsize(out), -1);
    }
    printf("# 56-72 MB: %d runs out of memory (one line each), %d clips\n", failed, ok);
    unlink(out);
    assert_int_equal(ft_test_temps_left(), 0);
}

/* --size above the 2048 px cap: the memory check is for the size asked
 * for, not the photo's own. An 81 MP photo at --size 2200 (about 300 MB of
 * work) runs under a 3 GB limit, where its full size (5 GB) would not; a
 * --size the memory cannot hold is refused up front, naming --size. */
static void test_size_memory_check(void **state)
{
    char big[600], pts[600], out[600], err[4096];
    ft_image *im = NULL;
    FILE *f;
    int st, i;
    (void)state;
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
    skip(); /* ASan and TSan reserve terabytes of address space up front */
#endif
    ft_test_tmp_path(big, sizeof big, "big81.png");
    ft_test_tmp_path(pts, sizeof pts, "big81.pts");
    ft_test_tmp_path(out, sizeof out, "big81_out.png");
    assert_int_equal(ft_image_create(9000, 9000, 1, &im), FT_OK);
    memset(im->data, 90, (size_t)im->stride * 9000);
    assert_int_equal(ft_image_save_png(im, big), FT_OK);
    ft_image_destroy(im);
    f = fopen(pts, "w");
    assert_non_null(f);
    fprintf(f, "version: 1\nn_points: 68\n{\n");
    for (i = 0; i < 68; i++)   /* a face-sized grid in the middle */
        fprintf(f, "%d %d\n", 3000 + (i % 17) * 180, 3000 + (i / 17) * 700);
    fprintf(f, "}\n");
    fclose(f);
    g_as_limit = (rlim_t)3 << 30;
    {
        const char *a[] = {"render", big, "--points", pts, "--size", "2200", "--style",
                           "photo", "-o", out, NULL};
        st = run(a, -1, err, sizeof err);
    }
    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0)
        fail_msg("--size 2200 under 3 GB: status %d, stderr: %s", st, err);
    assert_true(fsize(out) > 0);
    unlink(out);
    {
        const char *a[] = {"render", big, "--points", pts, "--size", "8192", "-o", out, NULL};
        st = run(a, -1, err, sizeof err);
    }
    g_as_limit = 0;
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 1);
    assert_int_equal(ft_test_count_lines(err), 1);
    if (!strstr(err, "--size 8192 needs"))
        fail_msg("stderr: %s", err);
    assert_int_equal(fsize(out), -1);
    unlink(big);
    unlink(pts);
}

/* argv[1]: "threads" runs the tests whose runs write on several threads
 * beside the signal thread (the signals' clean-up, the progress bar's
 * line ended at a signal, a frame batch's write failure): labelled
 * threads, run under ThreadSanitizer by .ci/run; "outputs" runs the others
 * (two ctest tests, in parallel, each with its own temporary folder);
 * none: every test. */
int main(int argc, char **argv)
{
    const struct CMUnitTest outputs[] = {
        cmocka_unit_test(test_output_is_input),
        cmocka_unit_test(test_other_outputs_are_not_inputs),
        cmocka_unit_test(test_device_and_fifo),
        cmocka_unit_test(test_closed_stdout),
        cmocka_unit_test(test_full_stdout),
        cmocka_unit_test(test_file_size_limit),
        cmocka_unit_test(test_umask_and_long_name),
        cmocka_unit_test(test_memory_limits_one_line),
        cmocka_unit_test(test_memory_limits_strokes),
        cmocka_unit_test(test_size_memory_check),
    };
    const struct CMUnitTest threads[] = {
        cmocka_unit_test(test_signal_removes_temporaries),
        cmocka_unit_test(test_signal_removes_made_batch_folder),
        cmocka_unit_test(test_signal_png_batch),
        cmocka_unit_test(test_signal_png_threads),
        cmocka_unit_test(test_signal_short_clips_batch),
        cmocka_unit_test(test_signal_ends_progress_line),
        cmocka_unit_test(test_signal_stopped_terminal),
        cmocka_unit_test(test_frames_size_limit),
        cmocka_unit_test(test_cpu_limit_removes_temporaries),
    };
    const char *part = argc > 1 ? argv[1] : "";
    int rc = 0;
    if (*part && strcmp(part, "threads") && strcmp(part, "outputs")) {
        fprintf(stderr, "usage: test_cli_safety [outputs|threads]\n");
        return 2;
    }
    if (*part)
        ft_test_tmpdir_part(part);
    FT_TEST_REQUIRE_PATH(ASTRONAUT);
    snprintf(g_photo, sizeof g_photo, "%s", ASTRONAUT);
    if (strcmp(part, "threads"))
        rc |= cmocka_run_group_tests_name("outputs", outputs, NULL, NULL);
    if (strcmp(part, "outputs"))
        rc |= cmocka_run_group_tests_name("threads", threads, NULL, NULL);
    return rc;
}
