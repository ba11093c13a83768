/* Private interface of the safe outputs (output.c): what the library's
 * writers call around making a file inside a temporary, so that it cannot
 * come after ft_output_stop's sweep. */
#ifndef FT_OUTPUT_INTERNAL_H
#define FT_OUTPUT_INTERNAL_H

#include "facetoon/output.h"

/* Begin making a file or folder in (or as) a registered temporary, or
 * renaming one into place: takes the outputs' lock (end with
 * ft__output_create_end, soon: a system call or two, never a wait; errno
 * is kept). After ft_output_stop it waits for the end of the process. */
void ft__output_create_begin(void);
void ft__output_create_end(void);

/* Create frame file i (frame_NNNNN.png, O_TRUNC, 0666 & ~umask) in the
 * temporary folder of a FOLDER output, recorded first (ft_output_set_frames
 * i + 1) so that a sweep removes it: the descriptor, or -1 with errno. */
int ft__output_create_frame(ft_output *o, int i);

#endif
