/* TEMPORARY: keeps the tool linking until the encoders land. The encode
 * engineer deletes this file when adding the real implementation. */
#include <string.h>
#include "facetoon/encode.h"

ft_anim_format ft_anim_format_from_path(const char *path) { (void)path; return FT_ANIM_UNKNOWN; }
ft_anim_format ft_anim_format_from_name(const char *name) { (void)name; return FT_ANIM_UNKNOWN; }
void ft_anim_opts_init(ft_anim_opts *o) { memset(o, 0, sizeof *o); }
ft_status ft_anim_writer_create(int width, int height, const ft_anim_opts *opts, ft_anim_writer **out)
{ (void)width; (void)height; (void)opts; *out = NULL; return FT_ERR_UNSUPPORTED; }
ft_status ft_anim_writer_add(ft_anim_writer *w, const ft_image *frame, int timestamp_ms)
{ (void)w; (void)frame; (void)timestamp_ms; return FT_ERR_UNSUPPORTED; }
ft_status ft_anim_writer_finish(ft_anim_writer *w, const char *path, int end_ms)
{ (void)w; (void)path; (void)end_ms; return FT_ERR_UNSUPPORTED; }
const char *ft_anim_writer_last_error(const ft_anim_writer *w) { (void)w; return "encoders not built yet"; }
void ft_anim_writer_destroy(ft_anim_writer *w) { (void)w; }
