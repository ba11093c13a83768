/*
 * Replays fuzz inputs through LLVMFuzzerTestOneInput without libFuzzer, so
 * the committed corpora run as ordinary ctest tests in every build (gcc,
 * ASan, valgrind). Modelled on libvips fuzz/StandaloneFuzzTargetMain.c.
 *
 * Usage: fuzz_<name>_replay PATH...   (files, or folders whose regular
 * files are replayed in sorted order). Missing paths are ignored so that an
 * empty regression folder is fine; a run that replays nothing exits 77
 * (reported by ctest as skipped, never as passed).
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv) __attribute__((weak));

/* Inputs larger than this are skipped (libFuzzer runs use -max_len far
 * below it). */
#define REPLAY_MAX_BYTES ((size_t)16 << 20)

static int replay_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    uint8_t *buf;
    long n;
    if (!f) {
        fprintf(stderr, "replay: cannot open %s\n", path);
        return -1;
    }
    if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 ||
        (size_t)n > REPLAY_MAX_BYTES || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        fprintf(stderr, "replay: skipping %s (unreadable or too large)\n", path);
        return 0;
    }
    /* Exact-size heap copy so ASan sees any read past the end. */
    buf = malloc(n ? (size_t)n : 1);
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        fclose(f);
        fprintf(stderr, "replay: cannot read %s\n", path);
        return -1;
    }
    fclose(f);
    LLVMFuzzerTestOneInput(buf, (size_t)n);
    free(buf);
    return 1;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int replay_dir(const char *dir, long *count)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char **names = NULL;
    size_t n = 0, cap = 0, i;
    int rc = 0;
    if (!d)
        return -1;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        if (n == cap) {
            char **nn;
            cap = cap ? cap * 2 : 64;
            nn = realloc(names, cap * sizeof *names);
            if (!nn) {
                rc = -1;
                break;
            }
            names = nn;
        }
        names[n] = malloc(strlen(dir) + strlen(e->d_name) + 2);
        if (!names[n]) {
            rc = -1;
            break;
        }
        sprintf(names[n], "%s/%s", dir, e->d_name);
        n++;
    }
    closedir(d);
    if (n)
        qsort(names, n, sizeof *names, cmp_str);
    for (i = 0; i < n; i++) {
        struct stat st;
        if (rc == 0 && stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
            int r = replay_file(names[i]);
            if (r < 0)
                rc = -1;
            else
                *count += r;
        }
        free(names[i]);
    }
    free(names);
    return rc;
}

int main(int argc, char **argv)
{
    long count = 0;
    int i, n = argc - 1;
    char **paths = calloc((size_t)(n > 0 ? n : 1), sizeof *paths);
    if (!paths)
        return 1;
    /* absolute paths first: a target's initialiser may change folder */
    for (i = 0; i < n; i++)
        paths[i] = realpath(argv[i + 1], NULL); /* NULL when missing */
    if (LLVMFuzzerInitialize)
        LLVMFuzzerInitialize(&argc, &argv);
    for (i = 0; i < n; i++) {
        struct stat st;
        int rc = 0;
        if (!paths[i] || stat(paths[i], &st) != 0)
            continue;
        if (S_ISDIR(st.st_mode))
            rc = replay_dir(paths[i], &count);
        else if (replay_file(paths[i]) < 0)
            rc = -1;
        else
            count++;
        if (rc != 0)
            return 1;
    }
    for (i = 0; i < n; i++)
        free(paths[i]);
    free(paths);
    printf("replayed %ld inputs\n", count);
    if (count == 0)
        printf("SKIP: no inputs to replay\n");
    return count > 0 ? 0 : 77;
}
