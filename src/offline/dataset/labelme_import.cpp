#include "ir_terrain/offline/dataset/labelme_import.h"

#include <algorithm>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/dataset/labelme_file.h"

namespace ir_terrain::offline::dataset {
namespace {

namespace fs = std::filesystem;

// The frame a file annotates: its imagePath's, else its own name's.
std::string frameOf(const fs::path& json, const LabelMeFile& file, const Dataset& dataset) {
  const auto& frames = dataset.frames();
  for (const std::string& name :
       {fs::path(file.image_path).stem().string(), json.stem().string()}) {
    if (std::binary_search(frames.begin(), frames.end(), name)) return name;
  }
  throw common::InvalidInput(json.string() + ": annotates '" + file.image_path +
                             "', which is not a frame of " + dataset.dir() +
                             " (frames are images/NNNNNN.png; the file may be named after it)");
}

}  // namespace

std::map<std::string, int> defaultLabelValues(const common::ClassSet& classes) {
  std::map<std::string, int> values = {{"unlabelled", 0}, {"unknown", 0}, {"_background_", 0}};
  for (int label = 1; label <= classes.size(); ++label) values[classes.name(label)] = label;
  return values;
}

std::map<int, std::string> defaultLabelNames(const common::ClassSet& classes) {
  std::map<int, std::string> names = {{0, "unknown"}};
  for (int label = 1; label <= classes.size(); ++label) names[label] = classes.name(label);
  return names;
}

void addLabelMappings(const std::vector<std::string>& mappings, const common::ClassSet& class_set,
                      std::map<std::string, int>& value_of_label) {
  const std::map<std::string, int> classes = defaultLabelValues(class_set);
  for (const std::string& m : mappings) {
    const size_t eq = m.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == m.size()) {
      common::failParameter("--map", m, "expected NAME=CLASS");
    }
    const std::string name = m.substr(0, eq), target = m.substr(eq + 1);
    int value = -1;
    if (const auto it = classes.find(target); it != classes.end()) {
      value = it->second;
    } else if (!target.empty() && target.size() <= 2 &&
               std::all_of(target.begin(), target.end(),
                           [](char c) { return c >= '0' && c <= '9'; }) &&
               std::stoi(target) <= class_set.size()) {
      value = std::stoi(target);
    } else {
      common::failParameter("--map", m,
                            "the class must be " + class_set.listOfNames() +
                                ", unlabelled or a value 0-" + std::to_string(class_set.size()));
    }
    value_of_label[name] = value;
  }
}

LabelMeImport importLabelMe(const std::string& labelme_dir, const std::string& dataset_dir,
                            const std::map<std::string, int>& value_of_label,
                            const std::function<void(int, int)>& progress) {
  const Dataset dataset = Dataset::open(dataset_dir);
  std::error_code ec;
  if (!fs::is_directory(labelme_dir, ec)) {
    throw common::FileFormatError(labelme_dir + ": not a folder of LabelMe JSON files");
  }
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(labelme_dir)) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw common::FileFormatError(labelme_dir + ": no .json files");

  // Every file read, matched to its frame and rasterised (which checks its labels) before any
  // label image is written: a bad file leaves the dataset as it was.
  struct Planned {
    fs::path json;
    LabelMeFile file;
    std::string frame;
  };
  std::vector<Planned> planned;
  std::map<std::string, fs::path> annotated;
  for (const fs::path& json : files) {
    Planned p{json, readLabelMeFile(json.string()), {}};
    p.frame = frameOf(json, p.file, dataset);
    if (const auto [it, fresh] = annotated.emplace(p.frame, json); !fresh) {
      throw common::InvalidInput(json.string() + " and " + it->second.string() +
                                 " both annotate frame " + p.frame);
    }
    const cv::Mat image = dataset.image(p.frame);
    if (image.cols != p.file.image_width || image.rows != p.file.image_height) {
      throw common::InvalidInput(
          json.string() + ": drawn on a " + std::to_string(p.file.image_width) + "x" +
          std::to_string(p.file.image_height) + " image, but frame " + p.frame + " is " +
          std::to_string(image.cols) + "x" + std::to_string(image.rows));
    }
    rasteriseLabelMe(p.file, value_of_label, json.string());  // refuses unknown labels
    planned.push_back(std::move(p));
    if (progress) progress(static_cast<int>(planned.size()), 2 * static_cast<int>(files.size()));
  }

  LabelMeImport result;
  const fs::path labels = fs::path(dataset_dir) / "labels";
  fs::create_directories(labels, ec);
  for (const Planned& p : planned) {
    const RasterisedLabels r = rasteriseLabelMe(p.file, value_of_label, p.json.string());
    const fs::path out = labels / (p.frame + ".png");
    if (!cv::imwrite(out.string(), r.labels)) {
      throw common::FileFormatError(out.string() + ": cannot be written");
    }
    ++result.files;
    result.shapes += static_cast<int>(p.file.shapes.size()) - r.ignored;
    result.ignored += r.ignored;
    result.frames.push_back(p.frame);
    if (progress)
      progress(static_cast<int>(files.size()) + result.files, 2 * static_cast<int>(files.size()));
  }
  return result;
}

}  // namespace ir_terrain::offline::dataset
