// Typed exceptions of the core library. Every message names the file, field or parameter and the
// offending value, so that a user can act on it without reading the code.
#pragma once

#include <stdexcept>
#include <string>

namespace ir_terrain::common {

/// Base of every error the core library throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A parameter is outside its documented range, e.g. "hessian_threshold = -1: must be >= 0".
class InvalidParameter : public Error {
 public:
  using Error::Error;
};

/// A file is missing, unreadable, truncated, of another version or inconsistent.
class FileFormatError : public Error {
 public:
  using Error::Error;
};

/// An image or frame cannot be processed (empty, wrong type, wrong size).
class InvalidInput : public Error {
 public:
  using Error::Error;
};

}  // namespace ir_terrain::common
