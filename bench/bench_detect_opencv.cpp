// bench_detect_opencv: OpenCV 4's CascadeClassifier and facetoon's ft_detect
// on the same images (decoded once by OpenCV) and the same cascade files, in
// the same run, one thread each.
//
//   bench_detect_opencv [--dir DIR] [--min-size N] [--neighbors N]
//                       [--scale S] [--reps R] [CASCADE.xml ...]
//
// Both get the same equalised input (OpenCV: cvtColor + equalizeHist, as in
// the reference measurements; facetoon does the same inside ft_detect from
// the RGB pixels). Per cascade it prints recall / FP per image / ms per image
// for both (the criterion, see bench_detect.c), the agreement on the
// annotated face (both miss it, or both find it with IoU >= 0.9), the share
// of images whose whole box lists agree (one-to-one, IoU >= 0.9) and the
// speed ratio OpenCV ms / facetoon ms.
#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <string>
#include <vector>

#include "facetoon/facetoon.h"

struct Box { double x, y, w, h; };

// CPU time of this thread: both detectors run single-threaded in it, and
// CPU time is far less disturbed than wall time on the shared cores.
static double now_ms()
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static double iou(const Box &a, const Box &b)
{
    double x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
    double x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
    double in = std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
    double un = a.w * a.h + b.w * b.h - in;
    return un > 0 ? in / un : 0;
}

static int match(const std::vector<Box> &f, const ft_rect &lb)
{
    double cx = lb.x + lb.w * 0.5, cy = lb.y + lb.h * 0.5;
    for (size_t i = 0; i < f.size(); i++) {
        double bx = f[i].x + f[i].w * 0.5, by = f[i].y + f[i].h * 0.5;
        if (std::hypot(bx - cx, by - cy) <= 0.3 * lb.w && f[i].w >= 0.5 * lb.w &&
            f[i].w <= 2.0 * lb.w)
            return (int)i;
    }
    return -1;
}

static bool lists_agree(const std::vector<Box> &a, const std::vector<Box> &b)
{
    if (a.size() != b.size())
        return false;
    std::vector<bool> used(b.size(), false);
    for (const Box &x : a) {
        bool ok = false;
        for (size_t j = 0; j < b.size() && !ok; j++)
            if (!used[j] && iou(x, b[j]) >= 0.9)
                used[j] = ok = true;
        if (!ok)
            return false;
    }
    return true;
}

int main(int argc, char **argv)
{
    std::string dir = FT_SHARED_DIR "/faces300w/val";
    std::vector<std::string> cascades;
    int min_size = 30, neighbors = 3, reps = 3;
    double scale = 1.1;
    for (int i = 1; i < argc; i++) {
        std::string a = argv[i];
        if (a == "--dir" && i + 1 < argc) dir = argv[++i];
        else if (a == "--min-size" && i + 1 < argc) min_size = atoi(argv[++i]);
        else if (a == "--neighbors" && i + 1 < argc) neighbors = atoi(argv[++i]);
        else if (a == "--scale" && i + 1 < argc) scale = atof(argv[++i]);
        else if (a == "--reps" && i + 1 < argc) reps = std::max(1, atoi(argv[++i]));
        else if (a[0] == '-') { fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
        else cascades.push_back(a);
    }
    if (cascades.empty()) {
        const char *d = FT_DETECT_OPENCV_DATA;
        cascades = {std::string(d) + "/lbpcascades/lbpcascade_frontalface_improved.xml",
                    std::string(d) + "/haarcascades/haarcascade_frontalface_alt2.xml",
                    std::string(d) + "/haarcascades/haarcascade_frontalface_default.xml"};
    }
    cv::setNumThreads(1);

    std::vector<std::string> names;
    if (DIR *dp = opendir(dir.c_str())) {
        while (dirent *de = readdir(dp)) {
            std::string n = de->d_name;
            if (n.size() > 4 && n.compare(n.size() - 4, 4, ".jpg") == 0)
                names.push_back(n);
        }
        closedir(dp);
    } else {
        printf("SKIP: %s is absent\n", dir.c_str());
        return 0;
    }
    std::sort(names.begin(), names.end());
    std::vector<cv::Mat> bgr, gray, rgb;
    std::vector<ft_rect> lbs;
    for (const std::string &n : names) {
        cv::Mat m = cv::imread(dir + "/" + n, cv::IMREAD_COLOR), g, r;
        if (m.empty()) { fprintf(stderr, "cannot read %s\n", n.c_str()); return 1; }
        cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
        cv::equalizeHist(g, g);
        cv::cvtColor(m, r, cv::COLOR_BGR2RGB);
        ft_landmarks lm;
        ft_rect box;
        std::string pts = dir + "/" + n.substr(0, n.size() - 4) + ".pts";
        if (ft_landmarks_load(pts.c_str(), 0, &lm, &box) != FT_OK) {
            fprintf(stderr, "cannot read %s\n", pts.c_str());
            return 1;
        }
        bgr.push_back(m);
        gray.push_back(g);
        rgb.push_back(r);
        lbs.push_back(ft_landmarks_bbox(&lm));
    }
    size_t N = names.size();
    printf("faces300w/val: %zu images; scale %.2f, minNeighbors %d, min size %d, "
           "min of %d runs, 1 thread\n", N, scale, neighbors, min_size, reps);
    printf("%-36s %-9s %7s %7s %8s | %9s %9s %7s\n", "cascade", "impl", "recall",
           "FP/img", "ms/img", "face-agr", "list-agr", "speedup");
    for (const std::string &c : cascades) {
        cv::CascadeClassifier cc;
        if (!cc.load(c)) { printf("%s: OpenCV cannot load it\n", c.c_str()); continue; }
        ft_detector *d = nullptr;
        if (ft_detector_load(c.c_str(), &d) != FT_OK) {
            printf("%s: %s\n", c.c_str(), ft_last_error());
            continue;
        }
        ft_detect_opts o;
        ft_detect_opts_init(&o);
        o.min_size = min_size;
        o.min_neighbors = neighbors;
        o.scale_factor = (float)scale;
        o.fallback = 0;      // plain detectMultiScale semantics for the comparison
        o.rel_support = 0.f;
        int found[2] = {0, 0}, fp[2] = {0, 0}, face_agree = 0, list_agree = 0;
        double ms[2] = {0, 0};
        for (size_t i = 0; i < N; i++) {
            std::vector<Box> res[2];
            double best = 1e30;
            std::vector<cv::Rect> cvf;
            for (int r = 0; r < reps; r++) {
                double t0 = now_ms();
                cc.detectMultiScale(gray[i], cvf, scale, neighbors, 0,
                                    cv::Size(min_size, min_size));
                best = std::min(best, now_ms() - t0);
            }
            ms[0] += best;
            for (const cv::Rect &r : cvf)
                res[0].push_back({(double)r.x, (double)r.y, (double)r.width, (double)r.height});
            ft_image view;
            memset(&view, 0, sizeof view);
            view.width = rgb[i].cols;
            view.height = rgb[i].rows;
            view.channels = 3;
            view.stride = (ptrdiff_t)rgb[i].step;
            view.data = rgb[i].data;
            view.owns = 0;
            best = 1e30;
            ft_face *f = nullptr;
            int n = 0;
            for (int r = 0; r < reps; r++) {
                ft_faces_free(f);
                f = nullptr;
                double t0 = now_ms();
                if (ft_detect(d, &view, &o, &f, &n) != FT_OK) { fprintf(stderr, "ft_detect failed\n"); return 1; }
                best = std::min(best, now_ms() - t0);
            }
            ms[1] += best;
            for (int k = 0; k < n; k++)
                res[1].push_back({f[k].box.x, f[k].box.y, f[k].box.w, f[k].box.h});
            ft_faces_free(f);
            int m[2];
            for (int k = 0; k < 2; k++) {
                m[k] = match(res[k], lbs[i]);
                if (m[k] >= 0) { found[k]++; fp[k] += (int)res[k].size() - 1; }
                else fp[k] += (int)res[k].size();
            }
            if ((m[0] < 0 && m[1] < 0) ||
                (m[0] >= 0 && m[1] >= 0 && iou(res[0][m[0]], res[1][m[1]]) >= 0.9))
                face_agree++;
            if (lists_agree(res[0], res[1]))
                list_agree++;
        }
        std::string name = c.substr(c.find_last_of('/') + 1);
        printf("%-36s %-9s %7.3f %7.3f %8.2f |\n", name.c_str(), "opencv",
               (double)found[0] / N, (double)fp[0] / N, ms[0] / N);
        printf("%-36s %-9s %7.3f %7.3f %8.2f | %9.3f %9.3f %7.2f\n", "", "facetoon",
               (double)found[1] / N, (double)fp[1] / N, ms[1] / N,
               (double)face_agree / N, (double)list_agree / N, ms[0] / ms[1]);
        ft_detector_destroy(d);
    }
    return 0;
}
