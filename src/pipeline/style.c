/* Stage 5b: the style of one warped frame. The one seam where the look is
 * decided: it gets the warped frame and the landmarks as the frame shows
 * them, from which the toon styles draw the face strokes. */
#include "pipeline_internal.h"

ft_status ft__pipeline_style(ft_pipeline *pl, const ft_image *frame,
                             const ft_landmarks *moved, const ft_rig_params *p,
                             ft_image *out)
{
    static const float neutral_eyes[2] = {1.0f, 1.0f};
    ft_status st;
    /* toon styles: the cached flat layer, then the face strokes drawn from
     * the moved landmarks (a closed eye from the rig's eye opening) */
    if (!pl->toon)
        st = ft_image_copy_pixels(frame, out);
    else if (moved && frame->channels >= 3)
        st = ft_toon_render_face(pl->toon_r, frame, moved,
                                 p ? p->eye_open : neutral_eyes, out);
    else
        st = ft_toon_render(pl->toon_r, frame, out);
    return st;
}
