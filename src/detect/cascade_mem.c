/* Releasing a cascade and its exact early-rejection bounds: shared by the
 * XML reader (the module facetoon-xml.so) and the compiled form. */
#include <string.h>

#include "core/ft_internal.h"
#include "detect/detect_internal.h"

void ft__cascade_free(ft__cascade *c)
{
    if (!c)
        return;
    ft__free(c->stages);
    ft__free(c->weaks);
    ft__free(c->nodes);
    ft__free(c->leaves);
    ft__free(c->subsets);
    ft__free(c->haar);
    ft__free(c->lbp);
    ft__free(c->rest_max);
    memset(c, 0, sizeof *c);
}

void ft__cascade_rest_max(ft__cascade *c)
{
    int si;
    for (si = 0; si < c->nstages; si++) {
        const ft__stage *stg = &c->stages[si];
        double acc = 0;
        int wi, k;
        for (wi = stg->nweak - 1; wi >= 0; wi--) {
            const ft__weak *wk = &c->weaks[stg->weak0 + wi];
            float mx = c->leaves[wk->leaf0];
            c->rest_max[stg->weak0 + wi] = (float)acc;
            for (k = 1; k <= wk->nnodes; k++)
                if (c->leaves[wk->leaf0 + k] > mx)
                    mx = c->leaves[wk->leaf0 + k];
            acc += mx;
        }
    }
}
