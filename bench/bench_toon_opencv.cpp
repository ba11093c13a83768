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
    cv::setNumThreads(1);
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
