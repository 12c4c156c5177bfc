// SPDX-License-Identifier: MIT
#include "lpz/sim/environment.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <BulletCollision/CollisionShapes/btHeightfieldTerrainShape.h>

namespace lpz::sim {
namespace {

using lpz::config::Node;

std::array<double, 3> get3(const Node& node, const std::string& key, std::array<double, 3> fallback) {
  auto child = node.find(key);
  if (!child) return fallback;
  auto v = child->as<std::vector<double>>();
  if (v.size() == 2) return {v[0], v[1], fallback[2]};
  if (v.size() != 3) child->fail("expected [x, y] or [x, y, z]");
  return {v[0], v[1], v[2]};
}

std::array<double, 2> get2(const Node& node, const std::string& key) {
  auto child = node.find(key);
  if (!child) return {0, 0};
  auto v = child->as<std::vector<double>>();
  if (v.size() != 2) child->fail("expected [x, y]");
  return {v[0], v[1]};
}

double positive(const Node& node, const std::string& key, double fallback) {
  const double v = node.get<double>(key, fallback);
  if (!(v > 0)) node[key].fail("must be > 0");
  return v;
}

Material material_or_default(const Node& node) {
  auto m = node.find("material");
  return m ? parse_material(*m) : Material::plastic();
}

ArenaSpec parse_arena(const Node& node) {
  node.expect_only({"shape", "size", "radius", "segments", "wall_height", "wall_thickness", "centre", "material"});
  ArenaSpec a;
  const auto shape = node.get<std::string>("shape");
  if (shape == "rectangle") {
    a.shape = ArenaSpec::Shape::Rectangle;
    if (auto s = node.find("size")) {
      auto v = s->as<std::vector<double>>();
      if (v.size() != 2 || v[0] <= 0 || v[1] <= 0) s->fail("expected the inner extents [x, y] > 0 in metres");
      a.size_x = v[0], a.size_y = v[1];
    }
  } else if (shape == "round") {
    a.shape = ArenaSpec::Shape::Round;
    a.radius = positive(node, "radius", a.radius);
    a.segments = node.get<int>("segments", a.segments);
    if (a.segments < 6) node["segments"].fail("need at least 6 wall segments");
  } else {
    node["shape"].fail("unknown arena shape '" + shape + "' (allowed: rectangle, round)");
  }
  a.wall_height = positive(node, "wall_height", a.wall_height);
  a.wall_thickness = positive(node, "wall_thickness", a.wall_thickness);
  a.centre = get2(node, "centre");
  a.material = material_or_default(node);
  return a;
}

ObstacleSpec parse_obstacle(const Node& node) {
  node.expect_only({"shape", "size", "radius", "length", "position", "rotation", "mass", "material"});
  ObstacleSpec o;
  const auto shape = node.get<std::string>("shape");
  if (shape == "box") {
    o.shape = ShapeKind::Box;
    o.size = get3(node, "size", o.size);
    for (double s : o.size)
      if (!(s > 0)) node["size"].fail("box extents must be > 0");
  } else if (shape == "sphere" || shape == "capsule" || shape == "cylinder") {
    o.shape = shape == "sphere" ? ShapeKind::Sphere : shape == "capsule" ? ShapeKind::Capsule : ShapeKind::Cylinder;
    o.radius = positive(node, "radius", o.radius);
    if (o.shape != ShapeKind::Sphere) o.length = positive(node, "length", o.length);
  } else {
    node["shape"].fail("unknown obstacle shape '" + shape + "' (allowed: box, sphere, capsule, cylinder)");
  }
  o.position = get3(node, "position", o.position);
  o.rotation = get3(node, "rotation", o.rotation);
  o.mass = node.get<double>("mass", 0.0);
  if (o.mass < 0) node["mass"].fail("must be >= 0 (0 = fixed in place)");
  o.material = material_or_default(node);
  return o;
}

WallLayoutSpec parse_walls(const Node& node) {
  node.expect_only({"file", "cell", "height", "centre", "material"});
  WallLayoutSpec w;
  w.file = resolve_path(node["file"]);
  const double cell = positive(node, "cell", 0.5);
  try {
    w.boxes = read_wall_layout(w.file, cell);
  } catch (const std::runtime_error& e) {
    node["file"].fail(e.what());
  }
  w.height = positive(node, "height", w.height);
  w.centre = get2(node, "centre");
  w.material = material_or_default(node);
  return w;
}

TerrainSpec parse_terrain(const Node& node) {
  node.expect_only({"file", "size", "height", "centre", "material"});
  TerrainSpec t;
  t.file = resolve_path(node["file"]);
  try {
    t.map = read_pgm(t.file);
  } catch (const std::runtime_error& e) {
    node["file"].fail(e.what());
  }
  if (auto s = node.find("size")) {
    auto v = s->as<std::vector<double>>();
    if (v.size() != 2 || v[0] <= 0 || v[1] <= 0) s->fail("expected the extents [x, y] > 0 in metres");
    t.size_x = v[0], t.size_y = v[1];
  }
  t.height = positive(node, "height", t.height);
  t.centre = get2(node, "centre");
  t.material = material_or_default(node);
  return t;
}

template <class T>
std::vector<T> one_or_list(const Node& node, T (*parse)(const Node&)) {
  std::vector<T> out;
  if (node.is_sequence()) {
    for (const auto& item : node.items()) out.push_back(parse(item));
  } else {
    out.push_back(parse(node));
  }
  return out;
}

btTransform pose(const std::array<double, 3>& p, const std::array<double, 3>& rpy) {
  btQuaternion q;
  q.setEulerZYX(rpy[2], rpy[1], rpy[0]);
  return btTransform(q, vec(p[0], p[1], p[2]));
}

void add_wall(Scene& scene, double x, double y, double size_x, double size_y, double height, double yaw,
              const Material& m, const std::string& name) {
  btQuaternion q(vec(0, 0, 1), yaw);
  auto* wall = scene.add_body(std::make_unique<btBoxShape>(vec(size_x / 2, size_y / 2, height / 2)), 0,
                 btTransform(q, vec(x, y, height / 2)), m);
  scene.name(wall, name);
}

void build_arena(Scene& scene, const ArenaSpec& a) {
  const double t = a.wall_thickness, h = a.wall_height, cx = a.centre[0], cy = a.centre[1];
  if (a.shape == ArenaSpec::Shape::Rectangle) {
    const double hx = a.size_x / 2, hy = a.size_y / 2;
    add_wall(scene, cx + hx + t / 2, cy, t, a.size_y + 2 * t, h, 0, a.material, "arena_0");
    add_wall(scene, cx - hx - t / 2, cy, t, a.size_y + 2 * t, h, 0, a.material, "arena_1");
    add_wall(scene, cx, cy + hy + t / 2, a.size_x, t, h, 0, a.material, "arena_2");
    add_wall(scene, cx, cy - hy - t / 2, a.size_x, t, h, 0, a.material, "arena_3");
  } else if (a.shape == ArenaSpec::Shape::Round) {
    const double r = a.radius + t / 2;
    // Slightly longer than the chord so that neighbouring segments close the circle.
    const double len = 2 * (a.radius + t) * std::tan(M_PI / a.segments);
    for (int i = 0; i < a.segments; ++i) {
      const double phi = 2 * M_PI * i / a.segments;
      add_wall(scene, cx + r * std::cos(phi), cy + r * std::sin(phi), t, len, h, phi, a.material,
               "arena_" + std::to_string(i));
    }
  }
}

void build_terrain(Scene& scene, const TerrainSpec& t) {
  const int w = t.map.width, l = t.map.height;
  std::vector<double> heights(static_cast<std::size_t>(w * l));
  // Bullet's row j runs along +y from the -y edge; image row 0 is the +y edge.
  for (int j = 0; j < l; ++j)
    for (int i = 0; i < w; ++i) heights[static_cast<std::size_t>(j * w + i)] = t.map.at(i, l - 1 - j) * t.height;
  const auto& kept = scene.keep(std::move(heights));  // Bullet does not copy the heights
  auto shape = std::make_unique<btHeightfieldTerrainShape>(w, l, kept.data(), 0.0, t.height, 2, false);
  shape->setLocalScaling(vec(t.size_x / (w - 1), t.size_y / (l - 1), 1));
  // The shape is centred on its bounding box, also in height.
  auto* body = scene.add_body(std::move(shape), 0,
                              btTransform(btQuaternion::getIdentity(), vec(t.centre[0], t.centre[1], t.height / 2)),
                              t.material);
  scene.name(body, "terrain");
}

std::unique_ptr<btCollisionShape> obstacle_shape(const ObstacleSpec& o) {
  switch (o.shape) {
    case ShapeKind::Box: return std::make_unique<btBoxShape>(vec(o.size[0] / 2, o.size[1] / 2, o.size[2] / 2));
    case ShapeKind::Sphere: return std::make_unique<btSphereShape>(o.radius);
    case ShapeKind::Capsule: return std::make_unique<btCapsuleShapeZ>(o.radius, o.length);
    case ShapeKind::Cylinder: return std::make_unique<btCylinderShapeZ>(vec(o.radius, o.radius, o.length / 2));
  }
  return nullptr;
}

}  // namespace

std::string resolve_path(const Node& node) { return lpz::config::resolve_file(node); }

const std::vector<std::string>& environment_keys() {
  static const std::vector<std::string> keys{"ground", "arena", "obstacles", "walls", "terrain"};
  return keys;
}

EnvironmentSpec parse_environment(const Node& world) {
  EnvironmentSpec env;
  if (auto g = world.find("ground")) {
    if (g->is_scalar()) {
      env.ground = g->as<bool>();
    } else {
      g->expect_only({"material"});
      env.ground_material = material_or_default(*g);
    }
  }
  if (auto a = world.find("arena")) env.arena = parse_arena(*a);
  if (auto o = world.find("obstacles")) {
    for (const auto& item : o->items()) env.obstacles.push_back(parse_obstacle(item));
  }
  if (auto w = world.find("walls")) env.wall_layouts = one_or_list(*w, parse_walls);
  if (auto t = world.find("terrain")) env.terrains = one_or_list(*t, parse_terrain);
  return env;
}

double EnvironmentSpec::ground_height(double x, double y) const {
  double h = 0;
  for (const auto& t : terrains) {
    const double u = (x - t.centre[0]) / t.size_x + 0.5, v = 0.5 - (y - t.centre[1]) / t.size_y;
    if (u < 0 || u > 1 || v < 0 || v > 1) continue;
    const double fx = u * (t.map.width - 1), fy = v * (t.map.height - 1);
    const int i = std::min(static_cast<int>(fx), t.map.width - 2), j = std::min(static_cast<int>(fy), t.map.height - 2);
    const double ax = fx - i, ay = fy - j;
    const double top = t.map.at(i, j) * (1 - ax) + t.map.at(i + 1, j) * ax;
    const double bottom = t.map.at(i, j + 1) * (1 - ax) + t.map.at(i + 1, j + 1) * ax;
    h = std::max(h, (top * (1 - ay) + bottom * ay) * t.height);
  }
  return h;
}

void build_environment(Scene& scene, const EnvironmentSpec& spec) {
  if (spec.ground)
    scene.name(scene.add_body(std::make_unique<btStaticPlaneShape>(vec(0, 0, 1), 0), 0, btTransform::getIdentity(),
                              spec.ground_material),
               "ground");
  build_arena(scene, spec.arena);
  for (std::size_t i = 0; i < spec.obstacles.size(); ++i) {
    const auto& o = spec.obstacles[i];
    scene.name(scene.add_body(obstacle_shape(o), o.mass, pose(o.position, o.rotation), o.material),
               "obstacle_" + std::to_string(i));
  }
  int wall = 0;
  for (const auto& w : spec.wall_layouts)
    for (const auto& b : w.boxes)
      add_wall(scene, w.centre[0] + b.x, w.centre[1] + b.y, b.size_x, b.size_y, w.height, 0, w.material,
               "wall_" + std::to_string(wall++));
  for (const auto& t : spec.terrains) build_terrain(scene, t);
}

}  // namespace lpz::sim
