// Robot kinds whose physics is still being written: a clear error instead of a silent dummy.
#include "robots.hpp"

namespace lpz::sim::robots {
namespace {
[[noreturn]] void pending(const Node& node) { node["kind"].fail("this robot kind is not implemented yet"); }
}  // namespace
std::unique_ptr<RobotSpec> parse_four_wheeled(const Node& node) { pending(node); }
std::unique_ptr<RobotSpec> parse_rocking_stamper(const Node& node) { pending(node); }
}  // namespace lpz::sim::robots
