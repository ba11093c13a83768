/* The optional libraries live in modules loaded on first use
 * (core/module.h): a program using libfacetoon maps no Cairo, libsndfile,
 * libmicrohttpd or libxml2 until it draws a face stroke, reads a sound
 * file, serves the studio or reads a cascade's XML; a missing module is FT_ERR_UNSUPPORTED with a one-line reason
 * naming it, not a crash, and the next call finds the module once it is
 * there (a failed search is not remembered). Each step depends on the one
 * before (a loaded module stays loaded), so this is one test. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>

#include "ft_test.h"

/* 68 points on an oval, 160 px across: eyes (36-47) 70 px apart */
static void oval_face(ft_landmarks *lm)
{
    int i;
    memset(lm, 0, sizeof *lm);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        double a = 2 * 3.14159265358979 * i / FT_NLANDMARKS;
        lm->pt[i].x = (float)(128 + 80 * cos(a));
        lm->pt[i].y = (float)(128 + 100 * sin(a));
    }
    for (i = 36; i < 48; i++) {
        double a = 2 * 3.14159265358979 * (i % 6) / 6;
        lm->pt[i].x = (float)((i < 42 ? 93 : 163) + 14 * cos(a));
        lm->pt[i].y = (float)(105 + 6 * sin(a));
    }
}

/* a 0.25 s 8 kHz mono 16-bit PCM WAV (a 440 Hz tone), written by hand */
static void write_wav(const char *path, int frames)
{
    uint8_t h[44];
    uint32_t data = (uint32_t)frames * 2, v;
    int i;
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    memcpy(h, "RIFF", 4);
    v = 36 + data;
    memcpy(h + 4, &v, 4); /* little-endian host (x86-64, arm64) */
    memcpy(h + 8, "WAVEfmt ", 8);
    v = 16;
    memcpy(h + 16, &v, 4);
    h[20] = 1, h[21] = 0, h[22] = 1, h[23] = 0;        /* PCM, mono */
    v = 8000;
    memcpy(h + 24, &v, 4);                             /* rate */
    v = 16000;
    memcpy(h + 28, &v, 4);                             /* bytes/s */
    h[32] = 2, h[33] = 0, h[34] = 16, h[35] = 0;       /* align, bits */
    memcpy(h + 36, "data", 4);
    memcpy(h + 40, &data, 4);
    assert_int_equal(fwrite(h, 1, sizeof h, f), sizeof h);
    for (i = 0; i < frames; i++) {
        int16_t s = (int16_t)lrint(8000 * sin(2 * 3.14159265358979 * 440 * i / 8000.0));
        assert_int_equal(fwrite(&s, 2, 1, f), 1);
    }
    fclose(f);
}

static void test_optional_libraries_load_on_first_use(void **state)
{
    char wav[1024], cmd[2048], line[2048];
    ft_toon_opts to;
    ft_landmarks lm;
    ft_audio a;
    ft_image *img = ft_test_gradient(256, 256, 3, 16), *ref;
    FILE *p;
    int lines = 0;
    (void)state;
    assert_non_null(img);
    ref = ft_test_gradient(256, 256, 3, 16);
    assert_non_null(ref);
    assert_false(ft_test_mapped("libcairo"));
    assert_false(ft_test_mapped("libsndfile"));
    assert_false(ft_test_mapped("libmicrohttpd"));
    assert_false(ft_test_mapped("libxml2"));

    /* the face strokes: module missing, then found */
    ft_toon_opts_init(&to);
    assert_true(to.stroke_width > 0.0f);
    oval_face(&lm);
    setenv("FT_CAIRO_MODULE", FT_TMP_DIR "/no-such-module.so", 1);
    assert_int_equal(ft_toon_draw_face(&to, &lm, NULL, img), FT_ERR_UNSUPPORTED);
    assert_non_null(strstr(ft_last_error(), "face strokes module"));
    assert_non_null(strstr(ft_last_error(), "FT_CAIRO_MODULE"));
    assert_int_equal(ft_test_diff_pixels(img, ref), 0); /* untouched */
    assert_false(ft_test_mapped("libcairo"));
    unsetenv("FT_CAIRO_MODULE");
    assert_int_equal(ft_toon_draw_face(&to, &lm, NULL, img), FT_OK);
    assert_true(ft_test_diff_pixels(img, ref) > 500); /* strokes drawn */
    assert_true(ft_test_mapped("facetoon-cairo.so"));
    assert_true(ft_test_mapped("libcairo"));

    /* sound files */
    mkdir(FT_TMP_DIR, 0755);
    snprintf(wav, sizeof wav, "%s/tone.wav", FT_TMP_DIR);
    write_wav(wav, 2000);
    setenv("FT_SNDFILE_MODULE", FT_TMP_DIR "/no-such-module.so", 1);
    assert_int_equal(ft_audio_load(wav, &a), FT_ERR_UNSUPPORTED);
    assert_non_null(strstr(ft_last_error(), "sound file module"));
    assert_non_null(strstr(ft_last_error(), "FT_SNDFILE_MODULE"));
    assert_null(strchr(ft_last_error(), '\n'));
    assert_false(ft_test_mapped("libsndfile"));
    unsetenv("FT_SNDFILE_MODULE");
    assert_int_equal(ft_audio_load(wav, &a), FT_OK);
    assert_int_equal(a.frames, 2000);
    assert_int_equal(a.sample_rate, 8000);
    assert_int_equal(a.channels, 1);
    assert_true(a.samples[20] > 0.1f || a.samples[20] < -0.1f);
    ft_audio_free(&a);
    assert_true(ft_test_mapped("libsndfile"));

    /* the web server of `facetoon serve`: one line, non-zero exit */
    snprintf(cmd, sizeof cmd, "FT_HTTP_MODULE=%s/none.so %s serve --port 0 2>&1",
             FT_TMP_DIR, FT_CLI);
    p = popen(cmd, "r");
    assert_non_null(p);
    line[0] = '\0';
    while (fgets(cmd, sizeof cmd, p)) {
        snprintf(line, sizeof line, "%s", cmd);
        lines++;
    }
    assert_true(pclose(p) != 0);
    assert_int_equal(lines, 1);
    assert_non_null(strstr(line, "web server module"));
    assert_non_null(strstr(line, "not found"));

    /* a cascade given as XML text */
    if (access(FT_DETECT_DEFAULT_CASCADE, R_OK) == 0) {
        uint8_t *xml = NULL;
        size_t len = 0;
        ft_detector *d = NULL;
        assert_int_equal(ft_read_file(FT_DETECT_DEFAULT_CASCADE, 1 << 24, &xml, &len), FT_OK);
        setenv("FT_XML_MODULE", FT_TMP_DIR "/no-such-module.so", 1);
        assert_int_equal(ft_detector_load_mem((const char *)xml, len, &d), FT_ERR_UNSUPPORTED);
        assert_null(d);
        assert_non_null(strstr(ft_last_error(), "cascade XML module"));
        assert_false(ft_test_mapped("libxml2"));
        unsetenv("FT_XML_MODULE");
        assert_int_equal(ft_detector_load_mem((const char *)xml, len, &d), FT_OK);
        assert_non_null(d);
        assert_true(ft_test_mapped("libxml2"));
        ft_detector_destroy(d);
        ft_free(xml);
    } else {
        printf("(opencv-data absent: the XML module part is left out)\n");
    }

    ft_image_destroy(img);
    ft_image_destroy(ref);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_optional_libraries_load_on_first_use),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
