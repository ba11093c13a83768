/* File descriptors the library opens are never 0, 1 or 2. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fcntl.h>
#include <unistd.h>

#include "ft_internal.h"

int ft__fd_above_std(int fd)
{
    int moved, e;
    if (fd < 0 || fd > 2)
        return fd;
    moved = fcntl(fd, F_DUPFD_CLOEXEC, 3);
    e = errno;
    close(fd);
    errno = e;
    return moved;
}
