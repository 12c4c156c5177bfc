// SPDX-License-Identifier: MIT
#include "lpz/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "lpz/sim/environment.hpp"
#include "lpz/sim/world_state.hpp"

namespace lpz::sim {

using lpz::config::Node;

WorldState::WorldState(const WorldParams& params, const WorldDescription& description, uint64_t seed)
    : scene(params), random(seed) {
  build_environment(scene, description.environment);
  int owner = 1;
  for (const auto& spec : description.robots) robots.push_back(spec->build(scene, owner++));
  robot_bodies.resize(robots.size());
  for (const auto& body : scene.bodies()) {
    const int tag = body->getUserIndex();
    if (tag > 0)
      robot_bodies[static_cast<std::size_t>(tag - 1)].push_back(body.get());
    else if (body->getInvMass() > 0)
      movable_obstacles.push_back(body.get());
  }
}

World::World(std::string name, WorldParams params, std::shared_ptr<const WorldDescription> description,
             uint64_t seed)
    : name_(std::move(name)), params_(params), description_(std::move(description)), seed_(seed) {
  for (const auto& spec : description_->robots) infos_.push_back(spec->info());
  reset();
}

World::~World() = default;

const RobotInfo& World::robot_info(std::size_t i) const { return infos_.at(i); }

std::size_t World::robot_index(const std::string& id) const {
  for (std::size_t i = 0; i < infos_.size(); ++i)
    if (infos_[i].id == id) return i;
  throw std::out_of_range("world " + name_ + " has no robot '" + id + "'");
}

std::size_t World::set_motors(std::size_t robot, const double* y, std::size_t m) {
  Robot& r = *state_->robots.at(robot);
  if (m != r.motor_count())
    throw std::invalid_argument("robot " + r.info().id + " has " + std::to_string(r.motor_count()) +
                                " motors, got " + std::to_string(m) + " values");
  std::vector<double> clean(y, y + m);
  std::size_t replaced = 0;
  for (double& v : clean) {
    if (!std::isfinite(v)) {
      v = 0.0;  // never fed to the physics
      ++replaced;
    } else {
      v = clip(v, -1.0, 1.0);
    }
  }
  r.set_motors(clean.data());
  return replaced;
}

void World::sensors(std::size_t robot, double* out, std::size_t n) const {
  const Robot& r = *state_->robots.at(robot);
  if (n != r.sensor_count())
    throw std::invalid_argument("robot " + r.info().id + " has " + std::to_string(r.sensor_count()) +
                                " sensors, asked for " + std::to_string(n));
  r.sense(out);
}

void World::set_control_interval(int physics_steps) {
  if (physics_steps < 1) throw std::out_of_range("control_interval must be >= 1");
  params_.control_interval = physics_steps;
}

void World::step() {
  const double dt = params_.step_size;
  for (int k = 0; k < params_.control_interval; ++k) {
    for (auto& r : state_->robots) r->actuate(dt);
    state_->scene.step();
    ++state_->physics_steps;
  }
  for (auto& r : state_->robots) r->after_control_step();
  ++state_->control_steps;
}

// Counted steps times the step size: no drift from summing dt.
double World::time() const { return static_cast<double>(state_->physics_steps) * params_.step_size; }
uint64_t World::steps() const { return state_->control_steps; }

void World::reset() {
  state_.reset();  // the old Bullet world goes first: nothing of it may leak into the new one
  state_ = std::make_unique<WorldState>(params_, *description_, seed_);
}

BodyState World::robot_state(std::size_t robot) const {
  BodyState s;
  const btRigidBody* body = state_->robots.at(robot)->main_body();
  if (!body) return s;
  const btTransform& t = body->getWorldTransform();
  const btQuaternion q = t.getRotation();
  s.position = {t.getOrigin().x(), t.getOrigin().y(), t.getOrigin().z()};
  s.orientation = {q.x(), q.y(), q.z(), q.w()};
  const btVector3 v = body->getLinearVelocity(), w = body->getAngularVelocity();
  s.linear_velocity = {v.x(), v.y(), v.z()};
  s.angular_velocity = {w.x(), w.y(), w.z()};
  return s;
}

std::size_t World::body_count() const { return state_->scene.body_count(); }

namespace {

const std::vector<std::string> kSolverKeys{"step_size", "control_interval", "erp", "cfm", "gravity", "solver_iterations"};

WorldParams parse_params(const Node& sim) {
  WorldParams p;
  p.step_size = sim.get<double>("step_size", p.step_size);
  if (!(p.step_size > 0) || p.step_size > 0.1)
    sim["step_size"].fail("the physics step must be in (0, 0.1] seconds (reference: 0.01)");
  p.control_interval = sim.get<int>("control_interval", p.control_interval);
  if (p.control_interval < 1) sim["control_interval"].fail("must be >= 1 (physics steps per control step)");
  p.erp = sim.get<double>("erp", p.erp);
  if (p.erp < 0 || p.erp > 1) sim["erp"].fail("must be in [0, 1] (reference: 0.3)");
  p.cfm = sim.get<double>("cfm", p.cfm);
  if (p.cfm < 0) sim["cfm"].fail("must be >= 0 (reference: 1e-4)");
  p.gravity = sim.get<double>("gravity", p.gravity);
  p.solver_iterations = sim.get<int>("solver_iterations", p.solver_iterations);
  if (p.solver_iterations < 1) sim["solver_iterations"].fail("must be >= 1");
  return p;
}

std::shared_ptr<const WorldDescription> parse_world(const Node& world) {
  auto d = std::make_shared<WorldDescription>();
  d->environment = parse_environment(world);
  const Node robots = world["robots"];
  std::set<std::string> ids;
  int unplaced = 0;
  for (const auto& item : robots.items()) {
    auto spec = parse_robot(item);
    if (!ids.insert(spec->id).second) item["id"].fail("robot id '" + spec->id + "' is used twice in this world");
    // Robots without a position go in a row along +y, 3 m apart, instead of inside each other.
    if (!item.has("position")) spec->placement.y = 3.0 * unplaced++;
    // Put the robot down on the terrain under it.
    spec->placement.z += d->environment.ground_height(spec->placement.x, spec->placement.y);
    d->robots.push_back(std::move(spec));
  }
  return d;
}

std::vector<std::string> joined(std::initializer_list<const std::vector<std::string>*> lists) {
  std::vector<std::string> all;
  for (const auto* l : lists) all.insert(all.end(), l->begin(), l->end());
  return all;
}

}  // namespace

const std::vector<std::string>& default_shell_keys() {
  static const std::vector<std::string> keys{"id",           "mode",          "realtime_factor", "motor_timeout",
                                             "start_timeout", "await_agents", "pose_interval", "on_detach",
                                             "logger_window", "logger_timeout", "start_check"};
  return keys;
}

std::vector<std::unique_ptr<World>> build_worlds(const Node& sim, uint64_t seed, const std::vector<std::string>& shell_keys) {
  const WorldParams params = parse_params(sim);
  const std::vector<std::string> single{"robots"}, multi{"worlds"};
  std::vector<std::unique_ptr<World>> worlds;
  const bool has_robots = sim.has("robots"), has_worlds = sim.has("worlds");
  if (has_robots == has_worlds)
    sim.fail(has_robots ? "give either `robots:` (one world) or `worlds:` (a list of worlds), not both"
                        : "missing `robots:` (one world) or `worlds:` (a list of worlds)");
  if (has_robots) {
    sim.expect_only(joined({&shell_keys, &kSolverKeys, &single, &environment_keys()}));
    worlds.push_back(std::make_unique<World>("w0", params, parse_world(sim), seed));
    return worlds;
  }
  sim.expect_only(joined({&shell_keys, &kSolverKeys, &multi}));
  std::set<std::string> names;
  const std::vector<std::string> world_keys{"name", "robots"};
  uint64_t index = 0;
  for (const auto& w : sim["worlds"].items()) {
    w.expect_only(joined({&world_keys, &environment_keys()}));
    const auto name = w.get<std::string>("name");
    if (!names.insert(name).second) w["name"].fail("world name '" + name + "' is used twice");
    // Each world its own stream of random numbers, still fixed by the run's seed.
    worlds.push_back(std::make_unique<World>(name, params, parse_world(w), seed + 0x9E3779B97F4A7C15ULL * index++));
  }
  if (worlds.empty()) sim["worlds"].fail("the list of worlds is empty");
  return worlds;
}

}  // namespace lpz::sim
