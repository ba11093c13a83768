/* facetoon: command-line entry point and subcommand dispatch. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "safety.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} ft_cli_cmd;

static const ft_cli_cmd ft_cli_cmds[] = {
    {"demo", ft_cmd_demo, "animate the built-in sample portrait"},
    {"detect", ft_cmd_detect, "find faces: x y w h score per face"},
    {"landmarks", ft_cmd_landmarks, "locate the 68 landmarks of a face"},
    {"render", ft_cmd_render, "render one still with an expression"},
    {"animate", ft_cmd_animate, "render a looping animation"},
    {"drive", ft_cmd_drive, "animate a portrait from a performer's video or webcam"},
    {"caricature", ft_cmd_caricature, "exaggerate a face like a caricature"},
    {"train-shape", ft_cmd_train_shape, "train the landmark models (ASM + regression trees)"},
    {"serve", ft_cmd_serve, "a local web studio with live sliders and export"},
};
#define FT_NCMDS (sizeof ft_cli_cmds / sizeof ft_cli_cmds[0])

static void ft_cli_help(FILE *f)
{
    size_t i;
    fprintf(f,
            "Usage: facetoon COMMAND [OPTIONS] ...\n"
            "Turn one photo of a face into a looping cartoon animation.\n\n"
            "Commands:\n");
    for (i = 0; i < FT_NCMDS; i++)
        fprintf(f, "  %-12s %s\n", ft_cli_cmds[i].name, ft_cli_cmds[i].summary);
    fprintf(f,
            "\nOptions:\n"
            "  -h, --help     show this help\n"
            "  -V, --version  show the version\n\n"
            "'facetoon COMMAND --help' describes a command's options.\n"
            "Exit status: 0 success, 1 runtime failure, 2 usage error.\n");
}

/* What went to stdout (the help, the version, detect's boxes, landmarks'
 * points) must have reached it: a closed or full stdout is a failure. */
static int ft__stdout_done(int rc)
{
    if (fflush(stdout) == 0 && !ferror(stdout))
        return rc;
    if (rc == FT_EXIT_OK) {
        fprintf(ft_cli_stderr(), "facetoon: cannot write to stdout: %s\n",
                errno ? strerror(errno) : "write error");
        return FT_EXIT_FAIL;
    }
    return rc;
}

static int ft__main(int argc, char **argv);

int main(int argc, char **argv)
{
    return ft__stdout_done(ft__main(argc, argv));
}

static int ft__main(int argc, char **argv)
{
    size_t i;
    /* OpenBLAS (loaded with LAPACKE on the first shape fit, and by some of
     * FFmpeg's dependencies) starts worker threads that, once the address
     * space is exhausted (ulimit -v), retry their 128 MB buffer mmap forever
     * and hang the process at exit. The fit's matrices are small (OpenBLAS
     * runs them on one thread anyway): no workers. A value the user set is
     * kept. */
    setenv("OPENBLAS_NUM_THREADS", "1", 0);
    /* one line per failure: libraries' own stderr lines are kept, not
     * printed, and folded into the failure line they explain */
    ft_cli_stderr_redirect();
    ft_cli_install_signal_cleanup();
    if (argc < 2) {
        ft_cli_help(ft_cli_stderr());
        return FT_EXIT_USAGE;
    }
    if (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0 ||
        strcmp(argv[1], "help") == 0) {
        ft_cli_help(stdout);
        return FT_EXIT_OK;
    }
    if (strcmp(argv[1], "-V") == 0 || strcmp(argv[1], "--version") == 0) {
        printf("facetoon %s (libfacetoon %s)\n", FT_VERSION_STRING, ft_version());
        return FT_EXIT_OK;
    }
    for (i = 0; i < FT_NCMDS; i++)
        if (strcmp(argv[1], ft_cli_cmds[i].name) == 0)
            return ft_cli_cmds[i].run(argc - 1, argv + 1);
    if (argv[1][0] == '-')
        fprintf(ft_cli_stderr(), "facetoon: unknown option '%s' (see 'facetoon --help')\n",
                argv[1]);
    else
        fprintf(ft_cli_stderr(), "facetoon: unknown command '%s' (see 'facetoon --help')\n",
                argv[1]);
    return FT_EXIT_USAGE;
}
