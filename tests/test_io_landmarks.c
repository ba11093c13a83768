/* .pts / JSON landmark files. */
#include <math.h>
#include "ft_test.h"

static ft_landmarks sample_points(void)
{
    ft_landmarks lm;
    int i;
    for (i = 0; i < FT_NLANDMARKS; i++) {
        lm.pt[i].x = 10.0f + (float)i * 1.25f;
        lm.pt[i].y = 200.0f - (float)i * 0.5f;
    }
    return lm;
}

static void test_pts_roundtrip(void **state)
{
    ft_landmarks a = sample_points(), b;
    ft_rect box;
    char *txt = NULL;
    int i;
    (void)state;
    assert_int_equal(ft_landmarks_format_pts(&a, &txt), FT_OK);
    assert_non_null(strstr(txt, "n_points: 68"));
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 0, &b, &box), FT_OK);
    for (i = 0; i < FT_NLANDMARKS; i++) {
        assert_float_equal(a.pt[i].x, b.pt[i].x, 1e-3);
        assert_float_equal(a.pt[i].y, b.pt[i].y, 1e-3);
    }
    assert_float_equal(box.x, 10.0f, 1e-3);
    assert_float_equal(box.w, 67 * 1.25f, 1e-3);
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 1, &b, NULL), FT_ERR_RANGE);
    ft_free(txt);
    /* what the parsers would not read back is not written: NaN, or a value
     * whose text would not fit the buffer (1e30 overran it) */
    txt = NULL;
    a.pt[5].x = NAN;
    assert_int_equal(ft_landmarks_format_pts(&a, &txt), FT_ERR_RANGE);
    assert_null(txt);
    assert_non_null(strstr(ft_last_error(), "point 6 of 68"));
    a.pt[5].x = 1e30f;
    assert_int_equal(ft_landmarks_format_json(&a, NULL, 1, &txt), FT_ERR_RANGE);
    assert_null(txt);
    a.pt[5].x = 1e6f;
    assert_int_equal(ft_landmarks_format_pts(&a, &txt), FT_OK);
    ft_free(txt);
}

static void test_json_roundtrip(void **state)
{
    ft_landmarks a[2] = {sample_points(), sample_points()}, b;
    ft_rect boxes[2] = {{1, 2, 3, 4}, {5, 6, 7, 8}}, box;
    char *txt = NULL;
    (void)state;
    a[1].pt[30].x = 123.5f;
    assert_int_equal(ft_landmarks_format_json(a, boxes, 2, &txt), FT_OK);
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 1, &b, &box), FT_OK);
    assert_float_equal(b.pt[30].x, 123.5f, 1e-3);
    assert_float_equal(box.x, 5.0f, 1e-3);
    assert_float_equal(box.h, 8.0f, 1e-3);
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 2, &b, &box), FT_ERR_RANGE);
    ft_free(txt);
}

static void test_extreme_box_roundtrip(void **state)
{
    /* Points at the accepted extremes: the bounding box written for them
     * (2e6 wide) must be read back (FUZZING.md finding 1). */
    ft_landmarks a = sample_points(), b;
    ft_rect box;
    char *txt = NULL;
    (void)state;
    a.pt[0].x = -1e6f;
    a.pt[1].x = 1e6f;
    assert_int_equal(ft_landmarks_format_json(&a, NULL, 1, &txt), FT_OK);
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 0, &b, &box), FT_OK);
    assert_float_equal(box.w, 2e6f, 1.0f);
    ft_free(txt);
}

static void test_eye_centres(void **state)
{
    /* each eye's six points on a circle about a centre of its own, and
     * every other point far away: the centres come back, in 36-41,
     * 42-47 order, untouched by the rest */
    ft_landmarks lm = sample_points();
    ft_point eye[2];
    static const float cx[2] = {120.5f, 183.25f}, cy[2] = {96.0f, 101.75f};
    int i, k;
    (void)state;
    for (i = 0; i < FT_NLANDMARKS; i++)
        lm.pt[i].x += 5000.0f;
    for (k = 0; k < 2; k++)
        for (i = 0; i < 6; i++) {
            double a = i * 3.14159265358979 / 3.0;
            lm.pt[36 + 6 * k + i].x = cx[k] + (float)(9.0 * cos(a));
            lm.pt[36 + 6 * k + i].y = cy[k] + (float)(4.0 * sin(a));
        }
    ft_landmarks_eye_centres(&lm, eye);
    for (k = 0; k < 2; k++) {
        assert_float_equal(eye[k].x, cx[k], 1e-4);
        assert_float_equal(eye[k].y, cy[k], 1e-4);
    }
    /* one lid point moved by 6 px moves its eye's centre by 1 px only */
    lm.pt[44].y += 6.0f;
    ft_landmarks_eye_centres(&lm, eye);
    assert_float_equal(eye[0].y, cy[0], 1e-4);
    assert_float_equal(eye[1].y, cy[1] + 1.0f, 1e-4);
}

#define T5 "version: 1\nn_points: 5\n{\n1 2\n}\n"
#define T1 "{\"faces\":[{\"points\":[[1,2]]}]}"

static void test_bad_landmarks(void **state)
{
    ft_landmarks a = sample_points(), b;
    char *txt = NULL, *p;
    (void)state;
    assert_int_equal(ft_landmarks_parse("", 0, 0, &b, NULL), FT_ERR_EMPTY);
    /* each refusal says what is wrong (ft_last_error) */
    assert_int_equal(ft_landmarks_parse(T5, strlen(T5), 0, &b, NULL),
                     FT_ERR_CORRUPT);
    assert_string_equal(ft_last_error(), "n_points is 5: facetoon reads the 68-point iBUG layout");
    assert_int_equal(ft_landmarks_parse(T1, strlen(T1), 0, &b, NULL),
                     FT_ERR_CORRUPT);
    assert_string_equal(ft_last_error(), "face 0: \"points\" is not 68 [x, y] pairs");
    assert_int_equal(ft_landmarks_parse("{\"faces\":", 9, 0, &b, NULL), FT_ERR_CORRUPT);
    assert_string_equal(ft_last_error(), "not valid JSON");
    assert_int_equal(ft_landmarks_parse("{\"faces\":[]}", 12, 0, &b, NULL), FT_ERR_RANGE);
    assert_string_equal(ft_last_error(), "no face 0: the file has 0");
    assert_int_equal(ft_landmarks_parse("hello", 5, 0, &b, NULL), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), "no '{'"));
    assert_int_equal(ft_landmarks_format_pts(&a, &txt), FT_OK);
    /* truncated .pts: the first point missing named */
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt) / 2, 0, &b, NULL), FT_ERR_CORRUPT);
    assert_non_null(strstr(ft_last_error(), " of 68: not two numbers"));
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 1, &b, NULL), FT_ERR_RANGE);
    assert_string_equal(ft_last_error(), "no face 1: a .pts file holds one face");
    /* NaN and inf */
    p = strstr(txt, "{\n") + 2;
    memcpy(p, "nan   ", 6);
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 0, &b, NULL), FT_ERR_RANGE);
    assert_string_equal(ft_last_error(),
                        "point 1 of 68: not a finite coordinate within +-1000000");
    memcpy(p, "inf   ", 6);
    assert_int_equal(ft_landmarks_parse(txt, strlen(txt), 0, &b, NULL), FT_ERR_RANGE);
    ft_free(txt);
    /* outside the image */
    assert_int_equal(ft_landmarks_check(&a, 500, 500, 0), FT_OK);
    assert_int_equal(ft_landmarks_check(&a, 50, 500, 0), FT_ERR_RANGE);
    a.pt[3].y = -5;
    assert_int_equal(ft_landmarks_check(&a, 500, 500, 2), FT_ERR_RANGE);
    assert_int_equal(ft_landmarks_check(&a, 500, 500, 10), FT_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pts_roundtrip),
        cmocka_unit_test(test_json_roundtrip),
        cmocka_unit_test(test_extreme_box_roundtrip),
        cmocka_unit_test(test_eye_centres),
        cmocka_unit_test(test_bad_landmarks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
