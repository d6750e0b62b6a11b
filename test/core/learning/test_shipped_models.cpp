// The models shipped in config/models still load, and still classify the held-out frames of
// the default drive as well as when they were made (the accuracy recorded in each file).
// Fails after a change to the simulator, the features or a classifier that moves the
// results: run scripts/train_models and commit the new models with the change. The held-out
// frames are rendered again here; the accuracy they are held to is the one the file records
// (training a model again takes minutes), so every failure says how to make the files again.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"
#include "ir_terrain/offline/training/classifier_training.h"

namespace ir_terrain::learning {
namespace {

using offline::simulation::DefaultDrive;

struct HeldOutFrames {
  std::vector<cv::Mat> images, labels;
};

const HeldOutFrames& defaultDriveTestFrames() {
  static const HeldOutFrames frames = [] {
    HeldOutFrames f;
    offline::simulation::DriveSimulation sim(offline::simulation::DefaultDrive::params());
    const offline::dataset::DriveSplit split = offline::dataset::makeDriveSplit(
        offline::simulation::DefaultDrive::kFrames, offline::simulation::DefaultDrive::kTrainFrames,
        offline::simulation::DefaultDrive::kTestFrames,
        offline::simulation::DefaultDrive::kGuardFrames);
    for (int index : split.test) {
      cv::Mat image, labels;
      common::StampedPose pose;
      sim.renderFrame(index, image, labels, pose);
      f.images.push_back(image);
      f.labels.push_back(labels);
    }
    return f;
  }();
  return frames;
}

// What a failure of a shipped model says: which file, and the command that makes it again.
std::string regenerate(const std::string& path) {
  const std::string file = std::filesystem::path(path).filename().string();
  const std::string classifier = file.substr(0, file.find(".yml"));
  return path +
         " no longer matches the code; if the change was meant to move the results, make the "
         "shipped models again with scripts/train_models (this one alone: scripts/train_models " +
         classifier + ") and commit config/models/ with the change";
}

class ShippedModel : public testing::TestWithParam<std::string> {};

TEST_P(ShippedModel, LoadsAndClassifiesAsWellAsWhenMade) {
  const std::string path = std::string(IR_TERRAIN_SOURCE_DIR) + "/config/models/" + GetParam();
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " is missing; " << regenerate(path);
  TerrainModel model;
  try {
    model = loadModel(path);
  } catch (const common::Error& e) {
    FAIL() << e.what() << "\n" << regenerate(path);
  }
  ASSERT_EQ(model.training.held_out_split, "test") << regenerate(path);
  ASSERT_GT(model.training.held_out_accuracy, 0.0) << regenerate(path);
  // Made from the default drive as it is now: its training split, re-derived here.
  const offline::dataset::DriveSplit split = offline::dataset::makeDriveSplit(
      offline::simulation::DefaultDrive::kFrames, offline::simulation::DefaultDrive::kTrainFrames,
      offline::simulation::DefaultDrive::kTestFrames,
      offline::simulation::DefaultDrive::kGuardFrames);
  EXPECT_EQ(model.training.split, "train") << regenerate(path);
  EXPECT_EQ(model.training.frames, static_cast<int>(split.train.size()))
      << "trained on another number of frames than the default drive's training split: "
      << regenerate(path);

  offline::training::ExtractionParams extraction;
  extraction.features = model.features;
  features::USurf usurf(model.features);
  offline::training::TrainingSet test;
  const HeldOutFrames& frames = defaultDriveTestFrames();
  for (size_t i = 0; i < frames.images.size(); ++i) {
    offline::training::extractLabelledFeatures(usurf, frames.images[i], frames.labels[i],
                                               extraction, static_cast<int>(i), test);
  }
  ASSERT_GT(test.size(), 1000) << "features of the held-out frames with the settings of "
                               << regenerate(path);
  const double accuracy = offline::training::scoreFeatures(*model.classifier, test).accuracy();
  std::printf("%s: held-out accuracy %.4f now, %.4f when made\n", GetParam().c_str(), accuracy,
              model.training.held_out_accuracy);
  EXPECT_GE(accuracy, model.training.held_out_accuracy - 0.002)
      << "the held-out accuracy fell below the one recorded when the model was made: "
      << regenerate(path);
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
