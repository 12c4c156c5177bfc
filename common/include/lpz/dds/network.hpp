// Network profiles: where a participant may send and listen.
#pragma once

#include <string>
#include <vector>

namespace lpz::dds {

enum class Vendor { fastdds, cyclone };

// "fastdds" / "cyclone" (also accepts "fast", "fastrtps", "cyclonedds").
// Throws std::invalid_argument listing the valid names.
Vendor parse_vendor(const std::string& name);
const char* to_string(Vendor vendor);

// The vendor a process uses: the command-line value if given, else the
// environment variable LPZ_DDS_VENDOR, else `fallback`.
Vendor select_vendor(const std::string& cli_value, Vendor fallback = Vendor::cyclone);

struct NetworkProfile {
  enum class Kind {
    local,  // loopback only, unicast discovery on 127.0.0.1: nothing leaves the machine
    hosts   // several hosts: one named interface, unicast discovery to `peers`
  };
  Kind kind = Kind::local;
  std::string interface;           // hosts: network interface name, e.g. "eth1"
  std::string interface_address;   // hosts: that interface's IPv4 address (filled in if empty)
  std::vector<std::string> peers;  // hosts: IPv4 addresses of the other hosts (and this one)

  static NetworkProfile local() { return {}; }
  // Checks the profile and resolves interface_address; throws
  // std::invalid_argument with a clear message when it is unusable.
  void validate_and_resolve();
  std::string describe() const;
};

// "local" or "hosts"; throws std::invalid_argument otherwise.
NetworkProfile::Kind parse_network_kind(const std::string& name);

// Environment overrides for a process (used when the command line says nothing):
// LPZ_NETWORK (local|hosts), LPZ_NETWORK_INTERFACE, LPZ_NETWORK_PEERS (comma list).
void apply_network_environment(NetworkProfile& profile);

}  // namespace lpz::dds
