// `ir_terrain evaluate`: the method's table of per-image error rates (mean, std, min, max) for
// each model on the training and test frames, confusion matrices, and per-frame pictures.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "argument_parser.h"
#include "commands.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/evaluation/confusion_matrix.h"
#include "ir_terrain/offline/evaluation/segmentation_evaluation.h"
#include "ir_terrain/offline/evaluation/tracking_evaluation.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#include "progress_bar.h"

namespace fs = std::filesystem;

namespace ir_terrain::tools {

namespace {

struct SplitResult {
  offline::evaluation::ErrorStatistics stats;
  offline::evaluation::ConfusionMatrix confusion;
  double ms_per_frame = 0;
};

// A model's predictions are label values of its class set: scoring them against a dataset
// labelled with other classes would compare values that mean different things.
void requireDatasetClasses(const std::string& file, const learning::TerrainModel& model,
                           const offline::dataset::Dataset& dataset) {
  if (model.classes.names() != dataset.classes().names()) {
    throw common::InvalidInput(file + ": the model knows the classes " +
                               model.classes.listOfNames() + " (label values 1-" +
                               std::to_string(model.classes.size()) + "), but " + dataset.dir() +
                               " is labelled with " + dataset.classes().listOfNames() +
                               " (classes.yaml): evaluate a model trained on this class set");
  }
}

std::string jsonNumber(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.4f", v);
  return buffer;
}

}  // namespace

int runEvaluate(const Arguments& args) {
  ArgumentParser p(
      "evaluate",
      "Runs features, classification and segmentation on every frame of a split and\n"
      "reports the per-image error (wrong / labelled pixels, unknown counts as wrong)\n"
      "as mean, std, min and max per model and split, with coverage, confusion\n"
      "matrices (text and PNG), a PNG per frame, and summary.json.");
  p.addOption("dataset", "dataset folder", "");
  p.addRepeated("model", "model file (repeatable)");
  p.addRepeated("split", "train, test or a list file (repeatable; default: train and test)");
  p.addOption("out", "output folder", "");
  segmentation::SegmentationParams defaults;
  p.addOption("radius", "segmentation radius r in pixels", std::to_string(defaults.radius_px));
  p.addOption("sigma", "segmentation Gaussian sigma in pixels", std::to_string(defaults.sigma_px));
  p.addOption("threshold", "segmentation threshold t on the winning membership",
              std::to_string(defaults.threshold));
  p.addOption("grid-factor", "segmentation grid step in pixels",
              std::to_string(defaults.grid_factor));
  p.addFlag("no-frames", "skip the per-frame PNGs");
  p.addFlag("tracking",
            "evaluate tracking instead (first --model, every frame in order, needs camera.yaml "
            "and poses.txt): blinking with and without tracking, motion and prediction errors; "
            "writes tracking.json, tracking.txt and plots");
  p.addOption("max-frames", "tracking: at most this many frames from the start (0 = all)", "0");
  const tracking::TrackingParams tracking_defaults;
  p.addOption("search-radius", "tracking: matching search radius in pixels",
              std::to_string(tracking_defaults.matching.search_radius_px));
  p.addOption("estimator", "tracking: ransac, usac_magsac or usac_default",
              toString(tracking_defaults.geometry.estimator));
  p.addFlag("no-transfer", "tracking: matched features do not take over memberships");
  p.addFlag("no-skip", "tracking: classify tracked features again");
  if (!p.parse(args)) {
    std::fputs(p.usage().c_str(), stdout);
    return 0;
  }
  const std::vector<std::string> model_files = p.getAll("model");
  if (model_files.empty()) throw UsageError("ir_terrain evaluate: --model is required");
  std::vector<std::string> splits = p.getAll("split");
  if (splits.empty()) splits = {"train", "test"};
  pipeline::TerrainPipelineParams params;
  params.segmentation.radius_px = p.getDouble("radius");
  params.segmentation.sigma_px = p.getDouble("sigma");
  params.segmentation.threshold = p.getDouble("threshold");
  params.segmentation.grid_factor = p.getInt("grid-factor");
  params.tracking.matching.search_radius_px = p.getDouble("search-radius");
  params.tracking.transfer_memberships = !p.getFlag("no-transfer");
  params.tracking.skip_classifier = !p.getFlag("no-skip");
  try {
    params.tracking.geometry.estimator = tracking::robustEstimatorFromString(p.get("estimator"));
    params.validate();
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("ir_terrain evaluate: ") + e.what());
  }

  const offline::dataset::Dataset dataset = offline::dataset::Dataset::open(p.get("dataset"));
  const fs::path out = p.get("out");
  fs::create_directories(out);
  std::vector<std::pair<std::string, std::shared_ptr<const learning::TerrainModel>>> models;
  std::map<std::string, int> seen;
  for (const auto& file : model_files) {
    auto model = std::make_shared<learning::TerrainModel>(learning::loadModel(file));
    requireDatasetClasses(file, *model, dataset);
    std::string key = model->name.empty() ? model->type() : model->name;
    if (seen[key]++) key += "-" + std::to_string(seen[key]);
    models.emplace_back(key, model);
  }

  if (p.getFlag("tracking")) {
    const int max_frames = p.getInt("max-frames");
    const int total =
        2 * static_cast<int>(max_frames > 0 ? std::min<size_t>(max_frames, dataset.frames().size())
                                            : dataset.frames().size());
    ProgressBar bar("tracking", total);
    const offline::evaluation::TrackingEvaluation e =
        offline::evaluation::evaluateTracking(dataset, models.front().second, params, max_frames,
                                              [&](int done, int) { bar.update(done); });
    bar.finish();
    const std::string text = offline::evaluation::trackingText(e);
    std::fputs(text.c_str(), stdout);
    std::ofstream(out / "tracking.txt") << text;
    std::ofstream(out / "tracking.json") << offline::evaluation::trackingJson(e);
    cv::imwrite((out / "tracking_blinking.png").string(),
                offline::evaluation::plotSeries(
                    {e.blink_off_series, e.blink_on_series}, {"tracking off", "tracking on"},
                    "blinking: share of stable pixels whose label changed", "share"));
    cv::imwrite(
        (out / "tracking_prediction.png").string(),
        offline::evaluation::plotSeries(
            {e.baseline_px_series, e.px_err_series}, {"previous position", "predicted position"},
            "median distance of matched features from where they were expected", "px"));
    std::printf("evaluate: tracking results in %s (tracking.json, tracking.txt, *.png)\n",
                out.string().c_str());
    return 0;
  }

  std::map<std::string, std::map<std::string, SplitResult>> results;
  for (const auto& [key, model] : models) {
    pipeline::TerrainPipeline pipeline(model, params);
    for (const auto& split : splits) {
      const std::vector<std::string> frames = dataset.split(split);
      const fs::path dir = out / key / fs::path(split).stem();
      if (!p.getFlag("no-frames")) fs::create_directories(dir / "frames");
      fs::create_directories(dir);
      ProgressBar bar(key + " " + split, static_cast<int>(frames.size()));
      std::vector<offline::evaluation::ImageScore> scores;
      SplitResult& result = results[key][split];
      result.confusion = offline::evaluation::ConfusionMatrix(dataset.classes());
      pipeline::FrameResult frame_result;
      double total_ms = 0;
      std::ofstream per_frame(dir / "per_frame.csv");
      per_frame << "frame,error,coverage,covered_error,features\n";
      for (size_t i = 0; i < frames.size(); ++i) {
        const cv::Mat image = dataset.image(frames[i]);
        const cv::Mat truth = dataset.labels(frames[i]);
        pipeline.process(image, frame_result);
        total_ms += frame_result.times.total();
        offline::evaluation::ImageScore score =
            offline::evaluation::scoreSegmentation(truth, frame_result.segmentation.labels);
        score.frame = frames[i];
        scores.push_back(score);
        result.confusion.addImages(truth, frame_result.segmentation.labels);
        per_frame << frames[i] << "," << score.error << "," << score.coverage << ","
                  << score.covered_error << "," << frame_result.keypoints.size() << "\n";
        if (!p.getFlag("no-frames")) {
          char caption[64];
          std::snprintf(caption, sizeof(caption), "%s  error %.1f%%", frames[i].c_str(),
                        100 * score.error);
          cv::imwrite((dir / "frames" / (frames[i] + ".png")).string(),
                      offline::evaluation::drawSegmentationComparison(
                          frame_result.image8, truth, frame_result.segmentation.labels,
                          dataset.classes(), caption));
        }
        char note[48];
        std::snprintf(note, sizeof(note), "error %.1f%%", 100 * score.error);
        bar.update(static_cast<int>(i) + 1, note);
      }
      bar.finish();
      result.stats = offline::evaluation::summarizeScores(scores);
      result.ms_per_frame = total_ms / std::max<size_t>(1, frames.size());
      std::ofstream(dir / "confusion.txt") << result.confusion.format();
      cv::imwrite((dir / "confusion.png").string(),
                  result.confusion.draw(key + ", " + split + ": pixel confusion"));
    }
  }

  std::ostringstream table;
  table << "per-image error in % (unknown counts as wrong), " << params.segmentation.radius_px
        << " px radius, sigma " << params.segmentation.sigma_px << " px, threshold "
        << params.segmentation.threshold << "\n";
  char line[256];
  std::snprintf(line, sizeof(line), "%-12s %-6s %6s %7s %7s %7s %7s %9s %8s %8s\n", "classifier",
                "split", "frames", "mean", "std", "min", "max", "coverage", "cov.err", "ms/frame");
  table << line;
  for (const auto& [key, model] : models) {
    for (const auto& split : splits) {
      const SplitResult& r = results[key][split];
      std::snprintf(line, sizeof(line),
                    "%-12s %-6s %6d %7.2f %7.2f %7.2f %7.2f %9.2f %8.2f %8.1f\n", key.c_str(),
                    split.c_str(), r.stats.images, r.stats.mean, r.stats.std, r.stats.min,
                    r.stats.max, r.stats.coverage, r.stats.covered_error, r.ms_per_frame);
      table << line;
    }
  }
  std::fputs(table.str().c_str(), stdout);
  std::ofstream(out / "summary.txt") << table.str();

  std::ofstream json(out / "summary.json");
  json << "{\n";
  for (size_t m = 0; m < models.size(); ++m) {
    const std::string& key = models[m].first;
    json << "  \"" << key << "\": {";
    for (size_t s = 0; s < splits.size(); ++s) {
      const SplitResult& r = results[key][splits[s]];
      json << (s ? ", " : "") << "\"" << fs::path(splits[s]).stem().string() << "\": {"
           << "\"mean\": " << jsonNumber(r.stats.mean) << ", \"std\": " << jsonNumber(r.stats.std)
           << ", \"min\": " << jsonNumber(r.stats.min) << ", \"max\": " << jsonNumber(r.stats.max)
           << ", \"coverage\": " << jsonNumber(r.stats.coverage)
           << ", \"covered_error\": " << jsonNumber(r.stats.covered_error)
           << ", \"frames\": " << r.stats.images << ", \"recall\": {";
      // Per class: a class can vanish behind a good mean.
      for (int c = 1; c <= dataset.classes().size(); ++c) {
        json << (c > 1 ? ", " : "") << "\"" << dataset.classes().name(c)
             << "\": " << jsonNumber(r.confusion.recall(c));
      }
      json << "}"
           << ", \"ms_per_frame\": " << jsonNumber(r.ms_per_frame) << "}";
    }
    json << "}" << (m + 1 < models.size() ? "," : "") << "\n";
  }
  json << "}\n";
  std::printf("evaluate: results in %s (summary.txt, summary.json, <model>/<split>/)\n",
              out.string().c_str());
  return 0;
}

}  // namespace ir_terrain::tools
