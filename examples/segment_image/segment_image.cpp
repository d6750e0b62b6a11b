// Segments one IR image with a shipped model: ir_terrain's runtime core in a program without ROS.
// Usage: segment_image MODEL IMAGE OUT.png
#include <memory>

#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "ir_terrain/visualization/label_overlay.h"

int main(int argc, char** argv) {
  if (argc != 4) return 2;
  auto model = std::make_shared<const ir_terrain::learning::TerrainModel>(
      ir_terrain::learning::loadModel(argv[1]));
  ir_terrain::pipeline::TerrainPipeline pipeline(model);
  ir_terrain::pipeline::FrameResult result;
  pipeline.process(cv::imread(argv[2], cv::IMREAD_ANYDEPTH), result);
  // 0 unknown, then the model's classes: model->classes.name(1) ... (grass, trees, road)
  const cv::Mat& labels = result.segmentation.labels;
  const cv::Mat overlay =
      ir_terrain::visualization::overlayLabels(result.image8, labels, model->classes);
  return cv::imwrite(argv[3], overlay) ? 0 : 1;
}
