/* Output safety of the tool: same-file refusal, signal clean-up. */
#ifndef FT_CLI_SAFETY_H
#define FT_CLI_SAFETY_H

/* Install SIGINT / SIGTERM / SIGHUP / SIGXCPU handlers that remove the
 * library's temporary files and folders (ft_output_remove_temps,
 * async-signal-safe) and then die of the same signal; ignore SIGXFSZ (a
 * write over ulimit -f fails with EFBIG, reported like a full disk). */
void ft_cli_install_signal_cleanup(void);
/* A folder this run made (dir, copied; NULL forgets it): those signals
 * then also remove it if it is empty once the temporaries are removed. */
void ft_cli_remove_on_signal(const char *dir);

/* When out is the same file (device + inode) as one of the n inputs
 * (NULL entries skipped), print a usage error for cmd
 * and return FT_EXIT_USAGE; else remove stale temporaries of earlier,
 * killed runs next to out and return FT_EXIT_OK. */
int ft_cli_check_output(const char *cmd, const char *out,
                        const char *const *inputs, int n);
/* 1 when a and b name the same file: the same device and inode, or, for
 * files not made yet, the same folder and name. */
int ft_cli_same_file(const char *a, const char *b);

/* The same for nout outputs (NULL entries skipped), which must also be
 * different files from each other (a file that does not exist yet counts
 * by its folder and name). */
int ft_cli_check_outputs(const char *cmd, const char *const *outs, int nout,
                         const char *const *inputs, int n);

#endif
