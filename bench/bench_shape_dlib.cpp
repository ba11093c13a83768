// bench_shape_dlib: dlib 19.24's 68-point shape predictor (ERT, Kazemi &
// Sullivan 2014) and facetoon's regression cascade (FT_FIT_ERT), ASM and
// default fit (FT_FIT_AUTO from its detector, with the detector's eyes) on
// the same 300-W val faces, one run.
//
//   bench_shape_dlib [--data DIR] [--predictor FILE] [--model FILE] [--limit N]
//                    [--repeat R]
//
// --repeat R fits every face R times with each method and keeps the least
// CPU time (as bench_shape does), so that neither method is timed with the
// caches the other, or the detector, has just emptied.
//
// Each face is decoded once by facetoon; dlib gets the same RGB pixels.
// Both are started (a) from the 300-W detector box of index.csv and (b) from
// their own detector (dlib's HOG frontal detector, facetoon's Viola-Jones);
// a face the detector misses counts as a failure. NME = mean point error /
// |g36 - g45|, failure = NME > 0.10; times are thread CPU ms per fit
// (predictor/ASM only, detection excluded).
#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>
#include <sys/stat.h>

extern "C" {
#include "facetoon/facetoon.h"
}

namespace {

double cpu_ms()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

double nme(const ft_landmarks &p, const ft_landmarks &g)
{
    double io = std::hypot(g.pt[36].x - g.pt[45].x, g.pt[36].y - g.pt[45].y), s = 0;
    for (int i = 0; i < FT_NLANDMARKS; i++)
        s += std::hypot(p.pt[i].x - g.pt[i].x, p.pt[i].y - g.pt[i].y);
    return s / FT_NLANDMARKS / io;
}

struct Run {
    const char *name;
    std::vector<double> e;
    int missed = 0;
    double ms = 0;
    long fits = 0;
    explicit Run(const char *n) : name(n) {}
    void add(double v, double t) { e.push_back(v); ms += t; fits++; }
    void print() const
    {
        std::vector<double> s = e;
        std::sort(s.begin(), s.end());
        double mean = 0;
        int fail = missed;
        for (double v : s) {
            mean += v;
            fail += v > 0.10;
        }
        int n = (int)s.size() + missed;
        std::printf("%-36s faces %3d  NME mean %.4f  median %.4f  failures %d (%.1f%%, %d missed)  %.2f ms CPU/fit\n",
                    name, n, s.empty() ? 0 : mean / s.size(), s.empty() ? 0 : s[s.size() / 2],
                    fail, 100.0 * fail / (n ? n : 1), missed, fits ? ms / fits : 0);
    }
};

// The detection whose centre is nearest the annotated face, inside its box.
template <class R>
int pick(const std::vector<R> &boxes, const ft_rect &gb)
{
    int best = -1;
    double bd = 1e30;
    for (size_t k = 0; k < boxes.size(); k++) {
        double cx = boxes[k].x + boxes[k].w / 2, cy = boxes[k].y + boxes[k].h / 2;
        double d = std::hypot(cx - (gb.x + gb.w / 2), cy - (gb.y + gb.h / 2));
        if (cx > gb.x && cx < gb.x + gb.w && cy > gb.y && cy < gb.y + gb.h && d < bd) {
            bd = d;
            best = (int)k;
        }
    }
    return best;
}

} // namespace

int main(int argc, char **argv)
{
    std::string dir = FT_SHARED_DIR "/faces300w/val";
    std::string pred_path = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
    const char *model = nullptr;
    int limit = 0, repeat = 1;
    for (int i = 1; i < argc; i++) {
        if (!std::strcmp(argv[i], "--data") && i + 1 < argc) dir = argv[++i];
        else if (!std::strcmp(argv[i], "--predictor") && i + 1 < argc) pred_path = argv[++i];
        else if (!std::strcmp(argv[i], "--limit") && i + 1 < argc) limit = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--model") && i + 1 < argc) model = argv[++i];
        else {
            std::fprintf(stderr, "usage: bench_shape_dlib [--data DIR] [--predictor FILE] [--model FILE] [--limit N] [--repeat R]\n");
            return 2;
        }
    }
    std::FILE *idx = std::fopen((dir + "/index.csv").c_str(), "r");
    if (!idx) {
        std::printf("SKIP: %s/index.csv is absent\n", dir.c_str());
        return 0;
    }
    dlib::shape_predictor sp;
    double t0 = cpu_ms();
    try {
        dlib::deserialize(pred_path) >> sp;
    } catch (std::exception &e) {
        std::printf("SKIP: cannot load %s: %s\n", pred_path.c_str(), e.what());
        std::fclose(idx);
        return 0;
    }
    double dlib_load = cpu_ms() - t0;
    dlib::frontal_face_detector hog = dlib::get_frontal_face_detector();
    ft_shape_model *m = nullptr;
    t0 = cpu_ms();
    if (ft_shape_model_load(model, &m) != FT_OK) {
        std::fprintf(stderr, "bench_shape_dlib: model: %s\n", ft_last_error());
        return 1;
    }
    double ft_load = cpu_ms() - t0;
    ft_shape_model_info minfo;
    ft_shape_model_get_info(m, &minfo);
    const bool has_ert = minfo.ert_stages > 0;
    ft_detector *det = nullptr;
    if (ft_detector_load(nullptr, &det) != FT_OK)
        det = nullptr;

    Run r_dlib_box("dlib ERT, 300-W box"), r_dlib_hog("dlib ERT, dlib HOG detector");
    Run r_ft_box("facetoon ASM, 300-W box"), r_ft_det("facetoon ASM, facetoon detector");
    Run r_ert_box("facetoon ERT, 300-W box"), r_ert_det("facetoon ERT, facetoon detector");
    Run r_auto_det("facetoon default, facetoon detector");
    Run r_face_det("facetoon landmarks' face (ft_shape_fit_face)");
    char line[1024];
    int nfaces = 0;
    while (std::fgets(line, sizeof line, idx)) {
        char *f[32], *p = line;
        int nf = 0;
        while (nf < 32) {
            f[nf++] = p;
            p = std::strchr(p, ',');
            if (!p)
                break;
            *p++ = 0;
        }
        if (nf < 14 || !std::strcmp(f[0], "name"))
            continue;
        if (limit && nfaces >= limit)
            break;
        ft_landmarks gt, out;
        ft_image *img = nullptr, *rgb = nullptr;
        if (ft_landmarks_load((dir + "/" + f[0] + ".pts").c_str(), 0, &gt, nullptr) != FT_OK ||
            ft_image_load((dir + "/" + f[0] + ".jpg").c_str(), nullptr, &img) != FT_OK)
            continue;
        if (ft_image_convert(img, 3, &rgb) != FT_OK) {
            ft_image_destroy(img);
            continue;
        }
        nfaces++;
        dlib::array2d<dlib::rgb_pixel> dimg(rgb->height, rgb->width);
        for (int y = 0; y < rgb->height; y++)
            for (int x = 0; x < rgb->width; x++) {
                const uint8_t *px = ft_image_px(rgb, x, y);
                dimg[y][x] = dlib::rgb_pixel(px[0], px[1], px[2]);
            }
        ft_rect box;
        box.x = (float)std::atof(f[nf - 4]);
        box.y = (float)std::atof(f[nf - 3]);
        box.w = (float)std::atof(f[nf - 2]) - box.x;
        box.h = (float)std::atof(f[nf - 1]) - box.y;
        ft_rect gb = ft_landmarks_bbox(&gt);

        auto run_dlib = [&](const dlib::rectangle &r, Run &run) {
            dlib::full_object_detection s;
            double t = 1e30;
            for (int rep = 0; rep < repeat; rep++) {
                double trep = cpu_ms();
                s = sp(dimg, r);
                t = std::min(t, cpu_ms() - trep);
            }
            for (int i = 0; i < FT_NLANDMARKS; i++) {
                out.pt[i].x = (float)s.part(i).x();
                out.pt[i].y = (float)s.part(i).y();
            }
            run.add(nme(out, gt), t);
        };
        run_dlib(dlib::rectangle(std::lround(box.x), std::lround(box.y),
                                 std::lround(box.x + box.w), std::lround(box.y + box.h)),
                 r_dlib_box);
        {
            std::vector<dlib::rectangle> dets = hog(dimg);
            std::vector<ft_rect> rs;
            for (auto &d : dets)
                rs.push_back(ft_rect{(float)d.left(), (float)d.top(), (float)d.width(),
                                     (float)d.height()});
            int k = pick(rs, gb);
            if (k < 0)
                r_dlib_hog.missed++;
            else
                run_dlib(dets[k], r_dlib_hog);
        }
        /* the ASM from a box (and eyes), least CPU time of `repeat` fits */
        auto run_ft = [&](const ft_rect &b, const ft_point *eyes, int kind, int method,
                          float angle, Run &run) {
            ft_fit_opts fo;
            ft_fit_opts_init(&fo);
            fo.box_kind = static_cast<ft_box_kind>(kind);
            fo.method = static_cast<ft_fit_method>(method);
            fo.angle = angle;
            double t = 1e30;
            bool ok = true;
            for (int rep = 0; rep < repeat && ok; rep++) {
                double trep = cpu_ms();
                ok = ft_shape_fit(m, img, &b, eyes, &fo, &out) == FT_OK;
                t = std::min(t, cpu_ms() - trep);
            }
            if (ok)
                run.add(nme(out, gt), t);
            else
                run.missed++;
        };
        run_ft(box, nullptr, FT_BOX_300W, FT_FIT_ASM, 0, r_ft_box);
        if (has_ert)
            run_ft(box, nullptr, FT_BOX_300W, FT_FIT_ERT, 0, r_ert_box);
        if (det) {
            ft_detect_opts dop;
            ft_detect_opts_init(&dop);
            dop.find_eyes = 1;
            ft_face *faces = nullptr;
            int n = 0;
            if (ft_detect(det, img, &dop, &faces, &n) != FT_OK)
                n = 0;
            std::vector<ft_rect> rs;
            for (int k = 0; k < n; k++)
                rs.push_back(faces[k].box);
            int k = pick(rs, gb);
            if (k < 0)
                r_ft_det.missed++;
            else
                run_ft(faces[k].box, faces[k].has_eyes ? faces[k].eye : nullptr,
                       FT_BOX_DETECTOR, FT_FIT_ASM, faces[k].angle, r_ft_det);
            if (k < 0)
                r_ert_det.missed++;
            else if (has_ert)
                run_ft(faces[k].box, nullptr, FT_BOX_DETECTOR, FT_FIT_ERT, faces[k].angle,
                       r_ert_det);
            /* the default: FT_FIT_AUTO with the detector's eyes (the
             * cascade, the ASM where it is unsure) */
            if (k < 0)
                r_auto_det.missed++;
            else
                run_ft(faces[k].box, faces[k].has_eyes ? faces[k].eye : nullptr,
                       FT_BOX_DETECTOR, FT_FIT_AUTO, faces[k].angle, r_auto_det);
            /* what `landmarks` gives: the largest face, wherever it is,
             * through ft_shape_fit_face (its time includes the detector's
             * other boxes where the fit is unsure) */
            if (n == 0) {
                r_face_det.missed++;
            } else {
                double t = 1e30;
                bool ok = true;
                for (int rep = 0; rep < repeat && ok; rep++) {
                    double trep = cpu_ms();
                    ok = ft_shape_fit_face(m, det, img, &faces[0], nullptr, &out,
                                           nullptr) == FT_OK;
                    t = std::min(t, cpu_ms() - trep);
                }
                if (ok)
                    r_face_det.add(nme(out, gt), t);
                else
                    r_face_det.missed++;
            }
            ft_faces_free(faces);
        }
        ft_image_destroy(rgb);
        ft_image_destroy(img);
    }
    std::fclose(idx);
    struct stat st1 {}, st2 {};
    stat(pred_path.c_str(), &st1);
    const char *mp = model ? model : ft_shape_default_model_path();
    if (mp)
        stat(mp, &st2);
    std::printf("%d faces from %s\n", nfaces, dir.c_str());
    std::printf("dlib predictor %.1f MB, load %.0f ms CPU; facetoon model %.2f MB, load %.1f ms CPU\n",
                st1.st_size / 1e6, dlib_load, st2.st_size / 1e6, ft_load);
    r_dlib_box.print();
    r_dlib_hog.print();
    r_ft_box.print();
    if (det)
        r_ft_det.print();
    if (has_ert) {
        r_ert_box.print();
        if (det)
            r_ert_det.print();
    }
    if (det) {
        r_auto_det.print();
        r_face_det.print();
    }
    ft_detector_destroy(det);
    ft_shape_model_destroy(m);
    return 0;
}
