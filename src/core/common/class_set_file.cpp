#include "ir_terrain/common/class_set_file.h"

#include <fstream>
#include <map>

#include <opencv2/core/persistence.hpp>

#include "ir_terrain/common/errors.h"
#include "yaml_text_check.h"

namespace ir_terrain::common {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw FileFormatError(path + ": " + problem);
}

bool readFlag(const std::string& path, const std::string& name, const cv::FileNode& node) {
  if (node.isInt()) {
    const int v = static_cast<int>(node);
    if (v == 0 || v == 1) return v == 1;
  } else if (node.isString()) {
    const std::string v = static_cast<std::string>(node);
    if (v == "true" || v == "True") return true;
    if (v == "false" || v == "False") return false;
  }
  fail(path, "class '" + name + "': 'ground' must be true or false");
}

}  // namespace

ClassSet readClassSetYaml(const std::string& path) {
  const cv::FileStorage fs = openCheckedYaml(path, "classes YAML");
  try {
    const cv::FileNode classes = fs["classes"];
    if (classes.empty() || !classes.isMap()) {
      fail(path, "needs a map 'classes' of class name -> {value, color, ground}");
    }
    std::map<int, TerrainClassInfo> by_value;
    for (const cv::FileNode& c : classes) {
      const std::string name = c.name();
      if (!isValidClassName(name)) {
        fail(path, "class name '" + name +
                       "': lower-case letters, digits and '_', starting with a letter");
      }
      if (!c.isMap() || !c["value"].isInt()) {
        fail(path, "class '" + name + "' needs a whole-number 'value' (its label value)");
      }
      const int value = static_cast<int>(c["value"]);
      if (value < 1 || value > ClassSet::kMaxClasses) {
        fail(path, "class '" + name + "' has value " + std::to_string(value) +
                       ": label values are 1.." + std::to_string(ClassSet::kMaxClasses) +
                       " (0 is unlabelled)");
      }
      if (by_value.count(value)) {
        fail(path, "classes '" + by_value[value].name + "' and '" + name + "' share value " +
                       std::to_string(value));
      }
      TerrainClassInfo info{name, paletteColor(value), true};
      const cv::FileNode color = c["color"];
      if (!color.empty()) {
        if (!color.isSeq() || color.size() != 3) {
          fail(path, "class '" + name + "': 'color' must be [r, g, b]");
        }
        int rgb[3];
        for (int k = 0; k < 3; ++k) {
          if (!color[k].isInt() || static_cast<int>(color[k]) < 0 ||
              static_cast<int>(color[k]) > 255) {
            fail(path, "class '" + name + "': 'color' must be [r, g, b] of 0-255");
          }
          rgb[k] = static_cast<int>(color[k]);
        }
        info.bgr = cv::Vec3b(static_cast<std::uint8_t>(rgb[2]), static_cast<std::uint8_t>(rgb[1]),
                             static_cast<std::uint8_t>(rgb[0]));
      }
      const cv::FileNode ground = c["ground"];
      if (!ground.empty()) info.ground = readFlag(path, name, ground);
      by_value[value] = info;
    }
    std::vector<TerrainClassInfo> list;
    for (const auto& [value, info] : by_value) {
      if (value != static_cast<int>(list.size()) + 1) {
        fail(path, "class '" + info.name + "' has value " + std::to_string(value) +
                       " but no class has value " + std::to_string(list.size() + 1) +
                       ": values must be 1..N, each once");
      }
      list.push_back(info);
    }
    try {
      return ClassSet(std::move(list));
    } catch (const InvalidParameter& e) {
      fail(path, e.what());
    }
  } catch (const cv::Exception& e) {
    fail(path, "not a valid classes YAML (" + e.msg + ")");
  }
}

void writeClassSetYaml(const std::string& path, const ClassSet& classes) {
  std::ofstream out(path);
  if (!out) fail(path, "cannot be written");
  out << "# The dataset's terrain classes: label value, display colour (r, g, b), and whether the\n"
         "# class lies on the ground (the tracker's height scale). 0 is unlabelled.\n"
         "classes:\n";
  for (int label = 1; label <= classes.size(); ++label) {
    const TerrainClassInfo& c = classes.at(label);
    out << "  " << c.name << ":\n    value: " << label << "\n    color: [" << int(c.bgr[2]) << ", "
        << int(c.bgr[1]) << ", " << int(c.bgr[0])
        << "]\n    ground: " << (c.ground ? "true" : "false") << "\n";
  }
  if (!out) fail(path, "write failed");
}

}  // namespace ir_terrain::common
