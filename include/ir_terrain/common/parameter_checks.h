// The one way parameter checks report a bad value: "<Owner>.<field> = <value>: <rule>".
#pragma once

#include <string>

namespace ir_terrain::common {

/// A number as a person typed it (up to 10 significant digits, no trailing zeros).
std::string formatValue(double value);

/// Throws InvalidParameter("<owner>.<field> = <value>: <rule>") unless `ok`.
void requireParameter(bool ok, const char* owner, const char* field, double value,
                      const char* rule);

/// Throws InvalidParameter("<owner>.<field> = <value>: must be > 0 and finite") unless it is.
void requirePositive(const char* owner, const char* field, double value);

/// Throws InvalidParameter("<owner>.<field> = <value>: must be in [<lo>, <hi>]") unless
/// lo <= value <= hi (NaN is refused). Integers pass exactly (doubles hold them to 2^53).
void requireRange(const char* owner, const char* field, double value, double lo, double hi);

/// Throws InvalidParameter("<name> = <value>: <rule>"), for the checks the two above do not
/// cover: a value that is text, a rule composed at run time, or a name other than
/// "<Owner>.<field>" (e.g. an element "Mlp.layer_sizes[2]"). Call it once the check failed.
[[noreturn]] void failParameter(const std::string& name, const std::string& value,
                                const std::string& rule);

}  // namespace ir_terrain::common
