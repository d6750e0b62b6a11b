// LabelMe files into a dataset's labels: the rasterisation against labelme's own
// (labelme.utils.shapes_to_label, whose output for the files of test/offline/dataset/labelme/ is
// committed beside them by make_reference.py there), the order of overlapping shapes, and the
// import's refusals, which name the file and the label and write nothing.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "../../core/pipeline/shipped_model.h"
#include "ir_terrain/common/camera_intrinsics.h"
#include "ir_terrain/common/errors.h"
#include "ir_terrain/offline/dataset/dataset.h"
#include "ir_terrain/offline/dataset/label_polygons.h"
#include "ir_terrain/offline/dataset/labelme_file.h"
#include "ir_terrain/offline/dataset/labelme_import.h"
#include "ir_terrain/offline/simulation/drive_simulation.h"
#include "ir_terrain/pipeline/terrain_pipeline.h"

namespace ir_terrain::offline::dataset {
namespace {

namespace fs = std::filesystem;

const fs::path kFiles = fs::path(IR_TERRAIN_SOURCE_DIR) / "test/offline/dataset/labelme";

// A dataset of three blank 64x48 frames, the size the LabelMe files were drawn on.
std::string blankDataset(const std::string& name) {
  const std::string dir = testing::TempDir() + "/" + name;
  fs::remove_all(dir);
  DatasetWriter writer(dir, std::nullopt);
  for (int i = 0; i < 3; ++i) writer.addImage(i, cv::Mat(48, 64, CV_8UC1, cv::Scalar(100)), {});
  return dir;
}

std::string copyOf(const std::string& name, const std::vector<std::string>& files) {
  const fs::path dir = fs::path(testing::TempDir()) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const std::string& f : files) fs::copy_file(kFiles / f, dir / f);
  return dir.string();
}

void writeText(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const common::Error& e) {
    return e.what();
  }
  return "(no error)";
}

// Polygons and rectangles as labelme paints them, pixel for pixel; circles to within a few
// outline pixels (Pillow's ellipse is its own; measured 2026-12-22: 8 pixels of a radius-10
// circle, all on its outline).
TEST(LabelMe, RasterisesAsLabelmesOwnShapesToLabel) {
  const std::map<std::string, int> most_differing = {
      {"overlapping", 0}, {"rectangle_circle", 8}, {"thin_and_edges", 0}};
  for (const auto& [name, allowed] : most_differing) {
    SCOPED_TRACE(name);
    const std::string json = (kFiles / (std::string(name) + ".json")).string();
    const cv::Mat reference = cv::imread((kFiles / (std::string(name) + ".reference.png")).string(),
                                         cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(reference.empty()) << "run make_reference.py in " << kFiles;
    const RasterisedLabels ours = rasteriseLabelMe(
        readLabelMeFile(json), defaultLabelValues(common::ClassSet::method()), json);
    ASSERT_EQ(ours.labels.size(), reference.size());
    cv::Mat differ = ours.labels != reference;
    const int different = cv::countNonZero(differ);
    // A differing pixel off every outline: one whose 3x3 neighbourhood has one label in both.
    int interior = 0;
    for (int r = 0; r < differ.rows; ++r) {
      for (int c = 0; c < differ.cols; ++c) {
        if (!differ.at<std::uint8_t>(r, c)) continue;
        const cv::Rect around =
            cv::Rect(c - 1, r - 1, 3, 3) & cv::Rect(0, 0, differ.cols, differ.rows);
        double lo, hi;
        cv::minMaxLoc(reference(around), &lo, &hi);
        if (lo == hi) ++interior;
      }
    }
    std::printf("%s: %d of %d pixels differ from labelme's (%.2f %%), %d off an outline\n",
                name.c_str(), different, static_cast<int>(reference.total()),
                100.0 * different / reference.total(), interior);
    EXPECT_EQ(interior, 0);
    EXPECT_LE(different, allowed);
  }
}

TEST(LabelMe, LaterShapesPaintOverEarlierOnesAndLinesMarkNoArea) {
  const std::string json = (kFiles / "rectangle_circle.json").string();
  const RasterisedLabels r =
      rasteriseLabelMe(readLabelMeFile(json), defaultLabelValues(common::ClassSet::method()), json);
  EXPECT_EQ(r.ignored, 2) << "the line and the point";
  EXPECT_EQ(r.labels.at<std::uint8_t>(17, 21), 2) << "the small circle over the grass rectangle";
  EXPECT_EQ(r.labels.at<std::uint8_t>(20, 12), 1) << "the grass rectangle";
  EXPECT_EQ(r.labels.at<std::uint8_t>(40, 20), 3) << "the road";
  EXPECT_EQ(r.labels.at<std::uint8_t>(2, 60), 0) << "the point marks nothing";
}

TEST(LabelMe, ImportsEachFileIntoTheLabelsOfItsFrame) {
  const std::string dataset = blankDataset("labelme_dataset");
  const std::string files =
      copyOf("labelme_files", {"overlapping.json", "rectangle_circle.json", "thin_and_edges.json"});
  const LabelMeImport r =
      importLabelMe(files, dataset, defaultLabelValues(common::ClassSet::method()));
  EXPECT_EQ(r.files, 3);
  EXPECT_EQ(r.ignored, 2);
  EXPECT_EQ(r.shapes, 4 + 4 + 4);
  const Dataset d = Dataset::open(dataset);
  for (const auto& [frame, name] :
       {std::pair{"000000", "overlapping"}, std::pair{"000001", "rectangle_circle"},
        std::pair{"000002", "thin_and_edges"}}) {
    const std::string json = (kFiles / (std::string(name) + ".json")).string();
    const cv::Mat expected = rasteriseLabelMe(readLabelMeFile(json),
                                              defaultLabelValues(common::ClassSet::method()), json)
                                 .labels;
    EXPECT_EQ(cv::norm(d.labels(frame), expected, cv::NORM_INF), 0.0) << frame;
  }
}

TEST(LabelMe, MapsALabelNameOfYoursToAClass) {
  const std::string dataset = blankDataset("labelme_mapped");
  const std::string files = copyOf("labelme_mapped_files", {"overlapping.json"});
  std::string text;
  {
    std::ifstream in(fs::path(files) / "overlapping.json");
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  text.replace(text.find("\"grass\""), 7, "\"meadow\"");
  writeText(fs::path(files) / "overlapping.json", text);
  std::map<std::string, int> values = defaultLabelValues(common::ClassSet::method());
  const std::string refused = errorOf([&] { importLabelMe(files, dataset, values); });
  EXPECT_NE(refused.find("overlapping.json: unknown label 'meadow'"), std::string::npos) << refused;
  EXPECT_TRUE(fs::is_empty(fs::path(dataset) / "labels")) << "nothing written";
  addLabelMappings({"meadow=grass"}, common::ClassSet::method(), values);
  EXPECT_EQ(importLabelMe(files, dataset, values).files, 1);
  EXPECT_EQ(Dataset::open(dataset).labels("000000").at<std::uint8_t>(40, 5), 1);
  EXPECT_THROW(addLabelMappings({"meadow"}, common::ClassSet::method(), values),
               common::InvalidParameter);
  EXPECT_THROW(addLabelMappings({"meadow=water"}, common::ClassSet::method(), values),
               common::InvalidParameter);
}

// A dataset of its own classes (classes.yaml): its names are the label names, a name of the
// method's three it lacks is unknown, and --map takes its values.
TEST(LabelMe, TakesTheDatasetsOwnClasses) {
  const std::string dataset = blankDataset("labelme_own_classes");
  std::ofstream(fs::path(dataset) / "classes.yaml")
      << "classes:\n  meadow:\n    value: 1\n  trees:\n    value: 2\n    ground: false\n"
         "  road:\n    value: 3\n  water:\n    value: 4\n";
  const common::ClassSet classes = Dataset::open(dataset).classes();
  ASSERT_EQ(classes.size(), 4);
  const std::string files = copyOf("labelme_own_files", {"overlapping.json"});
  std::map<std::string, int> values = defaultLabelValues(classes);
  const std::string refused = errorOf([&] { importLabelMe(files, dataset, values); });
  EXPECT_NE(refused.find("unknown label 'grass'"), std::string::npos) << refused;
  addLabelMappings({"grass=water"}, classes, values);
  EXPECT_EQ(importLabelMe(files, dataset, values).files, 1);
  const cv::Mat labels = Dataset::open(dataset).labels("000000");
  EXPECT_EQ(labels.at<std::uint8_t>(40, 5), 4) << "grass drawn, mapped to water";
  values = defaultLabelValues(classes);
  addLabelMappings({"grass=4"}, classes, values);
  EXPECT_EQ(values.at("grass"), 4);
  EXPECT_EQ(values.at("meadow"), 1);
  try {
    addLabelMappings({"grass=5"}, classes, values);
    ADD_FAILURE() << "a value above the class count was accepted";
  } catch (const common::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("meadow, trees, road or water"), std::string::npos)
        << e.what();
  }
}

TEST(LabelMe, RefusesBadFilesNamingThemAndWritesNothing) {
  const std::string dataset = blankDataset("labelme_refused");
  auto refusal = [&](const std::string& name, const std::string& text) {
    const fs::path dir = fs::path(testing::TempDir()) / ("labelme_bad_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    fs::copy_file(kFiles / "overlapping.json", dir / "000000.json");
    writeText(dir / (name + ".json"), text);
    const std::string e = errorOf([&] {
      importLabelMe(dir.string(), dataset, defaultLabelValues(common::ClassSet::method()));
    });
    EXPECT_TRUE(fs::is_empty(fs::path(dataset) / "labels")) << name << ": nothing written";
    return e;
  };
  const std::string header = R"({"imagePath": "000001.png", "imageHeight": 48, "imageWidth": 64, )";
  EXPECT_NE(refusal("broken", "{\"shapes\": [").find("broken.json: not a LabelMe JSON file"),
            std::string::npos);
  EXPECT_NE(refusal("wrong_size", R"({"imagePath": "000001.png", "imageHeight": 50, )"
                                  R"("imageWidth": 64, "shapes": []})")
                .find("wrong_size.json: drawn on a 64x50 image, but frame 000001 is 64x48"),
            std::string::npos);
  EXPECT_NE(refusal("two_points", header + R"("shapes": [{"label": "grass", "points": )"
                                           R"([[1, 1], [5, 5]], "shape_type": "polygon"}]})")
                .find("two_points.json: shape 0 ('grass', polygon) has 2 points"),
            std::string::npos);
  EXPECT_NE(refusal("ellipse", header + R"("shapes": [{"label": "grass", "points": )"
                                        R"([[1, 1], [5, 5]], "shape_type": "ellipse"}]})")
                .find("unknown shape_type 'ellipse'"),
            std::string::npos);
  EXPECT_NE(refusal("far", header + R"("shapes": [{"label": "grass", "points": )"
                                    R"([[1, 1], [5, 5], [1e12, 3]], "shape_type": "polygon"}]})")
                .find("far.json: shape 0 ('grass'): point (1000000000000.000000, 3.000000) is far"),
            std::string::npos);
  EXPECT_NE(refusal("000000_again", R"({"imagePath": "000000.png", "imageHeight": 48, )"
                                    R"("imageWidth": 64, "shapes": []})")
                .find("both annotate frame 000000"),
            std::string::npos);
  EXPECT_NE(refusal("nowhere", R"({"imagePath": "IMG_0042.png", "imageHeight": 48, )"
                               R"("imageWidth": 64, "shapes": []})")
                .find("nowhere.json: annotates 'IMG_0042.png', which is not a frame"),
            std::string::npos);
}

TEST(LabelMe, WritesFilesLabelmeAndTheReaderTakeBack) {
  LabelMeFile f;
  f.image_path = "000000.png";
  f.image_width = 64;
  f.image_height = 48;
  f.shapes.push_back({"road", "polygon", {{1.5, 2}, {30, 2}, {20, 40.25}}});
  const std::string path = testing::TempDir() + "/written.json";
  writeLabelMeFile(path, f);
  const LabelMeFile back = readLabelMeFile(path);
  EXPECT_EQ(back.image_path, f.image_path);
  ASSERT_EQ(back.shapes.size(), 1u);
  EXPECT_EQ(back.shapes[0].label, "road");
  EXPECT_EQ(back.shapes[0].points[2], cv::Point2d(20, 40.25));
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"imageData\": null"), std::string::npos) << "labelme needs the key";
}

// Regions inside regions (a tree in a hole of the grass, grass on an island in the tree), a
// thin road, an unknown patch: the polygons paint the image back but at simplified outlines.
TEST(LabelPolygons, PaintTheLabelImageBackInOrder) {
  cv::Mat labels(120, 160, CV_8UC1, cv::Scalar(1));
  cv::rectangle(labels, cv::Rect(0, 0, 160, 30), cv::Scalar(0), cv::FILLED);  // unknown sky
  cv::circle(labels, {60, 70}, 25, cv::Scalar(2), cv::FILLED);
  cv::circle(labels, {60, 70}, 8, cv::Scalar(1), cv::FILLED);
  cv::line(labels, {100, 119}, {150, 40}, cv::Scalar(3), 5);
  cv::rectangle(labels, cv::Rect(120, 90, 12, 9), cv::Scalar(0), cv::FILLED);
  const std::map<int, std::string> names = defaultLabelNames(common::ClassSet::method());
  const std::vector<LabelMeShape> shapes = labelPolygons(labels, names);
  LabelMeFile file;
  file.image_width = labels.cols;
  file.image_height = labels.rows;
  file.shapes = shapes;
  const cv::Mat back =
      rasteriseLabelMe(file, defaultLabelValues(common::ClassSet::method()), "round trip").labels;
  const double agreement = 1.0 - cv::countNonZero(back != labels) / double(labels.total());
  std::printf("%zu polygons paint back %.2f %% of the pixels\n", shapes.size(), 100 * agreement);
  EXPECT_GT(agreement, 0.99);
  EXPECT_EQ(back.at<std::uint8_t>(70, 60), 1) << "the grass island inside the tree";
  EXPECT_EQ(back.at<std::uint8_t>(70, 40), 2) << "the tree inside the grass";
  EXPECT_EQ(back.at<std::uint8_t>(94, 126), 0) << "the unknown patch";
  EXPECT_EQ(back.at<std::uint8_t>(10, 10), 0) << "the sky";
  for (const LabelMeShape& s : shapes) EXPECT_EQ(s.shape_type, "polygon");
}

// The round trip of `labels prelabel` and `labels import` on what a model gives: the shipped
// model's segmentation of two frames of the default drive, as polygons and painted back.
TEST(LabelPolygons, ARoundTripGivesBackAModelsSegmentation) {
  simulation::DriveSimulation sim(simulation::DefaultDrive::params());
  pipeline::TerrainPipeline segmenter(pipeline::test::shippedModel());
  const std::map<int, std::string> names = defaultLabelNames(common::ClassSet::method());
  for (const int index : {0, 120}) {
    cv::Mat image, truth;
    common::StampedPose pose;
    sim.renderFrame(index, image, truth, pose);
    pipeline::FrameResult result;
    segmenter.process(image, result);
    const cv::Mat& labels = result.segmentation.labels;
    LabelMeFile file;
    file.image_width = labels.cols;
    file.image_height = labels.rows;
    file.shapes = labelPolygons(labels, names);
    const std::string path = testing::TempDir() + "/prelabel.json";
    writeLabelMeFile(path, file);
    const cv::Mat back = rasteriseLabelMe(readLabelMeFile(path),
                                          defaultLabelValues(common::ClassSet::method()), path)
                             .labels;
    const double agreement = 1.0 - cv::countNonZero(back != labels) / double(labels.total());
    std::printf("frame %d: %zu polygons paint back %.2f %% of the segmentation\n", index,
                file.shapes.size(), 100 * agreement);
    EXPECT_GT(agreement, 0.98) << "frame " << index;
  }
}

}  // namespace
}  // namespace ir_terrain::offline::dataset
