#include "parts.hpp"

namespace lpz::sim::robots {

btHingeConstraint* add_hinge(Scene& scene, btRigidBody& child, btRigidBody& parent, const btVector3& pivot,
                             const btVector3& axis) {
  const btTransform& c = child.getWorldTransform();
  const btTransform& p = parent.getWorldTransform();
  auto hinge = std::make_unique<btHingeConstraint>(child, parent, c.invXform(pivot), p.invXform(pivot),
                                                   c.getBasis().transpose() * axis, p.getBasis().transpose() * axis);
  return scene.add_constraint(std::move(hinge));
}

btSliderConstraint* add_slider(Scene& scene, btRigidBody& hull, btRigidBody& mass, const btVector3& axis) {
  // The slider moves along its frames' x axis: build a frame whose x is `axis`.
  btVector3 x = axis.normalized(), y, z;
  btPlaneSpace1(x, y, z);
  btMatrix3x3 basis(x.x(), y.x(), z.x(), x.y(), y.y(), z.y(), x.z(), y.z(), z.z());
  const btTransform world_frame(basis, hull.getWorldTransform().getOrigin());
  const btTransform in_hull = hull.getWorldTransform().inverse() * world_frame;
  const btTransform in_mass = mass.getWorldTransform().inverse() * world_frame;
  auto slider = std::make_unique<btSliderConstraint>(hull, mass, in_hull, in_mass, true);
  return scene.add_constraint(std::move(slider));
}

IrSensor ir(const btRigidBody* body, const btVector3& origin, const btVector3& direction, double range, int owner) {
  IrSensor s;
  s.body = body;
  s.origin = origin;
  s.direction = direction.normalized();
  s.range = range;
  s.owner = owner;
  return s;
}

}  // namespace lpz::sim::robots
