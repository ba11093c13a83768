/* Private: reading driver videos, folders of frames and V4L2 cameras, and
 * the audio track of a media file, through libavformat / libavcodec /
 * libavdevice / libswscale / libswresample. Internal to facetoon (used by
 * the CLI's drive and animate commands): libfacetoon's forwarders
 * (src/encode/av_video.c) to the video module (src/av/av_decode.c, whose
 * ft__avm_* functions are declared in av/av_module.h). Errors set the
 * calling thread's ft_last_error() as the public functions do. */
#ifndef FT_AV_DECODE_H
#define FT_AV_DECODE_H

#include "facetoon/image.h"
#include "facetoon/driver.h"

typedef struct ft_video_reader ft_video_reader;

typedef enum { FT_VIDEO_FILE = 0, FT_VIDEO_CAMERA } ft_video_source;

/* Open a video file (anything libavformat demuxes), a folder of PNG/JPEG
 * frames (sorted by name, shown at `fps`), or with FT_VIDEO_CAMERA a V4L2
 * device. fps (> 0) is the folder's frame rate; for files and cameras it is
 * only a fallback when the stream has no timing. A file's frames come out
 * the way players show them: a display matrix on the video stream (what
 * phones write for a video filmed upright on a sideways sensor, "rotate=90")
 * that turns by a multiple of 90 degrees, or flips, is applied (so the
 * frames of a rotate=90 or 270 video are stored-height wide); another angle
 * is left as stored. Errors: FT_ERR_IO (cannot
 * open), FT_ERR_FORMAT (no video stream / not media), FT_ERR_EMPTY (no
 * frames in a folder), FT_ERR_UNSUPPORTED (no decoder / no v4l2 support,
 * or no video module), FT_ERR_NOMEM; ft_last_error() says more. */
ft_status ft_video_open(const char *path, ft_video_source src, double fps,
                        ft_video_reader **out);
/* Next frame: FT_OK and *frame (RGB, owned by the reader, valid until the
 * next call) shown from *t seconds after the first frame; *frame NULL at
 * the end. A camera has no end: the call waits for its next frame. A
 * file whose data is damaged at its end (cut short: a download or a copy
 * that stopped) ends with its last decodable frame; damage with more video
 * after it is FT_ERR_CORRUPT. Errors:
 * FT_ERR_CORRUPT (undecodable data), FT_ERR_IO (for a camera also when it
 * stops sending, e.g. unplugged: "the camera stopped: ..."), FT_ERR_NOMEM
 * (a frame too large for the memory: "out of memory for a W x H frame"),
 * FT_ERR_FORMAT (a folder frame), FT_ERR_CANCELLED (the stop function of
 * ft_video_set_stop said stop); ft_last_error() says more. */
ft_status ft_video_read(ft_video_reader *r, const ft_image **frame, double *t);
/* The stream's nominal frame rate (> 0), and its frame count when known
 * (0 otherwise); duration in seconds (0 unknown): the video stream's,
 * else the file's. */
double ft_video_fps(const ft_video_reader *r);
long ft_video_frame_count(const ft_video_reader *r);
double ft_video_duration(const ft_video_reader *r);
void ft_video_close(ft_video_reader *r);   /* NULL is a no-op */
/* While ft_video_read waits for a camera's next frame (a camera may send
 * none for a long time, or ever), it calls stop(arg) every few
 * milliseconds on the reading thread; nonzero ends the wait with
 * FT_ERR_CANCELLED. stop NULL (the default) waits for ever. */
void ft_video_set_stop(ft_video_reader *r, int (*stop)(void *), void *arg);
/* A camera's damaged frames ft_video_read left out so far (flagged by the
 * driver, or not decodable); 0 for files. */
long ft_video_skipped(const ft_video_reader *r);

/* Decode the first audio stream of a media file into interleaved float
 * (1 or 2 channels; the stream's rate when it is 8000..192000 Hz, else
 * resampled to 8000 Hz from below, 48000 Hz from above, what the lip-sync
 * and the video writers both take). The samples are placed on the video's
 * timeline: sample 0 is at the first video frame's time (ft_video_read's
 * t = 0), so audio that starts later is preceded by silence and audio
 * from before the video is dropped; without a video stream, at the
 * audio's own first timestamp. A gap in the audio's timestamps over 20 ms
 * is filled with silence (overlaps are not corrected). Damage at the
 * file's end ends the audio there. FT_OK with out->frames 0 when the file
 * has no audio stream. Errors: FT_ERR_IO, FT_ERR_FORMAT, FT_ERR_CORRUPT,
 * FT_ERR_TOO_LARGE (over 600 s), FT_ERR_NOMEM, FT_ERR_UNSUPPORTED (no video
 * module); ft_last_error() says more. Free with ft_audio_free. */
ft_status ft_av_read_audio(const char *path, ft_audio *out);
/* The same keeping only the first max_s seconds of that timeline (the
 * audio under a video of that length), and at most 600 s: what lies
 * beyond is not read, and is not an error. max_s 0 is ft_av_read_audio.
 * Errors: those of ft_av_read_audio, FT_ERR_INVALID_ARG (max_s < 0). */
ft_status ft_av_read_audio_max(const char *path, double max_s, ft_audio *out);

#endif
