// SPDX-License-Identifier: MIT
// Helpers for the controller tests: closed loops with the toy worlds.
#pragma once

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "lpz/config.hpp"
#include "lpz/ctrl/agent_core.hpp"
#include "lpz/ctrl/controller.hpp"
#include "lpz/ctrl/worlds.hpp"

namespace lpz::ctrl::test {

// One entry of an experiment's agents list, from YAML text ("  - id: a\n    controller: ...").
inline lpz::config::Node agent_entry(const std::string& text) {
  return lpz::config::Node::parse("agents:\n" + text, "test.yaml")["agents"].items().at(0);
}

// The configuration error an agent entry gets, "" if it builds.
inline std::string config_error(const std::string& entry) {
  try {
    make_agent_core(agent_entry(entry), 1);
  } catch (const lpz::config::ConfigError& e) {
    return e.what();
  }
  return "";
}

inline bool bit_equal(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// Runs `steps` closed-loop steps from x; calls after(t, x_t, y_t) after each step. Returns the last x.
inline Eigen::VectorXd run_loop(Controller& c, const World& world, Eigen::VectorXd x, int steps,
                                const std::function<void(int, const Eigen::VectorXd&, const Eigen::VectorXd&)>&
                                    after = {}) {
  Eigen::VectorXd y(c.motor_count()), x_next(x.size());
  for (int t = 0; t < steps; ++t) {
    c.step(x, y);
    if (after) after(t, x, y);
    world.advance(x, y, x_next);
    x = x_next;
  }
  return x;
}

inline Eigen::VectorXd x0_2d() {
  Eigen::VectorXd x(2);
  x << 0.1, -0.2;
  return x;
}

// Internals block by name prefix, e.g. "C[" -> values of C in row-major order.
inline std::vector<double> block(const Controller& c, const std::string& prefix) {
  const auto names = c.internal_names();
  Eigen::VectorXd v;
  c.internals(v);
  std::vector<double> out;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i].rfind(prefix, 0) == 0) out.push_back(v(static_cast<Eigen::Index>(i)));
  return out;
}

}  // namespace lpz::ctrl::test
