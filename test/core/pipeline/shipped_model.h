// The model the pipeline tests run: the shipped config/models/mlp-lm.yml, which
// scripts/train_models makes. The checks a stale model could fail (it no longer loads, it
// labels less of a frame) add kStaleModel to their message.
#pragma once

#include <memory>
#include <string>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/terrain_model.h"

namespace ir_terrain::pipeline::test {

inline constexpr const char* kStaleModel =
    "(with the shipped config/models/mlp-lm.yml: if the change was meant to move the results, "
    "make the shipped models again with scripts/train_models and commit them)";

/// config/models/mlp-lm.yml, loaded once; a file that no longer loads throws common::Error
/// with its problem and kStaleModel.
inline std::shared_ptr<const learning::TerrainModel> shippedModel() {
  static const auto model = [] {
    const std::string path = std::string(IR_TERRAIN_SOURCE_DIR) + "/config/models/mlp-lm.yml";
    try {
      return std::make_shared<const learning::TerrainModel>(learning::loadModel(path));
    } catch (const common::Error& e) {
      throw common::Error(std::string(e.what()) + " " + kStaleModel);
    }
  }();
  return model;
}

}  // namespace ir_terrain::pipeline::test
