/* A looping cartoon GIF of the face in a photo, through the pipeline API.
 *   cc photo_to_gif.c $(pkg-config --cflags --libs facetoon)
 *   ./a.out face.jpg out.gif */
#include <stdio.h>

#include <facetoon/facetoon.h>

int main(int argc, char **argv)
{
    ft_image *img = NULL;
    ft_pipeline *pl = NULL;
    ft_pipeline_opts po;
    ft_timeline *tl = NULL;
    ft_anim_opts ao;
    ft_expr_mix mix;
    ft_status st;
    if (argc != 3) {
        fprintf(stderr, "usage: %s IN OUT.gif\n", argv[0]);
        return 2;
    }
    if ((st = ft_image_load(argv[1], NULL, &img)) != FT_OK) {
        fprintf(stderr, "%s: %s\n", argv[1], ft_strerror(st));
        return 1;
    }
    ft_pipeline_opts_init(&po);   /* largest face, "toon" style */
    po.size = 256;                /* frames of at most 256 px */
    st = ft_pipeline_create(img, &po, &pl);
    ft_image_destroy(img);
    if (st != FT_OK) {
        fprintf(stderr, "%s: %s\n", argv[1], ft_last_error());
        return 1;
    }
    ft_expr_mix_zero(&mix);
    mix.w[FT_EXPR_HAPPINESS] = 1.0f;  /* smile in, hold, back: a loop */
    st = ft_timeline_create_default(&mix, 2.0f, 12, 1, 1, &tl);
    ft_anim_opts_init(&ao);
    ao.format = FT_ANIM_GIF;
    ao.loop_count = 0;                /* loop for ever */
    if (st == FT_OK)
        st = ft_pipeline_run(pl, tl, &ao, argv[2], NULL, NULL);
    if (st != FT_OK)
        fprintf(stderr, "%s: %s\n", argv[2], ft_last_error());
    ft_timeline_destroy(tl);
    ft_pipeline_destroy(pl);
    return st == FT_OK ? 0 : 1;
}
