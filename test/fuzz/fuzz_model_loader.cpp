// libFuzzer target: any bytes as a terrain model file (every classifier kind; the seeds are
// YAML models, and text that is not YAML must be refused too). The promise of loadModel(): a
// file either loads into a model that classifies descriptors of its size into memberships in
// [0, 1], or is refused with FileFormatError. Any other exception, a crash, a hang, a sanitizer
// report or a loaded model that breaks the promise is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include <opencv2/core.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/terrain_class.h"
#include "ir_terrain/learning/terrain_model.h"

namespace {

// One file per fuzzing process, rewritten for every input (loadModel reads a path) and removed
// at exit.
struct ScratchFile {
  std::string path;
  ScratchFile() {
    const char* dir = std::getenv("TMPDIR");
    path = std::string(dir ? dir : "/tmp") + "/ir_terrain_fuzz_model_" + std::to_string(getpid()) +
           ".yml";
  }
  ~ScratchFile() { std::remove(path.c_str()); }
};

const std::string& modelPath() {
  static const ScratchFile file;
  return file.path;
}

void checkClassifies(const ir_terrain::learning::TerrainModel& model) {
  const int size = model.classifier->descriptorSize();
  if (size != 4 * model.features.descriptor.subregions * model.features.descriptor.subregions) {
    std::fprintf(stderr, "loaded model takes %d-value descriptors, its features make others\n",
                 size);
    std::abort();
  }
  cv::Mat descriptors(3, size, CV_32F), memberships;
  cv::randu(descriptors, -1.0, 1.0);
  model.classifier->classify(descriptors, memberships);
  if (memberships.rows != 3 || memberships.cols != model.classes.size() ||
      memberships.type() != CV_32F || !cv::checkRange(memberships, true, nullptr, 0.0, 1.0001)) {
    std::fprintf(stderr, "loaded model gives memberships outside [0, 1]\n");
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  {
    std::ofstream out(modelPath(), std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    checkClassifies(ir_terrain::learning::loadModel(modelPath()));
  } catch (const ir_terrain::common::FileFormatError&) {
    // Refused with a message: the expected outcome for almost every input.
  }
  return 0;
}
