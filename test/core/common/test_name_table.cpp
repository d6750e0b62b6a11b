// The names of the enums at the edges: each name reads back as its enumerator, and a text that
// is no name is refused with a message that names it and the accepted names.
#include <gtest/gtest.h>

#include <string>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/common/name_table.h"
#include "ir_terrain/learning/nearest_neighbor_classifier.h"
#include "ir_terrain/learning/terrain_classifier.h"
#include "ir_terrain/pipeline/gain_control.h"
#include "ir_terrain/tracking/relative_pose.h"
#include "ir_terrain/tracking/terrain_tracker.h"

namespace ir_terrain::common {
namespace {

enum class Colour { kRed, kGreen, kBlue };
constexpr NameTable<Colour, 3> kColourNames = {{
    {Colour::kRed, "red"},
    {Colour::kGreen, "green"},
    {Colour::kBlue, "blue"},
}};

TEST(NameTable, ReadsBothWaysAndListsTheNames) {
  EXPECT_STREQ(nameOf(kColourNames, Colour::kGreen), "green");
  EXPECT_STREQ(nameOf(kColourNames, static_cast<Colour>(7)), "unknown");
  EXPECT_EQ(findNamed(kColourNames, "blue"), Colour::kBlue);
  EXPECT_FALSE(findNamed(kColourNames, "Blue").has_value());
  EXPECT_FALSE(findNamed(kColourNames, "").has_value());
  EXPECT_EQ(listOfNames(kColourNames), "red, green or blue");
  EXPECT_EQ(listOfNames(kColourNames, "\"", ", "), "\"red\", \"green\", \"blue\"");
}

// The message of a refused name, or "" when it was accepted.
template <typename Parse>
std::string refusal(Parse parse, const std::string& text) {
  try {
    parse(text);
  } catch (const InvalidParameter& e) {
    return e.what();
  }
  return "";
}

TEST(NameTable, TrackingStatesRoundTrip) {
  using tracking::TrackingState;
  for (tracking::TrackingState s :
       {tracking::TrackingState::kOff, tracking::TrackingState::kInitializing,
        tracking::TrackingState::kTracking, tracking::TrackingState::kCoasting,
        tracking::TrackingState::kLost, tracking::TrackingState::kReset,
        tracking::TrackingState::kFrozen}) {
    EXPECT_EQ(tracking::trackingStateFromString(toString(s)), s) << toString(s);
  }
  EXPECT_STREQ(toString(tracking::TrackingState::kCoasting), "coasting");
  EXPECT_EQ(refusal(tracking::trackingStateFromString, "running"),
            "tracking state 'running': expected off, initializing, tracking, coasting, lost, "
            "reset or frozen");
}

TEST(NameTable, GainModesRoundTrip) {
  for (pipeline::GainMode m :
       {pipeline::GainMode::kAdaptive, pipeline::GainMode::kFixed, pipeline::GainMode::kManual}) {
    EXPECT_EQ(pipeline::gainModeFromString(toString(m)), m) << toString(m);
  }
  EXPECT_EQ(refusal(pipeline::gainModeFromString, "auto"),
            "GainControlParams.mode = 'auto': must be adaptive, fixed or manual");
}

TEST(NameTable, RobustEstimatorsRoundTrip) {
  using tracking::RobustEstimator;
  for (tracking::RobustEstimator e :
       {tracking::RobustEstimator::kRansac, tracking::RobustEstimator::kUsacMagsac,
        tracking::RobustEstimator::kUsacDefault}) {
    EXPECT_EQ(tracking::robustEstimatorFromString(toString(e)), e) << toString(e);
  }
  EXPECT_EQ(refusal(tracking::robustEstimatorFromString, "lmeds"),
            "RelativePoseParams.estimator = \"lmeds\": must be one of \"ransac\", "
            "\"usac_magsac\", \"usac_default\"");
}

TEST(NameTable, ClassifierKindsRoundTrip) {
  using learning::ClassifierKind;
  for (learning::ClassifierKind k :
       {learning::ClassifierKind::kNearestNeighbor, learning::ClassifierKind::kMlpRprop,
        learning::ClassifierKind::kMlpLm}) {
    EXPECT_EQ(learning::classifierKindFromString(toString(k)), k) << toString(k);
  }
  EXPECT_STREQ(toString(learning::ClassifierKind::kMlpRprop), "mlp-rprop");
  EXPECT_EQ(refusal(learning::classifierKindFromString, "svm"),
            "classifier 'svm': expected nn, mlp-rprop or mlp-lm");
}

TEST(NameTable, NeighborSearchesRoundTrip) {
  using learning::NeighborSearch;
  for (learning::NeighborSearch s :
       {learning::NeighborSearch::kExact, learning::NeighborSearch::kFlann}) {
    EXPECT_EQ(learning::neighborSearchFromName(learning::neighborSearchName(s)), s);
  }
  EXPECT_EQ(refusal(learning::neighborSearchFromName, "kdtree"),
            "neighbour search 'kdtree': expected exact or flann");
}

}  // namespace
}  // namespace ir_terrain::common
