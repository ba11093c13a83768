/* Whether two paths name one file (device + inode, or folder + name for a
 * file not made yet): the tool's output-is-an-input checks. */
#define _GNU_SOURCE
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "safety.h"

/* 1 when a and b name the same file: the same device and inode when both
 * exist; when one does not exist yet, the same folder (device + inode) and
 * the same last component. */
int ft_cli_same_file(const char *a, const char *b)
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
