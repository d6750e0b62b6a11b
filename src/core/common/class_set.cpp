#include "ir_terrain/common/class_set.h"

#include <algorithm>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {

namespace {

std::vector<TerrainClassInfo> methodClasses() {
  return {{"grass", paletteColor(1), true},
          {"trees", paletteColor(2), false},
          {"road", paletteColor(3), true}};
}

}  // namespace

cv::Vec3b paletteColor(int label) {
  // BGR. The method's three are colour-blind friendly and distinct on a grey IR image (green,
  // dark teal, orange); then saturated or dark colours that stay apart from them and from grey.
  static const cv::Vec3b palette[] = {
      {60, 200, 90},   {120, 90, 0},   {0, 140, 255},   {230, 110, 30},
      {200, 60, 220},  {40, 230, 240}, {30, 70, 140},   {250, 200, 120},
      {40, 40, 220},   {30, 140, 130}, {200, 80, 150},  {160, 130, 110},
      {180, 150, 255}, {40, 100, 20},  {170, 215, 235}, {110, 20, 20}};
  constexpr int n = sizeof(palette) / sizeof(palette[0]);
  static_assert(n >= ClassSet::kMaxClasses, "a colour for every class");
  return label >= 1 && label <= n ? palette[label - 1] : cv::Vec3b(0, 0, 0);
}

bool isValidClassName(const std::string& name) {
  if (name.empty() || name.size() > 32 || name[0] < 'a' || name[0] > 'z') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

ClassSet::ClassSet() : classes_(methodClasses()) {}

ClassSet::ClassSet(std::vector<TerrainClassInfo> classes) : classes_(std::move(classes)) {
  const int n = size();
  if (n < kMinClasses || n > kMaxClasses) {
    throw InvalidParameter("a class set has " + std::to_string(n) + " classes: it must have " +
                           std::to_string(kMinClasses) + " to " + std::to_string(kMaxClasses));
  }
  for (int i = 0; i < n; ++i) {
    const std::string& name = classes_[i].name;
    if (!isValidClassName(name)) {
      throw InvalidParameter("class " + std::to_string(i + 1) + " is named '" + name +
                             "': a class name is lower-case letters, digits and '_', starting "
                             "with a letter, at most 32 characters");
    }
    if (name == "unknown" || name == "unlabelled") {
      throw InvalidParameter("class " + std::to_string(i + 1) + " is named '" + name +
                             "': that name is label value 0's (no class)");
    }
    for (int j = 0; j < i; ++j) {
      if (classes_[j].name == name) {
        throw InvalidParameter("class name '" + name + "' is given to label values " +
                               std::to_string(j + 1) + " and " + std::to_string(i + 1));
      }
    }
  }
}

void requireClassCount(const std::string& owner, int count) {
  if (count < ClassSet::kMinClasses || count > ClassSet::kMaxClasses) {
    throw InvalidInput(owner + ": " + std::to_string(count) + " classes (a class set has " +
                       std::to_string(ClassSet::kMinClasses) + "-" +
                       std::to_string(ClassSet::kMaxClasses) + ")");
  }
}

const ClassSet& ClassSet::method() {
  static const ClassSet set;
  return set;
}

const TerrainClassInfo& ClassSet::at(int label) const {
  if (label < 1 || label > size()) {
    throw InvalidInput("label value " + std::to_string(label) + " is not a class of " +
                       listOfNames() + " (1-" + std::to_string(size()) + ")");
  }
  return classes_[label - 1];
}

cv::Vec3b ClassSet::color(int label) const {
  return label >= 1 && label <= size() ? classes_[label - 1].bgr : cv::Vec3b(0, 0, 0);
}

bool ClassSet::isGround(int label) const {
  return label >= 1 && label <= size() && classes_[label - 1].ground;
}

std::optional<int> ClassSet::find(const std::string& name) const {
  for (int i = 0; i < size(); ++i) {
    if (classes_[i].name == name) return i + 1;
  }
  return std::nullopt;
}

int ClassSet::labelOf(const std::string& name) const {
  if (const auto label = find(name)) return *label;
  throw InvalidParameter("unknown terrain class '" + name + "': expected " + listOfNames());
}

std::vector<std::string> ClassSet::names() const {
  std::vector<std::string> out;
  for (const TerrainClassInfo& c : classes_) out.push_back(c.name);
  return out;
}

std::string ClassSet::listOfNames() const {
  std::string list;
  for (int i = 0; i < size(); ++i) {
    if (i > 0) list += i + 1 == size() ? " or " : ", ";
    list += classes_[i].name;
  }
  return list;
}

}  // namespace ir_terrain::common
