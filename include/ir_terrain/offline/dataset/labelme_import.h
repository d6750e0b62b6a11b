// Labels drawn in LabelMe into a dataset folder: every LabelMe JSON file of a folder rasterised
// (labelme_file.h) into labels/NNNNNN.png of the frame it annotates. `ir_terrain labels import`
// runs it.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ir_terrain/common/class_set.h"

namespace ir_terrain::offline::dataset {

/// The label names LabelMe files use for the classes: the class names (the dataset's, e.g.
/// grass, trees, road) and, for value 0, "unlabelled", "unknown" and labelme's "_background_".
std::map<std::string, int> defaultLabelValues(const common::ClassSet& classes);

/// The name a label value gets in the LabelMe files `labels prelabel` writes: the class names,
/// and "unknown" for 0.
std::map<int, std::string> defaultLabelNames(const common::ClassSet& classes);

/// Adds NAME=CLASS mappings ("grass_tall=grass", "water=0") to a table; CLASS is a class name of
/// `classes`, "unlabelled" or a label value 0..N. Throws InvalidParameter naming the mapping.
void addLabelMappings(const std::vector<std::string>& mappings, const common::ClassSet& classes,
                      std::map<std::string, int>& value_of_label);

struct LabelMeImport {
  int files = 0;                    ///< JSON files imported
  int shapes = 0;                   ///< shapes painted
  int ignored = 0;                  ///< lines, line strips and points left out
  std::vector<std::string> frames;  ///< the frames labelled, in file order
};

/// Imports every *.json of `labelme_dir` into `dataset_dir`/labels. A file annotates the frame
/// its imagePath names (000012.png, ../images/000012.png), or else the frame of its own name.
/// Every file is checked before any label is written: throws FileFormatError or InvalidInput
/// naming the file (and the label) for a file that is not LabelMe JSON, annotates no frame of
/// the dataset, has another image size than its frame, or a label not in `value_of_label`.
LabelMeImport importLabelMe(const std::string& labelme_dir, const std::string& dataset_dir,
                            const std::map<std::string, int>& value_of_label,
                            const std::function<void(int done, int total)>& progress = {});

}  // namespace ir_terrain::offline::dataset
