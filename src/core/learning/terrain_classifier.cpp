#include "ir_terrain/learning/terrain_classifier.h"

#include "ir_terrain/common/errors.h"

namespace ir_terrain::learning {

const char* toString(ClassifierKind kind) {
  return common::nameOf(kClassifierKindNames, kind);
}

ClassifierKind classifierKindFromString(const std::string& text) {
  if (const auto kind = common::findNamed(kClassifierKindNames, text)) return *kind;
  throw common::InvalidParameter("classifier '" + text + "': expected " +
                                 common::listOfNames(kClassifierKindNames));
}

}  // namespace ir_terrain::learning
