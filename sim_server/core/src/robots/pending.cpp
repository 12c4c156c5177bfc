// Robot kinds whose physics is still being written: a clear error instead of a silent dummy.
#include "robots.hpp"

namespace lpz::sim::robots {
namespace {
[[noreturn]] void pending(const Node& node) { node["kind"].fail("this robot kind is not implemented yet"); }
}  // namespace
std::unique_ptr<RobotSpec> parse_four_wheeled(const Node& node) { pending(node); }
std::unique_ptr<RobotSpec> parse_barrel(const Node& node) { pending(node); }
std::unique_ptr<RobotSpec> parse_spherical(const Node& node) { pending(node); }
std::unique_ptr<RobotSpec> parse_spherical_ir(const Node& node) { pending(node); }
std::unique_ptr<RobotSpec> parse_planar_snake(const Node& node) { pending(node); }
std::unique_ptr<RobotSpec> parse_armband(const Node& node) { pending(node); }
std::unique_ptr<RobotSpec> parse_rocking_stamper(const Node& node) { pending(node); }
}  // namespace lpz::sim::robots
