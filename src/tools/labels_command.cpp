// `ir_terrain labels import`: labels drawn in LabelMe into a dataset folder
// (offline/dataset/labelme_import.h).
#include <cstdio>
#include <memory>
#include <string>

#include "argument_parser.h"
#include "commands.h"
#include "ir_terrain/common/errors.h"
#ifdef IR_TERRAIN_WITH_LABELME
#include <filesystem>

#include "ir_terrain/learning/terrain_model.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/dataset/label_polygons.h"
#include "ir_terrain/offline/dataset/labelme_file.h"
#include "ir_terrain/offline/dataset/labelme_import.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"
#endif
#include "progress_bar.h"

namespace ir_terrain::tools {
namespace {

int runImport(const Arguments& args) {
  ArgumentParser p("labels import",
                   "Rasterises the LabelMe JSON files of a folder into the dataset's labels/, as\n"
                   "labelme's own tools do: shapes in order, later ones over earlier ones;\n"
                   "polygons, rectangles and circles (lines and points mark no area: left out).\n"
                   "Label names: the dataset's classes (classes.yaml; without one grass, trees,\n"
                   "road); unlabelled, unknown, _background_ for 0.");
  p.addOption("labelme", "the folder of LabelMe JSON files (one per frame)", "");
  p.addOption("dataset", "the dataset folder whose labels/ they fill", "");
  p.addRepeated("map",
                "NAME=CLASS: a label name of yours for a class of the dataset (e.g. grass, "
                "unlabelled) or a label value, e.g. --map tall_grass=grass");
  if (!p.parse(args)) {
    std::printf("%s", p.usage().c_str());
    return 0;
  }
#ifndef IR_TERRAIN_WITH_LABELME
  throw UsageError(
      "ir_terrain labels import: reading LabelMe's JSON needs nlohmann-json (Debian's "
      "nlohmann-json3-dev), which this build did not find");
#else
  const common::ClassSet classes = offline::dataset::Dataset::open(p.get("dataset")).classes();
  std::map<std::string, int> values = offline::dataset::defaultLabelValues(classes);
  try {
    offline::dataset::addLabelMappings(p.getAll("map"), classes, values);
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("ir_terrain labels import: ") + e.what());
  }
  std::unique_ptr<ProgressBar> progress;
  const offline::dataset::LabelMeImport r = offline::dataset::importLabelMe(
      p.get("labelme"), p.get("dataset"), values, [&](int done, int total) {
        if (!progress) progress = std::make_unique<ProgressBar>("import", total);
        progress->update(done);
      });
  if (progress) progress->finish();
  std::printf("labels import: %d files, %d shapes -> %s/labels\n", r.files, r.shapes,
              p.get("dataset").c_str());
  if (r.ignored > 0) {
    std::printf("labels import: %d lines, line strips or points left out (they mark no area)\n",
                r.ignored);
  }
  return 0;
#endif
}

int runPrelabel(const Arguments& args) {
  ArgumentParser p("labels prelabel",
                   "Writes a LabelMe JSON file of a model's segmentation for every frame of a\n"
                   "dataset (one polygon per region, simplified; 'unknown' where the model was\n"
                   "not sure), to correct in labelme and bring back with `labels import`.");
  p.addOption("dataset", "the dataset folder", "");
  p.addOption("model", "a model file (config/models/*.yml[.gz])", "");
  p.addOption("out", "the folder for the JSON files (NNNNNN.json)", "");
  p.addOption("split", "the frames: all, train, test, or a list file", "all");
  p.addOption("epsilon", "the largest distance of a simplified outline from the region, px", "1.5");
  p.addOption("min-area", "regions of fewer pixels are left to the region around them", "24");
  p.addFlag("overwrite", "replace JSON files in --out (corrections made in labelme are lost)");
  if (!p.parse(args)) {
    std::printf("%s", p.usage().c_str());
    return 0;
  }
#ifndef IR_TERRAIN_WITH_LABELME
  throw UsageError(
      "ir_terrain labels prelabel: writing LabelMe's JSON needs nlohmann-json (Debian's "
      "nlohmann-json3-dev), which this build did not find");
#else
  namespace fs = std::filesystem;
  offline::dataset::LabelPolygonParams params;
  params.epsilon_px = p.getDouble("epsilon");
  params.min_area_px = p.getDouble("min-area");
  if (!(params.epsilon_px >= 0) || !(params.min_area_px >= 0)) {
    throw UsageError("ir_terrain labels prelabel: --epsilon and --min-area must be >= 0");
  }
  const offline::dataset::Dataset dataset = offline::dataset::Dataset::open(p.get("dataset"));
  const std::vector<std::string> frames =
      p.get("split") == "all" ? dataset.frames() : dataset.split(p.get("split"));
  const auto model =
      std::make_shared<const learning::TerrainModel>(learning::loadModel(p.get("model")));
  pipeline::TerrainPipelineParams pipeline_params;
  pipeline_params.hold_frozen_frames = false;  // every frame on its own, repeats too
  pipeline::TerrainPipeline segmenter(model, pipeline_params);
  // The model's class names: `labels import` maps them to the dataset's classes (classes.yaml),
  // which may add classes the model does not know for people to draw.
  const std::map<int, std::string> names = offline::dataset::defaultLabelNames(model->classes);
  const fs::path out(p.get("out"));
  for (const std::string& frame : frames) {
    if (!p.getFlag("overwrite") && fs::exists(out / (frame + ".json"))) {
      throw UsageError("ir_terrain labels prelabel: " + (out / (frame + ".json")).string() +
                       " exists (corrected in labelme?): --overwrite replaces it");
    }
  }
  fs::create_directories(out);
  ProgressBar progress("prelabel", static_cast<int>(frames.size()));
  pipeline::FrameResult result;
  size_t shapes = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    segmenter.process(dataset.image(frames[i]), result);
    offline::dataset::LabelMeFile file;
    // labelme opens the image from the JSON's folder.
    file.image_path =
        fs::relative(fs::absolute(fs::path(dataset.dir()) / "images" / (frames[i] + ".png")),
                     fs::absolute(out))
            .string();
    file.image_width = result.segmentation.labels.cols;
    file.image_height = result.segmentation.labels.rows;
    file.shapes = offline::dataset::labelPolygons(result.segmentation.labels, names, params);
    shapes += file.shapes.size();
    offline::dataset::writeLabelMeFile((out / (frames[i] + ".json")).string(), file);
    progress.update(static_cast<int>(i + 1));
  }
  progress.finish();
  std::printf(
      "labels prelabel: %zu frames, %zu shapes -> %s (labelme %s --nodata; then labels "
      "import --labelme %s --dataset %s)\n",
      frames.size(), shapes, out.c_str(), out.c_str(), out.c_str(), dataset.dir().c_str());
  return 0;
#endif
}

}  // namespace

int runLabels(const Arguments& args) {
  const std::string usage =
      "usage: ir_terrain labels import --labelme DIR --dataset DIR [--map NAME=CLASS ...]\n"
      "       ir_terrain labels prelabel --dataset DIR --model MODEL --out DIR";
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    std::printf("%s\n", usage.c_str());
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "import") return runImport(Arguments(args.begin() + 1, args.end()));
  if (args[0] == "prelabel") return runPrelabel(Arguments(args.begin() + 1, args.end()));
  throw UsageError("ir_terrain labels: unknown subcommand '" + args[0] + "'\n" + usage);
}

}  // namespace ir_terrain::tools
