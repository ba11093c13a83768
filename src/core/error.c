#include "facetoon/core.h"

static const char *const ft__messages[] = {
#define FT__STATUS_MSG(name, msg) msg,
    FT_STATUS_LIST(FT__STATUS_MSG)
#undef FT__STATUS_MSG
};

const char *ft_strerror(ft_status st)
{
    if ((int)st < 0 || (int)st >= (int)FT_STATUS_COUNT)
        return "unknown error";
    return ft__messages[st];
}

const char *ft_version(void)
{
    return FT_VERSION_STRING;
}
