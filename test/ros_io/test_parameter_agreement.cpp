// The nodelet's parameters are named in four places: the nodelet's source (what it reads), the
// params file config/ir_terrain.yaml (their defaults, as the launch files load them),
// cfg/Terrain.cfg (the ones dynamic_reconfigure changes, with its defaults) and README's
// parameter list. These checks keep them agreeing: a parameter added to one is added to all.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace ir_terrain::ros_io {
namespace {

std::string readSource(const std::string& relative) {
  const std::string path = std::string(IR_TERRAIN_SOURCE_DIR) + "/" + relative;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path << " cannot be read";
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::map<std::string, std::string> matches(const std::string& text, const std::regex& pattern) {
  std::map<std::string, std::string> found;  // name -> the second group (a value), if any
  for (auto it = std::sregex_iterator(text.begin(), text.end(), pattern);
       it != std::sregex_iterator(); ++it) {
    found[(*it)[1]] = it->size() > 2 ? (*it)[2].str() : "";
  }
  return found;
}

// Parameters the params file leaves out on purpose: the launch files' `model` argument sets
// `model`; the features' settings follow the model file unless set.
const std::set<std::string> kNotInTheParamsFile = {"model", "hessian_threshold", "cell_size_px"};

struct Sources {
  std::map<std::string, std::string> read_by_nodelet, yaml, cfg;
  std::string readme;
};

const Sources& sources() {
  static const Sources s = [] {
    Sources s;
    s.read_by_nodelet = matches(readSource("src/ros/terrain_nodelet.cpp"),
                                std::regex(R"re((?:param|getParam)(?:<[^>]*>)?\("([a-z_]+)")re"));
    // Top-level keys, and the ones commented out to show they are left unset (expected_rate).
    s.yaml = matches(readSource("config/ir_terrain.yaml"),
                     std::regex(R"re((?:^|\n)#? ?([a-z_]+): *([^ #\n]*))re"));
    s.cfg = matches(readSource("cfg/Terrain.cfg"),
                    std::regex(R"re(\.add\("([a-z_]+)", *[a-z_]+, *\d+, *"[^"]*", *([^,)]+))re"));
    s.readme = readSource("README.md");
    return s;
  }();
  return s;
}

TEST(ParameterAgreement, TheSourcesWereRead) {
  // Guards the patterns: parameters every version has.
  EXPECT_TRUE(sources().read_by_nodelet.count("radius_px"));
  EXPECT_TRUE(sources().yaml.count("radius_px"));
  EXPECT_TRUE(sources().cfg.count("radius_px"));
  EXPECT_GT(sources().read_by_nodelet.size(), 30u);
}

TEST(ParameterAgreement, EveryParameterTheNodeletReadsIsInTheParamsFileAndReadme) {
  for (const auto& [name, unused] : sources().read_by_nodelet) {
    if (!kNotInTheParamsFile.count(name)) {
      EXPECT_TRUE(sources().yaml.count(name)) << "~" << name << " is not in config/ir_terrain.yaml";
    }
    EXPECT_NE(sources().readme.find("`" + name + "`"), std::string::npos)
        << "~" << name << " is not in README";
  }
}

TEST(ParameterAgreement, EveryKeyOfTheParamsFileIsReadByTheNodelet) {
  for (const auto& [name, unused] : sources().yaml) {
    EXPECT_TRUE(sources().read_by_nodelet.count(name))
        << "config/ir_terrain.yaml sets " << name << ", which the nodelet does not read";
  }
}

TEST(ParameterAgreement, ReconfigurableParametersHaveTheParamsFilesDefaults) {
  auto normalised = [](std::string v) {
    if (v == "True") return std::string("true");
    if (v == "False") return std::string("false");
    if (v.size() >= 2 && v.front() == '"' && v.back() == '"') v = v.substr(1, v.size() - 2);
    return v;
  };
  for (const auto& [name, cfg_default] : sources().cfg) {
    EXPECT_TRUE(sources().read_by_nodelet.count(name))
        << "cfg/Terrain.cfg has " << name << ", which the nodelet does not read at start-up";
    if (kNotInTheParamsFile.count(name)) continue;
    const auto yaml = sources().yaml.find(name);
    ASSERT_NE(yaml, sources().yaml.end())
        << name << " is reconfigurable but not in the params file";
    const std::string a = normalised(cfg_default), b = normalised(yaml->second);
    // Numbers compare as numbers (40.0 and 40); the rest as text.
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double x = std::strtod(a.c_str(), &end_a), y = std::strtod(b.c_str(), &end_b);
    if (*end_a == '\0' && *end_b == '\0' && !a.empty() && !b.empty()) {
      EXPECT_DOUBLE_EQ(x, y) << name << ": cfg/Terrain.cfg " << a << ", config/ir_terrain.yaml "
                             << b;
    } else {
      EXPECT_EQ(a, b) << name << ": cfg/Terrain.cfg and config/ir_terrain.yaml disagree";
    }
  }
}

}  // namespace
}  // namespace ir_terrain::ros_io
