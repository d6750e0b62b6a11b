// Study behind the U-SURF descriptor's Haar side and Gaussian sigma (doc/benchmarks.md): matching
// precision of descriptor variants on the keypoints of the library's detector, (a) on the
// graffiti pair graf1 / graf3 with H1to3p.xml, (b) on 12 images of OpenCV's sample data warped
// by known homographies (rotation 0, 10, 17, 25 degrees, scale 0.9, mild perspective).
//
//   ir_terrain_descriptor_study [DATA_DIR]   (default /usr/share/doc/opencv-doc/examples/data)
//
// The variants are computed by a plain reference implementation of the descriptor (box sums of
// IntegralImage, one sample at a time) with the library's sample layout (usurf_descriptor.h) and
// a free Haar side and Gaussian sigma; the first line checks it against the library.
// Matching: nearest neighbour with ratio test 0.8; precision = matches within 3 px / matches.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ir_terrain/features/surf_scale.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/offline/evaluation/detector_evaluation.h"

namespace {

using ir_terrain::features::IntegralImage;

struct Variant {
  const char* name;
  double haar_side_s;  // Haar wavelet side in units of s
  double sigma_s;      // Gaussian sigma in units of s; 0 = no weighting
};

// Reference U-SURF descriptor: N x N subregions of 5 x 5 samples over 20s, soft binning, Haar
// boxes at the pixel corner nearest to each sample, clamped inside the image.
cv::Mat describeReference(const IntegralImage& ii, const std::vector<cv::KeyPoint>& keypoints,
                          int n, const Variant& v) {
  const int m = 5 * n;
  const int max_side = std::min(ii.width(), ii.height()) & ~1;
  cv::Mat out(static_cast<int>(keypoints.size()), 4 * n * n, CV_32F, cv::Scalar(0));
  for (size_t p = 0; p < keypoints.size(); ++p) {
    const cv::KeyPoint& kp = keypoints[p];
    const double s = ir_terrain::features::surfScaleOfFilterSize<double>(kp.size), d = 20.0 * s / m;
    const int h =
        std::min(2 * std::max(1, static_cast<int>(std::lround(0.5 * v.haar_side_s * s))), max_side);
    const int half = h / 2;
    auto start = [&](double pos, int extent) {
      return std::clamp(static_cast<int>(std::floor(pos + 1.0)) - half, 0, extent - h);
    };
    std::vector<double> acc(4 * n * n, 0.0);
    for (int l = 0; l < m; ++l)
      for (int k = 0; k < m; ++k) {
        const double ox = (k - 0.5 * (m - 1)) * d, oy = (l - 0.5 * (m - 1)) * d;
        const int x0 = start(kp.pt.x + ox, ii.width()), y0 = start(kp.pt.y + oy, ii.height());
        double dx = ii.boxSum(x0 + half, y0, half, h) - ii.boxSum(x0, y0, half, h);
        double dy = ii.boxSum(x0, y0 + half, h, half) - ii.boxSum(x0, y0, h, half);
        const double g =
            v.sigma_s > 0.0 ? std::exp(-(ox * ox + oy * oy) / (2.0 * v.sigma_s * v.sigma_s * s * s))
                            : 1.0;
        dx *= g;
        dy *= g;
        // Subregion coordinates: subregion c is centred at u = c.
        const double ux = (k + 0.5) / 5.0 - 0.5, uy = (l + 0.5) / 5.0 - 0.5;
        const int cx = static_cast<int>(std::floor(ux)), cy = static_cast<int>(std::floor(uy));
        for (int b = 0; b < 2; ++b)
          for (int a = 0; a < 2; ++a) {
            const int col = cx + a, row = cy + b;
            if (col < 0 || row < 0 || col >= n || row >= n) continue;
            const double w = (a ? ux - cx : 1.0 - (ux - cx)) * (b ? uy - cy : 1.0 - (uy - cy));
            double* t = &acc[4 * (row * n + col)];
            t[0] += w * dx;
            t[1] += w * dy;
            t[2] += w * std::abs(dx);
            t[3] += w * std::abs(dy);
          }
      }
    double norm2 = 0.0;
    for (const double a : acc) norm2 += a * a;
    const double inv = norm2 > 0.0 ? 1.0 / std::sqrt(norm2) : 0.0;
    for (int i = 0; i < 4 * n * n; ++i)
      out.at<float>(static_cast<int>(p), i) = static_cast<float>(acc[i] * inv);
  }
  return out;
}

struct Tally {
  double correct = 0, matches = 0;
  double precision() const { return matches > 0 ? correct / matches : 0.0; }
};

void addMatches(Tally& t, const std::vector<cv::KeyPoint>& k1, const std::vector<cv::KeyPoint>& k2,
                const cv::Mat& d1, const cv::Mat& d2, const cv::Matx33d& H) {
  const ir_terrain::offline::evaluation::PrecisionResult r =
      ir_terrain::offline::evaluation::matchingPrecision(
          k1, k2, ir_terrain::offline::evaluation::matchDescriptors(d1, d2, 1e9f, 0.8f), H, 3.0);
  t.correct += r.correct;
  t.matches += r.matches;
}

// Homography of the warp test: rotation by deg and scale 0.9 about the centre, then a mild
// perspective.
cv::Matx33d warpHomography(cv::Size size, double deg) {
  const double a = deg * CV_PI / 180.0, sc = 0.9, cx = size.width / 2.0, cy = size.height / 2.0;
  const cv::Matx33d to_centre(1, 0, -cx, 0, 1, -cy, 0, 0, 1), back(1, 0, cx, 0, 1, cy, 0, 0, 1);
  const cv::Matx33d rotation(sc * std::cos(a), -sc * std::sin(a), 0, sc * std::sin(a),
                             sc * std::cos(a), 0, 0, 0, 1);
  const cv::Matx33d perspective(1, 0.05, 0, 0.02, 1, 0, 0.0002, -0.0001, 1);
  return back * perspective * rotation * to_centre;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "/usr/share/doc/opencv-doc/examples/data";
  const std::vector<Variant> variants = {{"paper: Haar 2s, sigma 3.3s", 2.0, 3.3},
                                         {"Haar 3.3s, sigma 3.3s", 3.3, 3.3},
                                         {"Haar 2s, sigma 6.6s", 2.0, 6.6},
                                         {"Haar 3.3s, sigma 5s", 3.3, 5.0},
                                         {"Haar 3.3s, sigma 6.6s (library)", 3.3, 6.6},
                                         {"Haar 3.3s, sigma 8s", 3.3, 8.0},
                                         {"Haar 3.3s, sigma 10s", 3.3, 10.0},
                                         {"Haar 3.3s, sigma 13.2s", 3.3, 13.2},
                                         {"Haar 3.3s, no weighting", 3.3, 0.0}};

  // (a) graffiti, the library's default detector (threshold for about 1500 points on graf1).
  const cv::Mat g1 = cv::imread(dir + "/graf1.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat g3 = cv::imread(dir + "/graf3.png", cv::IMREAD_GRAYSCALE);
  if (g1.empty() || g3.empty()) {
    std::fprintf(stderr, "graf1.png / graf3.png not found in %s\n", dir.c_str());
    return 1;
  }
  const cv::Matx33d H13 = ir_terrain::offline::evaluation::loadHomography(dir + "/H1to3p.xml");
  ir_terrain::features::USurfParams graffiti;
  graffiti.selection.enabled = false;
  ir_terrain::features::USurf detector(graffiti);
  std::vector<cv::KeyPoint> k1, k3;
  cv::Mat lib1, lib3;
  detector.detectAndDescribe(g1, k1, lib1);
  detector.detectAndDescribe(g3, k3, lib3);
  IntegralImage i1, i3;
  i1.compute(g1);
  i3.compute(g3);
  const cv::Mat ref1 = describeReference(i1, k1, 3, variants[4]);
  std::printf("reference vs library (36 values, graf1, %zu keypoints): max |difference| %.2g\n\n",
              k1.size(), cv::norm(ref1, lib1, cv::NORM_INF));

  // (b) warps: the 1000 strongest points of a low threshold, plain selection.
  const char* names[] = {"graf1.png",        "baboon.jpg", "building.jpg",     "home.jpg",
                         "fruits.jpg",       "aero1.jpg",  "leuvenA.jpg",      "messi5.jpg",
                         "starry_night.jpg", "board.jpg",  "box_in_scene.png", "left01.jpg"};
  const double angles[] = {0, 10, 17, 25};
  ir_terrain::features::USurfParams warp_params;
  warp_params.selection.enabled = false;
  warp_params.selection.max_features = 1000;
  warp_params.detector.hessian_threshold = 0.0002f;
  ir_terrain::features::USurf warp_detector(warp_params);
  struct WarpPair {
    IntegralImage a, b;
    std::vector<cv::KeyPoint> ka, kb;
    cv::Matx33d H;
    int angle;
  };
  std::vector<WarpPair> pairs;
  for (const char* name : names) {
    const cv::Mat img = cv::imread(dir + "/" + name, cv::IMREAD_GRAYSCALE);
    if (img.empty()) {
      std::fprintf(stderr, "%s not found in %s\n", name, dir.c_str());
      return 1;
    }
    for (int ai = 0; ai < 4; ++ai) {
      WarpPair p;
      p.H = warpHomography(img.size(), angles[ai]);
      p.angle = ai;
      cv::Mat warped;
      cv::warpPerspective(img, warped, cv::Mat(p.H), img.size(), cv::INTER_LINEAR,
                          cv::BORDER_CONSTANT, 0);
      warp_detector.detect(img, p.ka);
      warp_detector.detect(warped, p.kb);
      p.a.compute(img);
      p.b.compute(warped);
      pairs.push_back(std::move(p));
    }
  }

  for (const int n : {3, 4}) {
    std::printf(
        "%d values: graffiti precision (correct/matches) | warps, pooled precision "
        "(matches) at 0 / 10 / 17 / 25 degrees\n",
        4 * n * n);
    for (const Variant& v : variants) {
      Tally graf;
      addMatches(graf, k1, k3, describeReference(i1, k1, n, v), describeReference(i3, k3, n, v),
                 H13);
      Tally warp[4];
      for (const WarpPair& p : pairs)
        addMatches(warp[p.angle], p.ka, p.kb, describeReference(p.a, p.ka, n, v),
                   describeReference(p.b, p.kb, n, v), p.H);
      std::printf("  %-34s %.3f (%3.0f/%3.0f) |", v.name, graf.precision(), graf.correct,
                  graf.matches);
      for (const Tally& t : warp) std::printf(" %.3f (%4.0f)", t.precision(), t.matches);
      std::printf("\n");
    }
  }
  return 0;
}
