#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <random>
#include <sstream>
#include <thread>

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
  nn->train(d, labels, 3);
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
  m.classifier = std::make_shared<MlpClassifier>(mlp, ClassifierKind::kMlpLm, 12, 0.05);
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
  } catch (const common::FileFormatError& e) {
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
  wrong_version.replace(wrong_version.find("version: 4"), 10, "version: 5");
  writeText(path("v5.yml"), wrong_version);
  EXPECT_NE(loadError(path("v5.yml")).find("'version' = 5: this build reads versions 1 to 4"),
            std::string::npos)
      << loadError(path("v5.yml"));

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
  saveModel(path("v3_nn.yml"), nnModel(NeighborSearch::kFlann));
  std::string v1 = slurp(path("v3_nn.yml"));
  v1.replace(v1.find("version: 4"), 10, "version: 1");
  for (const std::string field :
       {"   condensing_margin:", "   search:", "   bound_dims:", "   row_budget:"}) {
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
  std::string no_search = slurp(path("v3_nn.yml"));
  no_search.replace(no_search.find("version: 4"), 10, "version: 2");
  no_search.replace(no_search.find("   search:"), 10, "   serach:");
  writeText(path("v2_no_search.yml"), no_search);
  EXPECT_NE(loadError(path("v2_no_search.yml")).find("'nn.search' is missing"), std::string::npos)
      << loadError(path("v2_no_search.yml"));
}

// The saved NN model with its training set replaced by two descriptors written as text (the
// saved file holds them in base64), the first value of which is `first_value`.
std::string nnWithTextDescriptors(const std::string& saved, const std::string& first_value,
                                  int rows = 2) {
  const size_t at = saved.find("descriptors:");
  const size_t line = saved.rfind('\n', at) + 1;
  const std::string in = saved.substr(line, at - line);
  std::string text = saved.substr(0, line) + in + "descriptors: !!opencv-matrix\n" + in +
                     "   rows: " + std::to_string(rows) + "\n" + in + "   cols: 36\n" + in +
                     "   dt: f\n" + in + "   data: [ " + first_value;
  for (int i = 1; i < 36 * rows; ++i) text += ", 0.5";
  text += " ]\n" + in + "labels: !!opencv-matrix\n" + in + "   rows: " + std::to_string(rows) +
          "\n" + in + "   cols: 1\n" + in + "   dt: i\n" + in + "   data: [ 1";
  for (int i = 1; i < rows; ++i) text += ", 2";
  return text + " ]\n";
}

// `text` with the value of the first `field:` after `after` replaced.
std::string withValue(std::string text, const std::string& field, const std::string& value,
                      const std::string& after = "") {
  const size_t at = text.find(field + ":", text.find(after));
  const size_t start = at + field.size() + 1, end = text.find('\n', at);
  return text.replace(start, end - start, " " + value);
}

TEST(TerrainModel, TruncatedAnywhereIsRefusedNamingTheFile) {
  saveModel(path("whole_mlp.yml"), mlpModel());
  saveModel(path("whole_nn.yml"), nnModel());
  for (const std::string kind : {"mlp", "nn"}) {
    const std::string whole = slurp(path("whole_" + kind + ".yml"));
    // Cut inside the last line the file may still parse (a shorter last number); before it,
    // something is always missing.
    const size_t last_line = whole.rfind('\n', whole.size() - 2);
    const std::string file = path("cut_" + kind + ".yml");
    int cuts = 0;
    for (size_t cut = 0; cut < last_line; cut += kind == "mlp" ? 173 : 457) {
      writeText(file, whole.substr(0, cut));
      const std::string error = loadError(file);
      EXPECT_NE(error.find(file), std::string::npos) << kind << " cut at " << cut << ": " << error;
      ++cuts;
    }
    EXPECT_GT(cuts, 100);
  }
  // A compressed file cut short.
  saveModel(path("whole_nn.yml.gz"), nnModel());
  const std::string gz = slurp(path("whole_nn.yml.gz"));
  for (size_t cut : {gz.size() / 3, gz.size() / 2, gz.size() - 9}) {
    writeText(path("cut_nn.yml.gz"), gz.substr(0, cut));
    EXPECT_NE(loadError(path("cut_nn.yml.gz")).find("cut_nn.yml.gz"), std::string::npos)
        << "cut at " << cut << " of " << gz.size() << ": " << loadError(path("cut_nn.yml.gz"));
  }
}

TEST(TerrainModel, NonFiniteNumbersAreRefusedNamingTheField) {
  saveModel(path("finite_mlp.yml"), mlpModel());
  saveModel(path("finite_nn.yml"), nnModel());
  const std::string mlp = slurp(path("finite_mlp.yml"));
  const std::string nn = slurp(path("finite_nn.yml"));

  writeText(path("text_nn.yml"), nnWithTextDescriptors(nn, "0.25"));
  EXPECT_EQ(loadError(path("text_nn.yml")), "accepted");  // the edit itself is sound
  writeText(path("nan_nn.yml"), nnWithTextDescriptors(nn, ".Nan"));
  EXPECT_NE(loadError(path("nan_nn.yml")).find("'nn.descriptors' holds a NaN or infinite value"),
            std::string::npos)
      << loadError(path("nan_nn.yml"));
  writeText(path("inf_nn.yml"), nnWithTextDescriptors(nn, "-.Inf"));
  EXPECT_NE(loadError(path("inf_nn.yml")).find("'nn.descriptors' holds a NaN or infinite value"),
            std::string::npos)
      << loadError(path("inf_nn.yml"));
  writeText(path("d0_nn.yml"), withValue(nn, "typical_distance", ".Inf"));
  EXPECT_NE(loadError(path("d0_nn.yml")).find("'nn.typical_distance' is not finite"),
            std::string::npos)
      << loadError(path("d0_nn.yml"));

  std::string nan_mean = mlp;
  const size_t data = nan_mean.find("data: [", nan_mean.find("input_mean:"));
  nan_mean.replace(data + 7, nan_mean.find(',', data) - data - 7, " .Nan");
  writeText(path("nan_mean.yml"), nan_mean);
  EXPECT_NE(loadError(path("nan_mean.yml")).find("'mlp.input_mean' holds a NaN"), std::string::npos)
      << loadError(path("nan_mean.yml"));
  writeText(path("nan_threshold.yml"), withValue(mlp, "hessian_threshold", ".Nan"));
  EXPECT_NE(loadError(path("nan_threshold.yml")).find("'features.hessian_threshold' is not finite"),
            std::string::npos)
      << loadError(path("nan_threshold.yml"));
}

TEST(TerrainModel, ImpossibleShapesAreRefusedBeforeAllocating) {
  saveModel(path("shape_mlp.yml"), mlpModel());
  const std::string mlp = slurp(path("shape_mlp.yml"));
  // 36-100000-100000-3 would need 10^10 weights (more than an int counts): refused by comparing
  // with the weights the file holds, before any network is built.
  writeText(path("huge.yml"), withValue(mlp, "layer_sizes", "[ 36, 100000, 100000, 3 ]"));
  EXPECT_NE(loadError(path("huge.yml"))
                .find("'mlp.weights' has 2363 values, the 36-100000-100000-3 network needs "
                      "10004100003"),
            std::string::npos)
      << loadError(path("huge.yml"));
  // Found by fuzz_model_loader: a corrupt column count (a byte 0xae before "83") made OpenCV
  // allocate 16 GiB for the matrix before it counted the values.
  writeText(path("huge_cols.yml"), withValue(mlp, "cols",
                                             "\xae"
                                             "83",
                                             "weights:"));
  EXPECT_NE(loadError(path("huge_cols.yml")).find("'mlp.weights' is not a matrix"),
            std::string::npos)
      << loadError(path("huge_cols.yml"));
  writeText(path("more_cols.yml"), withValue(mlp, "cols", "2000000000", "weights:"));
  EXPECT_NE(loadError(path("more_cols.yml"))
                .find("'mlp.weights' has rows x cols = 1 x 2000000000 but 2363 values"),
            std::string::npos)
      << loadError(path("more_cols.yml"));
  writeText(path("other_shape.yml"), withValue(mlp, "layer_sizes", "[ 36, 20, 40, 3 ]"));
  EXPECT_NE(loadError(path("other_shape.yml"))
                .find("'mlp.weights' has 2363 values, the 36-20-40-3 network needs 1703"),
            std::string::npos)
      << loadError(path("other_shape.yml"));
  EXPECT_THROW(Mlp({36, 100000, 100000, 3}), common::InvalidParameter);
}

TEST(TerrainModel, WrongVersionIsRefusedForEveryKind) {
  TerrainModel rprop = mlpModel();
  rprop.classifier =
      std::make_shared<MlpClassifier>(dynamic_cast<const MlpClassifier&>(*rprop.classifier).mlp(),
                                      ClassifierKind::kMlpRprop, 3, 0.1);
  for (const TerrainModel& model : {nnModel(), mlpModel(), rprop}) {
    saveModel(path("version.yml"), model);
    const std::string text = slurp(path("version.yml"));
    for (const std::string version : {"0", "5", "-1", "1.5", "one"}) {
      writeText(path("version.yml"), withValue(text, "version", version));
      const std::string error = loadError(path("version.yml"));
      EXPECT_NE(error.find("version.yml: field 'version'"), std::string::npos)
          << model.type() << " version " << version << ": " << error;
    }
  }
}

// Version 2 files (before the row budget) load with an exact search.
TEST(TerrainModel, ReadsVersionTwoFilesAsExact) {
  saveModel(path("budget_nn.yml"), nnModel());
  std::string v2 = slurp(path("budget_nn.yml"));
  ASSERT_NE(v2.find("row_budget: 1500"), std::string::npos);
  v2.replace(v2.find("version: 4"), 10, "version: 2");
  const size_t at = v2.find("   row_budget:");
  v2.erase(at, v2.find('\n', at) - at + 1);
  writeText(path("v2_nn.yml"), v2);
  const TerrainModel loaded = loadModel(path("v2_nn.yml"));
  EXPECT_EQ(nnOf(loaded).params().pruned.row_budget, 0);
  EXPECT_EQ(nnOf(loadModel(path("budget_nn.yml"))).params().pruned.row_budget, 1500);
  // In a version 3 file it is required, and checked.
  std::string v3 = slurp(path("budget_nn.yml"));
  writeText(path("v3_no_budget.yml"), withValue(v3, "row_budget", "-5"));
  EXPECT_NE(loadError(path("v3_no_budget.yml")).find("'nn.row_budget'"), std::string::npos)
      << loadError(path("v3_no_budget.yml"));
  v3.replace(v3.find("   row_budget:"), 14, "   row_budegt:");
  writeText(path("v3_no_budget.yml"), v3);
  EXPECT_NE(loadError(path("v3_no_budget.yml")).find("'nn.row_budget' is missing"),
            std::string::npos)
      << loadError(path("v3_no_budget.yml"));
}

// Found by fuzz_model_loader: files whose top level, or a block, is not a map made OpenCV throw
// cv::Exception out of loadModel (the first one is the fuzzer's input, byte for byte).
TEST(TerrainModel, FilesOfAnotherShapeAreRefused) {
  writeText(path("fuzzed.yml"), std::string("%YAML:1.\0\0\x7f\xfc"
                                            "bYVP2oTWj/gqXI+\n   -a=at:",
                                            37));
  EXPECT_NE(loadError(path("fuzzed.yml")).find("fuzzed.yml:"), std::string::npos)
      << loadError(path("fuzzed.yml"));
  writeText(path("sequence.yml"), "%YAML:1.0\n---\n- 1\n- 2\n");
  EXPECT_NE(loadError(path("sequence.yml")).find("sequence.yml: not an ir_terrain model"),
            std::string::npos)
      << loadError(path("sequence.yml"));
  saveModel(path("blocks.yml"), mlpModel());
  const std::string mlp = slurp(path("blocks.yml"));
  writeText(path("mlp_scalar.yml"), mlp.substr(0, mlp.find("mlp:")) + "mlp: 5\n");
  EXPECT_NE(loadError(path("mlp_scalar.yml")).find("field 'mlp' is not a map"), std::string::npos)
      << loadError(path("mlp_scalar.yml"));
}

// Found by fuzz_model_loader: an NN model whose training descriptors are finite but near
// FLT_MAX (9.9585e+36 in the fuzzer's input) loaded, and FLANN then failed an assertion in
// classify(); MLP weights beyond the float range (found by reading, after that) gave NaN
// memberships. Values outside plausible ranges are refused, naming the field.
TEST(TerrainModel, ImplausibleValuesAreRefusedNamingTheField) {
  saveModel(path("range_nn.yml"), nnModel());
  saveModel(path("range_mlp.yml"), mlpModel());
  const std::string nn = slurp(path("range_nn.yml"));
  const std::string mlp = slurp(path("range_mlp.yml"));
  auto refusal = [&](const std::string& name, const std::string& text) {
    writeText(path(name), text);
    return loadError(path(name));
  };
  EXPECT_NE(refusal("huge_descriptor.yml", nnWithTextDescriptors(nn, "9.9585e+36"))
                .find("'nn.descriptors' holds 9.9585e+36, outside the plausible range"),
            std::string::npos)
      << refusal("huge_descriptor.yml", nnWithTextDescriptors(nn, "9.9585e+36"));
  EXPECT_NE(refusal("one_descriptor.yml", nnWithTextDescriptors(nn, "0.5", 1))
                .find("'nn.descriptors' holds 1 descriptor(s): the classifier needs at least 2"),
            std::string::npos)
      << refusal("one_descriptor.yml", nnWithTextDescriptors(nn, "0.5", 1));
  EXPECT_NE(refusal("tiny_d0.yml", withValue(nn, "typical_distance", "1e-300"))
                .find("'nn.typical_distance' holds 1e-300, outside"),
            std::string::npos);
  EXPECT_NE(refusal("tiny_sigma.yml", withValue(nn, "sigma_factor", "1e-300"))
                .find("'nn.sigma_factor' holds 1e-300, outside"),
            std::string::npos);

  std::string huge_weight = mlp;
  const size_t data = huge_weight.find("data: [", huge_weight.find("weights:"));
  huge_weight.replace(data + 7, huge_weight.find(',', data) - data - 7, " 1e300");
  EXPECT_NE(refusal("huge_weight.yml", huge_weight)
                .find("'mlp.weights' holds 1e+300, outside the plausible range [-1e+06, 1e+06]"),
            std::string::npos)
      << refusal("huge_weight.yml", huge_weight);
  std::string tiny_scale = mlp;
  const size_t scale = tiny_scale.find("data: [", tiny_scale.find("input_scale:"));
  tiny_scale.replace(scale + 7, tiny_scale.find(',', scale) - scale - 7, " 1e-300");
  EXPECT_NE(refusal("tiny_scale.yml", tiny_scale).find("'mlp.input_scale' holds 1e-300"),
            std::string::npos)
      << refusal("tiny_scale.yml", tiny_scale);
  // The edits themselves are sound: in range, the same files load.
  EXPECT_EQ(refusal("fine_nn.yml", nnWithTextDescriptors(nn, "-0.9")), "accepted");
  EXPECT_EQ(refusal("fine_d0.yml", withValue(nn, "typical_distance", "0.05")), "accepted");
}

// loadError(), but a load that does not finish within a minute fails the test binary instead of
// hanging it.
std::string loadErrorWithin60s(const std::string& file) {
  auto done = std::make_shared<std::promise<std::string>>();
  std::future<std::string> error = done->get_future();
  std::thread([file, done] { done->set_value(loadError(file)); }).detach();
  if (error.wait_for(std::chrono::seconds(60)) != std::future_status::ready) {
    std::fprintf(stderr, "loadModel(%s) did not return within 60 s\n", file.c_str());
    std::_Exit(1);
  }
  return error.get();
}

// Found by fuzz_model_loader: OpenCV 4.6's parser loops forever on this !!binary block (the
// fuzzer's input, minimised by libFuzzer) and on the others below, so the loader checks the
// text before parsing it (yaml_text_check.h).
TEST(TerrainModel, TextIsCheckedBeforeOpenCVParsesIt) {
  writeText(path("base64_loop.yml"), std::string("%YAML:1.0\n---ormatpt: !!binary |\n"
                                                 "    $ MWkgAgICAgICACAgAAAAA#####   rows: 3\n"
                                                 "\xb2\xb2\xb2\xb2\xb2"
                                                 "0.480, N9/0.P4"));
  EXPECT_NE(loadErrorWithin60s(path("base64_loop.yml"))
                .find("base64_loop.yml:2: the second line must be ---"),
            std::string::npos)
      << loadErrorWithin60s(path("base64_loop.yml"));

  // Two more hangs found by fuzzing, minimised by hand: base64 whose header (the first 24
  // characters) names no element type, after "|" on the key line or on the next.
  for (const std::string block : {"!!binary |CVJP8bPMD/IoGE/w0rfPny8aD99ryk/rg0MP+j8dz9Rofw",
                                  "!!binary |\n   AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA"}) {
    writeText(path("header.yml"), "%YAML:1.0\n---\nformat: " + block + "\n");
    EXPECT_NE(loadErrorWithin60s(path("header.yml")).find("header.yml:3: "), std::string::npos)
        << block << ": " << loadErrorWithin60s(path("header.yml"));
  }

  saveModel(path("text_nn.yml"), nnModel());
  const std::string nn = slurp(path("text_nn.yml"));
  // Text after "---" on its line: a hang found by fuzzing (minimised by deleting bytes).
  writeText(path("after_dashes.yml"), "%YAML:1.0\n---c:x\ny \n-");
  EXPECT_NE(loadErrorWithin60s(path("after_dashes.yml"))
                .find("after_dashes.yml:2: the second line must be ---"),
            std::string::npos)
      << loadErrorWithin60s(path("after_dashes.yml"));
  std::string bad_base64 = nn;
  bad_base64.insert(bad_base64.find('\n', bad_base64.find("data: !!binary")) + 12, "*");
  writeText(path("bad_base64.yml"), bad_base64);
  EXPECT_NE(loadError(path("bad_base64.yml")).find("base64 data holds a character"),
            std::string::npos)
      << loadError(path("bad_base64.yml"));
  std::string nul = nn;
  nul.insert(nul.find("name:"), std::string(1, '\0'));
  writeText(path("nul.yml"), nul);
  EXPECT_NE(loadError(path("nul.yml")).find("nul.yml:6: holds a NUL byte"), std::string::npos)
      << loadError(path("nul.yml"));

  writeText(path("model.xml"),
            "<?xml version=\"1.0\"?>\n<opencv_storage>\n<format>ir_terrain_model</format>\n"
            "</opencv_storage>\n");
  writeText(path("model.json"), "{\n  \"format\": \"ir_terrain_model\"\n}\n");
  for (const std::string name : {"model.xml", "model.json"}) {
    EXPECT_NE(loadError(path(name)).find(name + ": not a model file (model files are YAML text"),
              std::string::npos)
        << loadError(path(name));
  }

  // A compressed file without its last bytes (the gzip trailer): every byte of the model may be
  // there, but the file is not whole.
  saveModel(path("whole.yml.gz"), mlpModel());
  const std::string gz = slurp(path("whole.yml.gz"));
  writeText(path("no_trailer.yml.gz"), gz.substr(0, gz.size() - 4));
  EXPECT_NE(loadError(path("no_trailer.yml.gz")).find("compressed data is truncated or corrupt"),
            std::string::npos)
      << loadError(path("no_trailer.yml.gz"));
  EXPECT_EQ(loadError(path("whole.yml.gz")), "accepted");
}

// `text` without the top-level `field` and the lines below it that are indented deeper (a block
// list or base64 data).
std::string withoutField(std::string text, const std::string& field) {
  const size_t at = text.find("\n" + field + ":");
  if (at == std::string::npos) return text;
  size_t end = text.find('\n', at + 1);
  while (end != std::string::npos && end + 1 < text.size() && text[end + 1] == ' ') {
    end = text.find('\n', end + 1);
  }
  return text.erase(at, end - at);
}

// `text` with a top-level field's value replaced, whatever form (block, flow, base64) it had.
std::string withTopLevelValue(const std::string& text, const std::string& field,
                              const std::string& value) {
  const std::string without = withoutField(text, field);
  const size_t at = without.find("\nfeatures:");
  return without.substr(0, at) + "\n" + field + ": " + value + without.substr(at);
}

// A class set of `n` classes, the first three the method's.
common::ClassSet ownClasses(int n) {
  std::vector<common::TerrainClassInfo> classes;
  for (int i = 1; i <= n; ++i) {
    classes.push_back({i <= 3 ? common::ClassSet::method().name(i) : "own" + std::to_string(i),
                       common::paletteColor(i), i != 2});
  }
  return common::ClassSet(classes);
}

TerrainModel nnModelOf(int n) {
  const cv::Mat d = randomDescriptors(40 * n, 5);
  std::vector<int> labels(d.rows);
  for (int i = 0; i < d.rows; ++i) labels[i] = 1 + i % n;
  auto nn = std::make_shared<NearestNeighborClassifier>();
  nn->train(d, labels, n);
  TerrainModel m;
  m.classes = ownClasses(n);
  m.classifier = nn;
  m.training.kept.assign(n, 40);
  return m;
}

TerrainModel mlpModelOf(int n) {
  Mlp mlp({36, 40, 20, n});
  mlp.initialize(3);
  TerrainModel m;
  m.classes = ownClasses(n);
  m.classifier = std::make_shared<MlpClassifier>(mlp, ClassifierKind::kMlpRprop, 5, 0.1);
  return m;
}

// Version 4: a model of its own classes (2 to 16) keeps their names, colours and ground flags,
// and gives a membership per class.
TEST(TerrainModel, KeepsItsOwnClassSet) {
  for (const int n : {2, 4, 8, 16}) {
    for (const TerrainModel& model : {nnModelOf(n), mlpModelOf(n)}) {
      const std::string file = path("own_" + std::to_string(n) + "_" + model.type() + ".yml");
      saveModel(file, model);
      const TerrainModel loaded = loadModel(file);
      EXPECT_EQ(loaded.classes, model.classes) << file;
      EXPECT_EQ(loaded.classifier->classCount(), n) << file;
      EXPECT_EQ(loaded.training.kept,
                model.training.kept.empty() ? std::vector<int>(n, 0) : model.training.kept);
      cv::Mat memberships;
      loaded.classifier->classify(randomDescriptors(7, 2), memberships);
      EXPECT_EQ(memberships.cols, n) << file;
      expectMembershipsIdentical(model, loaded);
    }
  }
}

TEST(TerrainModel, RefusesClassesThatDisagreeWithItsClassifier) {
  TerrainModel four = nnModelOf(4);
  four.classes = ownClasses(3);
  EXPECT_THROW(saveModel(path("mismatch.yml"), four), common::InvalidInput);
  TerrainModel counts = nnModelOf(4);
  counts.training.kept = {1, 2, 3};
  EXPECT_THROW(saveModel(path("mismatch.yml"), counts), common::InvalidInput);

  saveModel(path("four_mlp.yml"), mlpModelOf(4));
  const std::string mlp = slurp(path("four_mlp.yml"));
  saveModel(path("four_nn.yml"), nnModelOf(4));
  const std::string nn = slurp(path("four_nn.yml"));
  const auto refusal = [&](const std::string& name, const std::string& text) {
    writeText(path(name), text);
    return loadError(path(name));
  };
  // Three names for a four-unit output layer, and for NN labels up to 4.
  EXPECT_NE(
      refusal("names3_mlp.yml", withTopLevelValue(mlp, "class_names", "[ grass, trees, road ]"))
          .find("'class_colors' has 12 values for 3 classes"),
      std::string::npos);
  const std::string three = withTopLevelValue(
      withTopLevelValue(withTopLevelValue(mlp, "class_names", "[ grass, trees, road ]"),
                        "class_colors", "[ 1, 2, 3, 4, 5, 6, 7, 8, 9 ]"),
      "class_ground", "[ 1, 0, 1 ]");
  const std::string three_counted =
      withValue(withValue(three, "extracted", "[ 0, 0, 0 ]"), "kept", "[ 0, 0, 0 ]");
  EXPECT_NE(refusal("three_mlp.yml", three_counted)
                .find("'mlp.layer_sizes' ends with 4 outputs, expected one per class (3)"),
            std::string::npos)
      << refusal("three_mlp.yml", three_counted);
  EXPECT_NE(
      refusal("colour_mlp.yml",
              withTopLevelValue(mlp, "class_colors", "[ 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 300 ]"))
          .find("'class_colors' holds 300"),
      std::string::npos);
  EXPECT_NE(refusal("ground_mlp.yml", withTopLevelValue(mlp, "class_ground", "[ 1, 0, 1 ]"))
                .find("'class_ground' must hold one 0 or 1 per class"),
            std::string::npos);
  EXPECT_NE(
      refusal("name_mlp.yml", withTopLevelValue(mlp, "class_names", "[ grass, trees, road, Pond ]"))
          .find("'class_names' is not a class set"),
      std::string::npos);
  EXPECT_NE(
      refusal("twice_nn.yml", withTopLevelValue(nn, "class_names", "[ grass, trees, road, road ]"))
          .find("'road'"),
      std::string::npos);
  EXPECT_NE(refusal("kept_mlp.yml", withValue(mlp, "kept", "[ 40, 40, 40 ]"))
                .find("'training.kept' must hold one count per class"),
            std::string::npos)
      << refusal("kept_mlp.yml", withValue(mlp, "kept", "[ 40, 40, 40 ]"));
}

// Version 1-3 files hold the method's three classes, and say so.
TEST(TerrainModel, ReadsVersionThreeFilesAsTheMethodsClasses) {
  saveModel(path("method_nn.yml"), nnModel());
  std::string v3 = slurp(path("method_nn.yml"));
  v3.replace(v3.find("version: 4"), 10, "version: 3");
  ASSERT_NE(v3.find("\nclass_colors:"), std::string::npos);
  v3 = withoutField(withoutField(v3, "class_colors"), "class_ground");
  ASSERT_EQ(v3.find("class_colors"), std::string::npos);
  writeText(path("v3_method_nn.yml"), v3);
  const TerrainModel loaded = loadModel(path("v3_method_nn.yml"));
  EXPECT_EQ(loaded.classes, common::ClassSet::method());
  expectMembershipsIdentical(nnModel(), loaded);
  writeText(path("v3_water_nn.yml"),
            withTopLevelValue(v3, "class_names", "[ grass, trees, water ]"));
  EXPECT_NE(loadError(path("v3_water_nn.yml"))
                .find("'class_names' must be [grass, trees, road] in a version 3 file"),
            std::string::npos)
      << loadError(path("v3_water_nn.yml"));
}

}  // namespace
}  // namespace ir_terrain::learning
