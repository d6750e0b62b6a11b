// `ir_terrain COMMAND [options]`: the project's command-line tools on the core library.
#include <cstdio>
#include <functional>
#include <map>
#include <string>

#include "argument_parser.h"
#include "commands.h"
#include "ir_terrain/common/errors.h"

namespace {

struct Command {
  std::function<int(const ir_terrain::tools::Arguments&)> run;
  const char* summary;
};

const std::map<std::string, Command>& commands() {
  using namespace ir_terrain::tools;
  static const std::map<std::string, Command> table = {
      {"simulate", {runSimulate, "render an IR drive: dataset folder, optional rosbag"}},
      {"features", {runFeatures, "U-SURF keypoints and descriptors of an image"}},
      {"compare", {runCompare, "detector comparison of an image pair: U-SURF, ORB, SIFT"}},
      {"train", {runTrain, "train a terrain classifier (nn, mlp-rprop, mlp-lm) into a model file"}},
      {"evaluate", {runEvaluate, "per-image error table of models on a dataset's splits"}},
      {"analyze", {runAnalyze, "class-separation tables and PCA plots of a training set"}},
      {"export", {runExport, "a dataset folder from a rosbag of an IR drive, labels/ to fill"}},
      {"labels", {runLabels, "labels import / prelabel: LabelMe's JSON files and a dataset"}},
  };
  return table;
}

void printUsage() {
  std::fprintf(stderr, "usage: ir_terrain COMMAND [options]   (ir_terrain COMMAND --help)\n\n");
  for (const auto& [name, command] : commands()) {
    std::fprintf(stderr, "  %-10s %s\n", name.c_str(), command.summary);
  }
#ifndef IR_TERRAIN_WITH_ROSBAG
  std::fprintf(stderr,
               "\nThis ir_terrain was built without ROS (plain CMake): `export` and `simulate "
               "--bag` are not\navailable (they need rosbag); the catkin build has them.\n");
#endif
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    printUsage();
    return argc < 2 ? 2 : 0;
  }
  const auto it = commands().find(argv[1]);
  if (it == commands().end()) {
    std::fprintf(stderr, "ir_terrain: unknown command '%s'\n\n", argv[1]);
    printUsage();
    return 2;
  }
  try {
    return it->second.run(ir_terrain::tools::Arguments(argv + 2, argv + argc));
  } catch (const ir_terrain::tools::UsageError& e) {
    std::fprintf(stderr, "%s\n(see: ir_terrain %s --help)\n", e.what(), argv[1]);
    return 2;
  } catch (const ir_terrain::common::Error& e) {
    std::fprintf(stderr, "ir_terrain %s: %s\n", argv[1], e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ir_terrain %s: unexpected error: %s\n", argv[1], e.what());
    return 1;
  }
}
