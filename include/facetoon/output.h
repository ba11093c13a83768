/*
 * facetoon/output.h - safe output files: what every writer of the project
 * (ft_write_file_atomic, the animation writers) writes through.
 *
 *  - A regular file (or an absent path) is written to a temporary file in
 *    the same folder, named ".facetoon-<pid>-XXXXXX" (short: a 255-byte
 *    output name works), which is fsync'ed and renamed over the path only
 *    on ft_output_commit: the path never holds a partial file.
 *  - A new file gets 0666 minus the umask; a replaced file keeps its mode
 *    (and, when the process may, its owner).
 *  - A symlink to an existing file or folder stays a link: its target is
 *    what is replaced (the temporary is made next to the target). A
 *    dangling link is replaced by the new file.
 *  - "-" is stdout; an existing character device or FIFO (/dev/null, a
 *    named pipe) is opened and written directly, never renamed over; any
 *    other non-regular path (block device, socket, a folder for a file) is
 *    refused with FT_ERR_IO and a one-line detail.
 *  - A FOLDER output (PNG frame sets) is a temporary folder renamed into
 *    place; an existing folder at the path (already checked by the caller)
 *    is exchanged with it in one step (renameat2 RENAME_EXCHANGE; where the
 *    file system has none, moved aside first) and its frame_NNNNN.png files
 *    removed afterwards. Deleted meanwhile, the new folder just takes the
 *    name; replaced by anything but a folder, the commit fails and leaves
 *    it. A folder whose frame files (as ft_output_set_frames counted them)
 *    are not all there at the commit, removed while they were written, is
 *    refused too.
 *
 * Every temporary file and folder is recorded in a fixed table until it is
 * committed or aborted. A program that ends on a signal removes them with
 * ft_output_stop() on a thread that takes the signals (sigwait, every other
 * thread blocking them): no file is made in a temporary after it, so none
 * is left even while other threads write. ft_output_remove_temps() is the
 * async-signal-safe sweep for a signal handler before _exit; a file another
 * thread makes meanwhile can stay. ft_output_remove_stale() removes
 * temporary files of this naming left by processes that no longer exist (a
 * SIGKILL leaves at most one).
 */
#ifndef FACETOON_OUTPUT_H
#define FACETOON_OUTPUT_H

#include "facetoon/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ft_output ft_output;

typedef enum ft_output_kind {
    FT_OUTPUT_FILE = 0,
    FT_OUTPUT_FOLDER = 1 /* a folder of frame_NNNNN.png */
} ft_output_kind;

/* Open path for writing. On failure ft_last_error() gives a one-line reason ("cannot create a file next to x: Permission denied",
 * "/dev/sda is not a regular file, a character device or a FIFO", ...).
 * Errors: FT_ERR_INVALID_ARG (NULL, empty path, "-" for a folder),
 * FT_ERR_IO, FT_ERR_NOMEM. */
FT_API FT_NODISCARD ft_status ft_output_open(const char *path, ft_output_kind kind,
                                             ft_output **out);
/* A seekable, registered scratch file in $TMPDIR (or /tmp), removed by
 * ft_output_abort (or by ft_output_remove_temps); for writers that must
 * seek but write to a pipe. */
FT_API FT_NODISCARD ft_status ft_output_open_scratch(ft_output **out);
/* The file descriptor being written (FILE outputs). */
FT_API int ft_output_fd(const ft_output *o);
/* The file-system path being written: the temporary file or folder, or for
 * a direct output (stdout, device, FIFO) NULL. */
FT_API const char *ft_output_temp_path(const ft_output *o);
/* 1 when the output is written directly (stdout, device, FIFO). */
FT_API int ft_output_is_direct(const ft_output *o);
/* Write all of buf (retries short writes). FT_ERR_IO with errno kept and
 * ft_last_error() "cannot write <path>: <reason>" (the path as given). */
FT_API FT_NODISCARD ft_status ft_output_write(ft_output *o, const void *buf,
                                              size_t len);
/* FOLDER outputs: frames frame_00000.png .. frame_<n-1> now exist in the
 * temporary folder (so that ft_output_remove_temps can remove them). */
FT_API void ft_output_set_frames(ft_output *o, int n);
/* Make the output final (fsync, mode, rename) and free o (also on
 * failure, when nothing is left at the path that was not there before).
 * Detail (ft_last_error) as for open. */
FT_API FT_NODISCARD ft_status ft_output_commit(ft_output *o);
/* Drop the output: the temporary file or folder is removed; free o.
 * NULL is a no-op. */
FT_API void ft_output_abort(ft_output *o);

/* Remove every registered temporary file and folder now. Async-signal-
 * safe (only unlink and rmdir); the writes they belonged to then fail. A
 * file or temporary that another thread makes while it runs (or after) is
 * not removed: see ft_output_stop. */
FT_API void ft_output_remove_temps(void);
/* For a program about to end on a signal: remove every registered
 * temporary file and folder, and let no thread make one again. It waits
 * for such a step in progress on another thread (a system call or two),
 * and from then on, for the rest of the process, a thread that would make
 * a temporary, make a file in one (the frame files, the MP4/WebM muxer's
 * open) or rename one into place (ft_output_open, ft_output_commit, the
 * writers) waits instead, without failing or reporting anything. So call
 * it on the thread that took the signal (sigwait, every other thread
 * blocking it; not in a handler: it takes a lock) and then end the process
 * (raise the signal with its default action, or _exit). Calling it again on
 * that thread does nothing. */
FT_API void ft_output_stop(void);
/* Remove ".facetoon-<pid>-*" files and folders next to path ("-": in
 * $TMPDIR) whose process is gone and whose owner is this user. Returns how
 * many were removed. */
FT_API int ft_output_remove_stale(const char *path);

#ifdef __cplusplus
}
#endif
#endif
