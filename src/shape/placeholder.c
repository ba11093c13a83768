/* TEMPORARY: keeps the tool linking until the ASM lands. The shape
 * engineer deletes this file when adding the real implementation. */
#include <string.h>
#include "facetoon/shape.h"

ft_status ft_shape_model_load(const char *path, ft_shape_model **out, char *detail, size_t cap)
{ (void)path; (void)detail; (void)cap; *out = NULL; return FT_ERR_UNSUPPORTED; }
ft_status ft_shape_model_load_mem(const uint8_t *buf, size_t len, ft_shape_model **out, char *detail, size_t cap)
{ (void)buf; (void)len; (void)detail; (void)cap; *out = NULL; return FT_ERR_UNSUPPORTED; }
void ft_shape_model_destroy(ft_shape_model *m) { (void)m; }
void ft_shape_model_mean(const ft_shape_model *m, ft_landmarks *mean) { (void)m; memset(mean, 0, sizeof *mean); }
void ft_shape_align_mean(const ft_shape_model *m, const ft_landmarks *face, ft_landmarks *aligned) { (void)m; *aligned = *face; }
void ft_fit_opts_init(ft_fit_opts *o) { memset(o, 0, sizeof *o); }
ft_status ft_shape_fit(const ft_shape_model *m, const ft_image *img, const ft_rect *box, const ft_point *eyes, const ft_fit_opts *opts, ft_landmarks *out)
{ (void)m; (void)img; (void)box; (void)eyes; (void)opts; (void)out; return FT_ERR_UNSUPPORTED; }
ft_status ft_shape_fit_from(const ft_shape_model *m, const ft_image *img, const ft_landmarks *start, const ft_fit_opts *opts, ft_landmarks *out)
{ (void)m; (void)img; (void)start; (void)opts; (void)out; return FT_ERR_UNSUPPORTED; }
