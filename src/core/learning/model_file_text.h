// The text of a model file, read (decompressed when it is gzip) and checked before OpenCV's
// FileStorage parses it: refused with FileFormatError naming the file (and the line) when the
// gzip stream is truncated or corrupt, the text is empty, larger than kMaxModelTextBytes, not
// YAML (XML, JSON, binary), or outside the YAML subset of yaml_text_check.h, on some of which
// OpenCV 4.6's parser hangs or throws.
#pragma once

#include <cstddef>
#include <string>

namespace ir_terrain::learning {

/// Far above the largest model the project makes (an NN model of 60,000 training features is
/// about 20 MB of text).
constexpr size_t kMaxModelTextBytes = size_t(1) << 30;

/// The whole text of a plain or gzip-compressed model file; throws FileFormatError.
std::string readModelFileText(const std::string& path);

}  // namespace ir_terrain::learning
