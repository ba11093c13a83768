/* facetoon demo and batch animate, end to end on the sample portrait. */
#define _POSIX_C_SOURCE 200809L
#include <gif_lib.h>

#include "ft_test_cli.h"

/* The tool with only its stderr kept. */
static int run(const char *args, char *err, size_t cap)
{
    char out[8192];
    return ft_test_run_cli(args, out, sizeof out, err, cap);
}

static void test_demo_gif(void **state)
{
    char out[600], args[800], err[4096];
    GifFileType *g;
    int e = 0, i, loop = -1, delay_total = 0;
    (void)state;
    snprintf(out, sizeof out, "%s/demo.gif", ft_test_tmpdir());
    unlink(out);
    snprintf(args, sizeof args, "demo -o %s --fps 8 --size 160 --hold 0.75 -q", out);
    assert_int_equal(run(args, err, sizeof err), 0);
    assert_int_equal(ft_test_count_lines(err), 0);          /* --quiet */
    g = DGifOpenFileName(out, &e);
    assert_non_null(g);
    assert_int_equal(DGifSlurp(g), GIF_OK);
    assert_int_equal(g->SWidth, 160);
    assert_int_equal(g->SHeight, 160);
    /* 6 expressions x 0.75 s x 8 fps = 36 frames; identical neighbours may
     * be merged into longer frames, so check the total time instead */
    assert_true(g->ImageCount >= 12);
    for (i = 0; i < g->ImageCount; i++) {
        GraphicsControlBlock gcb;
        if (DGifSavedExtensionToGCB(g, i, &gcb) == GIF_OK)
            delay_total += gcb.DelayTime;
    }
    /* NETSCAPE2.0 loop block: giflib attaches it to the first image */
    {
        ExtensionBlock *b = g->SavedImages[0].ExtensionBlocks;
        int nb = g->SavedImages[0].ExtensionBlockCount;
        for (i = 0; i + 1 < nb; i++)
            if (b[i].Function == APPLICATION_EXT_FUNC_CODE && b[i].ByteCount == 11 &&
                memcmp(b[i].Bytes, "NETSCAPE2.0", 11) == 0 && b[i + 1].ByteCount >= 3)
                loop = b[i + 1].Bytes[1] | (b[i + 1].Bytes[2] << 8);
    }
    assert_int_equal(delay_total, 450);       /* 4.5 s in centiseconds */
    assert_int_equal(loop, 0);                /* forever */
    DGifCloseFile(g, &e);
}

static void test_demo_usage(void **state)
{
    char err[4096];
    (void)state;
    assert_int_equal(run("demo --fps 0", err, sizeof err), 2);
    assert_int_equal(ft_test_count_lines(err), 1);
    assert_int_equal(run("demo --hold -1", err, sizeof err), 2);
    assert_int_equal(run("demo -o - --format png", err, sizeof err), 2);
    assert_int_equal(run("demo extra", err, sizeof err), 2);
    assert_int_equal(run("demo --help", err, sizeof err), 0);
}

static void test_batch(void **state)
{
    char dir[600], bad[700], args[2400], err[4096], path[800];
    FILE *f;
    (void)state;
    snprintf(dir, sizeof dir, "%s/batch", ft_test_tmpdir());
    snprintf(args, sizeof args, "rm -rf %s", dir);
    assert_int_equal(system(args), 0);
    snprintf(bad, sizeof bad, "%s/broken.png", ft_test_tmpdir());
    f = fopen(bad, "w");
    fputs("not a png", f);
    fclose(f);
    snprintf(args, sizeof args,
             "animate %s/astronaut.png %s %s/astronaut.png -o %s/ --format webp "
             "--duration 0.4 --fps 5 --size 96 --style photo -q",
             FT_DATA_DIR, bad, FT_DATA_DIR, dir);
    assert_int_equal(run(args, err, sizeof err), 1);
    /* one line for the bad photo, one summary line (-q silences the
     * progress lines, never the summary of a failure) */
    assert_int_equal(ft_test_count_lines(err), 2);
    assert_non_null(strstr(err, "broken.png"));
    assert_non_null(strstr(err, "2 of 3 photos done, 1 failed"));
    snprintf(path, sizeof path, "%s/astronaut.webp", dir);
    assert_int_equal(access(path, R_OK), 0);
    snprintf(path, sizeof path, "%s/astronaut-2.webp", dir);
    assert_int_equal(access(path, R_OK), 0);
    snprintf(path, sizeof path, "%s/broken.webp", dir);
    assert_int_equal(access(path, F_OK), -1);
    /* several photos need a folder */
    snprintf(args, sizeof args, "animate %s/astronaut.png %s/astronaut.png -o x.gif",
             FT_DATA_DIR, FT_DATA_DIR);
    assert_int_equal(run(args, err, sizeof err), 2);
}


/* A batch in which every photo fails: exit 1, and the output folder the
 * run made (nothing was written into it) is gone again, for a GIF batch,
 * a batch of PNG frame folders, and a run that fails before the first
 * photo (the model). A folder that was there before the run stays, and
 * so does what is in it. */
static void test_batch_all_failed(void **state)
{
    static const char *const extra[] = {"", "--format png", "--model /nonexistent.ftsm"};
    char dir[600], bad[700], bad2[700], args[2400], err[4096], path[800];
    struct stat sb;
    unsigned i;
    (void)state;
    snprintf(dir, sizeof dir, "%s/allbad", ft_test_tmpdir());
    snprintf(bad, sizeof bad, "%s/broken.png", ft_test_tmpdir());
    snprintf(bad2, sizeof bad2, "%s/broken2.jpg", ft_test_tmpdir());
    ft_test_write_text(bad, "not a png");
    ft_test_write_text(bad2, "not a jpeg");
    for (i = 0; i < sizeof extra / sizeof extra[0]; i++) {
        ft_test_rm_tree(dir, 0);
        snprintf(args, sizeof args, "animate %s %s -o %s/ %s --duration 0.4 --fps 5 -q", bad,
                 bad2, dir, extra[i]);
        assert_int_equal(run(args, err, sizeof err), 1);
        if (stat(dir, &sb) == 0)
            fail_msg("'%s' left the folder it made (%d entries); stderr: %s", extra[i],
                     ft_test_dir_entries(dir, NULL), err);
        assert_int_equal(ft_test_temps_left(), 0);
    }
    /* a folder that was there, empty or not, is kept */
    assert_int_equal(mkdir(dir, 0755), 0);
    snprintf(args, sizeof args, "animate %s %s -o %s/ -q", bad, bad2, dir);
    assert_int_equal(run(args, err, sizeof err), 1);
    assert_int_equal(ft_test_dir_entries(dir, NULL), 0);
    snprintf(path, sizeof path, "%s/mine.txt", dir);
    ft_test_write_text(path, "the user's\n");
    snprintf(args, sizeof args, "animate %s %s -o %s -q", bad, bad2, dir);
    assert_int_equal(run(args, err, sizeof err), 1);
    assert_int_equal(ft_test_dir_entries(dir, NULL), 1);
    assert_int_equal(stat(path, &sb), 0);
    assert_int_equal(sb.st_size, 11);
    ft_test_rm_tree(dir, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_demo_gif),
        cmocka_unit_test(test_demo_usage),
        cmocka_unit_test(test_batch),
        cmocka_unit_test(test_batch_all_failed),
    };
    FT_TEST_REQUIRE_PATH(FT_DATA_DIR "/astronaut.png");
    return cmocka_run_group_tests(tests, NULL, NULL);
}
