#include "ir_terrain/learning/terrain_model.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <sstream>

#include <opencv2/core/persistence.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/mlp_classifier.h"
#include "ir_terrain/learning/nearest_neighbor_classifier.h"
#include "model_file_text.h"

namespace ir_terrain::learning {

namespace {

void writeFeatures(cv::FileStorage& fs, const features::USurfParams& f) {
  fs << "features"
     << "{";
  fs << "hessian_threshold" << static_cast<double>(f.detector.hessian_threshold);
  fs << "octaves" << f.detector.octaves;
  fs << "layers_per_octave" << f.detector.layers_per_octave;
  fs << "initial_sampling_step" << f.detector.initial_sampling_step;
  fs << "grid_selection" << static_cast<int>(f.selection.enabled);
  fs << "cell_size_px" << f.selection.cell_size_px;
  fs << "max_features" << f.selection.max_features;
  fs << "subregions" << f.descriptor.subregions;
  fs << "descriptor_size" << 4 * f.descriptor.subregions * f.descriptor.subregions;
  fs << "}";
}

// Per-class counts; none (a model made without a training set) are written as zeros.
std::vector<int> countsOf(const std::vector<int>& counts, int class_count) {
  return counts.empty() ? std::vector<int>(class_count, 0) : counts;
}

void writeTraining(cv::FileStorage& fs, const TrainingSummary& t, int class_count) {
  fs << "training"
     << "{";
  fs << "dataset" << t.dataset << "split" << t.split << "frames" << t.frames;
  fs << "extracted" << countsOf(t.extracted, class_count);
  fs << "kept" << countsOf(t.kept, class_count);
  fs << "seconds" << t.seconds << "min_label_purity" << t.min_label_purity;
  fs << "editing_k" << t.editing_k << "editing_min_agreeing" << t.editing_min_agreeing;
  fs << "condensing_margin" << t.condensing_margin;
  fs << "held_out_split" << t.held_out_split << "held_out_accuracy" << t.held_out_accuracy;
  fs << "}";
}

cv::Mat rowOf(const Eigen::VectorXd& v) {
  cv::Mat m(1, static_cast<int>(v.size()), CV_64F);
  for (int i = 0; i < v.size(); ++i) m.at<double>(0, i) = v[i];
  return m;
}

// Reads fields with messages that name the file and the field.
class Reader {
 public:
  Reader(const std::string& path, const cv::FileNode& root) : path_(path), root_(root) {}

  [[noreturn]] void fail(const std::string& field, const std::string& problem) const {
    throw common::FileFormatError(path_ + ": field '" + field + "' " + problem);
  }
  cv::FileNode node(const std::string& field) const {
    cv::FileNode n = root_;
    size_t start = 0;
    while (true) {
      const size_t dot = field.find('.', start);
      // OpenCV throws when a node that is not a map is indexed by name.
      if (!n.isMap()) fail(field.substr(0, start ? start - 1 : 0), "is not a map");
      n = n[field.substr(start, dot - start)];
      if (n.empty() || n.isNone()) fail(field, "is missing");
      if (dot == std::string::npos) return n;
      start = dot + 1;
    }
  }
  double number(const std::string& field) const {
    const cv::FileNode n = node(field);
    if (!n.isInt() && !n.isReal()) fail(field, "is not a number");
    const double v = static_cast<double>(n);
    if (!std::isfinite(v)) fail(field, "is not finite");
    return v;
  }
  int integer(const std::string& field, int lo, int hi) const {
    const cv::FileNode n = node(field);
    if (!n.isInt()) fail(field, "is not a whole number");
    const int v = static_cast<int>(n);
    if (v < lo || v > hi) {
      fail(field, "= " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "]");
    }
    return v;
  }
  std::string text(const std::string& field) const {
    const cv::FileNode n = node(field);
    if (!n.isString()) fail(field, "is not a string");
    return static_cast<std::string>(n);
  }
  std::vector<int> integers(const std::string& field) const {
    const cv::FileNode n = node(field);
    if (!n.isSeq()) fail(field, "is not a list");
    std::vector<int> v;
    for (const auto& x : n) {
      if (!x.isInt()) fail(field, "holds a value that is not a whole number");
      v.push_back(static_cast<int>(x));
    }
    return v;
  }
  cv::Mat matrix(const std::string& field, int type) const {
    // OpenCV allocates rows x cols before it counts the data: the counts are checked first, so
    // that a corrupt size cannot make it allocate gigabytes (found by fuzzing: 16 GiB).
    const cv::FileNode n = node(field);
    if (!n.isMap() || !n["rows"].isInt() || !n["cols"].isInt() || !n["data"].isSeq()) {
      fail(field, "is not a matrix (rows, cols, dt and data)");
    }
    const std::int64_t rows = static_cast<int>(n["rows"]), cols = static_cast<int>(n["cols"]);
    const std::int64_t values = static_cast<std::int64_t>(n["data"].size());
    if (rows < 0 || cols < 0 || rows * cols != values) {
      fail(field, "has rows x cols = " + std::to_string(rows) + " x " + std::to_string(cols) +
                      " but " + std::to_string(values) + " values");
    }
    cv::Mat m;
    try {
      n >> m;
    } catch (const cv::Exception& e) {
      fail(field, "is not a matrix (" + e.msg + ")");
    }
    if (m.empty()) fail(field, "is not a matrix or is empty");
    if (m.type() != type) fail(field, "has the wrong element type");
    if (m.depth() == CV_32F || m.depth() == CV_64F) {
      if (!cv::checkRange(m)) fail(field, "holds a NaN or infinite value");
    }
    return m;
  }
  void within(const std::string& field, double value, double lo, double hi) const {
    if (!(value >= lo && value <= hi)) outside(field, value, lo, hi);
  }
  void within(const std::string& field, const cv::Mat& values, double lo, double hi) const {
    double min = 0, max = 0;
    cv::minMaxLoc(values, &min, &max);
    if (min < lo) outside(field, min, lo, hi);
    if (max > hi) outside(field, max, lo, hi);
  }
  Eigen::VectorXd vector(const std::string& field, int expected_size) const {
    const cv::Mat m = matrix(field, CV_64F);
    if (m.rows != 1 || m.cols != expected_size) {
      fail(field, "has " + std::to_string(m.total()) + " values, expected " +
                      std::to_string(expected_size));
    }
    Eigen::VectorXd v(expected_size);
    for (int i = 0; i < expected_size; ++i) v[i] = m.at<double>(0, i);
    return v;
  }

 private:
  [[noreturn]] void outside(const std::string& field, double value, double lo, double hi) const {
    std::ostringstream text;
    text << "holds " << value << ", outside the plausible range [" << lo << ", " << hi << "]";
    fail(field, text.str());
  }

  std::string path_;
  cv::FileNode root_;
};

features::USurfParams readFeatures(const Reader& r) {
  features::USurfParams f;
  f.detector.hessian_threshold = static_cast<float>(r.number("features.hessian_threshold"));
  f.detector.octaves = r.integer("features.octaves", 1, 16);
  f.detector.layers_per_octave = r.integer("features.layers_per_octave", 1, 16);
  f.detector.initial_sampling_step = r.integer("features.initial_sampling_step", 1, 16);
  f.selection.enabled = r.integer("features.grid_selection", 0, 1) == 1;
  f.selection.cell_size_px = r.integer("features.cell_size_px", 1, 1 << 16);
  f.selection.max_features = r.integer("features.max_features", 0, 1 << 24);
  f.descriptor.subregions = r.integer("features.subregions", 1, 16);
  const int size = r.integer("features.descriptor_size", 1, 4096);
  if (size != 4 * f.descriptor.subregions * f.descriptor.subregions) {
    r.fail("features.descriptor_size",
           "= " + std::to_string(size) +
               " disagrees with subregions = " + std::to_string(f.descriptor.subregions));
  }
  try {
    f.validate();
  } catch (const common::InvalidParameter& e) {
    r.fail("features", std::string("holds an invalid value: ") + e.what());
  }
  return f;
}

// Version 4: class_names, class_colors (r g b per class) and class_ground (1 or 0 per class);
// before it, the method's three.
common::ClassSet readClasses(const Reader& r, int version) {
  const cv::FileNode names = r.node("class_names");
  if (!names.isSeq()) r.fail("class_names", "is not a list");
  std::vector<std::string> class_names;
  for (const auto& n : names) {
    if (!n.isString()) r.fail("class_names", "holds a value that is not a name");
    class_names.push_back(static_cast<std::string>(n));
  }
  if (version < 4) {
    if (class_names != common::ClassSet::method().names()) {
      r.fail("class_names",
             "must be [grass, trees, road] in a version " + std::to_string(version) + " file");
    }
    return common::ClassSet::method();
  }
  const int n = static_cast<int>(class_names.size());
  const std::vector<int> colors = r.integers("class_colors");
  if (static_cast<int>(colors.size()) != 3 * n) {
    r.fail("class_colors", "has " + std::to_string(colors.size()) + " values for " +
                               std::to_string(n) + " classes (r, g, b for each)");
  }
  const std::vector<int> ground = r.integers("class_ground");
  if (static_cast<int>(ground.size()) != n)
    r.fail("class_ground", "must hold one 0 or 1 per class");
  std::vector<common::TerrainClassInfo> classes;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (colors[3 * i + k] < 0 || colors[3 * i + k] > 255)
        r.fail("class_colors", "holds " + std::to_string(colors[3 * i + k]) + ", not in [0, 255]");
    }
    if (ground[i] != 0 && ground[i] != 1) r.fail("class_ground", "holds a value other than 0 or 1");
    const cv::Vec3b bgr(static_cast<std::uint8_t>(colors[3 * i + 2]),
                        static_cast<std::uint8_t>(colors[3 * i + 1]),
                        static_cast<std::uint8_t>(colors[3 * i]));
    classes.push_back({class_names[i], bgr, ground[i] == 1});
  }
  try {
    return common::ClassSet(std::move(classes));
  } catch (const common::InvalidParameter& e) {
    r.fail("class_names", std::string("is not a class set: ") + e.what());
  }
}

void writeClasses(cv::FileStorage& fs, const common::ClassSet& classes) {
  std::vector<int> colors, ground;
  for (const common::TerrainClassInfo& c : classes.classes()) {
    colors.insert(colors.end(), {c.bgr[2], c.bgr[1], c.bgr[0]});
    ground.push_back(c.ground ? 1 : 0);
  }
  fs << "class_names" << classes.names();
  fs << "class_colors" << colors;
  fs << "class_ground" << ground;
}

TrainingSummary readTraining(const Reader& r, int version, int class_count) {
  TrainingSummary t;
  t.dataset = r.text("training.dataset");
  t.split = r.text("training.split");
  t.frames = r.integer("training.frames", 0, 1 << 30);
  for (const char* field : {"training.extracted", "training.kept"}) {
    const std::vector<int> v = r.integers(field);
    if (static_cast<int>(v.size()) != class_count) r.fail(field, "must hold one count per class");
    (std::string(field) == "training.extracted" ? t.extracted : t.kept) = v;
  }
  t.seconds = r.number("training.seconds");
  t.min_label_purity = r.number("training.min_label_purity");
  t.editing_k = r.integer("training.editing_k", 0, 1000);
  t.editing_min_agreeing = r.integer("training.editing_min_agreeing", 0, 1000);
  if (version >= 2) {
    t.condensing_margin = r.number("training.condensing_margin");
    if (t.condensing_margin != -1 && !(t.condensing_margin >= 0 && t.condensing_margin <= 10)) {
      r.fail("training.condensing_margin", "must be -1 (not condensed) or in [0, 10]");
    }
  }
  t.held_out_split = r.text("training.held_out_split");
  t.held_out_accuracy = r.number("training.held_out_accuracy");
  return t;
}

std::shared_ptr<TerrainClassifier> readNearestNeighbor(const Reader& r, int version,
                                                       int descriptor_size, int class_count) {
  NearestNeighborParams p;
  p.k = r.integer("nn.k", 1, 50);
  p.sigma_factor = r.number("nn.sigma_factor");
  p.index.trees = r.integer("nn.trees", 1, 16);
  p.index.checks = r.integer("nn.checks", 1, 100000);
  p.search = NeighborSearch::kFlann;  // version 1 knew no other
  if (version >= 2) {
    try {
      p.search = neighborSearchFromName(r.text("nn.search"));
    } catch (const common::InvalidParameter& e) {
      r.fail("nn.search", std::string("is invalid: ") + e.what());
    }
    p.pruned.bound_dims = r.integer("nn.bound_dims", 1, 16);
  }
  // Older files were searched exactly (the default params have a budget).
  p.pruned.row_budget = version >= 3 ? r.integer("nn.row_budget", 0, 1 << 30) : 0;
  // Plausible ranges, which also keep the strength's Gaussian finite (a width that underflows
  // gives NaN memberships).
  r.within("nn.sigma_factor", p.sigma_factor, 1e-3, 1e3);
  const double d0 = r.number("nn.typical_distance");
  r.within("nn.typical_distance", d0, 1e-12, 100.0);
  const cv::Mat descriptors = r.matrix("nn.descriptors", CV_32F);
  if (descriptors.cols != descriptor_size) {
    r.fail("nn.descriptors", "has " + std::to_string(descriptors.cols) +
                                 " columns but features.descriptor_size is " +
                                 std::to_string(descriptor_size));
  }
  if (descriptors.rows < 2) {
    r.fail("nn.descriptors", "holds " + std::to_string(descriptors.rows) +
                                 " descriptor(s): the classifier needs at least 2");
  }
  // U-SURF descriptors are unit vectors. Found by fuzzing: FLANN's search fails an assertion
  // on training descriptors near FLT_MAX, whose distances overflow.
  r.within("nn.descriptors", descriptors, -1.0001, 1.0001);
  const cv::Mat labels = r.matrix("nn.labels", CV_32S);
  if (labels.total() != static_cast<size_t>(descriptors.rows)) {
    r.fail("nn.labels", "has " + std::to_string(labels.total()) + " entries for " +
                            std::to_string(descriptors.rows) + " descriptors");
  }
  std::vector<int> label_vector(labels.begin<int>(), labels.end<int>());
  for (int l : label_vector) {
    if (l < 1 || l > class_count) {
      r.fail("nn.labels", "holds label " + std::to_string(l) + ", not a class (1-" +
                              std::to_string(class_count) + ")");
    }
  }
  std::shared_ptr<NearestNeighborClassifier> nn;
  try {
    nn = std::make_shared<NearestNeighborClassifier>(p);
    nn->restore(descriptors, label_vector, class_count, d0);
  } catch (const common::Error& e) {
    r.fail("nn", std::string("cannot be restored: ") + e.what());
  }
  return nn;
}

std::shared_ptr<TerrainClassifier> readMlp(const Reader& r, ClassifierKind kind,
                                           int descriptor_size, int class_count) {
  const std::vector<int> sizes = r.integers("mlp.layer_sizes");
  if (sizes.size() < 2) r.fail("mlp.layer_sizes", "needs at least an input and an output layer");
  for (int s : sizes) {
    if (s < 1 || s > 100000)
      r.fail("mlp.layer_sizes", "holds a layer of " + std::to_string(s) + " units");
  }
  if (sizes.front() != descriptor_size) {
    r.fail("mlp.layer_sizes", "starts with " + std::to_string(sizes.front()) +
                                  " inputs but features.descriptor_size is " +
                                  std::to_string(descriptor_size));
  }
  if (sizes.back() != class_count) {
    r.fail("mlp.layer_sizes", "ends with " + std::to_string(sizes.back()) +
                                  " outputs, expected one per class (" +
                                  std::to_string(class_count) + ")");
  }
  // Count the weights the shape needs (in 64 bits: a corrupt shape can need more than an int
  // holds) and compare with the file before building a network of that shape.
  std::int64_t needed = 0;
  std::string shape = std::to_string(sizes.front());
  for (size_t l = 0; l + 1 < sizes.size(); ++l) {
    needed += (static_cast<std::int64_t>(sizes[l]) + 1) * sizes[l + 1];
    shape += "-" + std::to_string(sizes[l + 1]);
  }
  const cv::Mat weights = r.matrix("mlp.weights", CV_64F);
  if (weights.rows != 1 || static_cast<std::int64_t>(weights.total()) != needed) {
    r.fail("mlp.weights", "has " + std::to_string(weights.total()) + " values, the " + shape +
                              " network needs " + std::to_string(needed));
  }
  // Plausible ranges (trained weights stay within +-100, the standardisation's scale is floored
  // at 1e-8), which also keep the float forward pass finite: weights beyond the float range
  // give NaN memberships.
  r.within("mlp.weights", weights, -1e6, 1e6);
  Mlp mlp(sizes);
  mlp.setWeights(r.vector("mlp.weights", mlp.numWeights()));
  const Eigen::VectorXd mean = r.vector("mlp.input_mean", sizes.front());
  const Eigen::VectorXd scale = r.vector("mlp.input_scale", sizes.front());
  r.within("mlp.input_mean", r.matrix("mlp.input_mean", CV_64F), -1e6, 1e6);
  r.within("mlp.input_scale", r.matrix("mlp.input_scale", CV_64F), 1e-9, 1e6);
  mlp.setStandardization(mean, scale);
  const int epochs = r.integer("mlp.epochs", 0, 1 << 30);
  const double best = r.number("mlp.best_validation_mse");
  return std::make_shared<MlpClassifier>(std::move(mlp), kind, epochs, best);
}

TerrainModel readModel(const std::string& path, const cv::FileNode& root) {
  const Reader r(path, root);
  if (!root.isMap() || root["format"].empty() || r.text("format") != "ir_terrain_model") {
    throw common::FileFormatError(path +
                                  ": not an ir_terrain model (field 'format' is not "
                                  "'ir_terrain_model')");
  }
  const int version = r.integer("version", 0, 1 << 30);
  if (version < kOldestModelFormatVersion || version > kModelFormatVersion) {
    r.fail("version", "= " + std::to_string(version) + ": this build reads versions " +
                          std::to_string(kOldestModelFormatVersion) + " to " +
                          std::to_string(kModelFormatVersion));
  }
  const std::string type = r.text("type");
  const std::optional<ClassifierKind> kind = common::findNamed(kClassifierKindNames, type);
  if (!kind)
    r.fail("type", "= '" + type + "': expected " + common::listOfNames(kClassifierKindNames));
  TerrainModel model;
  model.name = r.text("name");
  model.classes = readClasses(r, version);
  const int class_count = model.classes.size();
  model.features = readFeatures(r);
  model.training = readTraining(r, version, class_count);
  const int descriptor_size =
      4 * model.features.descriptor.subregions * model.features.descriptor.subregions;
  model.classifier = *kind == ClassifierKind::kNearestNeighbor
                         ? readNearestNeighbor(r, version, descriptor_size, class_count)
                         : readMlp(r, *kind, descriptor_size, class_count);
  return model;
}

}  // namespace

void requireClassifierOfItsClasses(const TerrainModel& model, const std::string& owner) {
  if (model.classifier->classCount() != model.classes.size()) {
    throw common::InvalidInput(
        owner + ": the classifier tells " + std::to_string(model.classifier->classCount()) +
        " classes apart but the model names " + std::to_string(model.classes.size()));
  }
}

void saveModel(const std::string& path, const TerrainModel& model) {
  if (!model.classifier) throw common::InvalidInput("saveModel: the model has no classifier");
  requireClassifierOfItsClasses(model, "saveModel");
  for (const std::vector<int>* counts : {&model.training.extracted, &model.training.kept}) {
    if (!counts->empty() && static_cast<int>(counts->size()) != model.classes.size()) {
      throw common::InvalidInput("saveModel: the training summary counts " +
                                 std::to_string(counts->size()) + " classes, the model names " +
                                 std::to_string(model.classes.size()));
    }
  }
  cv::FileStorage fs;
  // The NN model holds its whole training set: matrices in base64 take a third of the text's
  // size. MLP weights stay readable text.
  const bool large = dynamic_cast<const NearestNeighborClassifier*>(model.classifier.get());
  try {
    fs.open(path, (large ? cv::FileStorage::WRITE_BASE64 : cv::FileStorage::WRITE) |
                      cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    throw common::FileFormatError(path + ": cannot be written (" + e.msg + ")");
  }
  if (!fs.isOpened()) throw common::FileFormatError(path + ": cannot be written");
  fs << "format"
     << "ir_terrain_model";
  fs << "version" << kModelFormatVersion;
  fs << "type" << model.type();
  fs << "name" << (model.name.empty() ? model.type() : model.name);
  writeClasses(fs, model.classes);
  writeFeatures(fs, model.features);
  writeTraining(fs, model.training, model.classes.size());
  if (const auto* nn = dynamic_cast<const NearestNeighborClassifier*>(model.classifier.get())) {
    fs << "nn"
       << "{";
    fs << "k" << nn->params().k << "sigma_factor" << nn->params().sigma_factor;
    fs << "search" << neighborSearchName(nn->params().search);
    fs << "bound_dims" << nn->params().pruned.bound_dims << "row_budget"
       << nn->params().pruned.row_budget;
    fs << "trees" << nn->params().index.trees << "checks" << nn->params().index.checks;
    fs << "typical_distance" << nn->typicalDistance();
    fs << "descriptors" << nn->descriptors();
    fs << "labels" << cv::Mat(nn->labels(), true);
    fs << "}";
  } else if (const auto* mlp = dynamic_cast<const MlpClassifier*>(model.classifier.get())) {
    fs << "mlp"
       << "{";
    fs << "layer_sizes" << mlp->mlp().layerSizes();
    fs << "weights" << rowOf(mlp->mlp().weights());
    fs << "input_mean" << rowOf(mlp->mlp().inputMean());
    fs << "input_scale" << rowOf(mlp->mlp().inputScale());
    fs << "epochs" << mlp->epochs() << "best_validation_mse" << mlp->bestValidationMse();
    fs << "}";
  } else {
    throw common::InvalidInput("saveModel: classifier type '" + model.type() + "' cannot be saved");
  }
  fs.release();
}

TerrainModel loadModel(const std::string& path) {
  if (!std::filesystem::exists(path))
    throw common::FileFormatError(path + ": model file does not exist");
  if (std::filesystem::file_size(path) == 0)
    throw common::FileFormatError(path + ": model file is empty");
  const std::string text = readModelFileText(path);
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const std::exception& e) {  // cv::Exception, and std::length_error seen by fuzzing
    throw common::FileFormatError(
        path + ": cannot be parsed as a model file (truncated or not YAML): " + e.what());
  }
  if (!fs.isOpened()) throw common::FileFormatError(path + ": cannot be opened as a model file");
  try {
    return readModel(path, fs.root());
  } catch (const cv::Exception& e) {
    // Every field is checked before it is read; this names what OpenCV found that was not.
    throw common::FileFormatError(path + ": cannot be read as a model file (" + e.msg + ")");
  }
}

}  // namespace ir_terrain::learning
