// A line-by-line check of the YAML that the project reads with OpenCV's FileStorage (model
// files, camera_info files, classes.yaml), before FileStorage parses it.
//
// OpenCV 4.6's YAML parser does not survive every malformed text: fuzzing found inputs on
// which it loops forever ("---" followed by text on its line; a base64 block whose header names
// no element type) and inputs on which it throws std::length_error. The check accepts the
// subset that OpenCV and ROS write, and refuses anything else with FileFormatError naming the
// file and the line:
//   "%YAML:1.0" and "---" as the first two lines (readCameraYaml adds them to ROS files);
//   then lines of spaces followed by "key:", "key: value" or "- value", where key is a name
//   (letters, digits, '_') and value a plain scalar, a quoted string, "!!opencv-matrix",
//   "!!binary |" (followed by deeper-indented base64 lines starting with a header that names
//   an element type) or a flow list "[ ... ]" of numbers and names, which may span lines;
//   blank lines and "#" comments; no NUL bytes, tabs or control characters.
#pragma once

#include <string>

#include <opencv2/core/persistence.hpp>

namespace ir_terrain::common {

/// Throws FileFormatError naming `path` and the line when `text` is not of the subset above.
void checkYamlText(const std::string& path, const std::string& text);

/// Opens a YAML file for reading after checkYamlText. ROS and people write these files without
/// the "%YAML:1.0" directive that OpenCV's reader wants first, so the text is handed to
/// FileStorage from memory with it added (line numbers in messages count the two lines added).
/// Throws FileFormatError "<path>: cannot be opened" or "<path>: not a valid <what> (...)".
cv::FileStorage openCheckedYaml(const std::string& path, const std::string& what);

}  // namespace ir_terrain::common
