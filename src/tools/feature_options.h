// Command-line options of the U-SURF settings, shared by every command that extracts features
// (train, analyze, features, evaluate), so that they are spelled and checked the same way.
#pragma once

#include "argument_parser.h"
#include "ir_terrain/features/usurf.h"
#include "ir_terrain/offline/training/training_set.h"

namespace ir_terrain::tools {

/// Declares --hessian-threshold, --octaves, --layers, --sampling-step, --cell-size,
/// --max-features, --grid and --subregions with the given defaults.
void addFeatureOptions(ArgumentParser& parser, const features::USurfParams& defaults);

/// Reads them back; throws UsageError naming the option for an invalid value.
features::USurfParams readFeatureOptions(const ArgumentParser& parser);

/// Declares --min-purity, --edit-k and --edit-min-agreeing: how a training set is labelled and
/// edited (train and analyze build it the same way).
void addTrainingSetOptions(ArgumentParser& parser);

/// Reads the feature and training-set options; throws UsageError naming the option.
void readTrainingSetOptions(const ArgumentParser& parser,
                            offline::training::ExtractionParams* extraction,
                            offline::training::EditingParams* editing);

/// The settings the method uses on IR terrain: a low threshold, then the strongest point of
/// each 16 px cell.
features::USurfParams terrainFeatureDefaults();

}  // namespace ir_terrain::tools
