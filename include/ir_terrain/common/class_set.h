// The terrain classes a model knows and a dataset is labelled with: for each label value
// v = 1..size(), a name, a display colour and whether the class lies on the ground (the tracker
// fits its ground plane, which gives the scale, to features of ground classes). Label images
// hold these values; 0 is unlabelled in ground truth and unknown in a prediction. The default
// is the method's three: grass (1), trees (2), road (3).
//
// Class names are what files, the command line and ROS messages use: lower-case letters,
// digits and '_', starting with a letter; "unknown" and "unlabelled" name value 0.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace ir_terrain::common {

struct TerrainClassInfo {
  std::string name;
  cv::Vec3b bgr;       ///< colour of label maps and overlays (OpenCV's channel order)
  bool ground = true;  ///< on the ground: grass, road, water; not trees, bushes, rocks, sky

  bool operator==(const TerrainClassInfo& other) const {
    return name == other.name && bgr == other.bgr && ground == other.ground;
  }
};

class ClassSet {
 public:
  static constexpr int kMinClasses = 2;
  /// Label values are bytes and memberships are a row per feature; 16 leaves room for any
  /// terrain taxonomy a rover team uses while keeping a class's colour recognisable.
  static constexpr int kMaxClasses = 16;

  /// The method's three classes.
  ClassSet();
  /// Class i gets label value i + 1. Throws InvalidParameter naming the class for a count out of
  /// [kMinClasses, kMaxClasses], a name that is not a valid class name, or a repeated name.
  explicit ClassSet(std::vector<TerrainClassInfo> classes);

  /// The method's three: grass, trees, road.
  static const ClassSet& method();

  int size() const { return static_cast<int>(classes_.size()); }
  /// Class of label value `label` (1..size()); throws InvalidInput naming the value otherwise.
  const TerrainClassInfo& at(int label) const;
  const std::string& name(int label) const { return at(label).name; }
  /// Colour of a label value; black for 0 (unknown) and for values without a class.
  cv::Vec3b color(int label) const;
  /// False for 0 and for values without a class.
  bool isGround(int label) const;
  /// Label value of a class name, or nothing.
  std::optional<int> find(const std::string& name) const;
  /// Label value of a class name; throws InvalidParameter naming the text and the classes.
  int labelOf(const std::string& name) const;
  std::vector<std::string> names() const;
  /// "grass, trees or road", for messages.
  std::string listOfNames() const;
  const std::vector<TerrainClassInfo>& classes() const { return classes_; }

  bool operator==(const ClassSet& other) const { return classes_ == other.classes_; }
  bool operator!=(const ClassSet& other) const { return !(*this == other); }

 private:
  std::vector<TerrainClassInfo> classes_;
};

/// Throws InvalidInput "<owner>: <count> classes (a class set has 2-16)" unless the count is one
/// a class set can have: for memberships and labels handed over without their class set.
void requireClassCount(const std::string& owner, int count);

/// A distinct colour for label value `label` (1..kMaxClasses) of a class set given without
/// colours: the method's three first, then colours that stay apart on a grey image.
cv::Vec3b paletteColor(int label);

/// True for the names ClassSet accepts: [a-z][a-z0-9_]*, at most 32 characters.
bool isValidClassName(const std::string& name);

}  // namespace ir_terrain::common
