/* Peak memory (ru_maxrss of the child, from wait4) and wall time of
 * `facetoon animate` runs:
 *   - long clips: SECONDS s at 512 px with a moving timeline (a key every
 *     3 s, the expression and the head pose changing), in every format;
 *   - huge photos: the sample face pasted into a 9999 x 9999 PNG (a ~100 KB
 *     file, inside the 100 MP limit) and a 40 MP JPEG, 3 s GIF, default
 *     options.
 * Usage: bench_memory FACETOON [SECONDS] [FORMATS] [--photos]
 *   FACETOON  the tool to measure (e.g. build/facetoon, or one built from
 *             main for the "before" figures)
 *   SECONDS   clip length (default 600)
 *   FORMATS   comma list of gif,mp4,webm,webp,png (default all)
 * Fixtures go to $TMPDIR/ft-bench-memory (removed at the end). It asserts
 * nothing; doc/bench-memory.md has the figures and commands. */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "facetoon/facetoon.h"

static char g_dir[512];

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Run argv; peak RSS in MB and wall seconds; returns the exit status. */
static int run(char *const *argv, double *mb, double *secs)
{
    struct rusage ru;
    int status = 0;
    double t0 = now_s();
    pid_t pid = fork();
    if (pid == 0) {
        int fd = open("/dev/null", 1);
        if (fd >= 0)
            dup2(fd, 1);
        execv(argv[0], argv);
        _exit(127);
    }
    wait4(pid, &status, 0, &ru);
    *secs = now_s() - t0;
    *mb = ru.ru_maxrss / 1024.0;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

static void write_timeline(const char *path, int seconds)
{
    static const char *ex[] = {"happiness", "surprise", "sadness", "anger"};
    FILE *f = fopen(path, "w");
    int t, k = 0;
    fprintf(f, "{\"duration\": %d, \"fps\": 25, \"loop\": false, \"keyframes\": [",
            seconds);
    for (t = 0; t <= seconds; t += 3, k++)
        fprintf(f, "%s{\"t\": %d, \"expr\": {\"%s\": %.2f}, \"brows\": %.2f, "
                   "\"mouth\": %.2f}",
                t ? ", " : "", t, ex[k % 4], 0.4 + 0.15 * (k % 5),
                (k % 2 ? 1 : -1) * 0.3, 0.1 * (k % 4));
    fprintf(f, "]}\n");
    fclose(f);
}

/* The sample photo pasted at the centre of a W x H grey canvas. */
static int write_big(const char *src, const char *path, int W, int H, int jpeg)
{
    ft_image *face = NULL, *big = NULL, *rgb = NULL;
    int x, y, ok;
    if (ft_image_load(src, NULL, &face) != FT_OK ||
        ft_image_convert(face, 3, &rgb) != FT_OK ||
        ft_image_create(W, H, 3, &big) != FT_OK)
        return 0;
    memset(big->data, 128, (size_t)big->stride * H);
    for (y = 0; y < rgb->height; y++)
        for (x = 0; x < rgb->width; x++)
            memcpy(ft_image_px(big, (W - rgb->width) / 2 + x, (H - rgb->height) / 2 + y),
                   ft_image_px(rgb, x, y), 3);
    ok = (jpeg ? ft_image_save_jpeg(big, 90, path) : ft_image_save_png(big, path)) ==
         FT_OK;
    ft_image_destroy(face);
    ft_image_destroy(rgb);
    ft_image_destroy(big);
    return ok;
}

static int rm_entry(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    remove(p);
    return 0;
}

int main(int argc, char **argv)
{
    const char *tool, *fmts = "gif,mp4,webm,webp,png", *td = getenv("TMPDIR");
    char tl[600], out[600], photo[600], secs_s[16];
    int seconds = 600, photos = 0, i;
    if (argc < 2) {
        fprintf(stderr, "usage: bench_memory FACETOON [SECONDS] [FORMATS] [--photos]\n");
        return 2;
    }
    tool = argv[1];
    for (i = 2; i < argc; i++) {
        if (strcmp(argv[i], "--photos") == 0)
            photos = 1;
        else if (strchr(argv[i], ',') || strspn(argv[i], "0123456789") == 0)
            fmts = argv[i];
        else
            seconds = atoi(argv[i]);
    }
    snprintf(g_dir, sizeof g_dir, "%s/ft-bench-memory", td && *td ? td : "/tmp");
    mkdir(g_dir, 0755);
    snprintf(tl, sizeof tl, "%s/moving.json", g_dir);
    write_timeline(tl, seconds);
    snprintf(secs_s, sizeof secs_s, "%d", seconds);
    printf("tool: %s\n", tool);
    printf("%-6s %8s %12s %10s\n", "format", "seconds", "peak RSS MB", "wall s");
    {
        char list[128], *save = NULL, *f;
        snprintf(list, sizeof list, "%s", fmts);
        for (f = strtok_r(list, ",", &save); f; f = strtok_r(NULL, ",", &save)) {
            double mb, s;
            int rc;
            char *args[] = {(char *)tool, "animate", FT_DATA_DIR "/astronaut.png",
                            "--timeline", tl, "-o", out, "--format", f, "-q", NULL};
            if (strcmp(f, "png") == 0)
                snprintf(out, sizeof out, "%s/frames/", g_dir);
            else
                snprintf(out, sizeof out, "%s/clip.%s", g_dir, f);
            rc = run(args, &mb, &s);
            printf("%-6s %8d %12.0f %10.1f%s\n", f, seconds, mb, s,
                   rc ? "  (failed)" : "");
            fflush(stdout);
            nftw(out, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
        }
    }
    if (photos) {
        static const struct { const char *name; int w, h, jpeg; } big[] = {
            {"9999x9999.png", 9999, 9999, 0}, {"7746x5164.jpg", 7746, 5164, 1}};
        size_t k;
        printf("%-16s %12s %10s\n", "photo (3 s GIF)", "peak RSS MB", "wall s");
        for (k = 0; k < sizeof big / sizeof big[0]; k++) {
            double mb, s;
            int rc;
            struct stat sb;
            char *args[] = {(char *)tool, "animate", photo, "-o", out, "-q", NULL};
            snprintf(photo, sizeof photo, "%s/%s", g_dir, big[k].name);
            snprintf(out, sizeof out, "%s/big.gif", g_dir);
            if (!write_big(FT_DATA_DIR "/astronaut.png", photo, big[k].w, big[k].h,
                           big[k].jpeg)) {
                printf("%-16s cannot make the fixture\n", big[k].name);
                continue;
            }
            stat(photo, &sb);
            rc = run(args, &mb, &s);
            printf("%-16s %12.0f %10.1f%s  (file %.0f KB)\n", big[k].name, mb, s,
                   rc ? "  (failed)" : "", sb.st_size / 1024.0);
            unlink(photo);
            unlink(out);
        }
    }
    nftw(g_dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
    return 0;
}
