// A small, strict parser for the options of one `ir_terrain` subcommand: `--name VALUE`, flags
// (`--name`), and repeatable options (`--name A --name B`). Unknown options, missing values and
// values of the wrong type throw UsageError naming the option and the value.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace ir_terrain::tools {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ArgumentParser {
 public:
  ArgumentParser(std::string command, std::string summary);

  /// An option taking one value; an empty default makes it required unless `optional` is set.
  void addOption(const std::string& name, const std::string& help, const std::string& default_value,
                 bool optional = false);
  /// An option without value, false unless given.
  void addFlag(const std::string& name, const std::string& help);
  /// An option that may be given several times; values are kept in order.
  void addRepeated(const std::string& name, const std::string& help);

  /// Parses the arguments after the subcommand name. Throws UsageError; returns false when
  /// --help was given (the caller prints usage()).
  bool parse(const std::vector<std::string>& args);

  bool has(const std::string& name) const;  ///< given on the command line or has a default
  std::string get(const std::string& name) const;
  int getInt(const std::string& name) const;
  double getDouble(const std::string& name) const;
  /// Numbers separated by commas ("-0.2,0.05,0,0"), at least one.
  std::vector<double> getDoubles(const std::string& name) const;
  bool getFlag(const std::string& name) const;
  std::vector<std::string> getAll(const std::string& name) const;

  std::string usage() const;

 private:
  enum class Kind { kValue, kFlag, kRepeated };
  struct Spec {
    Kind kind;
    std::string help;
    std::string default_value;
    bool optional;
  };
  const Spec& spec(const std::string& name) const;

  std::string command_;
  std::string summary_;
  std::vector<std::string> order_;
  std::map<std::string, Spec> specs_;
  std::map<std::string, std::vector<std::string>> values_;
};

}  // namespace ir_terrain::tools
