#include "ir_terrain/features/fast_hessian.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/LU>

#include "fast_hessian_kernels.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"

namespace ir_terrain::features {

namespace {

// Geometry of one layer's box filter, see the header for the definition of the lobes.
struct LayerGeometry {
  int size = 0;                          // L
  int lobe = 0;                          // l0 = L / 3 (odd)
  int radius = 0;                        // L / 2: the filter covers [x - radius, x + radius]
  int half = 0;                          // l0 / 2
  int j0 = 0, j1 = -1, i0 = 0, i1 = -1;  // valid sample range (inclusive), empty if j1 < j0
};

// Raw (unnormalised, integer) Dxx and Dyy at pixel (x, y) for filter size L; the filter must lie
// inside the image. Used for the sign of the Laplacian.
template <typename Sum>
void rawSecondDerivatives(const Sum* t, int stride, int x, int y, const LayerGeometry& g,
                          std::make_signed_t<Sum>& dxx, std::make_signed_t<Sum>& dyy) {
  using S = std::make_signed_t<Sum>;
  auto at = [&](int r, int c) { return t[static_cast<size_t>(r) * stride + c]; };
  auto box = [&](int x0, int y0, int x1, int y1) {
    return at(y1, x1) - at(y0, x1) - at(y1, x0) + at(y0, x0);
  };
  const int l0 = g.lobe, r = g.radius, b = g.half;
  dyy = static_cast<S>(box(x - l0 + 1, y - r, x + l0, y + r + 1) -
                       Sum(3) * box(x - l0 + 1, y - b, x + l0, y + b + 1));
  dxx = static_cast<S>(box(x - r, y - l0 + 1, x + r + 1, y + l0) -
                       Sum(3) * box(x - b, y - l0 + 1, x + b + 1, y + l0));
}

// Column-decimated ("phase") view of the integral table for sampling step s: entry (row, column c)
// is stored at row * row_len + (c mod s) * phase_len + c / s, so that for any fixed column
// offset the entries read by consecutive samples x = j * s are contiguous. For s = 1 this is the
// table itself.
template <typename Sum>
struct PhaseView {
  const Sum* base = nullptr;
  size_t row_len = 0;
  int phase_len = 0;
  int step = 1;
  // Offset from the entry (row 0, column 0) to the entry read by sample 0 at row `row`, column
  // `off` (the entry of sample j at the same offsets is j entries further).
  ptrdiff_t offset(int row, int off) const {
    const int q = off >= 0 ? off / step : -((-off + step - 1) / step);  // floor(off / step)
    const int phase = off - q * step;
    return static_cast<ptrdiff_t>(row) * static_cast<ptrdiff_t>(row_len) +
           static_cast<ptrdiff_t>(phase) * phase_len + q;
  }
};

void deinterleaveTable(const FastHessianKernels& kernels, const uint32_t* table, int stride,
                       int rows, int step, uint32_t* buffer, size_t row_len, int phase_len) {
  kernels.deinterleave32(table, stride, rows, step, buffer, row_len, phase_len);
}
void deinterleaveTable(const FastHessianKernels& kernels, const int64_t* table, int stride,
                       int rows, int step, int64_t* buffer, size_t row_len, int phase_len) {
  kernels.deinterleave64(table, stride, rows, step, buffer, row_len, phase_len);
}

template <typename Sum>
PhaseView<Sum> makePhaseView(const FastHessianKernels& kernels, const Sum* table, int stride,
                             int rows, int step, std::vector<Sum>& buffer) {
  PhaseView<Sum> v;
  v.step = step;
  if (step == 1) {
    v.base = table;
    v.row_len = static_cast<size_t>(stride);
    v.phase_len = stride;
    return v;
  }
  v.phase_len = (stride + step - 1) / step;
  v.row_len = static_cast<size_t>(v.phase_len) * step;
  const size_t need = v.row_len * rows;
  if (buffer.size() < need) buffer.resize(need);
  deinterleaveTable(kernels, table, stride, rows, step, buffer.data(), v.row_len, v.phase_len);
  v.base = buffer.data();
  return v;
}

// The 32 table entries of the three box filters of one layer, as offsets from the phase-view
// entry (row y, sample j) of the filter centre (x = j * step, y); sample j of a row segment
// reads entry base + y * row_len + j + offset[k]:
//   [0..3]   Dyy outer box (rows y-r, y+r+1) x (cols x-l0+1, x+l0)
//   [4..7]   Dyy middle lobe (rows y-b, y+b+1), same columns
//   [8..11]  Dxx outer box (rows y-l0+1, y+l0) x (cols x-r, x+r+1)
//   [12..15] Dxx middle lobe, columns (x-b, x+b+1)
//   [16..31] Dxy grid rows (y-l0, y, y+1, y+l0+1) x cols (x-l0, x, x+1, x+l0+1), row-major
// Each box is ordered (top-left, top-right, bottom-left, bottom-right).
struct FilterTaps {
  ptrdiff_t offset[32];
};

template <typename Sum>
FilterTaps filterTaps(const PhaseView<Sum>& v, const LayerGeometry& g) {
  const int l0 = g.lobe, r = g.radius, b = g.half;
  FilterTaps t;
  auto box = [&](ptrdiff_t* q, int r0, int r1, int c0, int c1) {
    q[0] = v.offset(r0, c0);
    q[1] = v.offset(r0, c1);
    q[2] = v.offset(r1, c0);
    q[3] = v.offset(r1, c1);
  };
  box(t.offset + 0, -r, r + 1, -l0 + 1, l0);
  box(t.offset + 4, -b, b + 1, -l0 + 1, l0);
  box(t.offset + 8, -l0 + 1, l0, -r, r + 1);
  box(t.offset + 12, -l0 + 1, l0, -b, b + 1);
  const int rows[4] = {-l0, 0, 1, l0 + 1};
  const int cols[4] = {-l0, 0, 1, l0 + 1};
  for (int a = 0; a < 4; ++a)
    for (int c = 0; c < 4; ++c) t.offset[16 + 4 * a + c] = v.offset(rows[a], cols[c]);
  return t;
}

void hessianRow(const FastHessianKernels& kernels, const uint32_t* const p[32], int n, float norm,
                float* out) {
  kernels.hessian_row32(p, n, norm, out);
}
void hessianRow(const FastHessianKernels& kernels, const int64_t* const p[32], int n, float norm,
                float* out) {
  kernels.hessian_row64(p, n, norm, out);
}

// det(H) of the samples j_begin..j_end (inclusive) of the sample row at table row y of one layer
// into out[j].
template <typename Sum>
void computeRow(const PhaseView<Sum>& view, const FilterTaps& taps, float norm, int y, int j_begin,
                int j_end, float* out, const FastHessianKernels& kernels) {
  const Sum* p[32];
  const Sum* centre =
      view.base + static_cast<ptrdiff_t>(y) * static_cast<ptrdiff_t>(view.row_len) + j_begin;
  for (int k = 0; k < 32; ++k) p[k] = centre + taps.offset[k];
  hessianRow(kernels, p, j_end - j_begin + 1, norm, out + j_begin);
}

// Response rows of the current octave: a ring of kRingRows rows per layer. Searching sample row i
// reads rows i - 3 .. i + 3 (neighbourhood of i +- 2 after two re-fits), so 8 rows suffice and
// the responses stay in cache instead of going through full-size maps.
constexpr int kRingRows = 8;
// The first and last layer of an octave are read only around the candidates of their neighbour
// layers: they are computed lazily, in blocks of kLazyBlock samples of a row (on graf1 9 % of
// their blocks at threshold 0.00165, 35 % at 3e-5).
constexpr int kLazyBlock = 16;
struct ResponseRing {
  float* base = nullptr;
  int gw = 0;
  float* row(int layer, int i) const {
    return base + (static_cast<size_t>(layer) * kRingRows + (i & (kRingRows - 1))) * gw;
  }
};

// Quadratic fit of the 3x3x3 neighbourhood of sample (j, i) of layer m (central differences) and
// one Newton step. If an offset exceeds move_offset the fit is repeated at the neighbouring sample
// in that direction (at most kMaxMoves times, staying where the 3x3x3 neighbourhood is valid);
// the last fit is kept if all |offset| <= max_offset. Returns false if it is not, if a move would
// leave the valid neighbourhood or if the fit is singular.
// On success (m, i, j) is the sample of the final fit, offset its (x, y, layer) offset and value
// the interpolated det(H). ensure(layer, i, j) is called before the 3x3 neighbourhood of (i, j)
// of the layers below and above is read (they may be computed lazily).
template <typename Ensure>
bool refineExtremum(const ResponseRing& ring, const LayerGeometry* geom, int layers,
                    double move_offset, double max_offset, int& m, int& i, int& j, double offset[3],
                    double& value, const Ensure& ensure) {
  constexpr int kMaxMoves = 2;
  for (int move = 0;; ++move) {
    const int below = m - 1, mid = m, above = m + 1;
    ensure(below, i, j);
    ensure(above, i, j);
    auto at = [&](int layer, int di, int dj) {
      return static_cast<double>(ring.row(layer, i + di)[j + dj]);
    };
    const double v = at(mid, 0, 0);
    const Eigen::Vector3d grad(0.5 * (at(mid, 0, 1) - at(mid, 0, -1)),
                               0.5 * (at(mid, 1, 0) - at(mid, -1, 0)),
                               0.5 * (at(above, 0, 0) - at(below, 0, 0)));
    Eigen::Matrix3d hess;
    hess(0, 0) = at(mid, 0, 1) + at(mid, 0, -1) - 2.0 * v;
    hess(1, 1) = at(mid, 1, 0) + at(mid, -1, 0) - 2.0 * v;
    hess(2, 2) = at(above, 0, 0) + at(below, 0, 0) - 2.0 * v;
    hess(0, 1) = hess(1, 0) =
        0.25 * (at(mid, 1, 1) - at(mid, 1, -1) - at(mid, -1, 1) + at(mid, -1, -1));
    hess(0, 2) = hess(2, 0) =
        0.25 * (at(above, 0, 1) - at(above, 0, -1) - at(below, 0, 1) + at(below, 0, -1));
    hess(1, 2) = hess(2, 1) =
        0.25 * (at(above, 1, 0) - at(above, -1, 0) - at(below, 1, 0) + at(below, -1, 0));
    bool invertible = false;
    double det = 0.0;
    Eigen::Matrix3d inv;
    hess.computeInverseAndDetWithCheck(inv, det, invertible, 1e-30);
    if (!invertible) return false;
    const Eigen::Vector3d o = -(inv * grad);
    const bool centred = std::abs(o[0]) <= move_offset && std::abs(o[1]) <= move_offset &&
                         std::abs(o[2]) <= move_offset;
    if (centred || move == kMaxMoves) {
      if (!(std::abs(o[0]) <= max_offset && std::abs(o[1]) <= max_offset &&
            std::abs(o[2]) <= max_offset))
        return false;
      offset[0] = o[0];
      offset[1] = o[1];
      offset[2] = o[2];
      value = v + 0.5 * grad.dot(o);
      return true;
    }
    const int nj = j + (o[0] > move_offset ? 1 : o[0] < -move_offset ? -1 : 0);
    const int ni = i + (o[1] > move_offset ? 1 : o[1] < -move_offset ? -1 : 0);
    const int nm = m + (o[2] > move_offset ? 1 : o[2] < -move_offset ? -1 : 0);
    if (nm < 1 || nm > layers - 2) return false;
    const LayerGeometry& g = geom[nm + 1];
    if (nj < g.j0 + 1 || nj > g.j1 - 1 || ni < g.i0 + 1 || ni > g.i1 - 1) return false;
    j = nj;
    i = ni;
    m = nm;
  }
}

}  // namespace

const FastHessianKernels& fastHessianKernels(common::SimdLevel level) {
#ifdef IR_TERRAIN_AVX2_KERNELS
  if (level == common::SimdLevel::kAvx2) return kernels_avx2::kFastHessianKernels;
#endif
  (void)level;
  return kernels_baseline::kFastHessianKernels;
}

void FastHessianParams::validate() const {
  if (!(hessian_threshold >= 0.0f) || !std::isfinite(hessian_threshold))
    throw common::InvalidParameter("FastHessianParams.hessian_threshold = " +
                                   std::to_string(hessian_threshold) + ": must be finite and >= 0");
  common::requireRange("FastHessianParams", "octaves", octaves, 1, 6);
  common::requireRange("FastHessianParams", "layers_per_octave", layers_per_octave, 3, 8);
  common::requireRange("FastHessianParams", "initial_sampling_step", initial_sampling_step, 1, 4);
}

FastHessianDetector::FastHessianDetector(const FastHessianParams& params) : params_(params) {
  params_.validate();
}

template <>
std::vector<uint32_t>& FastHessianDetector::phaseBuffer<uint32_t>() {
  return phase32_;
}
template <>
std::vector<int64_t>& FastHessianDetector::phaseBuffer<int64_t>() {
  return phase64_;
}

void FastHessianDetector::detect(const IntegralImage& integral,
                                 std::vector<cv::KeyPoint>& keypoints) {
  keypoints.clear();
  if (integral.empty()) return;
  if (integral.storage() == IntegralImage::Storage::kUInt32)
    detectImpl<uint32_t>(integral, keypoints);
  else
    detectImpl<int64_t>(integral, keypoints);
}

template <typename Sum>
void FastHessianDetector::detectImpl(const IntegralImage& integral,
                                     std::vector<cv::KeyPoint>& keypoints) {
  const Sum* table = integral.table<Sum>();
  const int width = integral.width(), height = integral.height(), stride = integral.stride();
  const int layers = params_.layers_per_octave;
  const float threshold = params_.hessian_threshold;
  const int step0 = params_.initial_sampling_step;
  // Grid of the first octave is the widest; all octaves reuse the same row ring.
  const int gw0 = (width - 1) / step0 + 1;
  const size_t ring_size = static_cast<size_t>(gw0) * kRingRows * layers;
  if (responses_.size() < ring_size) responses_.resize(ring_size);

  LayerGeometry geom[8];
  // Offsets in samples / layers: re-fit beyond 0.5 (Bay et al.), keep the last fit within 1.
  const FastHessianKernels& kernels = fastHessianKernels(common::simdLevel());
  if (candidates_.size() < static_cast<size_t>(gw0) + 8) candidates_.resize(gw0 + 8);
  const int lazy_blocks = (gw0 + kLazyBlock - 1) / kLazyBlock;
  const size_t ready_size = static_cast<size_t>(lazy_blocks) * kRingRows * layers;
  if (lazy_ready_.size() < ready_size) lazy_ready_.resize(ready_size);
  for (int o = 0; o < params_.octaves; ++o) {
    const int step = step0 << o;
    const int gw = (width - 1) / step + 1;
    // Layer geometry and valid sample ranges (where the whole filter lies inside the image).
    for (int l = 0; l < layers; ++l) {
      LayerGeometry& g = geom[l];
      g.size = filterSize(o, l);
      g.lobe = g.size / 3;
      g.radius = g.size / 2;
      g.half = g.lobe / 2;
      g.j0 = (g.radius + step - 1) / step;
      g.i0 = g.j0;
      g.j1 = width - 1 - g.radius >= 0 ? (width - 1 - g.radius) / step : -1;
      g.i1 = height - 1 - g.radius >= 0 ? (height - 1 - g.radius) / step : -1;
    }
    // Stop when the first detection triplet has no 3x3 neighbourhood (larger octaves neither).
    if (geom[2].j1 - geom[2].j0 < 2 || geom[2].i1 - geom[2].i0 < 2) break;

    const PhaseView<Sum> view =
        makePhaseView<Sum>(kernels, table, stride, height + 1, step, phaseBuffer<Sum>());
    const ResponseRing ring{responses_.data(), gw};
    // All reads (search and refinement) stay inside the valid range of layer 2, the largest
    // filter of the first detection triplet, so no layer is computed outside it.
    const LayerGeometry& g2 = geom[2];
    int next_row[8], row_end[8], col_begin[8], col_end[8];
    float norm[8];
    FilterTaps taps[8];
    for (int l = 0; l < layers; ++l) {
      const LayerGeometry& g = geom[l];
      next_row[l] = std::max(g.i0, g2.i0);
      row_end[l] = std::min(g.i1, g2.i1);
      col_begin[l] = std::max(g.j0, g2.j0);
      col_end[l] = std::min(g.j1, g2.j1);
      norm[l] = static_cast<float>(integral.unitScale() / (static_cast<double>(g.size) * g.size));
      taps[l] = filterTaps(view, g);
    }
    auto lazy = [&](int l) { return l == 0 || l == layers - 1; };
    auto readyFlags = [&](int l, int r) {
      return lazy_ready_.data() +
             (static_cast<size_t>(l) * kRingRows + (r & (kRingRows - 1))) * lazy_blocks;
    };
    // Computes the blocks of the 3x3 neighbourhood of (i, j) of a lazy layer not yet computed.
    auto ensure = [&](int l, int i, int j) {
      if (!lazy(l)) return;
      const int b0 = (j - 1 - col_begin[l]) / kLazyBlock, b1 = (j + 1 - col_begin[l]) / kLazyBlock;
      for (int r = i - 1; r <= i + 1; ++r) {
        uint8_t* ready = readyFlags(l, r);
        for (int b = b0; b <= b1; ++b) {
          if (ready[b]) continue;
          const int c0 = col_begin[l] + b * kLazyBlock;
          computeRow<Sum>(view, taps[l], norm[l], r * step, c0,
                          std::min(c0 + kLazyBlock - 1, col_end[l]), ring.row(l, r), kernels);
          ready[b] = 1;
        }
      }
    };
    for (int i = g2.i0 + 1; i <= g2.i1 - 1; ++i) {
      for (int l = 0; l < layers; ++l) {
        const int last = std::min(i + 3, row_end[l]);
        if (col_end[l] < col_begin[l]) continue;
        for (; next_row[l] <= last; ++next_row[l]) {
          if (lazy(l))
            std::memset(readyFlags(l, next_row[l]), 0, lazy_blocks);
          else
            computeRow<Sum>(view, taps[l], norm[l], next_row[l] * step, col_begin[l], col_end[l],
                            ring.row(l, next_row[l]), kernels);
        }
      }
      for (int m = 1; m + 1 < layers; ++m) {
        const LayerGeometry& gu = geom[m + 1];
        if (gu.j1 - gu.j0 < 2 || gu.i1 - gu.i0 < 2) break;
        if (i < gu.i0 + 1 || i > gu.i1 - 1) continue;
        const float* row = ring.row(m, i);
        const float* planes[3][3] = {
            {ring.row(m - 1, i - 1), ring.row(m - 1, i), ring.row(m - 1, i + 1)},
            {ring.row(m, i - 1), row, ring.row(m, i + 1)},
            {ring.row(m + 1, i - 1), ring.row(m + 1, i), ring.row(m + 1, i + 1)}};
        const int j_begin = gu.j0 + 1, j_end = gu.j1;  // exclusive
        if (j_end <= j_begin) continue;
        uint8_t* mask = candidates_.data();
        kernels.mark_candidates(row + j_begin, planes[1][0] + j_begin, planes[1][2] + j_begin,
                                j_end - j_begin, threshold, mask);
        std::memset(mask + (j_end - j_begin), 0, 8);
        // Visit the samples that passed, 8 mask bytes at a time.
        for (int base = j_begin; base < j_end; base += 8) {
          uint64_t word;
          std::memcpy(&word, mask + (base - j_begin), sizeof(word));
          for (; word != 0; word &= word - 1) {
            const int j = base + (__builtin_ctzll(word) >> 3);
            // Strict maximum of the 26 neighbours: the computed layers first, then the lazy ones.
            const float v = row[j];
            auto above = [&](int dl) {
              for (int di = 0; di < 3; ++di) {
                const float* p = planes[dl][di] + (j - 1);
                for (int dj = 0; dj < 3; ++dj)
                  if (!(v > p[dj]) && !(dl == 1 && di == 1 && dj == 1)) return false;
              }
              return true;
            };
            if (!above(1) || (!lazy(m - 1) && !above(0)) || (!lazy(m + 1) && !above(2))) continue;
            ensure(m - 1, i, j);
            ensure(m + 1, i, j);
            const bool is_max = above(0) && above(2);
            if (!is_max) continue;

            int rm = m, ri = i, rj = j;
            double offset[3], value = v;
            if (!refineExtremum(ring, geom, layers, 0.5, 1.0, rm, ri, rj, offset, value, ensure))
              continue;
            const LayerGeometry& gm = geom[rm];
            const int x = rj * step, y = ri * step;
            std::make_signed_t<Sum> dxx, dyy;
            rawSecondDerivatives<Sum>(table, stride, x, y, gm, dxx, dyy);
            const int layer_step = geom[rm + 1].size - gm.size;
            cv::KeyPoint kp;
            kp.pt.x = static_cast<float>((rj + offset[0]) * step);
            kp.pt.y = static_cast<float>((ri + offset[1]) * step);
            kp.size = static_cast<float>(gm.size + offset[2] * layer_step);
            kp.angle = -1.0f;
            kp.response = static_cast<float>(value);
            kp.octave = o;
            kp.class_id = (dxx + dyy >= 0) ? 1 : -1;
            keypoints.push_back(kp);
          }
        }
      }
    }
  }
}

}  // namespace ir_terrain::features
