// The one way an enumeration has names at the edges (command line, model files, ROS parameters
// and messages): a table of enumerator and name, read both ways. Inside the core the enums are
// compared, never the names.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>

namespace ir_terrain::common {

template <typename Enum>
struct NamedValue {
  Enum value;
  const char* name;
};

template <typename Enum, std::size_t N>
using NameTable = std::array<NamedValue<Enum>, N>;

/// The name of `value`; "unknown" for a value the table lacks (a cast out of range).
template <typename Enum, std::size_t N>
const char* nameOf(const NameTable<Enum, N>& table, Enum value) {
  for (const NamedValue<Enum>& entry : table) {
    if (entry.value == value) return entry.name;
  }
  return "unknown";
}

/// The value named `text` exactly, or nothing.
template <typename Enum, std::size_t N>
std::optional<Enum> findNamed(const NameTable<Enum, N>& table, const std::string& text) {
  for (const NamedValue<Enum>& entry : table) {
    if (text == entry.name) return entry.value;
  }
  return std::nullopt;
}

/// The accepted names for a message, e.g. "a, b or c": each between `quote`s, the last one after
/// `last_separator`.
template <typename Enum, std::size_t N>
std::string listOfNames(const NameTable<Enum, N>& table, const char* quote = "",
                        const char* last_separator = " or ") {
  std::string list;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) list += i + 1 == N ? last_separator : ", ";
    list += std::string(quote) + table[i].name + quote;
  }
  return list;
}

}  // namespace ir_terrain::common
