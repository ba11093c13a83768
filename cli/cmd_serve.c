/* facetoon serve: the local web studio (cli/serve/ holds the server). */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <malloc.h>
#include <pthread.h>
#include <semaphore.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "face.h"
#include "safety.h"
#include "serve/api.h"
#include "serve/http.h"
#include "serve/sessions.h"

static void ft__serve_help(void)
{
    printf("Usage: facetoon serve [OPTIONS]\n"
           "A local web studio: open the printed URL, drop a photo, correct its\n"
           "landmarks, move the expression and caricature sliders with a live\n"
           "preview, play the animation and export it. The JSON API the page uses\n"
           "is documented in doc/api.md.\n\n"
           "      --port N            TCP port (0..65535, 0 = any free one; default 8080)\n"
           "      --host ADDR         address to listen on (default 127.0.0.1; any\n"
           "                          other than loopback lets other machines in)\n"
           "      --max-upload MB     largest photo upload in MB (1..1024, default 20)\n"
           "      --max-sessions N    faces kept in memory (1..10000, default 16); the\n"
           "                          least recently used idle one makes room\n"
           "      --max-exports N     exports running at once (1..64, default 2)\n"
           "      --export-timeout S  export time limit in seconds (0.1..3600, default 120)\n"
           "  -h, --help              show this help\n\n"
           "Stops on Ctrl-C (SIGINT), SIGTERM or SIGHUP (and on SIGXCPU, a CPU\n"
           "time limit, with status 1), removing its private folder. Exit status:\n"
           "0 ok, 1 failure, 2 usage error.\n");
}

/* Posted by the tool's signal thread at SIGINT / SIGTERM / SIGHUP /
 * SIGXCPU (which one in ft__serve_sig): the main thread waits for it. */
static const int ft__serve_sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGXCPU};
#define FT__SERVE_NSIGS ((int)(sizeof ft__serve_sigs / sizeof ft__serve_sigs[0]))
static sem_t ft__serve_stop;
static atomic_int ft__serve_sig;

static void ft__serve_on_signal(int sig)
{
    atomic_store(&ft__serve_sig, sig);
    sem_post(&ft__serve_stop); /* async-signal-safe, like the store */
}

enum {
    FT__S_PORT = 0x1500, FT__S_HOST, FT__S_UPLOAD, FT__S_SESSIONS, FT__S_EXPORTS,
    FT__S_EXPORT_TIMEOUT
};

int ft_cmd_serve(int argc, char **argv)
{
    static const struct option longopts[] = {
        {"port", required_argument, NULL, FT__S_PORT},
        {"host", required_argument, NULL, FT__S_HOST},
        {"max-upload", required_argument, NULL, FT__S_UPLOAD},
        {"max-sessions", required_argument, NULL, FT__S_SESSIONS},
        {"max-exports", required_argument, NULL, FT__S_EXPORTS},
        {"export-timeout", required_argument, NULL, FT__S_EXPORT_TIMEOUT},
        {"help", no_argument, NULL, 'h'},
        {NULL, 0, NULL, 0},
    };
    const char *cmd = argv[0], *host = "127.0.0.1", *tmp;
    long port = 8080, upload_mb = 20, sessions = 16, exports = 2;
    double export_s = 120.0;
    char err[256] = "", tmpdir[4096];
    ft_shape_model *model = NULL;
    ft_detector *det = NULL;
    ft_srv_app app;
    ft_srv_http_opts ho;
    ft_srv_http *http = NULL;
    ft_status st;
    int opt, sig, i, rc = FT_EXIT_FAIL;

    optind = 0;
    opterr = 0;
    while ((opt = getopt_long(argc, argv, ":h", longopts, NULL)) != -1) {
        switch (opt) {
        case 'h':
            ft__serve_help();
            return FT_EXIT_OK;
        case FT__S_PORT:
            if (!ft_cli_parse_int(optarg, 0, 65535, &port))
                return ft_cli_usage(cmd, "--port must be an integer in 0..65535, not '%s'",
                                    optarg);
            break;
        case FT__S_HOST:
            if (!optarg[0])
                return ft_cli_usage(cmd, "--host must not be empty");
            host = optarg;
            break;
        case FT__S_UPLOAD:
            if (!ft_cli_parse_int(optarg, 1, 1024, &upload_mb))
                return ft_cli_usage(cmd, "--max-upload must be an integer in 1..1024 (MB), "
                                    "not '%s'", optarg);
            break;
        case FT__S_SESSIONS:
            if (!ft_cli_parse_int(optarg, 1, 10000, &sessions))
                return ft_cli_usage(cmd, "--max-sessions must be an integer in 1..10000, "
                                    "not '%s'", optarg);
            break;
        case FT__S_EXPORTS:
            if (!ft_cli_parse_int(optarg, 1, 64, &exports))
                return ft_cli_usage(cmd, "--max-exports must be an integer in 1..64, not '%s'",
                                    optarg);
            break;
        case FT__S_EXPORT_TIMEOUT:
            if (!ft_cli_parse_float(optarg, 0.1, 3600.0, &export_s))
                return ft_cli_usage(cmd, "--export-timeout must be a number in 0.1..3600, "
                                    "not '%s'", optarg);
            break;
        default:
            return ft_cli_bad_option(cmd, argv, optind, optopt);
        }
    }
    if (optind < argc)
        return ft_cli_usage(cmd, "unexpected argument '%s'", argv[optind]);

    /* A fixed mmap threshold: frame and photo buffers (hundreds of KB and
     * more) are mapped and unmapped whole instead of landing in the
     * connection threads' malloc arenas, where glibc's sliding threshold
     * would leave them fragmenting; with it the server's RSS returns to
     * its baseline once sessions are deleted (bench_serve --load). */
    mallopt(M_MMAP_THRESHOLD, 256 * 1024);
    st = ft_shape_model_load(NULL, &model);
    if (st != FT_OK)
        return ft_cli_fail("model", "%s", ft_last_error());
    st = ft_detector_load(NULL, &det);
    if (st != FT_OK) {
        ft_cli_fail("detector", "%s", ft_last_error());
        ft_shape_model_destroy(model);
        return FT_EXIT_FAIL;
    }
    /* Exports are encoded into this private folder and read back; its file
     * names are the server's own. */
    tmp = getenv("TMPDIR");
    if (!tmp || !*tmp)
        tmp = "/tmp";
    snprintf(tmpdir, sizeof tmpdir, "%s/facetoon-serve-XXXXXX", tmp);
    if (!mkdtemp(tmpdir)) {
        /* the folder it is made in and why (the name tried is no one's) */
        ft_cli_fail(cmd, "cannot create a temporary folder in %s: %s", tmp,
                    strerror(errno));
        goto done_nodir;
    }

    memset(&app, 0, sizeof app);
    app.store = ft_srv_store_create((int)sessions, ft_srv_face_destroy);
    if (!app.store) {
        ft_cli_fail(cmd, "out of memory");
        goto done;
    }
    app.env.model = model;
    app.env.detector = det;
    app.env.max_pixels = 40000000u;
    app.env.max_side = 1024;
    /* A 40 MP upload is decoded straight to the CLI's working size (its
     * rows averaged as they are read): the full-size photo never exists,
     * and the face is searched on 4 MP at most, not 40. */
    app.env.decode_side = FT_CLI_WORK_SIZE;
    app.env.tmpdir = tmpdir;
    app.env.export_seconds = export_s;
    app.max_exports = (int)exports;
    app.lock_wait_ms = 10000;

    /* The termination signals stop the server (the tool's signal thread
     * posts ft__serve_stop, below), instead of the clean-up and death: a
     * death would leave the private folder and the exports' temporaries
     * in it. */
    signal(SIGPIPE, SIG_IGN);
    sem_init(&ft__serve_stop, 0, 0);
    for (i = 0; i < FT__SERVE_NSIGS; i++)
        ft_cli_on_signal(ft__serve_sigs[i], ft__serve_on_signal);

    memset(&ho, 0, sizeof ho);
    ho.host = host;
    ho.port = (int)port;
    ho.max_upload = (size_t)upload_mb << 20;
    ho.timeout_s = 30;
    ho.max_connections = 64;
    http = ft_srv_http_start(&app, &ho, err, sizeof err);
    if (!http) {
        ft_cli_fail(cmd, "%s", err);
        goto done;
    }
    if (!ft_srv_http_is_loopback(http))
        fprintf(ft_cli_stderr(),
                "facetoon: serve: warning: listening on %s, which is not a loopback "
                "address: anyone who can reach this machine can use the studio\n",
                host);
    printf("facetoon serve: studio at http://%s:%d/ (Ctrl-C to stop)\n",
           ft_srv_http_host(http), ft_srv_http_port(http));
    fflush(stdout);
    while (sem_wait(&ft__serve_stop) != 0)
        ;
    sig = atomic_load(&ft__serve_sig);
    fprintf(ft_cli_stderr(), "facetoon: serve: stopping (%s)\n",
            sig == SIGINT    ? "SIGINT"
            : sig == SIGTERM ? "SIGTERM"
            : sig == SIGHUP  ? "SIGHUP"
                             : "SIGXCPU: CPU time limit reached");
    rc = sig == SIGXCPU ? FT_EXIT_FAIL : FT_EXIT_OK;
    /* running exports end at their next frame instead of being waited for */
    atomic_store(&app.stopping, 1);
done:
    for (i = 0; i < FT__SERVE_NSIGS; i++)
        ft_cli_on_signal(ft__serve_sigs[i], NULL);
    ft_srv_http_stop(http);
    ft_srv_store_destroy(app.store);
    rmdir(tmpdir);
done_nodir:
    ft_detector_destroy(det);
    ft_shape_model_destroy(model);
    return rc;
}
