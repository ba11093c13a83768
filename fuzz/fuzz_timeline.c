/* Fuzz target: JSON animation timelines (ft_timeline_parse_json) and the
 * evaluation of what was accepted. Input: a timeline document. An accepted
 * timeline must have a duration in (0, 600] s, fps in 1..120, and every
 * parameter it produces, at frame times and at arbitrary times (before the
 * start, after the end), must be finite. */
#include <math.h>

#include "fuzz_common.h"
#include "facetoon/expr.h"

static void check_params(const ft_rig_params *p)
{
    const float *f = (const float *)p;
    size_t i;
    for (i = 0; i < sizeof *p / sizeof(float); i++)
        FT_FUZZ_CHECK(isfinite(f[i]));
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char detail[256];
    ft_timeline *tl = (ft_timeline *)detail; /* poison */
    ft_rig_params p;
    ft_status st;
    int frames, i, step;
    static const float odd_times[] = {-1.0f, -1e30f, 0.0f, 1e-7f, 1e30f,
                                      INFINITY, -INFINITY, NAN};

    memset(&p, 0, sizeof p);
    memset(detail, 'x', sizeof detail);
    detail[0] = '\0';
    st = ft_timeline_parse_json((const char *)data, size, &tl);
    ft_fuzz_check_status(st);
    if (st != FT_OK) {
        FT_FUZZ_CHECK(tl == NULL);
        ft_fuzz_check_error();
        return 0;
    }
    FT_FUZZ_CHECK(tl != NULL);
    FT_FUZZ_CHECK(ft_timeline_duration(tl) > 0.0f &&
                  ft_timeline_duration(tl) <= FT_TIMELINE_MAX_SECONDS);
    FT_FUZZ_CHECK(ft_timeline_fps(tl) >= 1 &&
                  ft_timeline_fps(tl) <= FT_TIMELINE_MAX_FPS);
    frames = ft_timeline_frames(tl);
    FT_FUZZ_CHECK(frames >= 1 &&
                  frames <= (int)(FT_TIMELINE_MAX_SECONDS * FT_TIMELINE_MAX_FPS) + 1);
    /* at most ~64 evaluations per input */
    step = frames / 48 + 1;
    for (i = 0; i < frames; i += step) {
        float t = ft_timeline_frame_time(tl, i);
        FT_FUZZ_CHECK(isfinite(t));
        ft_timeline_eval(tl, t, &p);
        check_params(&p);
        FT_FUZZ_CHECK(isfinite(ft_timeline_blink(tl, t)));
    }
    ft_timeline_eval(tl, ft_timeline_frame_time(tl, frames - 1), &p);
    check_params(&p);
    for (i = 0; i < (int)(sizeof odd_times / sizeof odd_times[0]); i++) {
        ft_timeline_eval(tl, odd_times[i], &p);
        check_params(&p);
    }
    ft_timeline_destroy(tl);
    return 0;
}
