// Fast-Hessian blob detector (Bay, Ess, Tuytelaars, Van Gool, "SURF", CVIU 2008).
//
// Scale space: octave o (0-based), layer i (0-based) uses box filters of size
//   L(o, i) = 3 * (2^(o+1) * (i + 1) + 1)      -> 9 15 21 27 | 15 27 39 51 | 27 51 75 99 | ...
// evaluated every step(o) = initial_sampling_step * 2^o pixels, at pixel positions
// x = j * step(o), y = k * step(o) (pixel centres have integer coordinates, OpenCV convention).
// A response is computed only where the whole filter lies inside the image.
//
// Response: with intensities normalised to [0, 1] (see integral_image.h), the box-filter second
// derivatives Dxx, Dyy, Dxy are divided by the filter area L^2 and
//   det(H) = Dxx * Dyy - (0.9 * Dxy)^2.
// Extrema: det(H) > hessian_threshold and strictly greater than its 26 neighbours in the 3x3x3
// neighbourhood of (x, y, layer) within one octave (so each octave yields layers - 2 detection
// layers). The extremum is refined by a Newton step on the quadratic fit of the 3x3x3
// neighbourhood (central differences). If an offset exceeds 0.5 (sample or layer), the fit is
// redone at the neighbouring sample in that direction, at most twice (as Lowe does for SIFT).
// The last fit is kept if all its offsets are <= 1 (the original SURF library keeps up to 1.5);
// the point is rejected otherwise, if a re-fit would leave the valid range, or if the fit is
// singular. Keeping only offsets <= 0.5 lost maxima half-way between samples, whose fits mostly
// alternate between two samples (on graf1, 72 of the 84 points kept with an offset above 0.5
// were back at their first sample): graffiti repeatability 0.402 instead of 0.428 at about
// 1500 points.
//
// Evaluation: per octave the layers are computed row by row into a ring of 8 rows per layer and
// each sample row is searched as soon as the rows it needs are available (responses stay in
// cache; the buffer is 8 x layers rows instead of full maps). Layers are computed only inside
// the valid range of layer 2, outside of which no response is read. The first and the last
// layer of an octave serve only as neighbours of the detection layers: they are computed lazily,
// in blocks of 16 samples, where a candidate that already beats its neighbours in the other
// layers needs them (the result is the same as computing them fully; on graf1 it halves the
// time of the first octave).
//
// Output cv::KeyPoint, appended in octave / sample row / layer / column order:
//   pt       sub-pixel position, pixel centres at integer coordinates;
//   size     interpolated filter size L (pixels); the scale is s = 1.2 * L / 9 (Bay's Gaussian
//            sigma of the 9x9 filter). Note: a Gaussian blob of standard deviation sigma_b
//            gives its maximum at s = 0.72 .. 0.76 sigma_b (measured, blobs of sigma 3.2 and 5),
//            because the box filters with area normalisation have an effective smoothing of
//            about L / 5.6 rather than 1.2 L / 9 (lobe of width l0 = L/3 plus a second
//            difference at spacing l0: variance l0^2 / 4 across, l0^2 / 3 along the lobes).
//   response interpolated det(H) (normalised units, comparable with hessian_threshold);
//   angle    -1 (upright, no orientation);
//   octave   octave index o;
//   class_id sign of the Laplacian Dxx + Dyy at the detection sample: +1 if >= 0 (dark blob on a
//            bright background), -1 otherwise (bright blob).
//
// Thread safety: an instance owns its buffers; use one instance per thread. No global state.
// Allocation: buffers are reused, no allocation when the image size is unchanged (apart from the
// growth of the caller's keypoint vector, whose capacity is reused when the caller reuses it).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "ir_terrain/features/integral_image.h"

namespace ir_terrain::features {

struct FastHessianParams {
  /// Minimum det(H) (intensities in [0, 1], responses divided by L^2); >= 0.
  /// 0.00165 gives about 1500 points on the 800x640 graffiti image graf1 (4 octaves, step 1).
  /// With grid selection use a lower value (e.g. 0.0003) so that most cells hold a candidate.
  float hessian_threshold = 0.00165f;
  /// Number of octaves, in [1, 6]. Octaves whose filters do not fit the image give no points.
  int octaves = 4;
  /// Filter sizes per octave, in [3, 8] (Bay et al.: 4).
  int layers_per_octave = 4;
  /// Sampling step of the first octave in pixels, in [1, 4]; doubles each octave. Bay et al. use 2;
  /// the default 1 costs more time but step 2 aliases the 9x9 filter (sigma 1.2): repeatability on
  /// the graffiti pair 0.38 with step 2, 0.41 with step 1.
  int initial_sampling_step = 1;

  /// Throws InvalidParameter naming the field and value.
  void validate() const;
};

class FastHessianDetector {
 public:
  /// Validates the parameters (InvalidParameter).
  explicit FastHessianDetector(const FastHessianParams& params = FastHessianParams());

  /// Replaces `keypoints` with the detections of `integral` (see header comment for the
  /// fields). An empty integral image gives no points.
  void detect(const IntegralImage& integral, std::vector<cv::KeyPoint>& keypoints);

  const FastHessianParams& params() const { return params_; }

  /// Filter size L of (octave, layer), both 0-based.
  static int filterSize(int octave, int layer) { return 3 * ((2 << octave) * (layer + 1) + 1); }

 private:
  template <typename Sum>
  void detectImpl(const IntegralImage& integral, std::vector<cv::KeyPoint>& keypoints);

  template <typename Sum>
  std::vector<Sum>& phaseBuffer();

  FastHessianParams params_;
  std::vector<float> responses_;   // ring of 8 response rows per layer (see the .cpp)
  std::vector<uint32_t> phase32_;  // column-decimated copy of the integral image (see .cpp)
  std::vector<int64_t> phase64_;
  std::vector<uint8_t> candidates_;  // first-test mask of one response row (see the .cpp)
  std::vector<uint8_t> lazy_ready_;  // computed blocks of the lazily computed layers
};

}  // namespace ir_terrain::features
