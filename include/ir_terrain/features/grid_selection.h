// Feature selection after detection.
//
// Grid mode (enabled = true, the method's choice): the image is partitioned into square cells of
// cell_size_px pixels (cell (cx, cy) = floor(pt / cell_size_px), the last row/column of cells may
// be partial) and only the strongest keypoint (largest response) of each cell is kept. Detecting
// at a low threshold and keeping one point per textured cell keeps the count close to constant
// from frame to frame. Plain mode (enabled = false): every detected keypoint is kept.
// In both modes, max_features > 0 then keeps the max_features strongest of the survivors.
//
// Order of the output: response descending; ties broken by y, then x, then size (deterministic).
// Ties of response inside one cell keep the keypoint that comes first in the input.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::features {

struct GridSelectionParams {
  bool enabled = true;
  /// Cell side in pixels, in [1, 4096].
  int cell_size_px = 16;
  /// Maximum number of keypoints kept (the strongest); 0 = no cap. Must be >= 0.
  int max_features = 0;

  /// Throws InvalidParameter naming the field and value.
  void validate() const;
};

/// Applies the selection in place. `image_size` is the size of the image the keypoints come from
/// (keypoints outside it are clamped to the border cells). `scratch` is a work buffer (one int
/// per cell), reused across calls: no allocation once it has grown to the number of cells.
/// Throws InvalidParameter for invalid params.
void selectFeatures(const GridSelectionParams& params, cv::Size image_size,
                    std::vector<cv::KeyPoint>& keypoints, std::vector<int>& scratch);

/// Grid part only: keeps the strongest keypoint of each cell of `cell_size_px`, in input order.
void selectStrongestPerCell(int cell_size_px, cv::Size image_size,
                            std::vector<cv::KeyPoint>& keypoints, std::vector<int>& scratch);

}  // namespace ir_terrain::features
