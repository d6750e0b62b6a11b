// classes.yaml: a dataset's own terrain classes (the method's three when the file is absent),
// in block form (flow maps `{...}` are not read), one map per class keyed by the class name
// (label value 0 is unlabelled / unknown):
//
//   classes:
//     grass:
//       value: 1             the label value in labels/*.png; values are 1..N, each once
//       color: [90, 200, 60] r, g, b of label maps and overlays (optional: a palette colour)
//       ground: true         on the ground (optional, default true): set false for classes
//                            that stand above it (trees, bushes, rocks) or are not terrain
//
// Names follow class_set.h (lower-case letters, digits, '_'). The file is read with OpenCV's
// FileStorage after the line check of yaml_text_check.h.
#pragma once

#include <string>

#include "ir_terrain/common/class_set.h"

namespace ir_terrain::common {

/// Reads classes.yaml; throws FileFormatError naming the file and the class or field.
ClassSet readClassSetYaml(const std::string& path);

/// Writes the class set in the form above; throws FileFormatError if it cannot be written.
void writeClassSetYaml(const std::string& path, const ClassSet& classes);

}  // namespace ir_terrain::common
