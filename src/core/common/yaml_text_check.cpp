#include "yaml_text_check.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {

namespace {

int base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

bool isNameChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

// OpenCV's base64 data starts with 24 characters (18 bytes) naming the element type, e.g. "1f"
// or "2i1d", padded with spaces: one or more [count]type items, type one of ucwsifdr.
bool headerNamesAType(const std::string& base64) {
  if (base64.size() < 24) return false;
  std::string header;
  for (size_t i = 0; i < 24; i += 4) {
    int v = 0;
    for (size_t j = 0; j < 4; ++j) {
      const int d = base64Value(base64[i + j]);
      if (d < 0) return false;
      v = v << 6 | d;
    }
    header += {static_cast<char>(v >> 16 & 255), static_cast<char>(v >> 8 & 255),
               static_cast<char>(v & 255)};
  }
  const size_t end = header.find_last_not_of(' ');
  if (end == std::string::npos) return false;
  for (size_t i = 0; i <= end; ++i) {
    const char c = header[i];
    if (c >= '0' && c <= '9') continue;
    if (c == '\0' || std::strchr("ucwsifdr", c) == nullptr) return false;
  }
  return header[end] < '0' || header[end] > '9';
}

class Checker {
 public:
  Checker(const std::string& path) : path_(path) {}

  void line(size_t number, const std::string& raw) {
    number_ = number;
    std::string text = raw;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    for (char c : text) {
      if (c == '\0') fail("holds a NUL byte (not a text file)");
      if (c == '\t') fail("holds a tab (indent with spaces)");
      if (static_cast<unsigned char>(c) < 0x20) fail("holds a control character");
    }
    while (!text.empty() && text.back() == ' ') text.pop_back();
    if (number == 1) {
      if (text != "%YAML:1.0") fail("the first line must be %YAML:1.0");
      return;
    }
    if (number == 2) {
      if (text != "---") fail("the second line must be ---");
      return;
    }
    const size_t indent = text.find_first_not_of(' ');
    if (indent == std::string::npos) return;  // blank
    const std::string rest = text.substr(indent);
    if (in_base64_) {
      if (indent > base64_indent_) {
        for (char c : rest) {
          if (c == ' ') continue;
          if (base64Value(c) < 0 && c != '=')
            fail("base64 data holds a character that is not base64");
          base64_ += c;
        }
        return;
      }
      endBase64();
    }
    if (flow_depth_ > 0) {
      flowItems(rest);
      return;
    }
    if (rest[0] == '#') return;
    if (rest.rfind("- ", 0) == 0) {
      value(rest.substr(2), indent);
      return;
    }
    size_t key_end = 0;
    while (key_end < rest.size() && isNameChar(rest[key_end])) ++key_end;
    if (key_end == 0 || key_end == rest.size() || rest[key_end] != ':') {
      fail("expected 'key: value' or '- value'");
    }
    if (key_end + 1 == rest.size()) return;  // "key:" opens a block
    if (rest[key_end + 1] != ' ') fail("expected a space after 'key:'");
    value(rest.substr(key_end + 2), indent);
  }

  void end() {
    endBase64();
    if (flow_depth_ > 0) fail("a list '[' is not closed");
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const {
    throw FileFormatError(path_ + ":" + std::to_string(number_) + ": " + problem);
  }

  void value(const std::string& v, size_t indent) {
    if (v == "!!opencv-matrix") return;
    if (v == "!!binary |") {
      in_base64_ = true;
      base64_indent_ = indent;
      base64_line_ = number_;
      base64_.clear();
      return;
    }
    if (v[0] == '[') {
      flowItems(v);
      return;
    }
    if (v[0] == '"') {
      for (size_t i = 1; i < v.size(); ++i) {
        if (v[i] == '\\') {
          ++i;
        } else if (v[i] == '"') {
          if (i + 1 != v.size()) fail("text after a quoted string");
          return;
        }
      }
      fail("a quoted string is not closed");
    }
    // A plain scalar: a number, a name, a path. Characters YAML gives a meaning to at the start
    // of a value, and ": " or " #" inside one, are what OpenCV would quote.
    if (std::strchr("[]{}!&*|>'%@`#,?:", v[0]) != nullptr)
      fail("unexpected '" + v.substr(0, 1) + "'");
    if (v[0] == '-' && v.size() > 1 && v[1] == ' ') fail("unexpected '- '");
    if (v.find(": ") != std::string::npos || v.find(" #") != std::string::npos) {
      fail("a plain value holds ': ' or ' #' (quote it)");
    }
  }

  // Numbers and names separated by commas, in brackets.
  void flowItems(const std::string& items) {
    for (char c : items) {
      if (c == '[') {
        ++flow_depth_;
      } else if (c == ']') {
        if (--flow_depth_ < 0) fail("']' without '['");
      } else if (!(isNameChar(c) || c == '.' || c == '+' || c == '-' || c == ',' || c == ' ')) {
        fail("a list holds '" + std::string(1, c) + "' (numbers and names only)");
      } else if (flow_depth_ == 0) {
        fail("text after a list");
      }
    }
  }

  void endBase64() {
    if (in_base64_ && !headerNamesAType(base64_)) {
      number_ = base64_line_;
      fail("base64 data does not start with a header naming its element type");
    }
    in_base64_ = false;
  }

  std::string path_;
  size_t number_ = 0;
  int flow_depth_ = 0;
  bool in_base64_ = false;
  size_t base64_indent_ = 0, base64_line_ = 0;
  std::string base64_;
};

}  // namespace

void checkYamlText(const std::string& path, const std::string& text) {
  Checker checker(path);
  size_t number = 0;
  for (size_t start = 0; start <= text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (end > start || end < text.size()) checker.line(++number, text.substr(start, end - start));
    start = end + 1;
  }
  checker.end();
}

cv::FileStorage openCheckedYaml(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw FileFormatError(path + ": cannot be opened");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n---\n" + text;
  checkYamlText(path, text);
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const std::exception& e) {  // cv::Exception, and std::length_error seen by fuzzing
    throw FileFormatError(path + ": not a valid " + what + " (" + e.what() + ")");
  }
  if (!fs.isOpened()) throw FileFormatError(path + ": not a valid " + what);
  return fs;
}

}  // namespace ir_terrain::common
