/* Output safety of the tool: same-file refusal, signal clean-up. */
#ifndef FT_CLI_SAFETY_H
#define FT_CLI_SAFETY_H

/* At SIGINT / SIGTERM / SIGHUP / SIGXCPU, remove the library's temporary
 * files and folders and then die of the same signal; ignore SIGXFSZ (a
 * write over ulimit -f fails with EFBIG, reported like a full disk). Call
 * it first in main, before any thread starts: it blocks those signals
 * (every thread started later inherits the mask) and starts one thread
 * that takes them with sigwait and runs the clean-up there,
 * ft_output_stop, so that no other thread makes a file in a temporary
 * after it (a handler could not wait for them). A signal ignored at start
 * (nohup) stays ignored. Should that thread not start, handlers do the
 * clean-up (ft_output_remove_temps, async-signal-safe). */
void ft_cli_install_signal_cleanup(void);
/* A folder this run made (dir, copied; NULL forgets it): those signals
 * then also remove it if it is empty once the temporaries are removed. */
void ft_cli_remove_on_signal(const char *dir);
/* mkdir(dir, 0755) and, when it made the folder, ft_cli_remove_on_signal
 * (dir) in one step (a signal cannot come between them); 0 or -1 with
 * errno, as mkdir. */
int ft_cli_mkdir_removed_on_signal(const char *dir);
/* rmdir(dir) (only when empty) and forget the made folder, in one step. */
void ft_cli_rmdir_made(const char *dir);
/* While fn is set (NULL: no more), sig (one of the four) calls fn(sig)
 * instead of the clean-up and death: a command's own use of it (drive's
 * Ctrl-C ends the recording, serve's SIGINT / SIGTERM stop the server).
 * fn runs on the signal thread (in a handler in the fallback): it must be
 * short and async-signal-safe (an atomic store, sem_post), and call
 * nothing of this file. */
void ft_cli_on_signal(int sig, void (*fn)(int sig));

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
