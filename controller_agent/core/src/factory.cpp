// SPDX-License-Identifier: MIT
#include <stdexcept>

#include "lpz/ctrl/controller.hpp"
#include "lpz/ctrl/dep.hpp"
#include "lpz/ctrl/experts.hpp"
#include "lpz/ctrl/invertmotornstep.hpp"
#include "lpz/ctrl/sos.hpp"
#include "lpz/ctrl/simple.hpp"
#include "lpz/ctrl/sox.hpp"

namespace lpz::ctrl {

std::vector<std::string> controller_kinds() { return {"sox", "sos", "invertmotornstep", "dep", "sine", "constant", "babbling", "experts"}; }

std::unique_ptr<Controller> make_controller(const std::string& kind) {
  if (kind == "sox") return std::make_unique<Sox>();
  if (kind == "sos") return std::make_unique<Sos>();
  if (kind == "invertmotornstep") return std::make_unique<InvertMotorNStep>();
  if (kind == "dep") return std::make_unique<Dep>();
  if (kind == "sine") return std::make_unique<SineController>();
  if (kind == "constant") return std::make_unique<ConstantController>();
  if (kind == "babbling") return std::make_unique<BabblingController>();
  if (kind == "experts") return std::make_unique<Experts>();
  // built from its primitives by make_agent_core (read_qprimitives), not from a kind alone
  if (kind == "qprimitives")
    throw std::invalid_argument("qprimitives is built from its primitives: use it in an agent's controller section");
  std::string known;
  for (const auto& k : controller_kinds()) known += (known.empty() ? "" : ", ") + k;
  throw std::invalid_argument("unknown controller kind '" + kind + "'; known kinds: " + known +
                              " (and qprimitives, with primitives:)");
}

}  // namespace lpz::ctrl
