/* Fuzz target: the subcommands' command-line parsing, in process. Input:
 * byte 0 picks a subcommand (detect, landmarks, caricature, render,
 * animate), the rest is its argument list split at NUL bytes. The fuzzer
 * runs in an empty scratch folder and arguments naming other places ('/'
 * anywhere, or "-" for stdin) are refused, so every input file is missing
 * and a command stops at the latest when it opens one: what is fuzzed is
 * the option parsing and validation before it. A command must return 0, 1
 * or 2 and never crash or leak (LeakSanitizer runs at every input's end in
 * libFuzzer's -detect_leaks mode). Run with -close_fd_mask=3 to silence
 * the usage messages. demo and train-shape are not fuzzed: they read the
 * built-in sample photo / the 300-W folder by absolute path. */
#define _GNU_SOURCE
#include <stdlib.h>
#include <unistd.h>

#include "fuzz_common.h"
#include "cli.h"

#define MAX_ARGS 24

typedef int (*cmd_fn)(int, char **);

static const struct {
    const char *name;
    cmd_fn run;
} cmds[] = {
    {"detect", ft_cmd_detect},       {"landmarks", ft_cmd_landmarks},
    {"caricature", ft_cmd_caricature}, {"render", ft_cmd_render},
    {"animate", ft_cmd_animate},
};

static char scratch[] = "/tmp/ft_fuzz_cli_XXXXXX";

static void remove_scratch(void)
{
    if (chdir("/") == 0)
        (void)rmdir(scratch); /* empty unless a command wrote a file */
}

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    if (!mkdtemp(scratch) || chdir(scratch) != 0)
        abort();
    atexit(remove_scratch);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *buf, *argv[MAX_ARGS + 2];
    int argc = 1, rc;
    size_t i, start;
    const size_t ncmds = sizeof cmds / sizeof cmds[0];

    if (size < 1 || size > 2048)
        return 0;
    buf = malloc(size + 1);
    if (!buf)
        return 0;
    memcpy(buf, data, size);
    buf[size] = '\0';
    argv[0] = (char *)cmds[(uint8_t)buf[0] % ncmds].name;
    for (start = i = 1; i <= size && argc <= MAX_ARGS; i++) {
        if (buf[i] != '\0')
            continue;
        argv[argc] = buf + start;
        if (strchr(argv[argc], '/') || strcmp(argv[argc], "-") == 0) {
            free(buf);
            return 0;
        }
        argc++;
        start = i + 1;
    }
    argv[argc] = NULL;
    rc = cmds[(uint8_t)buf[0] % ncmds].run(argc, argv);
    FT_FUZZ_CHECK(rc == 0 || rc == 1 || rc == 2);
    free(buf);
    return 0;
}
