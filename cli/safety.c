/* Output safety of the tool: an output that is one of the inputs is
 * refused (device + inode: hard links and other spellings count), and a
 * signal removes the temporaries of the writes in progress. */
#define _GNU_SOURCE
#include <signal.h>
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

int ft_cli_check_output(const char *cmd, const char *out,
                        const char *const *inputs, int n)
{
    struct stat so, si;
    int i;
    if (!out || strcmp(out, "-") == 0)
        return FT_EXIT_OK;
    if (stat(out, &so) == 0) {
        for (i = 0; i < n; i++) {
            if (!inputs[i] || strcmp(inputs[i], "-") == 0)
                continue;
            if (stat(inputs[i], &si) == 0 && si.st_dev == so.st_dev &&
                si.st_ino == so.st_ino)
                return ft_cli_usage(cmd, "the output %s is the input %s: "
                                    "refusing to overwrite it", out, inputs[i]);
        }
    }
    ft_output_remove_stale(out);
    return FT_EXIT_OK;
}
