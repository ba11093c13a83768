/* Fuzz target: the expression-mix parser behind `--expr` on the command
 * line (ft_expr_mix_parse, "happiness=0.8,surprise=0.2"). Input: the option
 * text. An accepted mix has finite weights in [0, FT_EXPR_MAX_WEIGHT] and
 * gives finite rig parameters. */
#include <math.h>

#include "fuzz_common.h"
#include "facetoon/expr.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *s;
    ft_expr_mix mix;
    ft_rig_params p;
    ft_status st;
    int i;

    if (size > 4096)
        return 0;
    s = malloc(size + 1);
    if (!s)
        return 0;
    memcpy(s, data, size);
    s[size] = '\0';
    st = ft_expr_mix_parse(s, &mix);
    ft_fuzz_check_status(st);
    if (st != FT_OK)
        ft_fuzz_check_error();
    if (st == FT_OK) {
        const float *f = (const float *)&p;
        size_t k;
        for (i = 0; i < FT_EXPR_COUNT; i++)
            FT_FUZZ_CHECK(isfinite(mix.w[i]) && mix.w[i] >= 0.0f &&
                          mix.w[i] <= FT_EXPR_MAX_WEIGHT);
        memset(&p, 0, sizeof p);
        ft_expr_to_params(&mix, &p);
        for (k = 0; k < sizeof p / sizeof(float); k++)
            FT_FUZZ_CHECK(isfinite(f[k]));
    }
    free(s);
    return 0;
}
