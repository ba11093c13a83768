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

/* The status of the error libjpeg raised in a decompressor whose err is an
 * ft__jpeg_err (its message code; the progress monitor's too_many_scans),
 * its detail set for what is not plain corrupt data: a truncated file,
 * FT_ERR_NOMEM, FT_ERR_TOO_LARGE (a side over libjpeg's 65500, a buffer
 * over max_memory_to_use), FT_ERR_UNSUPPORTED (more scans than the limit,
 * 12-bit, lossless, hierarchical, arithmetic-coded, a colour space it does
 * not convert), FT_ERR_CORRUPT for the rest. */
ft_status ft__jpeg_decode_error(j_decompress_ptr cinfo);

/* libjpeg's memory limit (mem->max_memory_to_use) for a decompressor whose
 * header was read, as the pixel limit in force allows: a progressive (or
 * multi-scan) file's coefficients are kept for the whole image, 2 bytes
 * each (a JCOEF), one per pixel and component (600 MB for 100 MP of 4:4:4
 * colour, 800 MB of CMYK); max_pixels of them plus the MCUs' padding (up
 * to 32 px more each way) and 64 MB for its other buffers. Beyond the
 * limit libjpeg wants a backing store it has not (JERR_NO_BACKING_STORE). */
long ft__jpeg_memory_limit(const struct jpeg_decompress_struct *cinfo,
                           uint64_t max_pixels);

/* The encoder's parameters for a width x height image (grey: 1 component,
 * else RGB in): defaults, quality, 4:2:0 below quality 90 and 4:4:4 from 90. */
void ft__jpeg_encode_setup(struct jpeg_compress_struct *cinfo, int width, int height,
                           int grey, int quality);

/* Encode the w x h rectangle of img at (x0, y0) (img checked, quality
 * 1..100) to a malloc'ed buffer. FT_ERR_ENCODE on a libjpeg failure. */
ft_status ft__jpeg_encode_rect(const ft_image *img, int x0, int y0, int w, int h,
                               int quality, uint8_t **bufp, size_t *lenp);

#endif
