// The scale of a SURF feature from the size of the box filter that found it, in one place.
#pragma once

namespace ir_terrain::features {

/// Scale s = 1.2 L / 9 (pixels) of a feature of interpolated filter size L (pixels,
/// cv::KeyPoint::size of the Fast-Hessian detector): the 9x9 filter stands for Bay's Gaussian of
/// sigma 1.2. In the caller's precision (float or double), so that results stay bit for bit.
template <typename Real>
constexpr Real surfScaleOfFilterSize(Real filter_size_px) {
  return Real(1.2) * filter_size_px / Real(9);
}

}  // namespace ir_terrain::features
