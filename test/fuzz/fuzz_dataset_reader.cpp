// libFuzzer target: the dataset reader (Dataset) on a dataset folder made from the bytes. The
// promise of the reader: every file is either read into what the header documents (8- or
// 16-bit images, 8-bit labels 0-3 of the image's size, valid intrinsics, unit quaternions), or
// refused with FileFormatError naming it. Any other exception, a crash, a sanitizer report or a
// broken promise is a finding.
//
// Input: records, each a line "=== NAME" followed by the file's bytes up to the next such line.
// NAME is camera.yaml, poses.txt, train.txt, test.txt, images/NNNNNN.png or labels/NNNNNN.png
// (other names are skipped). Image records that are not an image file are raw images (see
// fuzz_image.h), written as PNG.
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <string_view>

#include <opencv2/imgcodecs.hpp>

#include "fuzz_image.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/terrain_class.h"
#include "ir_terrain/offline/dataset/dataset.h"

namespace fs = std::filesystem;

namespace {

constexpr int kMaxImageSide = 64;

// One folder per fuzzing process, emptied for every input and removed at exit.
struct ScratchDir {
  fs::path path;
  ScratchDir() {
    const char* dir = std::getenv("TMPDIR");
    path = fs::path(dir ? dir : "/tmp") / ("ir_terrain_fuzz_dataset_" + std::to_string(getpid()));
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

[[noreturn]] void brokenPromise(const std::string& what) {
  std::fprintf(stderr, "dataset reader: %s\n", what.c_str());
  std::abort();
}

void writeRecord(const fs::path& dir, const std::string& name, std::string_view bytes) {
  static const std::regex known(
      R"((camera\.yaml|classes\.yaml|poses\.txt|train\.txt|test\.txt|(images|labels)/[0-9]{6}\.png))");
  if (!std::regex_match(name, known)) return;
  const fs::path file = dir / name;
  const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
  if (file.extension() == ".png" && !ir_terrain::fuzz::looksLikeImageFile(data, bytes.size())) {
    const cv::Mat image = ir_terrain::fuzz::imageFromBytes(data, bytes.size(), kMaxImageSide);
    try {
      if (!image.empty()) cv::imwrite(file.string(), image);
    } catch (const cv::Exception&) {
      // PNG cannot hold this type (e.g. float): the frame has no file, as if it were missing.
    }
    return;
  }
  std::ofstream(file, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

void writeDataset(const fs::path& dir, std::string_view input) {
  static const std::string_view marker = "=== ";
  size_t start = input.rfind(marker, 0) == 0 ? 0 : input.find("\n" + std::string(marker));
  while (start != std::string_view::npos) {
    if (input[start] == '\n') ++start;
    const size_t name_end = input.find('\n', start);
    if (name_end == std::string_view::npos) return;
    const std::string name(input.substr(start + marker.size(), name_end - start - marker.size()));
    const size_t next = input.find("\n" + std::string(marker), name_end);
    const size_t end = next == std::string_view::npos ? input.size() : next;
    writeRecord(dir, name, input.substr(name_end + 1, end - name_end - 1));
    start = next;
  }
}

void readEverything(const std::string& dir) {
  const ir_terrain::offline::dataset::Dataset dataset =
      ir_terrain::offline::dataset::Dataset::open(dir);
  if (dataset.frames().empty()) brokenPromise("opened a dataset without frames");
  if (dataset.intrinsics()) dataset.intrinsics()->validate();
  for (const char* split : {"train", "test"}) {
    try {
      for (const auto& name : dataset.split(split)) {
        if (std::find(dataset.frames().begin(), dataset.frames().end(), name) ==
            dataset.frames().end()) {
          brokenPromise(std::string(split) + " lists '" + name + "', which has no image");
        }
      }
    } catch (const ir_terrain::common::FileFormatError&) {
    }
  }
  for (const auto& name : dataset.frames()) {
    if (const auto pose = dataset.pose(name)) {
      const auto& r = pose->world_T_camera.linear();
      if (!((r * r.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6)) {
        brokenPromise("pose of " + name + " is not a rotation");
      }
    }
    cv::Mat image;
    try {
      image = dataset.image(name);
    } catch (const ir_terrain::common::FileFormatError&) {
      continue;
    }
    if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_16UC1)) {
      brokenPromise("image " + name + " is " + cv::typeToString(image.type()));
    }
    try {
      const cv::Mat labels = dataset.labels(name);
      double max_label = 0;
      if (labels.type() == CV_8UC1 && labels.size() == image.size()) {
        cv::minMaxLoc(labels, nullptr, &max_label);
      }
      if (labels.type() != CV_8UC1 || labels.size() != image.size() ||
          max_label > dataset.classes().size()) {
        brokenPromise("labels of " + name + " do not match the image or hold unknown values");
      }
    } catch (const ir_terrain::common::FileFormatError&) {
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  static const ScratchDir scratch;
  std::error_code ec;
  fs::remove_all(scratch.path, ec);
  fs::create_directories(scratch.path / "images");
  fs::create_directories(scratch.path / "labels");
  writeDataset(scratch.path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    readEverything(scratch.path.string());
  } catch (const ir_terrain::common::FileFormatError&) {
    // Refused with a message naming the file: the expected outcome for most inputs.
  }
  return 0;
}
