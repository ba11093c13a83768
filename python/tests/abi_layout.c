/* Prints, as JSON, the size of every struct the Python binding declares
 * (python/facetoon/_ffi.py, cffi ABI mode lays them out from its own
 * declarations) and the offset of each field: test_abi.py compares them
 * with cffi's, so a header change the binding does not mirror fails. */
#include <stddef.h>
#include <stdio.h>

#include "facetoon/facetoon.h"
#include "facetoon/pipeline.h"

static int first_struct = 1, first_field;

static void begin(const char *name, size_t size)
{
    printf("%s\n  \"%s\": {\"size\": %zu, \"fields\": {", first_struct ? "{" : ",", name, size);
    first_struct = 0;
    first_field = 1;
}

static void field(const char *name, size_t off)
{
    printf("%s\"%s\": %zu", first_field ? "" : ", ", name, off);
    first_field = 0;
}

static void end(void)
{
    printf("}}");
}

#define S(T) begin(#T, sizeof(T))
#define F(T, f) field(#f, offsetof(T, f))

int main(void)
{
    S(ft_point); F(ft_point, x); F(ft_point, y); end();
    S(ft_rect); F(ft_rect, x); F(ft_rect, y); F(ft_rect, w); F(ft_rect, h); end();
    S(ft_landmarks); F(ft_landmarks, pt); end();
    S(ft_image); F(ft_image, width); F(ft_image, height); F(ft_image, channels);
    F(ft_image, stride); F(ft_image, data); F(ft_image, owns); end();
    S(ft_load_opts); F(ft_load_opts, max_pixels); F(ft_load_opts, no_orientation);
    F(ft_load_opts, reserved); end();
    S(ft_rig_params); F(ft_rig_params, eye_open); F(ft_rig_params, lower_lid);
    F(ft_rig_params, brow_raise); F(ft_rig_params, brow_head); F(ft_rig_params, brow_tail);
    F(ft_rig_params, brow_in); F(ft_rig_params, mouth_open); F(ft_rig_params, mouth_width);
    F(ft_rig_params, corner_lift); F(ft_rig_params, upper_lip); F(ft_rig_params, lower_lip);
    F(ft_rig_params, teeth); F(ft_rig_params, roll); F(ft_rig_params, reserved); end();
    S(ft_expr_mix); F(ft_expr_mix, w); end();
    S(ft_keyframe); F(ft_keyframe, t); F(ft_keyframe, mix); F(ft_keyframe, eyes);
    F(ft_keyframe, mouth); F(ft_keyframe, brows); F(ft_keyframe, ease); F(ft_keyframe, roll);
    end();
    S(ft_caricature_opts); F(ft_caricature_opts, exaggerate); F(ft_caricature_opts, trapezoid);
    F(ft_caricature_opts, trapezoid_amount); F(ft_caricature_opts, trapezoid_shrink);
    F(ft_caricature_opts, falloff); F(ft_caricature_opts, reserved); end();
    S(ft_anim_opts); F(ft_anim_opts, format); F(ft_anim_opts, loop_count);
    F(ft_anim_opts, quality); F(ft_anim_opts, threads); F(ft_anim_opts, gif_palette);
    F(ft_anim_opts, reserved); end();
    S(ft_pipeline_opts); F(ft_pipeline_opts, landmarks); F(ft_pipeline_opts, face_index);
    F(ft_pipeline_opts, model); F(ft_pipeline_opts, model_path); F(ft_pipeline_opts, detector);
    F(ft_pipeline_opts, size); F(ft_pipeline_opts, caricature); F(ft_pipeline_opts, style);
    F(ft_pipeline_opts, threads); F(ft_pipeline_opts, eyes); F(ft_pipeline_opts, mouth);
    F(ft_pipeline_opts, brows); F(ft_pipeline_opts, fit_method);
    F(ft_pipeline_opts, reserved); end();
    printf(",\n  \"constants\": {\"FT_MAX_DIM\": %d, \"FT_NLANDMARKS\": %d, "
           "\"FT_EXPR_COUNT\": %d, \"FT_ANIM_UNKNOWN\": %d},\n",
           FT_MAX_DIM, FT_NLANDMARKS, (int)FT_EXPR_COUNT, (int)FT_ANIM_UNKNOWN);
    printf("  \"statuses\": [");
#define FT__NAME(name, msg) printf("%s\"%s\"", name == 0 ? "" : ", ", #name);
    FT_STATUS_LIST(FT__NAME)
#undef FT__NAME
    printf("],\n  \"expressions\": [");
    {
        int i;
        for (i = 0; i < FT_EXPR_COUNT; i++)
            printf("%s\"%s\"", i ? ", " : "", ft_expr_name((ft_expr)i));
    }
    printf("]\n}\n");
    return 0;
}
