/* TEMPORARY: keeps the tool linking until the detector lands. The detect
 * engineer deletes this file when adding the real implementation. */
#include "facetoon/detect.h"

void ft_detect_opts_init(ft_detect_opts *o) { (void)o; }
ft_status ft_detector_load(const char *path, ft_detector **out, char *detail, size_t cap)
{ (void)path; (void)detail; (void)cap; *out = NULL; return FT_ERR_UNSUPPORTED; }
ft_status ft_detector_load_mem(const char *xml, size_t len, ft_detector **out, char *detail, size_t cap)
{ (void)xml; (void)len; (void)detail; (void)cap; *out = NULL; return FT_ERR_UNSUPPORTED; }
void ft_detector_destroy(ft_detector *d) { (void)d; }
ft_status ft_detect(const ft_detector *d, const ft_image *img, const ft_detect_opts *opts, ft_face **faces, int *n)
{ (void)d; (void)img; (void)opts; *faces = NULL; *n = 0; return FT_ERR_UNSUPPORTED; }
void ft_faces_free(ft_face *faces) { (void)faces; }
