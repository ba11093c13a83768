#include "facetoon/core.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "core/ft_internal.h"

static const char *const ft__messages[] = {
#define FT__STATUS_MSG(name, msg) msg,
    FT_STATUS_LIST(FT__STATUS_MSG)
#undef FT__STATUS_MSG
};

/* The calling thread's detail of its last failed call (ft_last_error). */
static _Thread_local char ft__last_error[FT__ERR_CAP];
/* Bumped at every change of it (ft__fail_new tells a call that set it). */
static _Thread_local unsigned ft__last_error_seq;

const char *ft_strerror(ft_status st)
{
    if ((int)st < 0 || (int)st >= (int)FT_STATUS_COUNT)
        return "unknown error";
    return ft__messages[st];
}

const char *ft_last_error(void)
{
    return ft__last_error;
}

/* The detail is one line: a line break in it (a file name may hold one)
 * becomes a space. */
static void ft__one_line(char *s)
{
    for (; *s; s++)
        if (*s == '\n' || *s == '\r')
            *s = ' ';
}

ft_status ft__fail(ft_status st, const char *fmt, ...)
{
    va_list ap;
    if (st == FT_OK)
        return st;
    va_start(ap, fmt);
    vsnprintf(ft__last_error, sizeof ft__last_error, fmt, ap);
    va_end(ap);
    ft__one_line(ft__last_error);
    ft__last_error_seq++;
    return st;
}

ft_status ft__fail_detail(ft_status st, const char *detail)
{
    if (st == FT_OK)
        return st;
    if (!detail || !*detail)
        detail = ft_strerror(st);
    if (detail != ft__last_error)
        snprintf(ft__last_error, sizeof ft__last_error, "%s", detail);
    ft__one_line(ft__last_error);
    ft__last_error_seq++;
    return st;
}

ft_status ft__fail_status(ft_status st)
{
    return ft__fail_detail(st, NULL);
}

unsigned ft__error_seq(void)
{
    return ft__last_error_seq;
}

ft_status ft__fail_new(ft_status st, unsigned seq)
{
    if (st != FT_OK && seq == ft__last_error_seq)
        ft__fail_detail(st, NULL);
    return st;
}

void ft__error_clear(void)
{
    ft__last_error[0] = '\0';
}

const char *ft_version(void)
{
    return FT_VERSION_STRING;
}
