// The models shipped in config/models still load, and still classify the held-out frames of
// the default drive as well as when they were made (the accuracy recorded in each file).
// Fails after a change to the simulator, the features or a classifier that moves the
// results: run scripts/train_models and commit the new models with the change.
#include <gtest/gtest.h>

#include <filesystem>

#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/training/classifier_training.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"

namespace ir_terrain::learning {
namespace {

using simulation::DefaultDrive;

struct HeldOutFrames {
  std::vector<cv::Mat> images, labels;
};

const HeldOutFrames& defaultDriveTestFrames() {
  static const HeldOutFrames frames = [] {
    HeldOutFrames f;
    simulation::DriveSimulation sim(DefaultDrive::params());
    const DriveSplit split = makeDriveSplit(DefaultDrive::kFrames, DefaultDrive::kTrainFrames,
                                            DefaultDrive::kTestFrames, DefaultDrive::kGuardFrames);
    for (int index : split.test) {
      cv::Mat image, labels;
      StampedPose pose;
      sim.renderFrame(index, image, labels, pose);
      f.images.push_back(image);
      f.labels.push_back(labels);
    }
    return f;
  }();
  return frames;
}

class ShippedModel : public testing::TestWithParam<std::string> {};

TEST_P(ShippedModel, LoadsAndClassifiesAsWellAsWhenMade) {
  const std::string path = std::string(IR_TERRAIN_SOURCE_DIR) + "/config/models/" + GetParam();
  ASSERT_TRUE(std::filesystem::exists(path)) << path;
  const TerrainModel model = loadModel(path);
  ASSERT_EQ(model.training.held_out_split, "test") << path;
  ASSERT_GT(model.training.held_out_accuracy, 0.0) << path;

  ExtractionParams extraction;
  extraction.features = model.features;
  USurf usurf(model.features);
  TrainingSet test;
  const HeldOutFrames& frames = defaultDriveTestFrames();
  for (size_t i = 0; i < frames.images.size(); ++i) {
    extractLabelledFeatures(usurf, frames.images[i], frames.labels[i], extraction,
                            static_cast<int>(i), test);
  }
  ASSERT_GT(test.size(), 1000);
  const double accuracy = scoreFeatures(*model.classifier, test).accuracy();
  std::printf("%s: held-out accuracy %.4f now, %.4f when made\n", GetParam().c_str(), accuracy,
              model.training.held_out_accuracy);
  EXPECT_GE(accuracy, model.training.held_out_accuracy - 0.002) << path;
}

INSTANTIATE_TEST_SUITE_P(ConfigModels, ShippedModel,
                         testing::Values("nn.yml.gz", "mlp-rprop.yml", "mlp-lm.yml"),
                         [](const testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param.substr(0, info.param.find('.'));
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace ir_terrain::learning
