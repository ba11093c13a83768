/* Output safety of the tool: an output that is one of the inputs is
 * refused (device + inode: hard links and other spellings count), and a
 * signal removes the temporaries of the writes in progress. */
#define _GNU_SOURCE
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "facetoon/output.h"
#include "cli.h"
#include "safety.h"

static void ft__on_signal(int sig)
{
    /* only async-signal-safe calls: unlink/rmdir, signal, raise */
    ft_output_remove_temps();
    signal(sig, SIG_DFL);
    raise(sig);
}

void ft_cli_install_signal_cleanup(void)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    struct sigaction sa;
    size_t i;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = ft__on_signal;
    sigfillset(&sa.sa_mask); /* no second handler runs inside the first */
    for (i = 0; i < sizeof sigs / sizeof sigs[0]; i++) {
        struct sigaction old;
        /* a signal ignored by the parent (nohup) stays ignored */
        if (sigaction(sigs[i], NULL, &old) == 0 && old.sa_handler == SIG_IGN)
            continue;
        sigaction(sigs[i], &sa, NULL);
    }
}

/* 1 when a and b name the same file: the same device and inode when both
 * exist; when one does not exist yet, the same folder (device + inode) and
 * the same last component. */
static int ft__same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    int ea = stat(a, &sa) == 0, eb = stat(b, &sb) == 0;
    if (ea && eb)
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    if (ea != eb)
        return 0;
    {
        const char *na = strrchr(a, '/'), *nb = strrchr(b, '/');
        char da[4096], db[4096];
        snprintf(da, sizeof da, "%.*s", na ? (int)(na - a) + 1 : 1, na ? a : ".");
        snprintf(db, sizeof db, "%.*s", nb ? (int)(nb - b) + 1 : 1, nb ? b : ".");
        na = na ? na + 1 : a;
        nb = nb ? nb + 1 : b;
        return strcmp(na, nb) == 0 && stat(da, &sa) == 0 && stat(db, &sb) == 0 &&
               sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    }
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
            if (ft__same_file(out, inputs[i]))
                return ft_cli_usage(cmd, "the output %s is the input %s: "
                                    "refusing to overwrite it", out, inputs[i]);
        }
        for (i = 0; i < j; i++)
            if (outs[i] && strcmp(outs[i], "-") != 0 && ft__same_file(out, outs[i]))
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
