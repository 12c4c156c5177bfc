#include "lpz/sim/components.hpp"

#include <algorithm>

#include "lpz/sim/robot.hpp"
#include "lpz/sim/scene.hpp"

namespace lpz::sim {
namespace {

// The nearest hit that is not a body of the ray's own robot.
class ForeignRayCallback : public btCollisionWorld::ClosestRayResultCallback {
 public:
  ForeignRayCallback(const btVector3& from, const btVector3& to, int owner)
      : ClosestRayResultCallback(from, to), owner_(owner) {
    m_collisionFilterGroup = kGroupAll;
    m_collisionFilterMask = kGroupAll;
  }
  bool needsCollision(btBroadphaseProxy* proxy) const override {
    if (!ClosestRayResultCallback::needsCollision(proxy)) return false;
    const auto* object = static_cast<const btCollisionObject*>(proxy->m_clientObject);
    return owner_ == 0 || object->getUserIndex() != owner_;
  }

 private:
  int owner_;
};

}  // namespace

double IrSensor::read(const btCollisionWorld& world) const {
  const btTransform& t = body->getWorldTransform();
  const btVector3 dir = t.getBasis() * direction;
  const btVector3 from = t * origin - dir * kInset;
  const btVector3 to = t * origin + dir * range;
  ForeignRayCallback hit(from, to, owner);
  world.rayTest(from, to, hit);
  if (!hit.hasHit()) return 0.0;
  const double distance = hit.m_closestHitFraction * (range + kInset) - kInset;
  return clip(1.0 - distance / range, 0.0, 1.0);  // 1 touching, 0 at the range
}

double axis_orientation(const btRigidBody& body, int axis) {
  return body.getWorldTransform().getBasis().getColumn(axis).z();
}

WheelMotor::WheelMotor(btHingeConstraint* hinge, double speed, double max_torque)
    : hinge_(hinge), speed_(speed), max_torque_(max_torque) {}

void WheelMotor::actuate(double dt) {
  // Bullet's motor limit is an impulse per step; the velocity is body A (the wheel)
  // relative to body B (the chassis).
  hinge_->enableAngularMotor(true, y_ * speed_, max_torque_ * dt);
}

double WheelMotor::speed_sensor() const {
  const btRigidBody& wheel = hinge_->getRigidBodyA();
  const btRigidBody& chassis = hinge_->getRigidBodyB();
  const btVector3 axis = wheel.getWorldTransform().getBasis() * hinge_->getAFrame().getBasis().getColumn(2);
  const double rate = (wheel.getAngularVelocity() - chassis.getAngularVelocity()).dot(axis);
  return rate / speed_;
}

double Pid::force(double target, double position, double dt) {
  if (!started_) reset(position);
  const double error = target - position;
  integral_ = clip(integral_ + dt * error * ki_, -0.5, 0.5);
  const double derivative = clip(-(position - last_) / dt * kd_, -0.9, 0.9);
  last_ = position;
  return clip(power_ * (error + integral_ + derivative), -power_, power_);
}

HingeServo::HingeServo(btHingeConstraint* hinge, double range_neg, double range_pos, double centre, Pid pid)
    : hinge_(hinge), range_neg_(range_neg), range_pos_(range_pos), centre_(centre), pid_(pid) {
  hinge_->setLimit(centre - 1.3 * range_neg, centre + 1.3 * range_pos, 0.9, 0.3, 1.0);
}

double HingeServo::angle() const { return hinge_->getHingeAngle(); }

double HingeServo::position() const {
  const double d = angle() - centre_;
  return d >= 0 ? d / range_pos_ : d / range_neg_;
}

void HingeServo::actuate(double dt) {
  const double torque = pid_.force(y_, position(), dt);
  btRigidBody& a = hinge_->getRigidBodyA();
  btRigidBody& b = hinge_->getRigidBodyB();
  const btVector3 axis = a.getWorldTransform().getBasis() * hinge_->getAFrame().getBasis().getColumn(2);
  // The hinge angle grows when B turns about A's axis; the reaction goes to A.
  b.applyTorque(axis * torque);
  a.applyTorque(-axis * torque);
}

SliderServo::SliderServo(btSliderConstraint* slider, double range, Pid pid)
    : slider_(slider), range_(range), pid_(pid) {
  slider_->setLowerLinLimit(-1.3 * range);
  slider_->setUpperLinLimit(1.3 * range);
  slider_->setLowerAngLimit(0);
  slider_->setUpperAngLimit(0);
}

double SliderServo::position() const {
  slider_->calculateTransforms(slider_->getRigidBodyA().getWorldTransform(),
                               slider_->getRigidBodyB().getWorldTransform());
  return slider_->getLinearPos() / range_;
}

void SliderServo::actuate(double dt) {
  const double force = pid_.force(y_, position(), dt);
  // btSliderConstraint hides the non-const body getters of its base.
  btTypedConstraint& joint = *slider_;
  btRigidBody& hull = joint.getRigidBodyA();
  btRigidBody& mass = joint.getRigidBodyB();
  const btVector3 axis = hull.getWorldTransform().getBasis() * slider_->getFrameOffsetA().getBasis().getColumn(0);
  mass.applyCentralForce(axis * force);
  // The reaction acts on the hull where the mass is, so the pair exerts no net torque.
  hull.applyForce(-axis * force, mass.getCenterOfMassPosition() - hull.getCenterOfMassPosition());
}

UniversalServo::UniversalServo(btUniversalConstraint* joint, double range, Pid pid1, Pid pid2)
    : joint_(joint), range_(range), pid1_(pid1), pid2_(pid2) {
  joint_->setLowerLimit(-1.3 * range, -1.3 * range);
  joint_->setUpperLimit(1.3 * range, 1.3 * range);
}

double UniversalServo::position(int axis) const {
  joint_->calculateTransforms();
  return (axis == 0 ? joint_->getAngle1() : joint_->getAngle2()) / range_;
}

void UniversalServo::actuate(double dt) {
  joint_->calculateTransforms();
  // Angle 1 turns about the 6-dof frame's z axis, angle 2 about its y axis.
  const double t1 = pid1_.force(y1_, joint_->getAngle1() / range_, dt);
  const double t2 = pid2_.force(y2_, joint_->getAngle2() / range_, dt);
  const btVector3 torque = joint_->getAxis(2) * t1 + joint_->getAxis(1) * t2;
  joint_->getRigidBodyB().applyTorque(torque);
  joint_->getRigidBodyA().applyTorque(-torque);
}

}  // namespace lpz::sim
