// `ir_terrain analyze`: the method's class-separation tables and PCA scatter plots.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "argument_parser.h"
#include "commands.h"
#include "feature_options.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/training/class_separation.h"
#include "progress_bar.h"

namespace ir_terrain::tools {

int runAnalyze(const Arguments& args) {
  ArgumentParser p("analyze",
                   "Class separation of the training set: mean descriptor distances within and\n"
                   "between classes for the whole set, its dense subsets (3 and 5 nearest\n"
                   "neighbours of the same class) and the rest; PCA scatter plots per subset.\n"
                   "Writes separation.txt, separation.csv and pca_<subset>.png.");
  p.addOption("dataset", "dataset folder", "");
  p.addOption("out", "folder for the tables and plots", "");
  p.addOption("split", "frames to analyse: train, test, or a list file", "train");
  addFeatureOptions(p, terrainFeatureDefaults());
  addTrainingSetOptions(p);
  p.addOption("samples", "at most this many features per class for the mean distances", "3000");
  if (!p.parse(args)) {
    std::fputs(p.usage().c_str(), stdout);
    return 0;
  }
  offline::training::ExtractionParams extraction;
  offline::training::EditingParams editing;
  readTrainingSetOptions(p, &extraction, &editing);
  offline::training::SeparationParams separation;
  separation.max_samples_per_class = p.getInt("samples");
  if (separation.max_samples_per_class < 0) {
    throw UsageError("ir_terrain analyze: --samples = " + p.get("samples") + ": must be >= 0");
  }

  const offline::dataset::Dataset dataset = offline::dataset::Dataset::open(p.get("dataset"));
  const auto frames = dataset.split(p.get("split"));
  ProgressBar bar("features", static_cast<int>(frames.size()));
  offline::training::TrainingSet set = offline::training::extractTrainingSet(
      dataset, frames, extraction, [&](int done, int) { bar.update(done); });
  bar.finish();
  if (editing.k > 0) set = offline::training::editTrainingSet(set, editing);
  const offline::training::SeparationAnalysis analysis =
      offline::training::analyzeSeparation(set, separation);

  const std::filesystem::path out = p.get("out");
  std::filesystem::create_directories(out);
  const std::string text = offline::training::formatSeparationTables(analysis);
  std::fputs(text.c_str(), stdout);
  std::ofstream(out / "separation.txt") << text;
  std::ofstream(out / "separation.csv") << offline::training::separationCsv(analysis);
  for (size_t i = 0; i < analysis.tables.size(); ++i) {
    const auto png = out / ("pca_" + analysis.tables[i].subset + ".png");
    if (!cv::imwrite(png.string(), offline::training::drawPcaScatter(analysis, i, set.labels))) {
      throw common::FileFormatError(png.string() + ": cannot be written");
    }
  }
  std::printf("analyze: tables and plots in %s\n", out.string().c_str());
  return 0;
}

}  // namespace ir_terrain::tools
