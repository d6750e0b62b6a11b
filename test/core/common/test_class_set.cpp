// A class set (class_set.h) and its file, classes.yaml (class_set_file.h): the method's three by
// default, 2 to 16 classes of valid and distinct names, label values 1..N in the file, and
// every malformed file refused with a message that names the file and the class.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <string>
#include <tuple>

#include "ir_terrain/common/class_set.h"
#include "ir_terrain/common/class_set_file.h"
#include "ir_terrain/common/errors.h"

namespace ir_terrain::common {
namespace {

std::vector<TerrainClassInfo> namedClasses(int n) {
  std::vector<TerrainClassInfo> classes;
  for (int i = 1; i <= n; ++i) classes.push_back({"c" + std::to_string(i), paletteColor(i), true});
  return classes;
}

std::string classSetFile(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// The message readClassSetYaml refuses a text with, or "" if it reads it.
std::string classSetFileRefusal(const std::string& name, const std::string& text) {
  const std::string path = classSetFile(name, text);
  try {
    readClassSetYaml(path);
  } catch (const FileFormatError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << "the message names the file: " << message;
    return message;
  }
  return "";
}

TEST(ClassSet, DefaultsToTheMethodsThree) {
  const ClassSet& method = ClassSet::method();
  EXPECT_EQ(ClassSet(), method);
  ASSERT_EQ(method.size(), 3);
  EXPECT_EQ(method.names(), (std::vector<std::string>{"grass", "trees", "road"}));
  EXPECT_EQ(method.labelOf("road"), 3);
  EXPECT_TRUE(method.isGround(1));
  EXPECT_FALSE(method.isGround(2));
  EXPECT_TRUE(method.isGround(3));
  EXPECT_FALSE(method.isGround(0));
  EXPECT_FALSE(method.isGround(4));
  EXPECT_EQ(method.color(0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(method.color(200), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(method.listOfNames(), "grass, trees or road");
  EXPECT_FALSE(method.find("water").has_value());
  try {
    method.labelOf("water");
    ADD_FAILURE() << "an unknown class name was accepted";
  } catch (const InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("'water'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("grass, trees or road"), std::string::npos) << e.what();
  }
  EXPECT_THROW(method.at(0), InvalidInput);
  EXPECT_THROW(method.at(4), InvalidInput);
}

TEST(ClassSet, HoldsTwoToSixteenClassesOfDistinctValidNames) {
  EXPECT_THROW(ClassSet(namedClasses(1)), InvalidParameter);
  EXPECT_NO_THROW(ClassSet(namedClasses(2)));
  EXPECT_EQ(ClassSet(namedClasses(16)).size(), 16);
  EXPECT_THROW(ClassSet(namedClasses(17)), InvalidParameter);
  for (const std::string& bad :
       std::vector<std::string>{"", "Water", "1water", "tall-grass", "a b", std::string(33, 'a'),
                                "unknown", "unlabelled"}) {
    std::vector<TerrainClassInfo> classes = namedClasses(3);
    classes[1].name = bad;
    EXPECT_THROW(ClassSet{classes}, InvalidParameter) << "'" << bad << "'";
  }
  std::vector<TerrainClassInfo> twice = namedClasses(3);
  twice[2].name = "c1";
  try {
    ClassSet{twice};
    ADD_FAILURE() << "a repeated name was accepted";
  } catch (const InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("'c1'"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(isValidClassName("tall_grass2"));
}

TEST(ClassSet, PaletteColoursAreDistinct) {
  std::set<std::tuple<int, int, int>> seen;
  for (int label = 1; label <= ClassSet::kMaxClasses; ++label) {
    const cv::Vec3b c = paletteColor(label);
    EXPECT_TRUE(seen.insert({c[0], c[1], c[2]}).second) << "label " << label;
  }
  EXPECT_EQ(ClassSet::method().color(2), paletteColor(2));
}

TEST(ClassSetFile, ReadsBackWhatItWrites) {
  std::vector<TerrainClassInfo> classes = ClassSet::method().classes();
  classes.push_back({"water", cv::Vec3b(230, 110, 30), true});
  classes.push_back({"rock", cv::Vec3b(128, 128, 128), false});
  const ClassSet set(classes);
  const std::string path = testing::TempDir() + "/classes_round_trip.yaml";
  writeClassSetYaml(path, set);
  EXPECT_EQ(readClassSetYaml(path), set);
}

TEST(ClassSetFile, ReadsAHandWrittenFileInAnyOrderWithDefaults) {
  // Values, not the order of the lines, give the label values; colour and ground are optional.
  const std::string path = classSetFile("classes_by_hand.yaml",
                                        "# our classes\n"
                                        "classes:\n"
                                        "  water:\n"
                                        "    value: 2\n"
                                        "    color: [0, 0, 255]\n"
                                        "  meadow:\n"
                                        "    value: 1\n"
                                        "  rock:\n"
                                        "    value: 3\n"
                                        "    ground: false\n");
  const ClassSet set = readClassSetYaml(path);
  ASSERT_EQ(set.size(), 3);
  EXPECT_EQ(set.names(), (std::vector<std::string>{"meadow", "water", "rock"}));
  EXPECT_EQ(set.color(2), cv::Vec3b(255, 0, 0)) << "r, g, b in the file; b, g, r in memory";
  EXPECT_EQ(set.color(1), paletteColor(1));
  EXPECT_TRUE(set.isGround(1));
  EXPECT_FALSE(set.isGround(3));
}

TEST(ClassSetFile, RefusesMalformedFilesNamingTheClass) {
  const auto refusal = [](const std::string& name, const std::string& body) {
    return classSetFileRefusal(name, "classes:\n" + body);
  };
  EXPECT_NE(classSetFileRefusal("classes_none.yaml", "names: [a, b]\n").find("'classes'"),
            std::string::npos);
  EXPECT_NE(refusal("classes_gap.yaml", "  a:\n    value: 1\n  b:\n    value: 3\n")
                .find("no class has value 2"),
            std::string::npos);
  EXPECT_NE(refusal("classes_twice.yaml", "  a:\n    value: 1\n  b:\n    value: 1\n")
                .find("share value 1"),
            std::string::npos);
  EXPECT_NE(refusal("classes_novalue.yaml", "  a:\n    value: 1\n  b:\n    color: [1, 2, 3]\n")
                .find("class 'b' needs a whole-number 'value'"),
            std::string::npos);
  EXPECT_NE(refusal("classes_zero.yaml", "  a:\n    value: 0\n  b:\n    value: 1\n")
                .find("class 'a' has value 0"),
            std::string::npos);
  EXPECT_NE(refusal("classes_colour.yaml",
                    "  a:\n    value: 1\n    color: [1, 2]\n  b:\n"
                    "    value: 2\n")
                .find("class 'a': 'color' must be [r, g, b]"),
            std::string::npos);
  EXPECT_NE(refusal("classes_colour256.yaml",
                    "  a:\n    value: 1\n    color: [1, 2, 256]\n"
                    "  b:\n    value: 2\n")
                .find("class 'a': 'color'"),
            std::string::npos);
  EXPECT_NE(refusal("classes_ground.yaml",
                    "  a:\n    value: 1\n    ground: maybe\n  b:\n"
                    "    value: 2\n")
                .find("class 'a': 'ground' must be true or false"),
            std::string::npos);
  EXPECT_NE(refusal("classes_name.yaml", "  Water:\n    value: 1\n  b:\n    value: 2\n")
                .find("class name 'Water'"),
            std::string::npos);
  EXPECT_NE(refusal("classes_one.yaml", "  a:\n    value: 1\n").find("1 classes"),
            std::string::npos);
  EXPECT_NE(classSetFileRefusal("classes_tab.yaml", "classes:\n\ta:\n").find("tab"),
            std::string::npos);
  EXPECT_THROW(readClassSetYaml(testing::TempDir() + "/no_such_classes.yaml"), FileFormatError);
}

}  // namespace
}  // namespace ir_terrain::common
