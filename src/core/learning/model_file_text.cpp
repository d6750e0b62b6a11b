#include "model_file_text.h"

#include <zlib.h>

#include <memory>

#include "../common/yaml_text_check.h"
#include "ir_terrain/common/errors.h"

namespace ir_terrain::learning {

std::string readModelFileText(const std::string& path) {
  // gzread reads plain files as they are, and gzip files decompressed.
  const std::unique_ptr<gzFile_s, int (*)(gzFile)> file(gzopen(path.c_str(), "rb"), gzclose);
  if (!file) throw common::FileFormatError(path + ": cannot be opened as a model file");
  std::string text;
  char buffer[1 << 16];
  int n = 0;
  while ((n = gzread(file.get(), buffer, sizeof(buffer))) > 0) {
    text.append(buffer, static_cast<size_t>(n));
    if (text.size() > kMaxModelTextBytes) {
      throw common::FileFormatError(path + ": holds more than " +
                                    std::to_string(kMaxModelTextBytes >> 20) +
                                    " MiB of text: not a model file");
    }
  }
  int error = Z_OK;
  const char* message = gzerror(file.get(), &error);
  if (n < 0 || (error != Z_OK && error != Z_STREAM_END)) {
    throw common::FileFormatError(path + ": compressed data is truncated or corrupt (" + message +
                                  ")");
  }
  if (text.empty()) throw common::FileFormatError(path + ": model file is empty");
  if (text.rfind("%YAML", 0) != 0) {
    throw common::FileFormatError(path +
                                  ": not a model file (model files are YAML text, starting with "
                                  "%YAML)");
  }
  common::checkYamlText(path, text);
  return text;
}

}  // namespace ir_terrain::learning
