/*
 * Writes the seed corpora of the fuzz targets: every seed is made here, in
 * code (no photo or landmark file from elsewhere). Run by the build:
 *     ft_fuzz_seeds OUTDIR      -> OUTDIR/<target>/<seed>
 * PNG variants go through libpng directly (palette, tRNS, 16-bit, 1-bit
 * grey, grey+alpha, Adam7) and JPEG variants through libjpeg (grey,
 * progressive, CMYK, restart markers, EXIF orientations), so the decoder
 * paths the fuzzer starts from are all reachable. Shape models are small but
 * complete ones written by the shape module's own encoder.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <jpeglib.h>
#include <math.h>
#include <zlib.h>

#include "facetoon/facetoon.h"
#include "shape/ert_comp.h"

static const char *g_out;
static int g_fail;

static void put(const char *target, const char *name, const void *buf,
                size_t len)
{
    char path[1024];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", g_out, target);
    if (mkdir(path, 0755) != 0 && errno != EEXIST) {
        perror(path);
        g_fail = 1;
        return;
    }
    snprintf(path, sizeof path, "%s/%s/%s", g_out, target, name);
    f = fopen(path, "wb");
    if (!f || fwrite(buf, 1, len, f) != len || fclose(f) != 0) {
        perror(path);
        g_fail = 1;
    }
}

static void put_str(const char *target, const char *name, const char *s)
{
    put(target, name, s, strlen(s));
}

/* ---- PNG ------------------------------------------------------------- */

typedef struct {
    uint8_t *buf;
    size_t len, cap;
} sink;

static void sink_write(png_structp png, png_bytep d, png_size_t n)
{
    sink *s = png_get_io_ptr(png);
    if (s->len + n > s->cap) {
        size_t cap = (s->len + n) * 2;
        uint8_t *nb = realloc(s->buf, cap);
        if (!nb)
            png_error(png, "oom");
        s->buf = nb;
        s->cap = cap;
    }
    memcpy(s->buf + s->len, d, n);
    s->len += n;
}

static void sink_flush(png_structp png) { (void)png; }

/* w x h PNG of colour type ctype and bit depth; pixels from a pattern. */
static void png_seed(const char *name, int w, int h, int ctype, int depth,
                     int interlace, int trns)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL,
                                              NULL, NULL);
    png_infop info = png_create_info_struct(png);
    sink s = {NULL, 0, 0};
    int ch, y, x, rowbytes;
    uint8_t *row;

    if (setjmp(png_jmpbuf(png))) {
        fprintf(stderr, "png seed %s failed\n", name);
        g_fail = 1;
        png_destroy_write_struct(&png, &info);
        free(s.buf);
        return;
    }
    png_set_write_fn(png, &s, sink_write, sink_flush);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, ctype,
                 interlace ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (ctype == PNG_COLOR_TYPE_PALETTE) {
        png_color pal[16];
        png_byte alpha[16];
        int i;
        for (i = 0; i < 16; i++) {
            pal[i].red = (png_byte)(i * 16);
            pal[i].green = (png_byte)(255 - i * 16);
            pal[i].blue = (png_byte)(i * 5);
            alpha[i] = (png_byte)(i * 17);
        }
        png_set_PLTE(png, info, pal, 16);
        if (trns)
            png_set_tRNS(png, info, alpha, 16, NULL);
    } else if (trns) {
        png_color_16 t;
        memset(&t, 0, sizeof t);
        t.gray = 0;
        t.red = t.green = t.blue = 0;
        png_set_tRNS(png, info, NULL, 0, &t);
    }
    png_write_info(png, info);
    ch = ctype == PNG_COLOR_TYPE_GRAY || ctype == PNG_COLOR_TYPE_PALETTE ? 1
         : ctype == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
         : ctype == PNG_COLOR_TYPE_RGB ? 3 : 4;
    rowbytes = (w * ch * depth + 7) / 8;
    row = calloc((size_t)rowbytes, 1);
    {
        int passes = png_set_interlace_handling(png), p;
        for (p = 0; p < passes; p++)
            for (y = 0; y < h; y++) {
                for (x = 0; x < rowbytes; x++)
                    row[x] = (uint8_t)((x * 7 + y * 13) ^ (x * y));
                if (ctype == PNG_COLOR_TYPE_PALETTE && depth == 8)
                    for (x = 0; x < rowbytes; x++)
                        row[x] &= 15; /* 16-entry palette */
                png_write_row(png, row);
            }
    }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    free(row);
    put("image", name, s.buf, s.len);
    free(s.buf);
}

/* ---- JPEG ------------------------------------------------------------ */

/* Minimal little-endian TIFF/EXIF APP1 payload holding one Orientation. */
static size_t exif_payload(uint8_t *p, int orientation)
{
    static const uint8_t head[] = {
        'E', 'x', 'i', 'f', 0, 0,
        'I', 'I', 42, 0, 8, 0, 0, 0,       /* TIFF header, IFD0 at 8 */
        1, 0,                              /* one entry */
        0x12, 0x01, 3, 0, 1, 0, 0, 0,      /* 0x0112 SHORT count 1 */
    };
    size_t n = sizeof head;
    memcpy(p, head, n);
    p[n++] = (uint8_t)orientation;
    p[n++] = 0;
    p[n++] = 0;
    p[n++] = 0;
    p[n++] = 0; /* next IFD = 0 */
    p[n++] = 0;
    p[n++] = 0;
    p[n++] = 0;
    return n;
}

static void jpeg_seed(const char *name, int w, int h, int comps,
                      J_COLOR_SPACE cs, int progressive, int restart,
                      int orientation, size_t truncate_to)
{
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr jerr;
    unsigned char *out = NULL;
    unsigned long outlen = 0;
    JSAMPLE *row = malloc((size_t)w * (size_t)comps);
    int x, k;

    c.err = jpeg_std_error(&jerr);
    jpeg_create_compress(&c);
    jpeg_mem_dest(&c, &out, &outlen);
    c.image_width = (JDIMENSION)w;
    c.image_height = (JDIMENSION)h;
    c.input_components = comps;
    c.in_color_space = cs;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, 60, TRUE);
    if (progressive)
        jpeg_simple_progression(&c);
    if (restart)
        c.restart_interval = 1;
    jpeg_start_compress(&c, TRUE);
    if (orientation) {
        uint8_t app1[64];
        size_t n = exif_payload(app1, orientation);
        jpeg_write_marker(&c, JPEG_APP0 + 1, app1, (unsigned int)n);
    }
    while (c.next_scanline < c.image_height) {
        int y = (int)c.next_scanline;
        for (x = 0; x < w; x++)
            for (k = 0; k < comps; k++)
                row[x * comps + k] = (JSAMPLE)((x * 255 / w) ^ (y * 40 * (k + 1)));
        jpeg_write_scanlines(&c, &row, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    free(row);
    put("image", name, out,
        truncate_to && truncate_to < outlen ? truncate_to : outlen);
    free(out);
}

static void image_seeds(void)
{
    png_seed("grey8.png", 7, 5, PNG_COLOR_TYPE_GRAY, 8, 0, 0);
    png_seed("grey1.png", 9, 4, PNG_COLOR_TYPE_GRAY, 1, 0, 0);
    png_seed("grey4_trns.png", 5, 5, PNG_COLOR_TYPE_GRAY, 4, 0, 1);
    png_seed("greyalpha.png", 6, 3, PNG_COLOR_TYPE_GRAY_ALPHA, 8, 0, 0);
    png_seed("rgb8.png", 8, 8, PNG_COLOR_TYPE_RGB, 8, 0, 0);
    png_seed("rgb16.png", 4, 3, PNG_COLOR_TYPE_RGB, 16, 0, 0);
    png_seed("rgba8_adam7.png", 11, 9, PNG_COLOR_TYPE_RGB_ALPHA, 8, 1, 0);
    png_seed("palette_trns.png", 6, 6, PNG_COLOR_TYPE_PALETTE, 4, 0, 1);
    png_seed("palette8.png", 3, 7, PNG_COLOR_TYPE_PALETTE, 8, 0, 0);
    jpeg_seed("rgb.jpg", 16, 16, 3, JCS_RGB, 0, 0, 0, 0);
    jpeg_seed("grey.jpg", 9, 11, 1, JCS_GRAYSCALE, 0, 0, 0, 0);
    jpeg_seed("progressive.jpg", 17, 9, 3, JCS_RGB, 1, 0, 0, 0);
    jpeg_seed("restart.jpg", 24, 8, 3, JCS_RGB, 0, 1, 0, 0);
    jpeg_seed("cmyk.jpg", 8, 8, 4, JCS_CMYK, 0, 0, 0, 0);
    jpeg_seed("exif6.jpg", 12, 6, 3, JCS_RGB, 0, 0, 6, 0);
    jpeg_seed("exif3_grey.jpg", 5, 7, 1, JCS_GRAYSCALE, 0, 0, 3, 0);
    jpeg_seed("exif8.jpg", 10, 4, 3, JCS_RGB, 0, 0, 8, 0);
    jpeg_seed("truncated.jpg", 16, 16, 3, JCS_RGB, 0, 0, 0, 200);
    /* A PNG whose header claims 100000 x 100000 pixels (CRC valid). */
    {
        static const uint8_t huge[] = {
            0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n',
            0, 0, 0, 13, 'I', 'H', 'D', 'R',
            0x00, 0x01, 0x86, 0xA0, 0x00, 0x01, 0x86, 0xA0, 8, 2, 0, 0, 0,
            0, 0, 0, 0, /* CRC, patched below */
        };
        uint8_t b[sizeof huge];
        uLong crc;
        memcpy(b, huge, sizeof b);
        crc = crc32(0L, b + 12, 17);
        b[29] = (uint8_t)(crc >> 24);
        b[30] = (uint8_t)(crc >> 16);
        b[31] = (uint8_t)(crc >> 8);
        b[32] = (uint8_t)crc;
        put("image", "huge_header.png", b, sizeof b);
    }
}

/* ---- landmarks --------------------------------------------------------- */

static void landmark_seeds(void)
{
    ft_landmarks lm[2];
    ft_rect box = {90, 80, 120, 140};
    char *s = NULL;
    int i;
    /* An ellipse of 68 points, face-like enough for the parser. */
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double t = i * 6.283185307179586 / FT_NLANDMARKS;
        lm[0].pt[i].x = (float)(150 + 60 * cos(t));
        lm[0].pt[i].y = (float)(150 + 70 * sin(t));
        lm[1].pt[i].x = lm[0].pt[i].x * 0.5f + 300.25f;
        lm[1].pt[i].y = lm[0].pt[i].y * 0.5f + 10.5f;
    }
    if (ft_landmarks_format_pts(&lm[0], &s) == FT_OK)
        put_str("landmarks", "face.pts", s);
    ft_free(s);
    s = NULL;
    if (ft_landmarks_format_json(lm, NULL, 2, &s) == FT_OK)
        put_str("landmarks", "two_faces.json", s);
    ft_free(s);
    s = NULL;
    if (ft_landmarks_format_json(lm, &box, 1, &s) == FT_OK)
        put_str("landmarks", "box.json", s);
    ft_free(s);
    put_str("landmarks", "nan.pts",
            "version: 1\nn_points: 68\n{\nnan 1\ninf -inf\n1e7 2\n}\n");
    put_str("landmarks", "short.pts", "version: 1\nn_points: 3\n{\n1 2\n3 4\n5 6\n}\n");
    put_str("landmarks", "empty_faces.json", "{\"faces\":[]}");
    put_str("landmarks", "bad_point.json",
            "{\"faces\":[{\"box\":[1,2,3],\"points\":[[1,2],[\"x\",3],[1e400,0]]}]}");
}

/* ---- CLI numbers ----------------------------------------------------- */

static void cli_seeds(void)
{
    static const char *const vals[] = {
        "12", "-3", "0", "1e9", "0x10", "nan", "inf", " 5", "5 ", "1.5",
        "-0", "2147483648", "9223372036854775808", "1e-320", "+7", "",
        "0.25", "3e", "--1", "1,5",
    };
    size_t i;
    for (i = 0; i < sizeof vals / sizeof vals[0]; i++) {
        char name[32], buf[64];
        size_t n = strlen(vals[i]);
        buf[0] = (char)(i % 8);
        buf[1] = (char)((i * 3) % 8);
        memcpy(buf + 2, vals[i], n);
        snprintf(name, sizeof name, "num%02zu", i);
        put("cli_numbers", name, buf, n + 2);
    }
}

/* ---- cascades ---------------------------------------------------------- */

static const char haar_xml[] =
    "<?xml version=\"1.0\"?>\n<opencv_storage>\n"
    "<cascade type_id=\"opencv-cascade-classifier\"><stageType>BOOST</stageType>\n"
    "  <featureType>HAAR</featureType>\n  <height>24</height>\n  <width>24</width>\n"
    "  <stageParams>\n    <maxWeakCount>2</maxWeakCount></stageParams>\n"
    "  <featureParams>\n    <maxCatCount>0</maxCatCount></featureParams>\n"
    "  <stageNum>2</stageNum>\n  <stages>\n"
    "    <_>\n      <maxWeakCount>2</maxWeakCount>\n"
    "      <stageThreshold>-1.5</stageThreshold>\n      <weakClassifiers>\n"
    "        <_>\n          <internalNodes>\n            0 -1 0 -3.1e-02</internalNodes>\n"
    "          <leafValues>\n            2.08 -2.21</leafValues></_>\n"
    "        <_>\n          <internalNodes>\n            0 -1 1 1.2e-02</internalNodes>\n"
    "          <leafValues>\n            -1.86 1.32</leafValues></_></weakClassifiers></_>\n"
    "    <_>\n      <maxWeakCount>1</maxWeakCount>\n"
    "      <stageThreshold>-0.5</stageThreshold>\n      <weakClassifiers>\n"
    "        <_>\n          <internalNodes>\n            0 -1 2 2.1e-02</internalNodes>\n"
    "          <leafValues>\n            -1.5 1.06</leafValues></_></weakClassifiers></_></stages>\n"
    "  <features>\n"
    "    <_>\n      <rects>\n        <_>\n          6 4 12 9 -1.</_>\n"
    "        <_>\n          6 7 12 3 3.</_></rects></_>\n"
    "    <_>\n      <rects>\n        <_>\n          6 4 12 7 -1.</_>\n"
    "        <_>\n          10 4 4 7 3.</_></rects></_>\n"
    "    <_>\n      <rects>\n        <_>\n          3 9 18 9 -1.</_>\n"
    "        <_>\n          3 12 18 3 3.</_></rects>\n      <tilted>0</tilted></_></features></cascade>\n"
    "</opencv_storage>\n";

static const char lbp_xml[] =
    "<?xml version=\"1.0\"?>\n<opencv_storage>\n"
    "<cascade type_id=\"opencv-cascade-classifier\">\n  <stageType>BOOST</stageType>\n"
    "  <featureType>LBP</featureType>\n  <height>24</height>\n  <width>24</width>\n"
    "  <stageParams>\n    <maxWeakCount>1</maxWeakCount></stageParams>\n"
    "  <featureParams>\n    <maxCatCount>256</maxCatCount></featureParams>\n"
    "  <stageNum>1</stageNum>\n  <stages>\n    <_>\n      <maxWeakCount>1</maxWeakCount>\n"
    "      <stageThreshold>-0.75</stageThreshold>\n      <weakClassifiers>\n"
    "        <_>\n          <internalNodes>\n"
    "            0 -1 0 -67130709 -21569 -1426120013 -1275125205 -21585\n"
    "            -16385 587145899 -24005</internalNodes>\n"
    "          <leafValues>\n            -0.65 0.88</leafValues></_></weakClassifiers></_></stages>\n"
    "  <features>\n    <_>\n      <rect>\n        0 0 3 5</rect></_></features></cascade>\n"
    "</opencv_storage>\n";

static void cascade_seeds(void)
{
    put_str("detector", "haar.xml", haar_xml);
    put_str("detector", "lbp.xml", lbp_xml);
    put_str("detector", "not_cascade.xml", "<?xml version=\"1.0\"?><opencv_storage/>");
    put_str("detector", "broken.xml", "<opencv_storage><cascade><stageNum>99999999");
}


/* A small regression cascade: n_stages stages of 3 trees of depth 2 over 4
 * feature points and a basis of 2 vectors. */
static ft__ert *ert_seed(int n_stages)
{
    ft__ert *e = calloc(1, sizeof *e);
    int s, k;
    if (!e)
        return NULL;
    e->n_stages = n_stages;
    e->depth = 2;
    e->n_feat = 4;
    e->n_basis = 2;
    e->radius_px = 40;
    e->n_starts = 3;
    e->start_shift = 0.05f;
    e->st = calloc((size_t)n_stages, sizeof *e->st);
    if (!e->st) {
        free(e);
        return NULL;
    }
    for (s = 0; s < n_stages; s++) {
        e->st[s].n_trees = 3;
        e->st[s].flags = s == 1 ? FT__ERT_RESTART : 0; /* a restart stage */
    }
    if (ft__ert_alloc_stages(e) != FT_OK) {
        ft__ert_free(e);
        return NULL;
    }
    for (s = 0; s < n_stages; s++) {
        ft__ert_stage *t = &e->st[s];
        t->leaf_scale = 1e-4f;
        for (k = 0; k < 4; k++) {
            t->anchor[k] = (uint8_t)(k * 17 % 68);
            t->off[2 * k] = 0.05f * (float)k;
            t->off[2 * k + 1] = -0.03f * (float)k;
        }
        for (k = 0; k < 2 * FT__SM_DIM; k++)
            t->basis[k] = (float)((k % 5) - 2) / 10.0f;
        for (k = 0; k < 3 * 3; k++) {
            t->fa[k] = (uint16_t)(k % 4);
            t->fb[k] = (uint16_t)((k + 1) % 4);
            t->thr[k] = (float)(k % 3) * 4.0f - 4.0f;
        }
        for (k = 0; k < 3 * 4 * 2; k++)
            t->leaf[k] = (int16_t)((k * 37) % 200 - 100);
    }
    return e;
}

/* Component cascades (versions 6 to 8): a twin eye (36-41) and a mirrored part
 * (48-51), one stage each, anchored on their points. */
static ft__ertc *comp_seed(void)
{
    static const int lo[2] = {36, 48}, hi[2] = {41, 51};
    static const unsigned fl[2] = {FT__ERTC_TWIN, FT__ERTC_AVG};
    ft__ertc *c = calloc(1, sizeof *c);
    int k, i;
    if (!c)
        return NULL;
    for (k = 0; k < 2; k++) {
        ft__ert *e = ert_seed(1);
        if (!e) {
            ft__ertc_free(c);
            return NULL;
        }
        c->p[c->n].e = e;
        c->p[c->n].flags = fl[k];
        c->n++;
        e->has_part = 1;
        for (i = lo[k]; i <= hi[k]; i++)
            e->part[i] = 1;
        for (i = 0; i < e->n_feat; i++)
            e->st[0].anchor[i] = (uint8_t)(lo[k] + i % (hi[k] - lo[k] + 1));
    }
    return c;
}

/* version 0: the current format (7: int8 leaves); 5 or 6: the int16 forms
 * older files hold (ft__shape_model_encode_version) */
static void shape_seed(const char *name, int n_modes, int n_levels,
                       int prof_half, int cells, int bins, int rank,
                       int n_priors, int ert_stages, int comp, int version)
{
    ft_shape_model *m = calloc(1, sizeof *m);
    uint8_t *buf = NULL;
    size_t len = 0;
    int i, l, k;
    if (!m) {
        g_fail = 1;
        return;
    }
    m->n_modes = n_modes;
    m->n_levels = n_levels;
    m->crop_size = 64;
    m->crop_scale = 20.0f;
    m->prof_half = prof_half;
    m->patch_cells = cells;
    m->patch_cell_px = 2;
    m->patch_bins = bins;
    m->patch_rank = rank;
    m->variance_kept = 0.95f;
    m->n_train = 10;
    m->n_priors = n_priors;
    for (i = 0; i < n_priors; i++) {
        m->priors[i].kind = i == 0 ? FT_BOX_DETECTOR : FT_BOX_300W;
        m->priors[i].dx = 0.01f;
        m->priors[i].dy = 0.05f;
        m->priors[i].scale = 0.3f;
    }
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double t = i * 6.283185307179586 / FT_NLANDMARKS;
        m->mean[2 * i] = (float)(0.9 * cos(t));
        m->mean[2 * i + 1] = (float)(1.1 * sin(t));
    }
    if (ft__model_alloc(m) != FT_OK) {
        g_fail = 1;
        free(m);
        return;
    }
    for (k = 0; k < n_modes; k++) {
        m->evals[k] = 0.1f / (float)(k + 1);
        for (i = 0; i < FT__SM_DIM; i++)
            m->modes[k * FT__SM_DIM + i] = (float)(((i + k) % 7) - 3) / 20.0f;
    }
    for (l = 0; l < n_levels; l++)
        for (i = 0; i < FT_NLANDMARKS; i++) {
            ft__profile *p = &m->prof[l * FT_NLANDMARKS + i];
            for (k = 0; k < p->dim; k++)
                p->mean[k] = (float)(k % 3) * 0.1f;
            if (p->kind == FT__PROF_1D) {
                for (k = 0; k < p->dim; k++)
                    p->icov[k * p->dim + k] = 1.0f;
            } else {
                for (k = 0; k < p->rank; k++) {
                    p->ieval[k] = 2.0f;
                    p->evec[k * p->dim + k % p->dim] = 1.0f;
                }
                p->iresid = 1.0f;
            }
        }
    if (ert_stages > 0) {
        m->ert = ert_seed(ert_stages);
        if (!m->ert)
            g_fail = 1;
    }
    if (comp) {
        m->comp = comp_seed();
        if (!m->comp)
            g_fail = 1;
    }
    /* comp 2 (version 8): the face cascade's and the mirrored part's last
     * two feature points read the chroma */
    if (comp >= 2 && m->ert && m->comp) {
        m->ert->n_chroma = 2;
        m->comp->p[1].e->n_chroma = 2;
    }
    /* comp 3 (version 9): and the face cascade's last stage and the twin
     * part's last two run again */
    if (comp == 3 && m->ert && m->comp) {
        m->ert->n_again = 1;
        m->comp->p[0].e->n_again = m->comp->p[0].e->n_stages < 2 ? m->comp->p[0].e->n_stages : 2;
    }
    if ((version ? ft__shape_model_encode_version(m, version, &buf, &len)
                 : ft_shape_model_encode(m, &buf, &len)) == FT_OK)
        put("shape_model", name, buf, len);
    else
        g_fail = 1;
    ft_free(buf);
    ft_shape_model_destroy(m);
}

static void shape_seeds(void)
{
    shape_seed("tiny.ftsm", 1, 1, 1, 1, 2, 0, 0, 0, 0, 0);
    shape_seed("small.ftsm", 3, 2, 2, 2, 4, 2, 1, 0, 0, 0);
    shape_seed("priors.ftsm", 2, 1, 3, 2, 2, 1, 2, 0, 0, 0);
    shape_seed("cascade.ftsm", 2, 1, 1, 1, 2, 0, 2, 2, 0, 0);
    shape_seed("components.ftsm", 2, 1, 1, 1, 2, 0, 2, 2, 1, 0);
    shape_seed("cascade_v5.ftsm", 2, 1, 1, 1, 2, 0, 2, 2, 0, 5);
    shape_seed("components_v6.ftsm", 2, 1, 1, 1, 2, 0, 2, 2, 1, 6);
    shape_seed("chroma_v8.ftsm", 2, 1, 1, 1, 2, 0, 2, 2, 2, 0);
    shape_seed("again_v9.ftsm", 2, 1, 1, 1, 2, 0, 2, 2, 3, 0);
}

/* ---- CLI argument lists and expression mixes ----------------------------- */

/* One argument-list seed: command index byte, then NUL-separated args. */
static void args_seed(const char *name, int cmd, const char *const *args)
{
    char buf[1024];
    size_t n = 0, k;
    int i;
    buf[n++] = (char)cmd;
    for (i = 0; args[i]; i++) {
        k = strlen(args[i]);
        if (n + k + 1 > sizeof buf)
            break;
        if (i)
            buf[n++] = '\0';
        memcpy(buf + n, args[i], k);
        n += k;
    }
    put("cli_args", name, buf, n);
}

static void cli_args_seeds(void)
{
    /* command index: 0 detect, 1 landmarks, 2 caricature, 3 render, 4 animate */
    static const char *const a0[] = {"--json", "--min-size", "30", "in.png", NULL};
    static const char *const a1[] = {"--cascade", "c.xml", "in.jpg", NULL};
    static const char *const a2[] = {"-o", "out.json", "--face", "1", "--box",
                                     "10,20,100,120", "in.png", NULL};
    static const char *const a3[] = {"--from", "start.pts", "--no-weights",
                                     "--draw", "d.png", "in.png", NULL};
    static const char *const a4[] = {"-o", "out.png", "--exaggerate", "1.8",
                                     "--trapezoid", "inverted-shrink:0.5",
                                     "--style", "comic", "in.png", NULL};
    static const char *const a5[] = {"--help", NULL};
    static const char *const a6[] = {"-o", "out.png", "--expr",
                                     "happiness=0.8,surprise=0.2", "in.png", NULL};
    static const char *const a7[] = {"-o", "out.gif", "--fps", "25", "--duration",
                                     "3", "--expr", "sad", "--style", "toon",
                                     "in.jpg", NULL};
    static const char *const a8[] = {"--min-size", "0", "in.png", NULL};
    static const char *const a9[] = {"-x", "--bogus", NULL};
    args_seed("detect_json", 0, a0);
    args_seed("detect_cascade", 0, a1);
    args_seed("landmarks_box", 1, a2);
    args_seed("landmarks_from", 1, a3);
    args_seed("caricature_all", 2, a4);
    args_seed("caricature_help", 2, a5);
    args_seed("render_expr", 3, a6);
    args_seed("animate_all", 4, a7);
    args_seed("detect_bad", 0, a8);
    args_seed("animate_bad", 4, a9);
}

static void expr_mix_seeds(void)
{
    static const char *const mixes[] = {
        "happiness=0.8,surprise=0.2", "sad", "fear=2", "anger=0.5,disgust=0.1",
        "HAPPY", "surprise=", "=1", "happiness=nan", "afraid=1e-3,angry=1,sad=0",
        "disgusted=2.0000001", "happiness=0.5,happiness=0.7", ",", "",
    };
    size_t i;
    for (i = 0; i < sizeof mixes / sizeof mixes[0]; i++) {
        char name[32];
        snprintf(name, sizeof name, "mix%02zu", i);
        put("expr_mix", name, mixes[i], strlen(mixes[i]));
    }
}

/* ---- timelines ------------------------------------------------------------ */

static void timeline_seeds(void)
{
    put_str("timeline", "doc.json",
            "{\"duration\": 4, \"fps\": 25, \"loop\": true, \"blink\": true, "
            "\"seed\": 7, \"keyframes\": ["
            "{\"t\": 0, \"expr\": {\"happiness\": 0}, \"ease\": \"smooth\"},"
            "{\"t\": 1.2, \"expr\": {\"happiness\": 1, \"surprise\": 0.3}, "
            "\"mouth\": 0.1},"
            "{\"t\": 2.5, \"expr\": \"sad=0.8\", \"eyes\": 0.8, \"brows\": -0.2, "
            "\"ease\": \"hold\"},"
            "{\"t\": 4, \"expr\": {}}]}");
    put_str("timeline", "minimal.json", "{\"keyframes\": [{\"t\": 0}]}");
    put_str("timeline", "eases.json",
            "{\"duration\": 1, \"fps\": 120, \"loop\": false, \"blink\": false, "
            "\"keyframes\": [{\"t\": 0, \"ease\": \"linear\"}, "
            "{\"t\": 0.25, \"ease\": \"in\", \"expr\": \"fear=2\"}, "
            "{\"t\": 0.5, \"ease\": \"out\", \"expr\": {\"anger\": 0.5, "
            "\"disgust\": 0.2}}, {\"t\": 1, \"eyes\": 0, \"mouth\": 0.8, "
            "\"brows\": 1}]}");
    put_str("timeline", "long.json",
            "{\"duration\": 600, \"fps\": 1, \"seed\": 4294967295, "
            "\"keyframes\": [{\"t\": 600, \"expr\": \"surprise\"}, {\"t\": 0}]}");
    put_str("timeline", "bad_range.json",
            "{\"duration\": 0, \"fps\": 1000, \"keyframes\": [{\"t\": -1}]}");
    put_str("timeline", "bad_types.json",
            "{\"duration\": \"4\", \"keyframes\": {\"t\": 0}}");
}

/* ---- pixels for the detector and the ASM fit ---------------------------- */

/* Header + pixels of a detect_image / shape_fit seed. */
static void pixel_seed(const char *target, const char *name, const uint8_t *hdr,
                       size_t hlen, const ft_image *im)
{
    size_t n = (size_t)im->width * (size_t)im->height * (size_t)im->channels;
    uint8_t *buf = malloc(hlen + n);
    int y;
    if (!buf) {
        g_fail = 1;
        return;
    }
    memcpy(buf, hdr, hlen);
    for (y = 0; y < im->height; y++)
        memcpy(buf + hlen + (size_t)y * im->width * im->channels,
               ft_image_px(im, 0, y), (size_t)im->width * im->channels);
    put(target, name, buf, hlen + n);
    free(buf);
}

/* A synthetic face: light skin ellipse, dark eyes, brows, mouth. */
static ft_image *synthetic_face(int s)
{
    ft_image *im = NULL;
    int x, y;
    if (ft_image_create(s, s, 1, &im) != FT_OK)
        return NULL;
    for (y = 0; y < s; y++)
        for (x = 0; x < s; x++) {
            double u = (x - s / 2.0) / (s * 0.32), v = (y - s / 2.0) / (s * 0.42);
            double ex = fabs(fabs(x - s / 2.0) - s * 0.14) / (s * 0.06);
            double ey = (y - s * 0.42) / (s * 0.035);
            int val = u * u + v * v < 1 ? 180 : 60;
            if (ex * ex + ey * ey < 1)
                val = 30;
            if (fabs(y - s * 0.34) < s * 0.02 && fabs(fabs(x - s / 2.0) - s * 0.14) < s * 0.08)
                val = 50;
            if (fabs(y - s * 0.7) < s * 0.025 && fabs(x - s / 2.0) < s * 0.12)
                val = 70;
            ft_image_px(im, x, y)[0] = (uint8_t)val;
        }
    return im;
}

static void put_s16(uint8_t *p, float v)
{
    int q = (int)lroundf(v * 4.0f);
    p[0] = (uint8_t)(q & 0xff);
    p[1] = (uint8_t)((q >> 8) & 0xff);
}

static void fit_seed(const char *name, const ft_image *grey, float bx, float by,
                     float bw, float bh, uint8_t opts)
{
    uint8_t hdr[11];
    hdr[0] = (uint8_t)(grey->width - 8);
    hdr[1] = (uint8_t)(grey->height - 8);
    put_s16(hdr + 2, bx);
    put_s16(hdr + 4, by);
    put_s16(hdr + 6, bw);
    put_s16(hdr + 8, bh);
    hdr[10] = opts;
    pixel_seed("shape_fit", name, hdr, sizeof hdr, grey);
}

static void face_pixel_seeds(const char *astronaut)
{
    ft_image *syn = synthetic_face(96), *a = NULL;
    uint8_t hdr[4];
    if (syn) {
        hdr[0] = 95;
        hdr[1] = 95;
        hdr[2] = 0;    /* grey, default options */
        hdr[3] = 0;
        pixel_seed("detect_image", "synthetic.bin", hdr, 4, syn);
        hdr[2] = 0x30; /* eyes, min_size */
        hdr[3] = 20;
        pixel_seed("detect_image", "synthetic_eyes.bin", hdr, 4, syn);
        fit_seed("synthetic.bin", syn, 18, 14, 60, 70, 0);
        fit_seed("synthetic_eyes_300w.bin", syn, 14, 10, 66, 76, 0x60);
        fit_seed("outside.bin", syn, -500, 90, 40, 40, 0);
        ft_image_destroy(syn);
    }
    /* The public-domain sample photo, when scripts/setup.sh has put it in
     * data/: its head, 128 x 128 (generated at build time, never
     * committed). */
    if (astronaut && ft_image_load(astronaut, NULL, &a) == FT_OK &&
        a->width >= 353 && a->height >= 256) {
        ft_image *g = NULL, *rgb = NULL;
        int x, y, c;
        if (ft_image_create(128, 128, 1, &g) == FT_OK &&
            ft_image_create(128, 128, 3, &rgb) == FT_OK) {
            for (y = 0; y < 128; y++)
                for (x = 0; x < 128; x++)
                    for (c = 0; c < 3; c++) {
                        int sx = 97 + 2 * x, sy = 2 * y;
                        int v = (ft_image_px(a, sx, sy)[c % a->channels] +
                                 ft_image_px(a, sx + 1, sy)[c % a->channels] +
                                 ft_image_px(a, sx, sy + 1)[c % a->channels] +
                                 ft_image_px(a, sx + 1, sy + 1)[c % a->channels] + 2) / 4;
                        ft_image_px(rgb, x, y)[c] = (uint8_t)v;
                    }
            for (y = 0; y < 128; y++)
                for (x = 0; x < 128; x++) {
                    const uint8_t *p = ft_image_px(rgb, x, y);
                    ft_image_px(g, x, y)[0] = (uint8_t)((p[0] * 77 + p[1] * 150 + p[2] * 29) >> 8);
                }
            hdr[0] = 127;
            hdr[1] = 127;
            hdr[2] = 1; /* RGB */
            hdr[3] = 0;
            pixel_seed("detect_image", "astronaut_rgb.bin", hdr, 4, rgb);
            hdr[2] = 0x20; /* grey, eyes */
            pixel_seed("detect_image", "astronaut_grey.bin", hdr, 4, g);
            fit_seed("astronaut.bin", g, 45.5f, 42.5f, 37, 37, 0);
            fit_seed("astronaut_300w.bin", g, 43, 45, 42, 42, 0x21);
        }
        ft_image_destroy(g);
        ft_image_destroy(rgb);
    }
    ft_image_destroy(a);
}

/* ---- animation writers ----------------------------------------------------- */

static void encode_seeds(void)
{
    static const struct {
        const char *name;
        uint8_t w, h, n, mode, q;
    } v[] = {
        {"gif_rgb3.bin", 31, 23, 2, 1, 80},          /* RGB, auto palette */
        {"gif_grey_global.bin", 15, 15, 1, 0 | 8, 50},
        {"gif_rgba_perframe.bin", 47, 9, 5, 2 | 16, 100},
        {"gif_loop1.bin", 7, 40, 3, 1 | 128, 0},
        {"webp_rgba.bin", 20, 20, 2, 2 | 64, 70},
        {"webp_lossless.bin", 9, 12, 3, 1 | 64, 100},
    };
    size_t i, j;
    for (i = 0; i < sizeof v / sizeof v[0]; i++) {
        uint8_t buf[5 + 6 + 600];
        size_t n = 0;
        buf[n++] = (uint8_t)(v[i].w - 1);
        buf[n++] = (uint8_t)(v[i].h - 1);
        buf[n++] = (uint8_t)(v[i].n - 1);
        buf[n++] = v[i].mode;
        buf[n++] = v[i].q;
        for (j = 0; j < v[i].n; j++)
            buf[n++] = (uint8_t)(3 + j * 7);
        for (j = 0; j < 600; j++)
            buf[n++] = (uint8_t)((j * 37) ^ (j >> 3) ^ (i * 11));
        put("encode_gif", v[i].name, buf, n);
    }
}

int main(int argc, char **argv)
{
    if (argc != 2 && argc != 3) {
        fprintf(stderr, "usage: %s OUTDIR [SAMPLE_PHOTO]\n", argv[0]);
        return 2;
    }
    g_out = argv[1];
    if (mkdir(g_out, 0755) != 0 && errno != EEXIST) {
        perror(g_out);
        return 1;
    }
    image_seeds();
    landmark_seeds();
    cli_seeds();
    cascade_seeds();
    shape_seeds();
    cli_args_seeds();
    expr_mix_seeds();
    timeline_seeds();
    face_pixel_seeds(argc == 3 ? argv[2] : NULL);
    encode_seeds();
    return g_fail;
}
