/* Shared pieces of the facetoon command-line tool. The CLI owns every
 * message and exit code; the library only returns statuses. */
#ifndef FT_CLI_H
#define FT_CLI_H

#include <stdio.h>

#include "facetoon/facetoon.h"

/* Exit codes. */
#define FT_EXIT_OK 0
#define FT_EXIT_FAIL 1   /* runtime failure: unreadable image, no face, ... */
#define FT_EXIT_USAGE 2  /* bad command line */

/* The process's real stderr, for every message of the CLI's own. main()
 * first calls ft_cli_stderr_redirect(), after which the stdio variable
 * `stderr` keeps third-party libraries' lines (libx264 prints its own
 * "x264 [error]: ..." there) instead of printing them; the last such line
 * is taken by ft_cli_library_message (copied into buf, "" when none; then
 * cleared) and folded into the next failure line. See lib_stderr.c. */
FILE *ft_cli_stderr(void);
void ft_cli_stderr_redirect(void);
size_t ft_cli_library_message(char *buf, size_t cap);

/* "facetoon: <what>: <reason>" on stderr, one line; returns FT_EXIT_FAIL. */
int ft_cli_fail(const char *what, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
/* While a capture is active on the calling thread, ft_cli_fail and
 * ft_cli_usage write their first message into buf ("<reason>" when `what`
 * equals `subject`, else "<what>: <reason>") instead of stderr. Batch
 * workers use it so that each failed photo gives exactly one line. */
void ft_cli_capture_begin(char *buf, size_t cap, const char *subject);
void ft_cli_capture_end(void);
/* Same for a status code. */
int ft_cli_fail_status(const char *what, ft_status st);
/* The same with the library's detail as it is (ft_last_error: "cannot
 * write x.png: No space left on device", "point 3 of 68: not two
 * numbers"), else the status's text: for a file being written (the path
 * need not exist yet, so what it is says nothing), and what
 * ft_cli_fail_status gives once its checks of an input path are done. */
int ft_cli_fail_detail(const char *what, ft_status st);
/* "facetoon: <cmd>: <reason> (see 'facetoon <cmd> --help')"; returns
 * FT_EXIT_USAGE. */
int ft_cli_usage(const char *cmd, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/* Strict number parsing: the whole string must be a finite number in
 * [lo, hi]. Return 1 on success. */
int ft_cli_parse_int(const char *s, long lo, long hi, long *out);
/* "ert" / "asm" -> FT_FIT_ERT / FT_FIT_ASM in *method; 0 ok, -1 otherwise. */
int ft_cli_parse_method(const char *s, int *method);
int ft_cli_parse_float(const char *s, double lo, double hi, double *out);

/* The one IMAGE operand after the options (argv[optind]): FT_EXIT_OK and
 * *path, or the usage error for none or several. */
int ft_cli_one_image(const char *cmd, int argc, char **argv, int optind_,
                     const char **path);
/* --face N: FT_EXIT_OK and *index, or the usage error. */
/* --face N: 0..FT_CLI_MAX_FACE in every command (the messages say 100000) */
#define FT_CLI_MAX_FACE 100000
int ft_cli_parse_face(const char *cmd, const char *arg, int *index);
/* The usage error for getopt's '?' or ':' (an unknown short option, or
 * one without its value, in optopt; else the argument at optind - 1). */
int ft_cli_bad_option(const char *cmd, char **argv, int optind_, int optopt_);

/* Make opts find faces of every size, for commands that list faces or
 * pick one by index: unless the user gave a minimum size, an explicit one
 * at the automatic search's lower bound (FT_DETECT_AUTO_MIN_FRAC2 x the
 * shorter side); the automatic search would leave small faces out next to
 * a large one. */
void ft_cli_detect_every_size(ft_detect_opts *o, const ft_image *img);

/* Quiet flag shared by the progress reporting of long commands. */
typedef struct ft_cli_common {
    int quiet;
} ft_cli_common;

/* Subcommands: argv[0] is the subcommand's name. */
int ft_cmd_detect(int argc, char **argv);
int ft_cmd_landmarks(int argc, char **argv);
int ft_cmd_render(int argc, char **argv);
int ft_cmd_animate(int argc, char **argv);
int ft_cmd_caricature(int argc, char **argv);
int ft_cmd_demo(int argc, char **argv);
int ft_cmd_train_shape(int argc, char **argv);
int ft_cmd_serve(int argc, char **argv);
int ft_cmd_drive(int argc, char **argv);

/* Path of the built-in sample photo (data/astronaut.png in the source tree,
 * or the installed copy); NULL when absent. */
const char *ft_cli_sample_path(void);

#endif
