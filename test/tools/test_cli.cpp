// Runs the real `ir_terrain` program: bad options are refused with a message naming the option
// and the value, and a tiny simulation writes the dataset folder that README documents.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Result {
  int exit_code;
  std::string output;
};

Result run(const std::string& args) {
  const std::string command = std::string(IR_TERRAIN_CLI) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 512> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

void expectRefused(const std::string& args, const std::string& message) {
  const Result r = run(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
}

const std::string kOut = "--out " + testing::TempDir() + "/cli_drive";

TEST(SimulateCommand, RefusesBadOptionsByName) {
  expectRefused("simulate " + kOut + " --texture sand=x.png", "unknown terrain class 'sand'");
  expectRefused("simulate " + kOut + " --texture grass=/nonexistent.png",
                "file '/nonexistent.png' does not exist");
  expectRefused("simulate " + kOut + " --texture grass", "expected CLASS=PNG");
  expectRefused("simulate " + kOut + " --frames 0", "--frames = 0");
  expectRefused("simulate " + kOut + " --frames ten", "--frames = 'ten' is not a whole number");
  expectRefused("simulate " + kOut + " --hfov 0", "--hfov = 0");
  expectRefused("simulate " + kOut + " --width 3", "--width = 3");
  expectRefused("simulate " + kOut + " --bit-depth 12", "--bit-depth = 12");
  expectRefused("simulate " + kOut + " --no-such-option 1", "unknown option --no-such-option");
  expectRefused("simulate", "--out is required");
  expectRefused("simulate " + kOut + " --frames 5 --train 4 --test 3", "does not fit in 5 frames");
  expectRefused("nonsense", "unknown command 'nonsense'");
}

TEST(TrainCommand, RefusesBadNearestNeighbourOptionsByName) {
  const std::string train = "train --dataset /nonexistent --classifier nn --out /tmp/x.yml";
  expectRefused(train + " --nn-search kdtree",
                "neighbour search 'kdtree': expected exact or flann");
  expectRefused(train + " --condense-margin -1", "CondensingParams.margin = -1");
  expectRefused(train + " --condense-margin x", "--condense-margin");
}

TEST(SimulateCommand, RefusesNonsenseIntrinsics) {
  const std::string yaml = testing::TempDir() + "/bad_camera.yaml";
  FILE* f = std::fopen(yaml.c_str(), "w");
  std::fputs(
      "image_width: 64\nimage_height: 48\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
      "  data: [0, 0, 32, 0, 50, 24, 0, 0, 1]\n",
      f);
  std::fclose(f);
  expectRefused("simulate " + kOut + " --camera " + yaml, "fx = 0");
}

TEST(SimulateCommand, WritesTheDatasetFolder) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(testing::TempDir()) / "cli_tiny_drive";
  fs::remove_all(dir);
  const Result r = run("simulate --out " + dir.string() +
                       " --frames 6 --train 3 --test 1 --guard 0 --width 64 --height 48" +
                       " --contact-sheet " + (dir / "sheet.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* file : {"images/000000.png", "images/000005.png", "labels/000005.png",
                           "camera.yaml", "poses.txt", "train.txt", "test.txt", "sheet.png"}) {
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  }
  EXPECT_EQ(run("--help").exit_code, 0);
  EXPECT_NE(run("simulate --help").output.find("--texture"), std::string::npos);
}

std::string bytesOf(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A fourth class end to end: the simulator's ponds (water) give a dataset with classes.yaml;
// the three classifiers train on its four classes and evaluate reports each class, water too.
// Measured (320x256, 30 frames, seed 2, 2026-12-22): water's pixel recall on the test frames
// 0.51 (nn), 0.54 (mlp-rprop, 60 epochs), 0.21 (mlp-lm, 6 epochs); per-image error 13-16 %.
TEST(FourClasses, TrainAndEvaluateOnADriveWithWater) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(testing::TempDir()) / "cli_water";
  fs::remove_all(dir);
  const fs::path drive = dir / "drive";
  const Result simulated = run("simulate --out " + drive.string() +
                               " --seed 2 --ponds 25 --width 320 --height 256 --frames 30 "
                               "--train 12 --test 4 --guard 1");
  ASSERT_EQ(simulated.exit_code, 0) << simulated.output;
  const std::string classes = bytesOf(drive / "classes.yaml");
  EXPECT_NE(classes.find("  water:\n    value: 4"), std::string::npos) << classes;
  const std::vector<std::pair<std::string, std::string>> trainers = {
      {"nn", ""}, {"mlp-rprop", " --max-epochs 60"}, {"mlp-lm", " --max-epochs 6"}};
  std::string models;
  for (const auto& [classifier, options] : trainers) {
    const fs::path model = dir / (classifier + ".yml");
    const Result trained = run("train --dataset " + drive.string() + " --classifier " +
                               classifier + options + " --out " + model.string());
    ASSERT_EQ(trained.exit_code, 0) << trained.output;
    EXPECT_NE(trained.output.find("4 classes (grass, trees, road or water)"), std::string::npos)
        << trained.output;
    EXPECT_EQ(trained.output.find("warning"), std::string::npos) << trained.output;
    EXPECT_NE(bytesOf(model).find("   - water\n"), std::string::npos) << classifier;
    models += " --model " + model.string();
  }
  const Result evaluated = run("evaluate --dataset " + drive.string() + models + " --out " +
                               (dir / "eval").string() + " --no-frames");
  ASSERT_EQ(evaluated.exit_code, 0) << evaluated.output;
  const std::string summary = bytesOf(dir / "eval" / "summary.json");
  // The test split's recall of water, for each model.
  const auto waterRecall = [&](const std::string& model) {
    const size_t at = summary.find("\"water\": ", summary.find("\"test\"", summary.find("\"" + model + "\"")));
    return at == std::string::npos ? -1.0 : std::stod(summary.substr(at + 9));
  };
  EXPECT_GT(waterRecall("nn"), 0.35) << summary;
  EXPECT_GT(waterRecall("mlp-rprop"), 0.35) << summary;
  EXPECT_GT(waterRecall("mlp-lm"), 0.1) << summary;
  EXPECT_NE(bytesOf(dir / "eval" / "nn" / "test" / "confusion.txt").find("water"),
            std::string::npos);
  // A model of the method's three cannot be scored against four classes: refused, named.
  const Result mismatch =
      run("evaluate --dataset " + drive.string() + " --model " + IR_TERRAIN_SOURCE_DIR +
          "/config/models/mlp-lm.yml --out " + (dir / "eval3").string() + " --no-frames");
  EXPECT_NE(mismatch.exit_code, 0);
  EXPECT_NE(mismatch.output.find("the model knows the classes grass, trees or road"),
            std::string::npos)
      << mismatch.output;
}

TEST(ExportCommand, RefusesBadOptionsByName) {
  expectRefused("export --out /tmp/x", "--bag is required");
#ifdef IR_TERRAIN_CLI_WITH_ROSBAG
  // The options' own checks: BagExport.RefusesBadOptionsByName.
  const std::string bag = "export --bag /nonexistent.bag --out /tmp/x";
  expectRefused(bag + " --min-motion 1,2,3", "expected METRES or METRES,DEGREES");
  const Result missing = run(bag);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("/nonexistent.bag: cannot read the bag"), std::string::npos)
      << missing.output;
#else
  expectRefused("export --bag x.bag --out /tmp/x", "built without ROS");
#endif
}

#ifdef IR_TERRAIN_CLI_WITH_ROSBAG
std::vector<std::vector<double>> poseLines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> out;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::vector<double> values(8);
    for (double& v : values) fields >> v;
    out.push_back(values);
  }
  return out;
}

std::string frameFile(int index) {
  char name[32];
  std::snprintf(name, sizeof(name), "images/%06d.png", index);
  return name;
}

// A simulated drive and its bag (`simulate --bag`), and the drive back from the bag: every
// other frame, byte for byte, and the true camera poses the simulator wrote (world ->
// ir_optical_gt on /tf).
TEST(ExportCommand, GivesBackTheSimulatedDriveFromItsBag) {
  namespace fs = std::filesystem;
  const fs::path drive = fs::path(testing::TempDir()) / "cli_bag_drive";
  const fs::path out = fs::path(testing::TempDir()) / "cli_export";
  fs::remove_all(drive);
  fs::remove_all(out);
  const Result simulated = run("simulate --out " + drive.string() + " --bag " + drive.string() +
                               ".bag --frames 12 --train 6 --test 2 --width 64 --height 48");
  ASSERT_EQ(simulated.exit_code, 0) << simulated.output;
  const Result r = run("export --bag " + drive.string() + ".bag --out " + out.string() +
                       " --pose-frame ir_optical_gt --every 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("export: 6 frames of 12 messages on /ir/image_raw"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("camera.yaml from /ir/camera_info"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("poses.txt: ir_optical_gt in world"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("warning"), std::string::npos) << r.output;
  const auto truth = poseLines(drive / "poses.txt");
  const auto exported = poseLines(out / "poses.txt");
  ASSERT_EQ(truth.size(), 12u);
  ASSERT_EQ(exported.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(bytesOf(out / frameFile(i)), bytesOf(drive / frameFile(2 * i))) << "frame " << i;
    const std::vector<double>& e = exported[i];
    const std::vector<double>& t = truth[2 * i];
    // q and -q are one rotation.
    const double sign = e[4] * t[4] + e[5] * t[5] + e[6] * t[6] + e[7] * t[7] < 0 ? -1 : 1;
    for (int k = 0; k < 8; ++k) {
      EXPECT_NEAR(e[k], (k >= 4 ? sign : 1) * t[k], 2e-6) << "pose " << i << " value " << k;
    }
  }
  EXPECT_NE(bytesOf(out / "camera.yaml").find("image_width: 64"), std::string::npos);
  EXPECT_TRUE(fs::is_empty(out / "labels"));
}
#endif

}  // namespace
