// `ir_terrain train`: features of labelled frames -> edited training set -> (nn: condensed to
// prototypes) -> classifier -> model.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "argument_parser.h"
#include "commands.h"
#include "feature_options.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/parameter_checks.h"
#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/offline/training/classifier_training.h"
#include "progress_bar.h"

namespace ir_terrain::tools {

namespace {

std::vector<int> parseLayers(const std::string& text) {
  std::vector<int> layers;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      const int units = std::stoi(item, &used);
      if (used != item.size() || units < 1 || units > 10000) throw std::invalid_argument(item);
      layers.push_back(units);
    } catch (const std::exception&) {
      throw UsageError("ir_terrain train: --hidden = '" + text +
                       "': expected unit counts separated by commas, e.g. 40,20");
    }
  }
  return layers;
}

std::string perClass(const common::ClassSet& classes, const std::vector<int>& counts) {
  std::ostringstream out;
  int total = 0;
  for (int c = 0; c < classes.size(); ++c) {
    out << (c ? ", " : "") << classes.name(c + 1) << " " << counts[c];
    total += counts[c];
  }
  return std::to_string(total) + " (" + out.str() + ")";
}

// A class the classifier never sees is a class it never predicts: said, not hidden in a mean.
void warnAboutMissingClasses(const common::ClassSet& classes, const std::vector<int>& counts,
                             const char* stage) {
  for (int c = 0; c < classes.size(); ++c) {
    if (counts[c] == 0) {
      std::fprintf(stderr,
                   "train: warning: class '%s' has no feature %s: the model will never "
                   "predict it\n",
                   classes.name(c + 1).c_str(), stage);
    }
  }
}

}  // namespace

int runTrain(const Arguments& args) {
  ArgumentParser p("train",
                   "Trains a terrain classifier on the U-SURF features of labelled frames and\n"
                   "writes a model file. Reports features per class before and after editing\n"
                   "(and the NN's prototypes per class after condensing), the training time, the\n"
                   "model size and the feature-level accuracy on the held-out frames.");
  p.addOption("dataset", "dataset folder (images/, labels/, train.txt)", "");
  p.addOption("classifier", "nn, mlp-rprop or mlp-lm", "");
  p.addOption("out", "model file to write (.yml, or .yml.gz compressed)", "");
  p.addOption("split", "frames to train on: train, test, or a list file", "train");
  p.addOption("report-split", "frames for the held-out accuracy (none = skip)", "test");
  p.addOption("name", "name stored in the model (default: the classifier)", "", true);
  addFeatureOptions(p, terrainFeatureDefaults());
  addTrainingSetOptions(p);
  p.addOption("nn-k", "nn: neighbours that vote", "1");
  p.addOption("sigma-factor", "nn: strength width in typical nearest-neighbour distances", "1.5");
  p.addFlag("no-condense", "nn: keep every edited feature instead of condensed prototypes");
  p.addOption("condense-margin", "nn: condensing keeps a feature unless (1 + M) d_own < d_other",
              common::formatValue(offline::training::CondensingParams().margin));
  p.addOption("nn-search", "nn: exact, or flann (randomised k-d trees, approximate)", "exact");
  p.addOption("nn-row-budget",
              "nn: rows the exact search bounds per query before it answers (0 = exact)",
              common::formatValue(learning::NearestNeighborParams().pruned.row_budget));
  p.addOption("hidden", "mlp: hidden layer sizes", "40,20");
  p.addOption("max-epochs", "mlp: epoch limit (default: 300 for rprop, 60 for lm)", "", true);
  p.addOption("patience", "mlp: stop after this many epochs without validation gain", "", true);
  p.addOption("validation", "mlp: share of the training features held out for early stopping",
              "0.15");
  p.addOption("seed",
              "mlp: seed of the weights and the validation split; the sample of --max-features",
              "1");
  p.addOption("max-features",
              "train on at most this many of the edited features, a random sample stratified "
              "by class (0 = all); for thousands of frames, where mlp-lm's epochs grow with them",
              "0");
  if (!p.parse(args)) {
    std::fputs(p.usage().c_str(), stdout);
    return 0;
  }

  offline::training::ClassifierTrainingParams tp;
  const std::string classifier_name = p.get("classifier");
  if (const auto kind = common::findNamed(learning::kClassifierKindNames, classifier_name)) {
    tp.classifier = *kind;
  } else {
    throw UsageError("ir_terrain train: --classifier = '" + classifier_name + "': expected " +
                     common::listOfNames(learning::kClassifierKindNames));
  }
  offline::training::ExtractionParams extraction;
  offline::training::EditingParams editing;
  readTrainingSetOptions(p, &extraction, &editing);
  tp.nn.k = p.getInt("nn-k");
  tp.nn.sigma_factor = p.getDouble("sigma-factor");
  tp.condense = !p.getFlag("no-condense");
  tp.condensing.margin = p.getDouble("condense-margin");
  try {
    tp.nn.search = learning::neighborSearchFromName(p.get("nn-search"));
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("ir_terrain train: --nn-search: ") + e.what());
  }
  tp.nn.pruned.row_budget = p.getInt("nn-row-budget");
  tp.hidden_layers = parseLayers(p.get("hidden"));
  const bool lm = tp.classifier == learning::ClassifierKind::kMlpLm;
  tp.options.max_epochs = p.has("max-epochs") ? p.getInt("max-epochs") : (lm ? 60 : 300);
  tp.options.patience = p.has("patience") ? p.getInt("patience") : (lm ? 8 : 30);
  tp.options.validation_fraction = p.getDouble("validation");
  tp.options.seed = static_cast<std::uint32_t>(p.getInt("seed"));
  try {
    tp.validate();
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("ir_terrain train: ") + e.what());
  }

  const offline::dataset::Dataset dataset = offline::dataset::Dataset::open(p.get("dataset"));
  const std::vector<std::string> frames = dataset.split(p.get("split"));
  ProgressBar extract_bar("features", static_cast<int>(frames.size()));
  offline::training::TrainingSet set = offline::training::extractTrainingSet(
      dataset, frames, extraction, [&](int done, int) { extract_bar.update(done); });
  extract_bar.finish();
  if (set.size() == 0)
    throw common::InvalidInput("no labelled feature found in the training frames");
  std::printf("train: %zu frames, %d classes (%s), %s features\n", frames.size(),
              set.classes.size(), set.classes.listOfNames().c_str(),
              perClass(set.classes, set.countPerClass()).c_str());
  warnAboutMissingClasses(set.classes, set.countPerClass(), "in the labelled training frames");

  learning::TrainingSummary summary;
  summary.dataset = std::filesystem::absolute(p.get("dataset")).string();
  summary.split = p.get("split");
  summary.frames = static_cast<int>(frames.size());
  summary.extracted = set.countPerClass();
  summary.min_label_purity = extraction.min_label_purity;
  if (editing.k > 0) {
    offline::training::EditingReport report;
    ProgressBar edit_bar("editing", set.size());
    set = offline::training::editTrainingSet(set, editing, &report,
                                             [&](int done, int) { edit_bar.update(done); });
    edit_bar.finish();
    summary.editing_k = editing.k;
    summary.editing_min_agreeing = editing.min_agreeing;
    std::printf("train: editing (k = %d, min agreeing = %d) kept %s\n", editing.k,
                editing.min_agreeing, perClass(set.classes, report.after).c_str());
    warnAboutMissingClasses(set.classes, report.after, "left after editing");
  }
  const int max_features = p.getInt("max-features");
  if (max_features < 0) throw UsageError("ir_terrain train: --max-features must be >= 0");
  if (max_features > 0 && set.size() > max_features) {
    const int before = set.size();
    set = offline::training::sampleTrainingSet(set, max_features,
                                               static_cast<std::uint32_t>(p.getInt("seed")));
    std::printf("train: --max-features %d: trains on %s of %d (a random sample by class)\n",
                max_features, perClass(set.classes, set.countPerClass()).c_str(), before);
  }
  summary.kept = set.countPerClass();

  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<ProgressBar> epoch_bar;
  if (tp.classifier != learning::ClassifierKind::kNearestNeighbor) {
    epoch_bar = std::make_unique<ProgressBar>(toString(tp.classifier), tp.options.max_epochs);
  }
  offline::training::TrainingReport report;
  offline::training::CondensingReport condensing;
  // One bar per pass of condensing: each visits the features that are not prototypes yet.
  std::unique_ptr<ProgressBar> condensing_bar;
  int condensing_pass = 0;
  auto on_condensing = [&](int pass, int done, int total) {
    if (pass != condensing_pass) {
      if (condensing_bar) condensing_bar->finish();
      condensing_bar =
          std::make_unique<ProgressBar>("condensing pass " + std::to_string(pass), total);
      condensing_pass = pass;
    }
    condensing_bar->update(done);
  };
  auto classifier = offline::training::trainClassifier(
      set, tp,
      [&](const offline::training::EpochRecord& e) {
        char note[96];
        std::snprintf(note, sizeof(note), "train mse %.4f  val mse %.4f", e.train_mse,
                      e.validation_mse);
        epoch_bar->update(e.epoch, note);
      },
      &report, &condensing, on_condensing);
  if (condensing_bar) condensing_bar->finish();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (epoch_bar) epoch_bar->finish(report.stop_reason);
  if (tp.classifier == learning::ClassifierKind::kNearestNeighbor && tp.condense) {
    summary.condensing_margin = tp.condensing.margin;
    std::printf("train: condensing (margin %g, %d passes) kept %s prototypes\n",
                tp.condensing.margin, condensing.passes,
                perClass(set.classes, condensing.after).c_str());
  }

  // Held-out accuracy before saving, so that the model records how well it did when made.
  std::string held_out_report;
  if (p.get("report-split") != "none") {
    std::vector<std::string> held_out;
    try {
      held_out = dataset.split(p.get("report-split"));
    } catch (const common::FileFormatError& e) {
      held_out_report = std::string("train: no held-out accuracy (") + e.what() + ")\n";
    }
    if (!held_out.empty()) {
      offline::training::ExtractionParams plain = extraction;
      plain.min_label_purity = 0;  // judge on every labelled feature, as segmentation sees them
      const offline::training::TrainingSet test =
          offline::training::extractTrainingSet(dataset, held_out, plain);
      const offline::evaluation::ConfusionMatrix confusion =
          offline::training::scoreFeatures(*classifier, test);
      summary.held_out_split = p.get("report-split");
      summary.held_out_accuracy = confusion.accuracy();
      char line[160];
      std::snprintf(line, sizeof(line),
                    "train: feature-level accuracy on %zu held-out frames (%s): %.2f%% of %d "
                    "features\n",
                    held_out.size(), p.get("report-split").c_str(), 100 * confusion.accuracy(),
                    test.size());
      held_out_report = line + confusion.format();
    }
  }

  learning::TerrainModel model;
  model.name = p.has("name") ? p.get("name") : toString(tp.classifier);
  model.classes = set.classes;
  model.features = extraction.features;
  model.training = summary;
  model.classifier = classifier;
  const std::string out = p.get("out");
  learning::saveModel(out, model);
  std::printf("train: %s trained in %.2f s", toString(tp.classifier), summary.seconds);
  if (tp.classifier != learning::ClassifierKind::kNearestNeighbor) {
    std::printf(" (%zu epochs, best validation mse %.4f at epoch %d)", report.epochs.size(),
                report.best_validation_mse, report.best_epoch);
  }
  std::printf("\ntrain: model %s, %ju bytes\n%s", out.c_str(),
              static_cast<std::uintmax_t>(std::filesystem::file_size(out)),
              held_out_report.c_str());
  return 0;
}

}  // namespace ir_terrain::tools
