/* OpenCV cascade XML ("new" format, as written by opencv_traincascade and
 * shipped in opencv-data) -> ft__cascade.
 *
 * Layout read here:
 *   <opencv_storage><cascade>
 *     <stageType>BOOST</stageType> <featureType>HAAR|LBP</featureType>
 *     <height>H</height> <width>W</width>
 *     <featureParams><maxCatCount>0|256</maxCatCount></featureParams>
 *     <stageNum>N</stageNum>           (optional cross-check)
 *     <stages><_> <stageThreshold>t</stageThreshold>
 *                 <weakClassifiers><_> <internalNodes>..</internalNodes>
 *                                      <leafValues>..</leafValues></_>..
 *     <features><_> HAAR: <rects><_>x y w h weight</_>..</rects> [<tilted>1</tilted>]
 *                   LBP:  <rect>x y w h</rect>
 * internalNodes holds per node: left right featureIdx threshold (HAAR) or
 * left right featureIdx subset[8] (LBP). Every count and index is checked; a
 * malformed file yields FT_ERR_CORRUPT and a one-line detail.
 *
 * This is the module facetoon-xml.so (with cascade_mem.c and core/alloc.c):
 * libfacetoon loads it, and libxml2 with it, only when a cascade has no
 * compiled form (detect/cascade_bin.c) or comes from memory
 * (detect/cascade_load.c); its one export returns the parser. */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include <libxml/parser.h>
#include <libxml/tree.h>

#include "core/ft_internal.h"
#include "detect/cascade_xml_api.h"
#include "detect/detect_internal.h"

#define FT__THRESHOLD_EPS 1e-5f /* OpenCV lowers every stage threshold by it */

static pthread_once_t ft__xml_once = PTHREAD_ONCE_INIT;

static void ft__xml_init(void)
{
    xmlInitParser();
}

/* ---- small helpers ------------------------------------------------------ */

static int ft__is(const xmlNode *n, const char *name)
{
    return n && n->type == XML_ELEMENT_NODE &&
           xmlStrcmp(n->name, (const xmlChar *)name) == 0;
}

static xmlNode *ft__child(const xmlNode *n, const char *name)
{
    xmlNode *c;
    if (!n)
        return NULL;
    for (c = n->children; c; c = c->next)
        if (ft__is(c, name))
            return c;
    return NULL;
}

static xmlNode *ft__first_elem(xmlNode *c)
{
    while (c && c->type != XML_ELEMENT_NODE)
        c = c->next;
    return c;
}

static xmlNode *ft__next_elem(xmlNode *c)
{
    return c ? ft__first_elem(c->next) : NULL;
}

static size_t ft__count_elems(const xmlNode *n)
{
    size_t k = 0;
    xmlNode *c;
    for (c = ft__first_elem(n ? n->children : NULL); c; c = ft__next_elem(c))
        k++;
    return k;
}

/* A cursor over the whitespace-separated numbers of an element's text. */
typedef struct ft__nums {
    xmlChar *text;
    const char *p;
} ft__nums;

static int ft__nums_open(ft__nums *s, const xmlNode *n)
{
    s->text = n ? xmlNodeGetContent(n) : NULL;
    s->p = s->text ? (const char *)s->text : NULL;
    return s->p != NULL;
}

static void ft__nums_close(ft__nums *s)
{
    if (s->text)
        xmlFree(s->text);
    s->text = NULL;
    s->p = NULL;
}

static void ft__skip_ws(ft__nums *s)
{
    while (*s->p == ' ' || *s->p == '\t' || *s->p == '\n' || *s->p == '\r')
        s->p++;
}

static int ft__nums_done(ft__nums *s)
{
    ft__skip_ws(s);
    return *s->p == '\0';
}

/* Count the tokens left, without consuming them. */
static size_t ft__nums_count(const ft__nums *s)
{
    const char *p = s->p;
    size_t k = 0;
    while (*p) {
        while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
            p++;
        if (!*p)
            break;
        k++;
        while (*p && *p != ' ' && *p != '\t' && *p != '\n' && *p != '\r')
            p++;
    }
    return k;
}

static int ft__nums_double(ft__nums *s, double *v)
{
    char *end;
    ft__skip_ws(s);
    if (!*s->p)
        return 0;
    errno = 0;
    *v = strtod(s->p, &end);
    if (end == s->p || errno == ERANGE || !isfinite(*v) || fabs(*v) > 1e30)
        return 0;
    if (*end && *end != ' ' && *end != '\t' && *end != '\n' && *end != '\r')
        return 0;
    s->p = end;
    return 1;
}

static int ft__nums_int(ft__nums *s, long lo, long hi, int32_t *v)
{
    double d;
    if (!ft__nums_double(s, &d) || d != floor(d) || d < (double)lo ||
        d > (double)hi)
        return 0;
    *v = (int32_t)d;
    return 1;
}

/* The single integer held by element `name` under n. */
static int ft__elem_int(const xmlNode *n, const char *name, long lo, long hi,
                        int32_t *v)
{
    ft__nums s;
    int ok;
    if (!ft__nums_open(&s, ft__child(n, name)))
        return 0;
    ok = ft__nums_int(&s, lo, hi, v) && ft__nums_done(&s);
    ft__nums_close(&s);
    return ok;
}

static int ft__elem_text_is(const xmlNode *n, const char *name,
                            const char *want)
{
    xmlChar *t;
    const char *p;
    size_t k = strlen(want);
    int ok;
    if (!ft__child(n, name))
        return -1;
    t = xmlNodeGetContent(ft__child(n, name));
    if (!t)
        return 0;
    p = (const char *)t;
    while (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r')
        p++;
    ok = strncmp(p, want, k) == 0;
    if (ok) {
        p += k;
        while (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r')
            p++;
        ok = *p == '\0';
    }
    xmlFree(t);
    return ok;
}

/* Growable array with overflow-checked doubling. */
static int ft__grow(void **p, size_t *cap, size_t need, size_t elem)
{
    size_t ncap, bytes;
    void *q;
    if (need <= *cap)
        return 1;
    ncap = *cap ? *cap : 64;
    while (ncap < need) {
        if (ncap > SIZE_MAX / 2)
            return 0;
        ncap *= 2;
    }
    if (!ft__mul_size(ncap, elem, &bytes))
        return 0;
    q = ft__realloc(*p, bytes);
    if (!q)
        return 0;
    *p = q;
    *cap = ncap;
    return 1;
}

#define FT__FAIL(code, ...)                                                   \
    do {                                                                      \
        ft__set_detail(detail, cap, __VA_ARGS__);                             \
        st = (code);                                                          \
        goto done;                                                            \
    } while (0)

/* ---- stages -------------------------------------------------------------- */

static ft_status ft__parse_stages(const xmlNode *stages, ft__cascade *c,
                                  int subset_words, char *detail, size_t cap)
{
    ft_status st = FT_OK;
    size_t ncap_nodes = 0, ncap_leaves = 0, ncap_weaks = 0, ncap_subsets = 0;
    size_t nstages = ft__count_elems(stages), si;
    int node_step = 3 + (subset_words ? subset_words : 1);
    xmlNode *sn;
    ft__nums s = {0};

    if (nstages == 0)
        FT__FAIL(FT_ERR_CORRUPT, "cascade has no stages");
    if (nstages > FT__CASCADE_MAX_STAGES)
        FT__FAIL(FT_ERR_CORRUPT, "cascade has too many stages (%zu)", nstages);
    c->stages = ft__calloc(nstages, sizeof *c->stages);
    if (!c->stages)
        FT__FAIL(FT_ERR_NOMEM, "out of memory for %zu stages", nstages);
    c->stumps = 1;

    for (si = 0, sn = ft__first_elem(stages->children); sn;
         si++, sn = ft__next_elem(sn)) {
        ft__stage *stg = &c->stages[si];
        xmlNode *weaks = ft__child(sn, "weakClassifiers"), *wn;
        double thr;
        if (!ft__nums_open(&s, ft__child(sn, "stageThreshold")) ||
            !ft__nums_double(&s, &thr) || !ft__nums_done(&s))
            FT__FAIL(FT_ERR_CORRUPT, "stage %zu: missing or bad stageThreshold",
                     si);
        ft__nums_close(&s);
        if (!weaks || ft__count_elems(weaks) == 0)
            FT__FAIL(FT_ERR_CORRUPT, "stage %zu: no weakClassifiers", si);
        stg->threshold = (float)thr - FT__THRESHOLD_EPS;
        stg->weak0 = c->nweaks;
        for (wn = ft__first_elem(weaks->children); wn; wn = ft__next_elem(wn)) {
            size_t ntok, nnodes, k;
            ft__weak *wk;
            if (c->nweaks >= FT__CASCADE_MAX_WEAKS)
                FT__FAIL(FT_ERR_CORRUPT, "cascade has too many weak classifiers");
            if (!ft__nums_open(&s, ft__child(wn, "internalNodes")))
                FT__FAIL(FT_ERR_CORRUPT, "stage %zu: weak classifier without "
                         "internalNodes", si);
            ntok = ft__nums_count(&s);
            if (ntok == 0 || ntok % (size_t)node_step != 0)
                FT__FAIL(FT_ERR_CORRUPT, "stage %zu: internalNodes holds %zu "
                         "numbers, not a multiple of %d", si, ntok, node_step);
            nnodes = ntok / (size_t)node_step;
            if (nnodes > FT__CASCADE_MAX_TREE_NODES)
                FT__FAIL(FT_ERR_CORRUPT, "stage %zu: tree of %zu nodes is too "
                         "large", si, nnodes);
            if (!ft__grow((void **)&c->weaks, &ncap_weaks, (size_t)c->nweaks + 1,
                          sizeof *c->weaks) ||
                !ft__grow((void **)&c->nodes, &ncap_nodes,
                          (size_t)c->nnodes + nnodes, sizeof *c->nodes) ||
                !ft__grow((void **)&c->leaves, &ncap_leaves,
                          (size_t)c->nleaves + nnodes + 1, sizeof *c->leaves) ||
                (subset_words &&
                 !ft__grow((void **)&c->subsets, &ncap_subsets,
                           ((size_t)c->nnodes + nnodes) * (size_t)subset_words,
                           sizeof *c->subsets)))
                FT__FAIL(FT_ERR_NOMEM, "out of memory reading the cascade");
            wk = &c->weaks[c->nweaks];
            wk->node0 = c->nnodes;
            wk->nnodes = (int32_t)nnodes;
            wk->leaf0 = c->nleaves;
            for (k = 0; k < nnodes; k++) {
                ft__dnode *nd = &c->nodes[c->nnodes + (int)k];
                int j;
                if (!ft__nums_int(&s, -(long)nnodes, (long)nnodes - 1, &nd->left) ||
                    !ft__nums_int(&s, -(long)nnodes, (long)nnodes - 1, &nd->right) ||
                    !ft__nums_int(&s, 0, FT__CASCADE_MAX_FEATURES - 1,
                                  &nd->feature))
                    FT__FAIL(FT_ERR_CORRUPT, "stage %zu: bad node %zu (child "
                             "or feature index out of range)", si, k);
                /* child nodes must come later in the list: no cycles */
                if ((nd->left > 0 && (size_t)nd->left <= k) ||
                    (nd->right > 0 && (size_t)nd->right <= k))
                    FT__FAIL(FT_ERR_CORRUPT, "stage %zu: node %zu points "
                             "backwards", si, k);
                if (subset_words) {
                    int32_t *sub = &c->subsets[(size_t)(c->nnodes + (int)k) *
                                               (size_t)subset_words];
                    for (j = 0; j < subset_words; j++)
                        if (!ft__nums_int(&s, INT32_MIN, INT32_MAX, &sub[j]))
                            FT__FAIL(FT_ERR_CORRUPT, "stage %zu: bad LBP subset",
                                     si);
                    nd->threshold = 0.f;
                } else {
                    double t;
                    if (!ft__nums_double(&s, &t))
                        FT__FAIL(FT_ERR_CORRUPT, "stage %zu: bad node threshold",
                                 si);
                    nd->threshold = (float)t;
                }
                if (nnodes != 1 || nd->left != 0 || nd->right != -1)
                    c->stumps = 0;
            }
            ft__nums_close(&s);
            if (!ft__nums_open(&s, ft__child(wn, "leafValues")) ||
                ft__nums_count(&s) != nnodes + 1)
                FT__FAIL(FT_ERR_CORRUPT, "stage %zu: leafValues must hold %zu "
                         "numbers", si, nnodes + 1);
            for (k = 0; k <= nnodes; k++) {
                double v;
                if (!ft__nums_double(&s, &v))
                    FT__FAIL(FT_ERR_CORRUPT, "stage %zu: bad leaf value", si);
                c->leaves[c->nleaves + (int)k] = (float)v;
            }
            ft__nums_close(&s);
            c->nnodes += (int)nnodes;
            c->nleaves += (int)nnodes + 1;
            c->nweaks++;
        }
        stg->nweak = c->nweaks - stg->weak0;
    }
    c->nstages = (int)nstages;
    /* rest_max: a stage can be rejected as soon as the partial sum plus the
     * best the remaining trees could add stays below its threshold; the
     * decision is the same as after summing every tree. */
    c->rest_max = ft__alloc_array((size_t)c->nweaks, sizeof *c->rest_max);
    if (!c->rest_max)
        FT__FAIL(FT_ERR_NOMEM, "out of memory reading the cascade");
    ft__cascade_rest_max(c);
done:
    ft__nums_close(&s);
    return st;
}

/* ---- features ------------------------------------------------------------ */

static ft_status ft__parse_features(const xmlNode *feats, ft__cascade *c,
                                    char *detail, size_t cap)
{
    ft_status st = FT_OK;
    size_t nf = ft__count_elems(feats), fi;
    xmlNode *fn;
    ft__nums s = {0};
    int W = c->win_w, H = c->win_h;

    if (nf == 0 || nf > FT__CASCADE_MAX_FEATURES)
        FT__FAIL(FT_ERR_CORRUPT, "cascade has %zu features", nf);
    if (c->type == FT__FEAT_HAAR)
        c->haar = ft__calloc(nf, sizeof *c->haar);
    else
        c->lbp = ft__calloc(nf, sizeof *c->lbp);
    if (!c->haar && !c->lbp)
        FT__FAIL(FT_ERR_NOMEM, "out of memory for %zu features", nf);

    for (fi = 0, fn = ft__first_elem(feats->children); fn;
         fi++, fn = ft__next_elem(fn)) {
        if (c->type == FT__FEAT_LBP) {
            ft__lbp_feat *f = &c->lbp[fi];
            int32_t v[4];
            int j;
            if (!ft__nums_open(&s, ft__child(fn, "rect")))
                FT__FAIL(FT_ERR_CORRUPT, "feature %zu: missing rect", fi);
            for (j = 0; j < 4; j++)
                if (!ft__nums_int(&s, 0, FT__CASCADE_MAX_WIN, &v[j]))
                    FT__FAIL(FT_ERR_CORRUPT, "feature %zu: bad rect", fi);
            if (!ft__nums_done(&s))
                FT__FAIL(FT_ERR_CORRUPT, "feature %zu: bad rect", fi);
            ft__nums_close(&s);
            f->x = v[0], f->y = v[1], f->w = v[2], f->h = v[3];
            if (f->w < 1 || f->h < 1 || f->x + 3 * f->w > W ||
                f->y + 3 * f->h > H)
                FT__FAIL(FT_ERR_CORRUPT, "feature %zu: LBP grid outside the "
                         "%dx%d window", fi, W, H);
        } else {
            ft__haar_feat *f = &c->haar[fi];
            xmlNode *rects = ft__child(fn, "rects"), *rn;
            int32_t tilted = 0;
            if (!rects)
                FT__FAIL(FT_ERR_CORRUPT, "feature %zu: missing rects", fi);
            if (ft__child(fn, "tilted") &&
                !ft__elem_int(fn, "tilted", 0, 1, &tilted))
                FT__FAIL(FT_ERR_CORRUPT, "feature %zu: bad tilted flag", fi);
            f->tilted = tilted;
            if (tilted)
                c->has_tilted = 1;
            for (rn = ft__first_elem(rects->children); rn; rn = ft__next_elem(rn)) {
                ft__haar_rect *r;
                int32_t v[4];
                double wgt;
                int j;
                if (f->nrects >= 3)
                    FT__FAIL(FT_ERR_CORRUPT, "feature %zu: more than 3 rects",
                             fi);
                r = &f->r[f->nrects];
                if (!ft__nums_open(&s, rn))
                    FT__FAIL(FT_ERR_CORRUPT, "feature %zu: empty rect", fi);
                for (j = 0; j < 4; j++)
                    if (!ft__nums_int(&s, 0, FT__CASCADE_MAX_WIN, &v[j]))
                        FT__FAIL(FT_ERR_CORRUPT, "feature %zu: bad rect", fi);
                if (!ft__nums_double(&s, &wgt) || !ft__nums_done(&s))
                    FT__FAIL(FT_ERR_CORRUPT, "feature %zu: bad rect weight", fi);
                ft__nums_close(&s);
                r->x = v[0], r->y = v[1], r->w = v[2], r->h = v[3];
                r->weight = (float)wgt;
                if (tilted) {
                    /* corners (x,y) (x-h,y+h) (x+w,y+w) (x+w-h,y+w+h) */
                    if (r->x - r->h < 0 || r->x + r->w > W ||
                        r->y + r->w + r->h > H)
                        FT__FAIL(FT_ERR_CORRUPT, "feature %zu: tilted rect "
                                 "outside the %dx%d window", fi, W, H);
                } else if (r->x + r->w > W || r->y + r->h > H) {
                    FT__FAIL(FT_ERR_CORRUPT, "feature %zu: rect outside the "
                             "%dx%d window", fi, W, H);
                }
                f->nrects++;
            }
            if (f->nrects < 1)
                FT__FAIL(FT_ERR_CORRUPT, "feature %zu: no rects", fi);
        }
    }
    c->nfeatures = (int)nf;
done:
    ft__nums_close(&s);
    return st;
}

/* ---- document ------------------------------------------------------------ */

static ft_status ft__cascade_parse_doc(const char *xml, size_t len,
                                       ft__cascade *c, char *detail, size_t cap)
{
    ft_status st = FT_OK;
    xmlParserCtxtPtr ctx = NULL;
    xmlDocPtr doc = NULL;
    xmlNode *root, *cas, *n;
    int32_t W = 0, H = 0, maxcat = 0, nstage_decl = 0;
    int subset_words = 0, r;
    int i;

    memset(c, 0, sizeof *c);
    if (!xml || len == 0)
        FT__FAIL(FT_ERR_CORRUPT, "empty cascade document");
    if (len > FT__CASCADE_MAX_BYTES || len > (size_t)INT32_MAX)
        FT__FAIL(FT_ERR_TOO_LARGE, "cascade document larger than %zu bytes",
                 FT__CASCADE_MAX_BYTES);
    pthread_once(&ft__xml_once, ft__xml_init);
    ctx = xmlNewParserCtxt();
    if (!ctx)
        FT__FAIL(FT_ERR_NOMEM, "cannot create an XML parser");
    /* NONET: never fetch anything; no NOENT (no entity substitution), no
     * DTD loading, no HUGE; NOERROR/NOWARNING: libxml2 must not print. */
    doc = xmlCtxtReadMemory(ctx, xml, (int)len, "cascade.xml", NULL,
                            XML_PARSE_NONET | XML_PARSE_NOERROR |
                                XML_PARSE_NOWARNING);
    if (!doc) {
        xmlErrorPtr e = xmlCtxtGetLastError(ctx);
        if (e && e->code == XML_ERR_NO_MEMORY)
            FT__FAIL(FT_ERR_NOMEM, "out of memory while parsing the XML");
        if (e && e->message) {
            char msg[160];
            size_t k;
            snprintf(msg, sizeof msg, "%s", e->message);
            for (k = 0; msg[k]; k++)
                if (msg[k] == '\n' || msg[k] == '\r')
                    msg[k] = ' ';
            while (k > 0 && msg[k - 1] == ' ')
                msg[--k] = '\0';
            FT__FAIL(FT_ERR_CORRUPT, "malformed XML (line %d): %s", e->line,
                     msg);
        }
        FT__FAIL(FT_ERR_CORRUPT, "malformed XML");
    }
    root = xmlDocGetRootElement(doc);
    if (!ft__is(root, "opencv_storage"))
        FT__FAIL(FT_ERR_CORRUPT, "not an OpenCV storage file (root element "
                 "is not <opencv_storage>)");
    cas = ft__first_elem(root->children);
    if (!cas)
        FT__FAIL(FT_ERR_CORRUPT, "no cascade inside <opencv_storage>");
    {
        xmlChar *tid = xmlGetProp(cas, (const xmlChar *)"type_id");
        int old = tid && xmlStrcmp(tid, (const xmlChar *)"opencv-haar-classifier") == 0;
        if (tid)
            xmlFree(tid);
        if (old || (!ft__child(cas, "featureType") && ft__child(cas, "size")))
            FT__FAIL(FT_ERR_UNSUPPORTED, "old-format (pre-2.4) Haar cascade; "
                     "convert it with OpenCV's traincascade format");
    }
    r = ft__elem_text_is(cas, "stageType", "BOOST");
    if (r == -1)
        FT__FAIL(FT_ERR_CORRUPT, "missing <stageType>");
    if (r == 0)
        FT__FAIL(FT_ERR_UNSUPPORTED, "stage type is not BOOST");
    if (ft__elem_text_is(cas, "featureType", "HAAR") == 1)
        c->type = FT__FEAT_HAAR;
    else if (ft__elem_text_is(cas, "featureType", "LBP") == 1)
        c->type = FT__FEAT_LBP;
    else if (!ft__child(cas, "featureType"))
        FT__FAIL(FT_ERR_CORRUPT, "missing <featureType>");
    else
        FT__FAIL(FT_ERR_UNSUPPORTED, "feature type is neither HAAR nor LBP");
    if (!ft__elem_int(cas, "width", 3, FT__CASCADE_MAX_WIN, &W) ||
        !ft__elem_int(cas, "height", 3, FT__CASCADE_MAX_WIN, &H))
        FT__FAIL(FT_ERR_CORRUPT, "missing or bad window <width>/<height> "
                 "(3..%d)", FT__CASCADE_MAX_WIN);
    c->win_w = W;
    c->win_h = H;
    n = ft__child(cas, "featureParams");
    if (n && ft__child(n, "maxCatCount") &&
        !ft__elem_int(n, "maxCatCount", 0, 1 << 20, &maxcat))
        FT__FAIL(FT_ERR_CORRUPT, "bad <maxCatCount>");
    if (c->type == FT__FEAT_LBP) {
        if (maxcat != 256)
            FT__FAIL(FT_ERR_UNSUPPORTED, "LBP cascade with maxCatCount %d "
                     "(only 256 is supported)", (int)maxcat);
        subset_words = FT__LBP_SUBSET_WORDS;
    } else if (maxcat != 0) {
        FT__FAIL(FT_ERR_UNSUPPORTED, "categorical Haar features "
                 "(maxCatCount %d)", (int)maxcat);
    }
    n = ft__child(cas, "stages");
    if (!n)
        FT__FAIL(FT_ERR_CORRUPT, "missing <stages>");
    st = ft__parse_stages(n, c, subset_words, detail, cap);
    if (st != FT_OK)
        goto done;
    if (ft__child(cas, "stageNum")) {
        if (!ft__elem_int(cas, "stageNum", 1, FT__CASCADE_MAX_STAGES,
                          &nstage_decl) || nstage_decl != c->nstages)
            FT__FAIL(FT_ERR_CORRUPT, "<stageNum> does not match the %d stages "
                     "present", c->nstages);
    }
    n = ft__child(cas, "features");
    if (!n)
        FT__FAIL(FT_ERR_CORRUPT, "missing <features>");
    st = ft__parse_features(n, c, detail, cap);
    if (st != FT_OK)
        goto done;
    for (i = 0; i < c->nnodes; i++)
        if (c->nodes[i].feature >= c->nfeatures)
            FT__FAIL(FT_ERR_CORRUPT, "node %d uses feature %d of %d", i,
                     (int)c->nodes[i].feature, c->nfeatures);
done:
    if (doc)
        xmlFreeDoc(doc);
    if (ctx)
        xmlFreeParserCtxt(ctx);
    if (st != FT_OK)
        ft__cascade_free(c);
    return st;
}

/* libxml2 reports some failures (allocation failures above all) through its
 * generic error handler even with XML_PARSE_NOERROR, and that handler prints
 * to stderr. The library never prints: silence it for this thread while the
 * cascade is read, then give the caller's handler back (libxml2 keeps it per
 * thread). */
static void ft__xml_silent(void *ctx, const char *msg, ...)
{
    (void)ctx;
    (void)msg;
}

ft_status ft__cascade_parse(const char *xml, size_t len, ft__cascade *c,
                            char *detail, size_t cap)
{
    xmlGenericErrorFunc old_fn = xmlGenericError;
    void *old_ctx = xmlGenericErrorContext;
    ft_status st;
    xmlSetGenericErrorFunc(NULL, ft__xml_silent);
    st = ft__cascade_parse_doc(xml, len, c, detail, cap);
    xmlSetGenericErrorFunc(old_ctx, old_fn);
    return st;
}

static const ft__xml_api ft__xml_table = {{FT__XML_ABI, sizeof(ft__xml_api)},
                                          ft__cascade_parse};

__attribute__((visibility("default"))) const void *ft_xml_module_entry(uint32_t abi);
const void *ft_xml_module_entry(uint32_t abi)
{
    return abi == FT__XML_ABI ? &ft__xml_table : NULL;
}
