// Profile::tableEnds: where a wheel runs off each tabulated feature of its track (the
// time history's off-profile events).
#include <gtest/gtest.h>

#include <limits>

#include "taxidyn/runway/profile.hpp"

namespace taxidyn::runway {
namespace {

TabulatedParams table(double last, double offset) {
  TabulatedParams t;
  t.file = "t.csv";
  t.x = {0.0, 0.5 * last, last};
  t.r = {0.0, 1.0, 0.5};
  t.offset = offset;
  return t;
}

TEST(TableEnds, ListTheLastPointOfEveryTableWithItsOffsetInConfigOrder) {
  const std::vector<NamedFeature> features{
      {"mat", Am2MatParams{}}, {"survey", table(1000.0, 100.0)}, {"bump", CosineBumpParams{0.0, 10.0, 1.0}},
      {"patch", table(40.0, -20.0)}};
  const Profile p(features);
  ASSERT_EQ(p.tableEnds().size(), 2u);  // the tables only
  EXPECT_EQ(p.tableEnds()[0].name, "survey");
  EXPECT_NEAR(p.tableEnds()[0].x, 1100.0, 1e-12);
  EXPECT_EQ(p.tableEnds()[1].name, "patch");
  EXPECT_NEAR(p.tableEnds()[1].x, 20.0, 1e-12);
  EXPECT_EQ(Profile().tableEnds().size(), 0u);
}

TEST(TableEnds, ATrackListsOnlyTheTablesItsBandSees) {
  NamedFeature left{"left", table(500.0, 0.0)};
  left.y_max = -10.0;  // under the left wheels only
  const std::vector<NamedFeature> features{left, {"all", table(300.0, 0.0)}};
  EXPECT_EQ(Profile(features, -50.0).tableEnds().size(), 2u);
  ASSERT_EQ(Profile(features, 50.0).tableEnds().size(), 1u);
  EXPECT_NEAR(Profile(features, 50.0).tableEnds()[0].x, 300.0, 1e-12);
}

}  // namespace
}  // namespace taxidyn::runway
