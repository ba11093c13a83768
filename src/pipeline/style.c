/* Stage 5b: the style of one warped frame. The one seam where the look is
 * decided: it gets the warped frame and the landmarks as the frame shows
 * them (a stroke renderer draws from those). */
#include "pipeline_internal.h"

ft_status ft__pipeline_style(ft_pipeline *pl, const ft_image *frame,
                             const ft_landmarks *moved, const ft_rig_params *p,
                             ft_image **out)
{
    ft_status st;
    (void)moved;
    (void)p;
    *out = NULL;
    st = ft_image_create(frame->width, frame->height, frame->channels, out);
    if (st != FT_OK)
        return st;
    st = pl->toon ? ft_toon_render(pl->toon_r, frame, *out)
                  : ft_image_copy_pixels(frame, *out);
    if (st != FT_OK) {
        ft_image_destroy(*out);
        *out = NULL;
    }
    return st;
}
