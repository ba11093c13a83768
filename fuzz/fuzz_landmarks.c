/* Fuzz target: .pts / JSON landmark parsing (ft_landmarks_parse).
 * Input: a landmark document. Accepted landmarks must be finite and within
 * the documented +-1e6; formatting them as .pts and JSON and parsing the
 * text again must give the same points (to the 3 printed decimals). */
#include <math.h>

#include "fuzz_common.h"

static void check_same(const ft_landmarks *a, const ft_landmarks *b)
{
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        float tx = 1e-3f + 1e-6f * fabsf(a->pt[i].x);
        float ty = 1e-3f + 1e-6f * fabsf(a->pt[i].y);
        FT_FUZZ_CHECK(fabsf(a->pt[i].x - b->pt[i].x) <= tx);
        FT_FUZZ_CHECK(fabsf(a->pt[i].y - b->pt[i].y) <= ty);
    }
}

static void roundtrip(const ft_landmarks *lm, const ft_rect *box)
{
    char *text = NULL;
    ft_landmarks back;
    ft_rect bbox;
    ft_status st;

    FT_FUZZ_CHECK(ft_landmarks_format_pts(lm, &text) == FT_OK);
    st = ft_landmarks_parse(text, strlen(text), 0, &back, &bbox);
    FT_FUZZ_CHECK(st == FT_OK);
    check_same(lm, &back);
    ft_free(text);

    /* Known limitation (FUZZING.md, finding 1): the box of points spread
     * over more than 1e6 px is itself wider than the parser's 1e6 limit, so
     * such a document is written but refused on reading. */
    if (fabsf(box->w) > 1e6f || fabsf(box->h) > 1e6f)
        return;
    text = NULL;
    FT_FUZZ_CHECK(ft_landmarks_format_json(lm, box, 1, &text) == FT_OK);
    st = ft_landmarks_parse(text, strlen(text), 0, &back, &bbox);
    FT_FUZZ_CHECK(st == FT_OK);
    check_same(lm, &back);
    ft_free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int face;
    for (face = 0; face < 2; face++) {
        ft_landmarks lm;
        ft_rect box;
        ft_status st = ft_landmarks_parse((const char *)data, size, face, &lm,
                                          &box);
        int i;
        ft_fuzz_check_status(st);
        if (st != FT_OK)
            continue;
        for (i = 0; i < FT_NLANDMARKS; i++) {
            FT_FUZZ_CHECK(isfinite(lm.pt[i].x) && isfinite(lm.pt[i].y));
            FT_FUZZ_CHECK(fabsf(lm.pt[i].x) <= 1e6f && fabsf(lm.pt[i].y) <= 1e6f);
        }
        FT_FUZZ_CHECK(isfinite(box.x) && isfinite(box.y) && isfinite(box.w) &&
                      isfinite(box.h));
        (void)ft_landmarks_check(&lm, 640, 480, 0.0f);
        roundtrip(&lm, &box);
    }
    return 0;
}
