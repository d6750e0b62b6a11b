// Evaluation of feature detectors and descriptors on an image pair related by a homography
// (Mikolajczyk & Schmid protocol, position-only variant). Used by tests and `ir_terrain compare`.
// H maps image-1 pixel coordinates to image-2 pixel coordinates (x2 ~ H x1, homogeneous).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::offline::evaluation {

struct RepeatabilityResult {
  /// correspondences / min(points1_in_overlap, points2_in_overlap); 0 if either is 0.
  double repeatability = 0.0;
  int correspondences = 0;     ///< one-to-one pairs within tol_px
  int points1_in_overlap = 0;  ///< keypoints of image 1 whose H-image lies inside image 2
  int points2_in_overlap = 0;  ///< keypoints of image 2 whose H^-1-image lies inside image 1
};

/// Repeatability of keypoint positions: keypoints of both images restricted to the common region,
/// pairs (p1, p2) with |H p1 - p2| <= tol_px, made one to one greedily by increasing distance.
/// Scale is ignored. Throws InvalidParameter if tol_px <= 0 or H is singular.
RepeatabilityResult repeatability(const std::vector<cv::KeyPoint>& keypoints1,
                                  const std::vector<cv::KeyPoint>& keypoints2, const cv::Matx33d& H,
                                  cv::Size size1, cv::Size size2, double tol_px = 2.5);

/// Nearest-neighbour matching in L2 distance of CV_32F descriptor rows (query = desc1,
/// train = desc2). A match is kept if its distance is <= max_distance and, when 0 < ratio < 1,
/// if distance < ratio * (distance to the second nearest neighbour); with a single train row the
/// ratio test is skipped. Returns matches ordered by queryIdx. Empty inputs give no matches.
/// Throws InvalidInput for non-CV_32F or mismatched column counts, InvalidParameter for
/// ratio < 0 or ratio > 1.
std::vector<cv::DMatch> matchDescriptors(
    const cv::Mat& desc1, const cv::Mat& desc2,
    float max_distance = std::numeric_limits<float>::infinity(), float ratio = 0.8f);

/// Same as matchDescriptors, restricted to pairs of keypoints with the same class_id: the nearest
/// and second nearest neighbours (ratio test) of query row i are searched only among the train
/// rows j with keypoints2[j].class_id == keypoints1[i].class_id. For SURF keypoints class_id is
/// the sign of the Laplacian (fast_hessian.h), so this is SURF's contrast-sign matching (Bay et
/// al. 2008, sec. 4.1): a dark blob on a bright background never matches a bright blob.
/// Throws InvalidInput if a keypoint vector's size differs from its descriptor rows, and as
/// matchDescriptors otherwise.
std::vector<cv::DMatch> matchDescriptorsSameClass(
    const cv::Mat& desc1, const std::vector<cv::KeyPoint>& keypoints1, const cv::Mat& desc2,
    const std::vector<cv::KeyPoint>& keypoints2,
    float max_distance = std::numeric_limits<float>::infinity(), float ratio = 0.8f);

struct PrecisionResult {
  double precision = 0.0;  ///< correct / matches (0 if no match)
  int correct = 0;         ///< |H p1 - p2| <= tol_px
  int matches = 0;
};

/// Fraction of matches whose image-1 keypoint is mapped by H within tol_px of its image-2
/// keypoint. Throws InvalidInput if a match index is out of range.
PrecisionResult matchingPrecision(const std::vector<cv::KeyPoint>& keypoints1,
                                  const std::vector<cv::KeyPoint>& keypoints2,
                                  const std::vector<cv::DMatch>& matches, const cv::Matx33d& H,
                                  double tol_px = 3.0);

/// Loads a 3x3 homography from an OpenCV FileStorage file (XML / YAML / JSON; the first matrix
/// node at the top level, e.g. "H13" in OpenCV's H1to3p.xml) or from a plain text file of 9
/// whitespace-separated numbers in row-major order (Oxford affine dataset format).
/// Throws FileFormatError naming the file if it is missing, unreadable or not a 3x3 matrix.
cv::Matx33d loadHomography(const std::string& path);

}  // namespace ir_terrain::offline::evaluation
