// The one way parameter checks report a bad value: "<Owner>.<field> = <value>: <rule>".
#pragma once

#include <string>

namespace ir_terrain {

/// A number as a person typed it (up to 10 significant digits, no trailing zeros).
std::string formatValue(double value);

/// Throws InvalidParameter("<owner>.<field> = <value>: <rule>") unless `ok`.
void requireParameter(bool ok, const char* owner, const char* field, double value,
                      const char* rule);

}  // namespace ir_terrain
