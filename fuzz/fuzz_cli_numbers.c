/* Fuzz target: the CLI's strict number parsers (ft_cli_parse_int/float in
 * cli/common.c), which every subcommand uses for its option values.
 * Input: 2 bytes choosing the [lo, hi] range, then the option text. An
 * accepted value must lie in the range and be finite, and printing it and
 * parsing it again must give it back. */
#include <math.h>

#include "fuzz_common.h"
#include "cli.h"

static const long int_bounds[][2] = {
    {0, 0}, {1, 1000}, {-100, 100}, {0, 65535}, {-2147483647L - 1, 2147483647L},
    {0, 1}, {1, 240}, {-1, 10},
};
static const double float_bounds[][2] = {
    {0, 1}, {0.01, 100}, {-1e6, 1e6}, {0, 1e-9}, {-1, 1}, {1, 240},
    {-1e300, 1e300}, {0.5, 4},
};

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *s, again[64];
    long iv = 0x5a5a;
    double fv = -12345.0;
    const long *ib;
    const double *fb;

    if (size < 2 || size > 4096)
        return 0;
    ib = int_bounds[data[0] % (sizeof int_bounds / sizeof int_bounds[0])];
    fb = float_bounds[data[1] % (sizeof float_bounds / sizeof float_bounds[0])];
    s = malloc(size - 1);
    if (!s)
        return 0;
    memcpy(s, data + 2, size - 2);
    s[size - 2] = '\0';

    if (ft_cli_parse_int(s, ib[0], ib[1], &iv)) {
        long back = 0;
        FT_FUZZ_CHECK(iv >= ib[0] && iv <= ib[1]);
        snprintf(again, sizeof again, "%ld", iv);
        FT_FUZZ_CHECK(ft_cli_parse_int(again, ib[0], ib[1], &back) && back == iv);
    } else {
        FT_FUZZ_CHECK(iv == 0x5a5a); /* output untouched on failure */
    }
    if (ft_cli_parse_float(s, fb[0], fb[1], &fv)) {
        double back = 0;
        FT_FUZZ_CHECK(isfinite(fv) && fv >= fb[0] && fv <= fb[1]);
        snprintf(again, sizeof again, "%.17g", fv);
        FT_FUZZ_CHECK(ft_cli_parse_float(again, fb[0], fb[1], &back) &&
                      back == fv);
    } else {
        FT_FUZZ_CHECK(fv == -12345.0);
    }
    free(s);
    return 0;
}
