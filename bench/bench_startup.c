/* Start-up cost of the facetoon tool, process start included: wall time of
 * posix_spawn + waitpid for `--version`, `detect` and `landmarks` on the
 * sample and on a ~0.1 MP crop of a 300-W val photo (made here from the
 * photo's .pts centre; written to $TMPDIR, never into the repository), many
 * runs each, median and min; and the number of shared objects the dynamic
 * loader maps for each command (LD_DEBUG=files: every object loaded,
 * including dlopen()ed ones).
 *
 * Usage: bench_startup [-n RUNS] [FACETOON ...]
 * (default: this build's facetoon). Several tools (e.g. main's build and
 * this one) are measured interleaved in the same run, so their ratios hold
 * on a shared machine. */
#define _GNU_SOURCE
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench_common.h"
#include "facetoon/facetoon.h"

extern char **environ;

#define VAL FT_SHARED_DIR "/faces300w/val/lfpw_testset_image_0001"
#define MAXT 4
#define MAXRUNS 1000

/* CPU time (user + system) of the last child run, ms */
static double last_cpu_ms;

static int run(const char *const *argv, char **env)
{
    pid_t pid;
    int status, fd;
    struct rusage ru;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", 0x1 /* O_WRONLY */, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", 0x1, 0);
    (void)fd;
    if (posix_spawn(&pid, argv[0], &fa, NULL, (char *const *)argv, env) != 0) {
        posix_spawn_file_actions_destroy(&fa);
        return -1;
    }
    posix_spawn_file_actions_destroy(&fa);
    if (wait4(pid, &status, 0, &ru) < 0)
        return -1;
    last_cpu_ms = (double)(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) * 1e3 +
                  (double)(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) / 1e3;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* Objects the loader maps for argv: LD_DEBUG=files logs one "file=" line
 * with "generating link map" per object (the vdso not included). */
static int count_objects(const char *const *argv)
{
    char logbase[256], env1[300], cmd[700], line[1024];
    char *env[] = {"LD_DEBUG=files", env1, NULL};
    FILE *f;
    int n = 0;
    const char *td = getenv("TMPDIR");
    snprintf(logbase, sizeof logbase, "%s/ft_bench_startup_%d",
             td && *td ? td : "/tmp", (int)getpid());
    snprintf(env1, sizeof env1, "LD_DEBUG_OUTPUT=%s", logbase);
    if (run(argv, env) < 0)
        return -1;
    snprintf(cmd, sizeof cmd, "cat %s.* 2>/dev/null; rm -f %s.*", logbase, logbase);
    f = popen(cmd, "r");
    if (!f)
        return -1;
    while (fgets(line, sizeof line, f))
        if (strstr(line, "file=") && strstr(line, "generating link map"))
            n++;
    pclose(f);
    return n;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* 0.1 MP (316 x 316) crop centred on the face of the val photo. */
static int make_crop(const char *out)
{
    ft_image *img = NULL, *crop = NULL, view;
    ft_landmarks lm;
    ft_rect b;
    int s = 316, x, y;
    if (ft_image_load(VAL ".jpg", NULL, &img) != FT_OK)
        return 0;
    if (ft_landmarks_load(VAL ".pts", 0, &lm, NULL) != FT_OK) {
        ft_image_destroy(img);
        return 0;
    }
    b = ft_landmarks_bbox(&lm);
    if (s > img->width)
        s = img->width;
    if (s > img->height)
        s = img->height;
    x = (int)(b.x + b.w / 2) - s / 2;
    y = (int)(b.y + b.h / 2) - s / 2;
    x = x < 0 ? 0 : (x + s > img->width ? img->width - s : x);
    y = y < 0 ? 0 : (y + s > img->height ? img->height - s : y);
    view = ft_image_view(img, x, y, s, s);
    if (ft_image_create(s, s, img->channels, &crop) != FT_OK ||
        ft_image_copy_pixels(&view, crop) != FT_OK ||
        ft_image_save_png(crop, out) != FT_OK) {
        ft_image_destroy(crop);
        ft_image_destroy(img);
        return 0;
    }
    printf("crop: %s %dx%d (%.3f MP) at %d,%d\n", out, s, s, s * s / 1e6, x, y);
    ft_image_destroy(crop);
    ft_image_destroy(img);
    return 1;
}

int main(int argc, char **argv)
{
    const char *tools[MAXT];
    int ntools = 0, runs = 60, i, t, c, r;
    char crop[256];
    const char *td = getenv("TMPDIR");
    struct {
        const char *name, *a1, *a2;
    } cmds[] = {
        {"--version", "--version", NULL},
        {"detect sample", "detect", FT_DATA_DIR "/astronaut.png"},
        {"landmarks sample", "landmarks", FT_DATA_DIR "/astronaut.png"},
        {"detect 0.1MP val", "detect", crop},
        {"landmarks 0.1MP val", "landmarks", crop},
    };
    int ncmds = (int)(sizeof cmds / sizeof cmds[0]);
    static double ms[MAXT][5][MAXRUNS], cpu[MAXT][5][MAXRUNS];

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-n") == 0 && i + 1 < argc)
            runs = atoi(argv[++i]);
        else if (ntools < MAXT)
            tools[ntools++] = argv[i];
    }
    if (runs < 1 || runs > MAXRUNS)
        runs = 60;
    if (!ntools)
        tools[ntools++] = FT_BUILD_DIR "/facetoon";
    snprintf(crop, sizeof crop, "%s/ft_bench_startup_crop.png",
             td && *td ? td : "/tmp");
    if (!make_crop(crop)) {
        printf("SKIP: %s.jpg/.pts absent: the val crop rows are left out\n", VAL);
        ncmds = 3;
    }
    /* warm the page cache, then interleave tools and commands */
    for (t = 0; t < ntools; t++)
        for (c = 0; c < ncmds; c++) {
            const char *av[] = {tools[t], cmds[c].a1, cmds[c].a2, NULL};
            run(av, environ);
        }
    for (r = 0; r < runs; r++)
        for (c = 0; c < ncmds; c++)
            for (t = 0; t < ntools; t++) {
                const char *av[] = {tools[t], cmds[c].a1, cmds[c].a2, NULL};
                double t0 = ft_bench_now_ms();
                run(av, environ);
                ms[t][c][r] = ft_bench_now_ms() - t0;
                cpu[t][c][r] = last_cpu_ms;
            }
    printf("%d runs each: wall ms of spawn + exit (median / min), the "
           "child's CPU ms (user + system, median / min), shared objects "
           "mapped\n", runs);
    for (c = 0; c < ncmds; c++)
        for (t = 0; t < ntools; t++) {
            const char *av[] = {tools[t], cmds[c].a1, cmds[c].a2, NULL};
            qsort(ms[t][c], (size_t)runs, sizeof(double), cmp_d);
            qsort(cpu[t][c], (size_t)runs, sizeof(double), cmp_d);
            printf("%-20s %-32s wall %7.2f / %7.2f  cpu %7.2f / %7.2f  %3d objects\n",
                   cmds[c].name, tools[t], ms[t][c][runs / 2], ms[t][c][0],
                   cpu[t][c][runs / 2], cpu[t][c][0], count_objects(av));
        }
    if (!getenv("FT_BENCH_KEEP"))
        unlink(crop);
    return 0;
}
