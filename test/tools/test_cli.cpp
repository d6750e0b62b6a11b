// Runs the real `ir_terrain` program: bad options are refused with a message naming the option
// and the value, and a tiny simulation writes the dataset folder that README documents.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <filesystem>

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

}  // namespace
