#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/learning/mlp_classifier.h"
#include "ir_terrain/learning/nearest_neighbor_classifier.h"
#include "ir_terrain/learning/terrain_model.h"

namespace ir_terrain::learning {
namespace {

cv::Mat randomDescriptors(int rows, std::uint32_t seed) {
  cv::Mat d(rows, 36, CV_32F);
  cv::RNG rng(seed);
  rng.fill(d, cv::RNG::UNIFORM, 0.0, 1.0);
  return d;
}

TerrainModel nnModel(NeighborSearch search = NeighborSearch::kExact) {
  const cv::Mat d = randomDescriptors(300, 1);
  std::vector<int> labels(300);
  for (int i = 0; i < 300; ++i) labels[i] = 1 + i % 3;
  NearestNeighborParams params;
  params.search = search;
  auto nn = std::make_shared<NearestNeighborClassifier>(params);
  nn->train(d, labels);
  TerrainModel m;
  m.name = "test-nn";
  m.classifier = nn;
  m.training.frames = 3;
  m.training.kept = {100, 100, 100};
  m.training.condensing_margin = 0.25;
  return m;
}

const NearestNeighborClassifier& nnOf(const TerrainModel& m) {
  return dynamic_cast<const NearestNeighborClassifier&>(*m.classifier);
}

TerrainModel mlpModel() {
  Mlp mlp({36, 40, 20, 3});
  mlp.initialize(7);
  TerrainModel m;
  m.classifier = std::make_shared<MlpClassifier>(mlp, "lm", 12, 0.05);
  return m;
}

std::string path(const std::string& name) {
  return testing::TempDir() + "/" + name;
}

std::string slurp(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void expectMembershipsIdentical(const TerrainModel& a, const TerrainModel& b) {
  const cv::Mat queries = randomDescriptors(500, 99);
  cv::Mat ma, mb;
  a.classifier->classify(queries, ma);
  b.classifier->classify(queries, mb);
  ASSERT_EQ(ma.size(), mb.size());
  EXPECT_EQ(cv::norm(ma, mb, cv::NORM_INF), 0.0);
}

TEST(TerrainModel, SavedAndLoadedGivesIdenticalMemberships) {
  for (const TerrainModel& model : {nnModel(), mlpModel()}) {
    const std::string file = path("model_" + model.type() + ".yml");
    saveModel(file, model);
    const TerrainModel loaded = loadModel(file);
    EXPECT_EQ(loaded.type(), model.type());
    EXPECT_EQ(loaded.features.descriptor.subregions, 3);
    expectMembershipsIdentical(model, loaded);
  }
  // Compressed files work the same way.
  saveModel(path("model.yml.gz"), nnModel());
  expectMembershipsIdentical(nnModel(), loadModel(path("model.yml.gz")));
  EXPECT_EQ(loadModel(path("model_nn.yml")).name, "test-nn");
  // The NN's search and the condensing margin are kept.
  const TerrainModel exact = loadModel(path("model_nn.yml"));
  EXPECT_EQ(nnOf(exact).params().search, NeighborSearch::kExact);
  EXPECT_EQ(exact.training.condensing_margin, 0.25);
  saveModel(path("model_flann.yml"), nnModel(NeighborSearch::kFlann));
  const TerrainModel flann = loadModel(path("model_flann.yml"));
  EXPECT_EQ(nnOf(flann).params().search, NeighborSearch::kFlann);
  expectMembershipsIdentical(nnModel(NeighborSearch::kFlann), flann);
}

std::string loadError(const std::string& file) {
  try {
    loadModel(file);
  } catch (const FileFormatError& e) {
    return e.what();
  }
  return "accepted";
}

void writeText(const std::string& file, const std::string& text) {
  std::ofstream(file) << text;
}

TEST(TerrainModel, RefusesBrokenFilesWithClearMessages) {
  saveModel(path("good_mlp.yml"), mlpModel());
  saveModel(path("good_nn.yml"), nnModel());
  const std::string mlp = slurp(path("good_mlp.yml"));
  const std::string nn = slurp(path("good_nn.yml"));

  writeText(path("truncated.yml"), mlp.substr(0, mlp.size() / 2));
  EXPECT_NE(loadError(path("truncated.yml")).find("truncated.yml"), std::string::npos);
  EXPECT_NE(loadError(path("truncated.yml")), "accepted");

  writeText(path("empty.yml"), "");
  EXPECT_NE(loadError(path("empty.yml")).find("empty"), std::string::npos);

  std::string wrong_version = mlp;
  wrong_version.replace(wrong_version.find("version: 2"), 10, "version: 3");
  writeText(path("v3.yml"), wrong_version);
  EXPECT_NE(loadError(path("v3.yml")).find("'version' = 3: this build reads versions 1 to 2"),
            std::string::npos)
      << loadError(path("v3.yml"));

  std::string bad_search = nn;
  bad_search.replace(bad_search.find("search: exact"), 13, "search: kdtree");
  writeText(path("bad_search.yml"), bad_search);
  EXPECT_NE(loadError(path("bad_search.yml")).find("'nn.search'"), std::string::npos)
      << loadError(path("bad_search.yml"));

  std::string nan_weight = mlp;
  const size_t data = nan_weight.find("data: [", nan_weight.find("weights:"));
  nan_weight.replace(data + 7, 0, ".Nan, ");
  nan_weight.replace(nan_weight.find("cols: ", nan_weight.find("weights:")), 10, "cols: 2364");
  writeText(path("nan.yml"), nan_weight);
  EXPECT_NE(loadError(path("nan.yml")).find("mlp.weights"), std::string::npos)
      << loadError(path("nan.yml"));

  std::string bad_type = nn;
  bad_type.replace(bad_type.find("type: nn"), 8, "type: svm");
  writeText(path("svm.yml"), bad_type);
  EXPECT_NE(loadError(path("svm.yml")).find("'type'"), std::string::npos);

  std::string inconsistent = nn;
  inconsistent.replace(inconsistent.find("descriptor_size: 36"), 19, "descriptor_size: 64");
  writeText(path("inconsistent.yml"), inconsistent);
  EXPECT_NE(loadError(path("inconsistent.yml")).find("features.descriptor_size"), std::string::npos)
      << loadError(path("inconsistent.yml"));

  std::string no_labels = nn;
  no_labels.replace(no_labels.find("labels:"), 7, "lables:");
  writeText(path("nolabels.yml"), no_labels);
  EXPECT_NE(loadError(path("nolabels.yml")).find("'nn.labels' is missing"), std::string::npos)
      << loadError(path("nolabels.yml"));

  writeText(path("other.yml"), "%YAML:1.0\n---\nfoo: 1\n");
  EXPECT_NE(loadError(path("other.yml")).find("not an ir_terrain model"), std::string::npos);
  EXPECT_NE(loadError(path("missing.yml")).find("does not exist"), std::string::npos);
}

// Version 1 files (before condensing and the exact search) still load: not condensed, FLANN.
TEST(TerrainModel, ReadsVersionOneFiles) {
  saveModel(path("v2_nn.yml"), nnModel(NeighborSearch::kFlann));
  std::string v1 = slurp(path("v2_nn.yml"));
  v1.replace(v1.find("version: 2"), 10, "version: 1");
  for (const std::string field : {"   condensing_margin:", "   search:", "   bound_dims:"}) {
    const size_t at = v1.find(field);
    ASSERT_NE(at, std::string::npos) << field;
    v1.erase(at, v1.find('\n', at) - at + 1);
  }
  writeText(path("v1_nn.yml"), v1);
  const TerrainModel loaded = loadModel(path("v1_nn.yml"));
  EXPECT_EQ(nnOf(loaded).params().search, NeighborSearch::kFlann);
  EXPECT_EQ(loaded.training.condensing_margin, -1);
  expectMembershipsIdentical(nnModel(NeighborSearch::kFlann), loaded);
  // In a version 2 file the new fields are required.
  std::string no_search = slurp(path("v2_nn.yml"));
  no_search.replace(no_search.find("   search:"), 10, "   serach:");
  writeText(path("v2_no_search.yml"), no_search);
  EXPECT_NE(loadError(path("v2_no_search.yml")).find("'nn.search' is missing"), std::string::npos)
      << loadError(path("v2_no_search.yml"));
}

}  // namespace
}  // namespace ir_terrain::learning
