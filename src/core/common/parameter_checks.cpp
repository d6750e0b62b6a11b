#include "ir_terrain/common/parameter_checks.h"

#include <sstream>

#include "ir_terrain/common/errors.h"

namespace ir_terrain {

std::string formatValue(double value) {
  std::ostringstream s;
  s.precision(10);
  s << value;
  return s.str();
}

void requireParameter(bool ok, const char* owner, const char* field, double value,
                      const char* rule) {
  if (ok) return;
  throw InvalidParameter(std::string(owner) + "." + field + " = " + formatValue(value) + ": " +
                         rule);
}

}  // namespace ir_terrain
