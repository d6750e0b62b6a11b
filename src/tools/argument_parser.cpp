#include "argument_parser.h"

#include <cerrno>
#include <cstdlib>
#include <sstream>

namespace ir_terrain::tools {

ArgumentParser::ArgumentParser(std::string command, std::string summary)
    : command_(std::move(command)), summary_(std::move(summary)) {}

void ArgumentParser::addOption(const std::string& name, const std::string& help,
                               const std::string& default_value, bool optional) {
  specs_[name] = {Kind::kValue, help, default_value, optional};
  order_.push_back(name);
}

void ArgumentParser::addFlag(const std::string& name, const std::string& help) {
  specs_[name] = {Kind::kFlag, help, "", true};
  order_.push_back(name);
}

void ArgumentParser::addRepeated(const std::string& name, const std::string& help) {
  specs_[name] = {Kind::kRepeated, help, "", true};
  order_.push_back(name);
}

bool ArgumentParser::parse(const std::vector<std::string>& args) {
  values_.clear();
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") return false;
    if (arg.rfind("--", 0) != 0) {
      throw UsageError("ir_terrain " + command_ + ": unexpected argument '" + arg + "'");
    }
    std::string name = arg.substr(2);
    std::string value;
    bool inline_value = false;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    const auto it = specs_.find(name);
    if (it == specs_.end()) {
      throw UsageError("ir_terrain " + command_ + ": unknown option --" + name);
    }
    if (it->second.kind == Kind::kFlag) {
      if (inline_value) {
        throw UsageError("ir_terrain " + command_ + ": --" + name + " takes no value");
      }
      values_[name] = {"1"};
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= args.size()) {
        throw UsageError("ir_terrain " + command_ + ": --" + name + " needs a value");
      }
      value = args[++i];
    }
    if (it->second.kind == Kind::kRepeated) {
      values_[name].push_back(value);
    } else {
      values_[name] = {value};
    }
  }
  for (const auto& name : order_) {
    const Spec& s = specs_.at(name);
    if (s.kind == Kind::kValue && !s.optional && s.default_value.empty() && !values_.count(name)) {
      throw UsageError("ir_terrain " + command_ + ": --" + name + " is required");
    }
  }
  return true;
}

const ArgumentParser::Spec& ArgumentParser::spec(const std::string& name) const {
  const auto it = specs_.find(name);
  if (it == specs_.end()) throw std::logic_error("option --" + name + " was never declared");
  return it->second;
}

bool ArgumentParser::has(const std::string& name) const {
  return values_.count(name) > 0 || !spec(name).default_value.empty();
}

std::string ArgumentParser::get(const std::string& name) const {
  const Spec& s = spec(name);
  const auto it = values_.find(name);
  return it != values_.end() ? it->second.back() : s.default_value;
}

int ArgumentParser::getInt(const std::string& name) const {
  const std::string text = get(name);
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || value < INT32_MIN || value > INT32_MAX) {
    throw UsageError("ir_terrain " + command_ + ": --" + name + " = '" + text +
                     "' is not a whole number");
  }
  return static_cast<int>(value);
}

namespace {

bool parseDouble(const std::string& text, double* value) {
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0' && errno != ERANGE && *value == *value;
}

}  // namespace

double ArgumentParser::getDouble(const std::string& name) const {
  const std::string text = get(name);
  double value;
  if (!parseDouble(text, &value)) {
    throw UsageError("ir_terrain " + command_ + ": --" + name + " = '" + text +
                     "' is not a number");
  }
  return value;
}

std::vector<double> ArgumentParser::getDoubles(const std::string& name) const {
  const std::string text = get(name);
  std::vector<double> values;
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? comma : comma - start);
    double value;
    if (!parseDouble(item, &value)) {
      throw UsageError("ir_terrain " + command_ + ": --" + name + " = '" + text + "': '" + item +
                       "' is not a number (numbers separated by commas)");
    }
    values.push_back(value);
    if (comma == std::string::npos) return values;
    start = comma + 1;
  }
}

bool ArgumentParser::getFlag(const std::string& name) const {
  spec(name);
  return values_.count(name) > 0;
}

std::vector<std::string> ArgumentParser::getAll(const std::string& name) const {
  spec(name);
  const auto it = values_.find(name);
  return it != values_.end() ? it->second : std::vector<std::string>{};
}

std::string ArgumentParser::usage() const {
  std::ostringstream out;
  out << "usage: ir_terrain " << command_ << " [options]\n" << summary_ << "\n\noptions:\n";
  for (const auto& name : order_) {
    const Spec& s = specs_.at(name);
    std::string left = "  --" + name;
    if (s.kind == Kind::kValue) left += " VALUE";
    if (s.kind == Kind::kRepeated) left += " VALUE (repeatable)";
    out << left;
    if (left.size() < 32)
      out << std::string(32 - left.size(), ' ');
    else
      out << "\n" << std::string(32, ' ');
    out << s.help;
    if (s.kind == Kind::kValue) {
      if (!s.default_value.empty())
        out << " [default: " << s.default_value << "]";
      else if (!s.optional)
        out << " [required]";
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace ir_terrain::tools
