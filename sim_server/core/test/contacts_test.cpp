// SPDX-License-Identifier: MIT
// environment_contacts: a robot in the open touches nothing but the floor; driven into a wall or
// an obstacle it touches that one body; backing away ends the contact.
#include <gtest/gtest.h>

#include "lpz/sim/contacts.hpp"
#include "test_util.hpp"

namespace lpz::sim {
namespace {

TEST(EnvironmentContacts, TheFloorDoesNotCountAWallDoes) {
  auto w = test::world_from(R"(
robots: [{id: r, kind: TwoWheeled, position: [0, 0]}]
arena: {shape: rectangle, size: [4, 4], wall_height: 0.4}
)");
  test::run(*w, 0.5);
  EXPECT_EQ(environment_contacts(*w, 0), 0u) << "standing on the ground";
  test::set(*w, 0, {1, 1});  // along +x towards the wall at x = 2
  std::size_t touching = 0;
  double first = -1;
  for (int t = 0; t < 400 && touching == 0; ++t) {
    w->step();
    touching = environment_contacts(*w, 0);
    if (touching) first = w->time();
  }
  EXPECT_EQ(touching, 1u) << "one wall";
  // 1.5 m from the body's front to the wall at about 3 m/s, after accelerating
  EXPECT_GT(first, 0.3);
  EXPECT_LT(first, 2.0);
  EXPECT_GE(w->robot_state(0).position[0], 1.2);
  test::set(*w, 0, {-1, -1});
  test::run(*w, 1.0);
  EXPECT_EQ(environment_contacts(*w, 0), 0u) << "backed away";
  EXPECT_THROW(environment_contacts(*w, 1), std::out_of_range);
}

TEST(EnvironmentContacts, AnObstacleCounts) {
  auto w = test::world_from(R"(
robots: [{id: r, kind: TwoWheeled, position: [0, 0]}]
obstacles: [{shape: box, size: [0.4, 2, 0.4], position: [1.5, 0, 0.2]}]
)");
  test::set(*w, 0, {1, 1});
  std::size_t touching = 0;
  for (int t = 0; t < 300 && touching == 0; ++t) {
    w->step();
    touching = environment_contacts(*w, 0);
  }
  EXPECT_EQ(touching, 1u);
}

}  // namespace
}  // namespace lpz::sim
