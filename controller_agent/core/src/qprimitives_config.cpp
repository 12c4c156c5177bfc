// SPDX-License-Identifier: MIT
// The configuration of a qprimitives controller: its primitives (stored controller states read
// from files, with parameter overrides), its state bins and its sensor reward.
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/qprimitives.hpp"

namespace lpz::ctrl {

namespace {

using lpz::config::Node;

std::vector<int> sensor_list(const Node& node) {
  if (!node.is_sequence()) node.fail("expected a list of sensor indices, e.g. [2, 3]");
  std::vector<int> sensors;
  for (const Node& item : node.items()) {
    const int i = item.as<int>();
    if (i < 0) item.fail("a sensor index is 0 or more");
    sensors.push_back(i);
  }
  return sensors;
}

// "lpzdds-controller-state 1 / kind K / sensors N / motors M": what a stored state is for.
struct StateHeader {
  std::string kind;
  int sensors = 0, motors = 0;
  std::vector<std::pair<std::string, double>> parameters;  // some size the state ("applied at init")
};

StateHeader read_header(const std::string& text, const Node& where) {
  std::istringstream in(text);
  std::string magic, version, kw_kind, kw_sensors, kw_motors;
  StateHeader h;
  if (!(in >> magic >> version) || magic != "lpzdds-controller-state")
    where.fail("'" + where.as<std::string>() + "' is not a stored controller state (no 'lpzdds-controller-state' line)");
  if (!(in >> kw_kind >> h.kind >> kw_sensors >> h.sensors >> kw_motors >> h.motors) || kw_kind != "kind" ||
      kw_sensors != "sensors" || kw_motors != "motors")
    where.fail("'" + where.as<std::string>() + "': expected 'kind', 'sensors' and 'motors' after the first line");
  if (h.sensors < 1 || h.motors < 1) where.fail("'" + where.as<std::string>() + "': no sensors or no motors");
  std::string kw_parameters;
  long count = 0;
  if (!(in >> kw_parameters >> count) || kw_parameters != "parameters" || count < 0)
    where.fail("'" + where.as<std::string>() + "': expected 'parameters <count>' after the motors");
  for (long i = 0; i < count; ++i) {
    std::string name;
    double value = 0;
    if (!(in >> name >> value)) where.fail("'" + where.as<std::string>() + "': a parameter line is broken");
    h.parameters.emplace_back(std::move(name), value);
  }
  return h;
}

Primitive read_primitive(const Node& node) {
  node.expect_only({"state", "kind", "params"});
  Primitive p;
  p.where = node.where() + ": ";
  const auto state = node.find("state");
  const auto kind = node.find("kind");
  if (!state && !kind) node.fail("a primitive needs 'state' (a stored controller) or 'kind' (a fresh one)");
  std::string text;
  StateHeader header;
  if (state) {
    const std::string path = lpz::config::resolve_file(*state);
    std::ifstream in(path);
    if (!in) state->fail("cannot read '" + path + "'");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    text = buffer.str();
    header = read_header(text, *state);
    if (kind && kind->as<std::string>() != header.kind)
      kind->fail("the stored state holds a '" + header.kind + "' controller, not a '" + kind->as<std::string>() + "'");
  }
  const std::string k = state ? header.kind : kind->as<std::string>();
  try {
    p.controller = make_controller(k);
  } catch (const std::invalid_argument& e) {
    (state ? *state : *kind).fail(e.what());
  }
  if (state) {
    // the stored parameters first: those applied at init size the state that is restored
    for (const auto& [name, value] : header.parameters) {
      if (!p.controller->has_parameter(name)) continue;  // restore names it
      try {
        p.controller->set(name, value);
      } catch (const std::exception& e) {
        state->fail(e.what());
      }
    }
    Drand48 unused;  // the stored state replaces whatever init draws
    p.controller->init(header.sensors, header.motors, unused);
    std::istringstream in(text);
    try {
      p.controller->restore(in);
    } catch (const std::exception& e) {
      state->fail(e.what());
    }
  }
  if (auto params = node.find("params")) apply_controller_params(*p.controller, *params);
  if (state) p.controller->keep_as_initial();  // the overrides are part of what reset() returns to
  return p;
}

}  // namespace

std::unique_ptr<QPrimitives> read_qprimitives(const Node& ctrl) {
  if (ctrl.find("state")) ctrl["state"].fail("qprimitives starts from its primitives' states; 'state' is not used");
  if (ctrl.find("cross_motor")) ctrl["cross_motor"].fail("qprimitives cannot be taught");
  const Node list = ctrl["primitives"];
  if (!list.is_sequence() || list.items().empty()) list.fail("expected a list of primitives, e.g. [{state: sox.ctrl}]");
  std::vector<Primitive> primitives;
  const Node* first_stored = nullptr;
  const std::vector<Node> items = list.items();
  for (const Node& item : items) {
    primitives.push_back(read_primitive(item));
    const Controller& c = *primitives.back().controller;
    if (!c.initialised()) continue;
    if (!first_stored) {
      first_stored = &item;
    } else {
      const Controller& f = *primitives[static_cast<std::size_t>(first_stored - items.data())].controller;
      if (c.sensor_count() != f.sensor_count() || c.motor_count() != f.motor_count())
        item["state"].fail("the stored controller is for " + std::to_string(c.sensor_count()) + " sensors x " +
                           std::to_string(c.motor_count()) + " motors, the first stored primitive (" +
                           first_stored->where() + ") for " + std::to_string(f.sensor_count()) + " x " +
                           std::to_string(f.motor_count()));
    }
  }

  // one group {sensors, thresholds} or a list of them
  const Node state = ctrl["q_state"];
  StateBins bins;
  const std::vector<Node> groups = state.is_sequence() ? state.items() : std::vector<Node>{state};
  if (groups.empty()) state.fail("expected {sensors: [...], thresholds: [...]} or a list of them");
  for (const Node& g : groups) {
    g.expect_only({"sensors", "thresholds"});
    StateBins::Group group;
    group.sensors = sensor_list(g["sensors"]);
    if (group.sensors.empty()) g["sensors"].fail("the state needs at least one sensor");
    group.thresholds = g["thresholds"].as<std::vector<double>>();
    for (std::size_t i = 1; i < group.thresholds.size(); ++i)
      if (!(group.thresholds[i] > group.thresholds[i - 1])) g["thresholds"].fail("thresholds must be ascending");
    bins.groups.push_back(std::move(group));
  }

  SensorReward reward;
  if (auto r = ctrl.find("q_reward")) {
    r->expect_only({"speed", "proximity"});
    if (auto k = r->find("speed")) reward.speed = sensor_list(*k);
    if (auto k = r->find("proximity")) reward.proximity = sensor_list(*k);
    if (reward.speed.empty() && reward.proximity.empty()) r->fail("needs 'speed' and/or 'proximity' sensors");
  }
  try {
    return std::make_unique<QPrimitives>(std::move(primitives), std::move(bins), std::move(reward));
  } catch (const std::invalid_argument& e) {
    ctrl.fail(e.what());
  }
}

}  // namespace lpz::ctrl
