#include "feature_options.h"

#include <sstream>

#include "ir_terrain/common/errors.h"

namespace ir_terrain::tools {

namespace {

std::string str(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

}  // namespace

features::USurfParams terrainFeatureDefaults() {
  features::USurfParams p;
  p.detector.hessian_threshold = 0.00003f;
  p.detector.octaves = 4;
  p.selection.enabled = true;
  p.selection.cell_size_px = 16;
  p.descriptor.subregions = 3;
  return p;
}

void addFeatureOptions(ArgumentParser& p, const features::USurfParams& d) {
  p.addOption("hessian-threshold", "Fast-Hessian threshold on det(H) (intensities in [0, 1])",
              str(d.detector.hessian_threshold));
  p.addOption("octaves", "octaves of the Fast-Hessian scale space", str(d.detector.octaves));
  p.addOption("layers", "filter sizes per octave", str(d.detector.layers_per_octave));
  p.addOption("sampling-step", "sampling step of the first octave in pixels",
              str(d.detector.initial_sampling_step));
  p.addOption("cell-size", "grid selection: keep the strongest point of each cell of this size",
              str(d.selection.cell_size_px));
  p.addOption("max-features", "keep at most this many of the strongest points (0 = all)",
              str(d.selection.max_features));
  p.addOption("grid",
              "on: keep the strongest point of each cell; off: every point above the "
              "threshold",
              d.selection.enabled ? "on" : "off");
  p.addOption("subregions", "descriptor subregions per side: 3 (36 values) or 4 (64)",
              str(d.descriptor.subregions));
}

features::USurfParams readFeatureOptions(const ArgumentParser& p) {
  features::USurfParams f;
  f.detector.hessian_threshold = static_cast<float>(p.getDouble("hessian-threshold"));
  f.detector.octaves = p.getInt("octaves");
  f.detector.layers_per_octave = p.getInt("layers");
  f.detector.initial_sampling_step = p.getInt("sampling-step");
  const std::string grid = p.get("grid");
  if (grid != "on" && grid != "off") {
    throw UsageError("--grid = '" + grid + "': expected on or off");
  }
  f.selection.enabled = grid == "on";
  f.selection.cell_size_px = p.getInt("cell-size");
  f.selection.max_features = p.getInt("max-features");
  f.descriptor.subregions = p.getInt("subregions");
  try {
    f.validate();
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("invalid feature option: ") + e.what());
  }
  return f;
}

void addTrainingSetOptions(ArgumentParser& p) {
  const offline::training::EditingParams editing;
  p.addOption("min-purity", "drop features whose support holds less of their class (0 = keep)",
              "0.0");
  p.addOption("edit-k", "editing: neighbours looked at (0 = no editing)", str(editing.k));
  p.addOption("edit-min-agreeing", "editing: drop a feature when fewer neighbours agree",
              str(editing.min_agreeing));
}

void readTrainingSetOptions(const ArgumentParser& p,
                            offline::training::ExtractionParams* extraction,
                            offline::training::EditingParams* editing) {
  extraction->features = readFeatureOptions(p);
  extraction->min_label_purity = p.getDouble("min-purity");
  editing->k = p.getInt("edit-k");
  editing->min_agreeing = p.getInt("edit-min-agreeing");
  try {
    extraction->validate();
    if (editing->k > 0) editing->validate();
  } catch (const common::InvalidParameter& e) {
    throw UsageError(std::string("invalid training-set option: ") + e.what());
  }
}

}  // namespace ir_terrain::tools
