/* Which method ft_shape_fit runs for a model and options: what a caller
 * needs to know before the fit (only the ASM uses the eye positions, so a
 * caller fitting with the cascade need not look for them). */
#include "ert_internal.h"

ft_fit_method ft_shape_fit_method(const ft_shape_model *m, const ft_fit_opts *opts)
{
    ft_fit_opts o;
    ft_status st;
    if (opts)
        o = *opts;
    else
        ft_fit_opts_init(&o);
    if (!m)
        return o.method == FT_FIT_ERT ? FT_FIT_ERT : FT_FIT_ASM;
    /* the choice ft_shape_fit makes (src/shape/ert_fit.c); FT_FIT_ERT asked
     * of a model without a cascade stays FT_FIT_ERT (the fit then fails) */
    if (ft__ert_wanted(m, &o, 0, &st) || st != FT_OK)
        return FT_FIT_ERT;
    return FT_FIT_ASM;
}
