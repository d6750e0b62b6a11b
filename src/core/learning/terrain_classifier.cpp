#include "ir_terrain/learning/terrain_classifier.h"

#include "ir_terrain/common/errors.h"

namespace ir_terrain::learning {

const char* toString(ClassifierKind kind) {
  return nameOf(kClassifierKindNames, kind);
}

ClassifierKind classifierKindFromString(const std::string& text) {
  if (const auto kind = findNamed(kClassifierKindNames, text)) return *kind;
  throw InvalidParameter("classifier '" + text + "': expected " +
                         listOfNames(kClassifierKindNames));
}

}  // namespace ir_terrain::learning
