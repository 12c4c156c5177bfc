// SPDX-License-Identifier: MIT
// Contacts of a robot with the world's walls and obstacles, read from Bullet's contact manifolds:
// what measures such as "collisions per minute" count.
#pragma once

#include <cstddef>

#include "lpz/sim/world.hpp"

namespace lpz::sim {

// The number of environment bodies (arena and layout walls, fixed and movable obstacles; not the
// ground plane or a terrain) that touch one of the robot's bodies after the last step: a contact
// point at a distance of at most `tolerance` metres.
std::size_t environment_contacts(World& world, std::size_t robot, double tolerance = 0.001);

}  // namespace lpz::sim
