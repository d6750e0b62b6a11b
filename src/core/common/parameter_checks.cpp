#include "ir_terrain/common/parameter_checks.h"

#include <cmath>
#include <sstream>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {

std::string formatValue(double value) {
  std::ostringstream s;
  s.precision(10);
  s << value;
  return s.str();
}

void failParameter(const std::string& name, const std::string& value, const std::string& rule) {
  throw InvalidParameter(name + " = " + value + ": " + rule);
}

void requireParameter(bool ok, const char* owner, const char* field, double value,
                      const char* rule) {
  if (ok) return;
  failParameter(std::string(owner) + "." + field, formatValue(value), rule);
}

void requirePositive(const char* owner, const char* field, double value) {
  requireParameter(value > 0.0 && std::isfinite(value), owner, field, value,
                   "must be > 0 and finite");
}

void requireRange(const char* owner, const char* field, double value, double lo, double hi) {
  if (value >= lo && value <= hi) return;
  failParameter(std::string(owner) + "." + field, formatValue(value),
                "must be in [" + formatValue(lo) + ", " + formatValue(hi) + "]");
}

}  // namespace ir_terrain::common
