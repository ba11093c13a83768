// Reference for the toon pass: OpenCV 4.x bilateral filter + Canny on the
// same 512x512 frame as bench_toon, single thread (cv::setNumThreads(1)).
//   bench_toon_opencv [IMAGE] [REPEATS]
// Prints median wall and thread-CPU ms per frame for a few bilateral sizes.
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "facetoon/facetoon.h"
#include "facetoon/toon.h"

// cv::stylization against facetoon's toon (flat layer + face strokes, a
// full frame without the cache) on the first faces of ../shared/faces300w/val
// at their own size, in the same run, one thread; with STYLES_PNG the faces
// in every style side by side with cv::stylization.
static double clock_ms(clockid_t id);

/* One row of a style sheet: [photo |] the five styles | cv::stylization,
 * each cell 300x300. */
static int ft_sheet_row(const cv::Mat &img, const ft_image *src, const ft_landmarks *lm,
                        const cv::Mat &sty, bool with_photo, std::vector<cv::Mat> &rows)
{
    const char *styles[] = {"toon", "comic", "soft", "poster", "sketch"};
    std::vector<cv::Mat> cells;
    ft_image *dst = nullptr;
    if (ft_image_create(src->width, src->height, 3, &dst) != FT_OK)
        return 1;
    if (with_photo)
        cells.push_back(img.clone());
    for (const char *st : styles) {
        ft_toon_opts o;
        ft_toon *t = nullptr;
        if (ft_toon_preset(st, &o) != FT_OK || ft_toon_create(&o, &t) != FT_OK ||
            ft_toon_render_face(t, src, lm, nullptr, dst) != FT_OK) {
            ft_toon_destroy(t);
            ft_image_destroy(dst);
            return 1;
        }
        ft_toon_destroy(t);
        cv::Mat m(src->height, src->width, CV_8UC3, dst->data, (size_t)dst->stride), bgr;
        cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
        cells.push_back(bgr);
    }
    cells.push_back(sty.clone());
    ft_image_destroy(dst);
    for (auto &c : cells)
        cv::resize(c, c, cv::Size(300, 300), 0, 0, cv::INTER_AREA);
    cv::Mat row;
    cv::hconcat(cells, row);
    rows.push_back(row);
    return 0;
}

/* The committed sheet doc/styles.png: the public-domain sample only (the
 * 300-W photos are research-only and never go into the repository, not even
 * as a column of a sheet). */
static int ft_sample_sheet(const char *path, const char *out_png)
{
    ft_image *img = nullptr, *rgb = nullptr;
    ft_pipeline_opts po;
    ft_pipeline *pl = nullptr;
    ft_landmarks lm;
    std::vector<cv::Mat> rows;
    cv::Mat bgr, sty;
    if (ft_image_load(path, nullptr, &img) != FT_OK || ft_image_convert(img, 3, &rgb) != FT_OK) {
        ft_image_destroy(img);
        return 1;
    }
    ft_image_destroy(img);
    ft_pipeline_opts_init(&po);
    po.style = "photo";
    if (ft_pipeline_create(rgb, &po, &pl) != FT_OK) {
        ft_image_destroy(rgb);
        return 1;
    }
    ft_pipeline_landmarks(pl, &lm);
    ft_pipeline_destroy(pl);
    cv::Mat m(rgb->height, rgb->width, CV_8UC3, rgb->data, (size_t)rgb->stride);
    cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    cv::stylization(bgr, sty, 60, 0.45f);
    int rc = ft_sheet_row(bgr, rgb, &lm, sty, true, rows);
    ft_image_destroy(rgb);
    if (rc == 0) {
        cv::imwrite(out_png, rows[0]);
        std::printf("wrote %s: photo | toon | comic | soft | poster | sketch | cv::stylization\n", out_png);
    }
    return rc;
}

/* styles_png (may be NULL): the val faces' sheet, for looking at only: it
 * shows research-only faces, so write it outside the repository. */
static int ft_stylization(const char *styles_png, int nfaces, int reps)
{
    std::string dir = std::string(FT_SHARED_DIR) + "/faces300w/val/";
    FILE *f = std::fopen((dir + "index.csv").c_str(), "r");
    char line[512];
    std::vector<std::string> names;
    if (!f) {
        std::printf("no %sindex.csv: cv::stylization comparison skipped\n", dir.c_str());
        return 0;
    }
    if (std::fgets(line, sizeof line, f))
        while ((int)names.size() < nfaces && std::fgets(line, sizeof line, f)) {
            char *c = std::strchr(line, ',');
            if (c)
                names.push_back(std::string(line, c));
        }
    std::fclose(f);
    std::vector<double> cv_ms, ft_ms;
    std::vector<cv::Mat> rows;
    for (size_t i = 0; i < names.size(); i++) {
        cv::Mat img = cv::imread(dir + names[i] + ".jpg", cv::IMREAD_COLOR), sty;
        ft_image *src = nullptr, *dst = nullptr;
        ft_landmarks lm;
        if (img.empty() || ft_landmarks_load((dir + names[i] + ".pts").c_str(), 0, &lm, nullptr) != FT_OK)
            return 1;
        cv::Mat rgb;
        cv::cvtColor(img, rgb, cv::COLOR_BGR2RGB);
        if (ft_image_create(rgb.cols, rgb.rows, 3, &src) != FT_OK ||
            ft_image_create(rgb.cols, rgb.rows, 3, &dst) != FT_OK)
            return 1;
        for (int y = 0; y < rgb.rows; y++)
            std::memcpy(src->data + (ptrdiff_t)y * src->stride, rgb.ptr(y), (size_t)rgb.cols * 3);
        std::vector<double> c1, c2;
        for (int r = 0; r < reps; r++) {
            double t0 = clock_ms(CLOCK_THREAD_CPUTIME_ID);
            cv::stylization(img, sty, 60, 0.45f);
            c1.push_back(clock_ms(CLOCK_THREAD_CPUTIME_ID) - t0);
            ft_toon *t = nullptr;
            if (ft_toon_create(nullptr, &t) != FT_OK)
                return 1;
            t0 = clock_ms(CLOCK_THREAD_CPUTIME_ID);
            if (ft_toon_render_face(t, src, &lm, nullptr, dst) != FT_OK)
                return 1;
            c2.push_back(clock_ms(CLOCK_THREAD_CPUTIME_ID) - t0);
            ft_toon_destroy(t);
        }
        std::sort(c1.begin(), c1.end());
        std::sort(c2.begin(), c2.end());
        double px = (double)rgb.cols * rgb.rows / (512.0 * 512.0);
        cv_ms.push_back(c1[c1.size() / 2] / px);
        ft_ms.push_back(c2[c2.size() / 2] / px);
        if (styles_png && i < 4 && ft_sheet_row(img, src, &lm, sty, false, rows) != 0)
            return 1;
        ft_image_destroy(src);
        ft_image_destroy(dst);
    }
    std::sort(cv_ms.begin(), cv_ms.end());
    std::sort(ft_ms.begin(), ft_ms.end());
    double a = cv_ms[cv_ms.size() / 2], b = ft_ms[ft_ms.size() / 2];
    std::printf("%zu val faces at their own size, thread CPU ms per 512x512 of image (median of faces, each median of %d):\n"
                "  cv::stylization(60, 0.45)                         %8.2f\n"
                "  facetoon toon, full frame (no cache) + strokes    %8.2f   (%.1fx faster; renderer created once, outside the timing)\n",
                names.size(), reps, a, b, a / b);
    if (styles_png && !rows.empty()) {
        cv::Mat all;
        cv::vconcat(rows, all);
        cv::imwrite(styles_png, all);
        std::printf("wrote %s (research-only faces: keep it out of the repository): toon | comic | soft | poster | sketch | cv::stylization\n", styles_png);
    }
    return 0;
}

static double clock_ms(clockid_t id)
{
    timespec ts;
    clock_gettime(id, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : FT_DATA_DIR "/astronaut.png";
    int reps = argc > 2 ? std::atoi(argv[2]) : 50;
    const char *sample_png = argc > 3 ? argv[3] : nullptr;  /* doc/styles.png */
    const char *val_png = argc > 4 ? argv[4] : nullptr;     /* e.g. out/styles-val.png */
    cv::setNumThreads(1);
    if (ft_stylization(val_png, 12, 3) != 0)
        return 1;
    if (sample_png && ft_sample_sheet(path, sample_png) != 0) {
        std::fprintf(stderr, "bench_toon_opencv: cannot make the sheet of %s\n", path);
        return 1;
    }
    cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    if (img.empty()) {
        std::fprintf(stderr, "bench_toon_opencv: cannot read %s\n", path);
        return 1;
    }
    cv::resize(img, img, cv::Size(512, 512), 0, 0, cv::INTER_NEAREST);
    std::printf("OpenCV %s, 512x512, %d repeats, 1 thread; ms per frame\n", CV_VERSION, reps);
    std::printf("%-34s %10s %10s\n", "pipeline", "wall", "cpu");
    const int ds[] = {5, 7, 9};
    for (int d : ds) {
        std::vector<double> w, c;
        cv::Mat smooth, grey, edges;
        for (int i = 0; i < reps; i++) {
            double t0 = clock_ms(CLOCK_MONOTONIC), c0 = clock_ms(CLOCK_THREAD_CPUTIME_ID);
            cv::bilateralFilter(img, smooth, d, 40, 5);
            cv::cvtColor(smooth, grey, cv::COLOR_BGR2GRAY);
            cv::Canny(grey, edges, 60, 120);
            w.push_back(clock_ms(CLOCK_MONOTONIC) - t0);
            c.push_back(clock_ms(CLOCK_THREAD_CPUTIME_ID) - c0);
        }
        std::sort(w.begin(), w.end());
        std::sort(c.begin(), c.end());
        char name[64];
        std::snprintf(name, sizeof name, "bilateral d=%d + Canny", d);
        std::printf("%-34s %10.2f %10.2f\n", name, w[w.size() / 2], c[c.size() / 2]);
    }
    return 0;
}
