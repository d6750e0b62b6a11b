// catkin_add_gtest does not provide main(), nor does GTest::gtest: every gtest binary but the
// rostest nodes links this one.
#include <gtest/gtest.h>

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
