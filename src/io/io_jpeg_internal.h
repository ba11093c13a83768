/* Private to the JPEG files of the io module (io_jpeg.c, jpeg_reuse.c):
 * libjpeg's error handling and the encoder's settings, shared so that
 * both encode exactly alike. */
#ifndef FT_IO_JPEG_INTERNAL_H
#define FT_IO_JPEG_INTERNAL_H

#include <setjmp.h>
#include <stdio.h>

#include <jpeglib.h>

#include "facetoon/image.h"

typedef struct {
    struct jpeg_error_mgr pub;
    jmp_buf jb;
    int truncated;
    int too_many_scans; /* the decoder's progress monitor stopped it */
    /* jpeg_mem_dest's output lives here: memory whose address escapes,
     * so it stays valid across the longjmp. */
    unsigned char *outbuf;
    unsigned long outlen;
} ft__jpeg_err;

/* error_exit (longjmp to jb), emit_message (counts warnings, notes a
 * truncated file), output_message (silent). */
void ft__jpeg_error_exit(j_common_ptr cinfo);
void ft__jpeg_emit(j_common_ptr cinfo, int level);
void ft__jpeg_output_message(j_common_ptr cinfo);

/* The encoder's parameters for a width x height image (grey: 1 component,
 * else RGB in): defaults, quality, 4:2:0 below quality 90 and 4:4:4 from 90. */
void ft__jpeg_encode_setup(struct jpeg_compress_struct *cinfo, int width, int height,
                           int grey, int quality);

/* Encode the w x h rectangle of img at (x0, y0) (img checked, quality
 * 1..100) to a malloc'ed buffer. FT_ERR_ENCODE on a libjpeg failure. */
ft_status ft__jpeg_encode_rect(const ft_image *img, int x0, int y0, int w, int h,
                               int quality, uint8_t **bufp, size_t *lenp);

#endif
