/* facetoon animate --audio SPEECH: the lip-synced animation of one photo. */
#ifndef FT_CLI_ANIMATE_AUDIO_H
#define FT_CLI_ANIMATE_AUDIO_H

#include "face.h"

/* The duration follows o->audio; the mouth follows the voice on top of the
 * expression mix and blinks; MP4/WebM carry the audio. Returns an exit
 * code (messages printed). */
int ft_cli_animate_audio(const char *cmd, const char *in, const char *out,
                         const ft_cli_anim_opts *o);

#endif
