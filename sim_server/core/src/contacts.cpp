// SPDX-License-Identifier: MIT
#include "lpz/sim/contacts.hpp"

#include <stdexcept>
#include <string>

#include <btBulletDynamicsCommon.h>

#include "lpz/sim/world_state.hpp"

namespace lpz::sim {

namespace {
// What the robots stand and roll on, not what they bump into.
bool is_floor(const btCollisionObject* o) {
  const int type = o->getCollisionShape()->getShapeType();
  return type == STATIC_PLANE_PROXYTYPE || type == TERRAIN_SHAPE_PROXYTYPE;
}
}  // namespace

std::size_t environment_contacts(World& world, std::size_t robot, double tolerance) {
  if (robot >= world.robot_count()) throw std::out_of_range("environment_contacts: no robot " + std::to_string(robot));
  const int owner = static_cast<int>(robot) + 1;  // the robots' bodies are tagged index + 1
  btDispatcher& dispatcher = *world.state().scene.dynamics().getDispatcher();
  std::size_t count = 0;
  const btCollisionObject* counted[64];  // distinct bodies touched (a robot touches few at once)
  std::size_t distinct = 0;
  for (int i = 0; i < dispatcher.getNumManifolds(); ++i) {
    const btPersistentManifold* m = dispatcher.getManifoldByIndexInternal(i);
    const btCollisionObject* a = m->getBody0();
    const btCollisionObject* b = m->getBody1();
    const btCollisionObject* other = nullptr;
    if (a->getUserIndex() == owner && b->getUserIndex() == 0) other = b;
    if (b->getUserIndex() == owner && a->getUserIndex() == 0) other = a;
    if (!other || is_floor(other)) continue;
    bool touching = false;
    for (int p = 0; p < m->getNumContacts() && !touching; ++p) touching = m->getContactPoint(p).getDistance() <= tolerance;
    if (!touching) continue;
    bool seen = false;
    for (std::size_t k = 0; k < distinct; ++k) seen = seen || counted[k] == other;
    if (seen) continue;
    if (distinct < 64) counted[distinct++] = other;
    ++count;
  }
  return count;
}

}  // namespace lpz::sim
