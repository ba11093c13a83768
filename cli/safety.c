/* Output safety of the tool: an output that is one of the inputs is
 * refused (device + inode: hard links and other spellings count); the
 * signal clean-up is in signals.c. */
#define _GNU_SOURCE
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "facetoon/output.h"
#include "cli.h"
#include "safety.h"

/* 1 when out names a folder (a frame folder: its path ends in '/' or it
 * is one) and file lies directly in it: writing the frames would replace
 * the folder's files. */
static int ft__inside_folder(const char *out, const char *file)
{
    struct stat so, sp;
    size_t n = strlen(out);
    const char *slash = strrchr(file, '/');
    char parent[4096];
    if (n == 0 || (stat(out, &so) != 0 && out[n - 1] != '/'))
        return 0;
    if (out[n - 1] != '/' && !S_ISDIR(so.st_mode))
        return 0;
    if (stat(out, &so) != 0)   /* a folder not made yet holds nothing */
        return 0;
    snprintf(parent, sizeof parent, "%.*s", slash ? (int)(slash - file) + 1 : 1,
             slash ? file : ".");
    return stat(parent, &sp) == 0 && sp.st_dev == so.st_dev && sp.st_ino == so.st_ino;
}

int ft_cli_check_outputs(const char *cmd, const char *const *outs, int nout,
                         const char *const *inputs, int n)
{
    int i, j;
    for (j = 0; j < nout; j++) {
        const char *out = outs[j];
        if (!out || strcmp(out, "-") == 0)
            continue;
        for (i = 0; i < n; i++) {
            if (!inputs[i] || strcmp(inputs[i], "-") == 0)
                continue;
            if (ft_cli_same_file(out, inputs[i]))
                return ft_cli_usage(cmd, "the output %s is the input %s: "
                                    "refusing to overwrite it", out, inputs[i]);
            if (ft__inside_folder(out, inputs[i]))
                return ft_cli_usage(cmd, "the input %s is in the output folder %s, "
                                    "whose files the frames replace: refusing", inputs[i],
                                    out);
        }
        for (i = 0; i < j; i++)
            if (outs[i] && strcmp(outs[i], "-") != 0 && ft_cli_same_file(out, outs[i]))
                return ft_cli_usage(cmd, "%s is given as two outputs: one would "
                                    "overwrite the other", out);
    }
    for (j = 0; j < nout; j++)
        if (outs[j] && strcmp(outs[j], "-") != 0)
            ft_output_remove_stale(outs[j]);
    return FT_EXIT_OK;
}

int ft_cli_check_output(const char *cmd, const char *out,
                        const char *const *inputs, int n)
{
    return ft_cli_check_outputs(cmd, &out, 1, inputs, n);
}
