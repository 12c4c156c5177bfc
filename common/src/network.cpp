#include "lpz/dds/network.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace lpz::dds {

Vendor parse_vendor(const std::string& name) {
  if (name == "fastdds" || name == "fast" || name == "fastrtps") return Vendor::fastdds;
  if (name == "cyclone" || name == "cyclonedds") return Vendor::cyclone;
  throw std::invalid_argument("unknown DDS vendor '" + name + "' (use fastdds or cyclone)");
}

const char* to_string(Vendor vendor) { return vendor == Vendor::fastdds ? "fastdds" : "cyclone"; }

Vendor select_vendor(const std::string& cli_value, Vendor fallback) {
  if (!cli_value.empty()) return parse_vendor(cli_value);
  if (const char* env = std::getenv("LPZ_DDS_VENDOR"); env && *env) {
    try {
      return parse_vendor(env);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("LPZ_DDS_VENDOR: ") + e.what());
    }
  }
  return fallback;
}

NetworkProfile::Kind parse_network_kind(const std::string& name) {
  if (name == "local") return NetworkProfile::Kind::local;
  if (name == "hosts") return NetworkProfile::Kind::hosts;
  throw std::invalid_argument("unknown network profile '" + name + "' (use local or hosts)");
}

namespace {
bool is_ipv4(const std::string& s) {
  in_addr addr{};
  return inet_pton(AF_INET, s.c_str(), &addr) == 1;
}

// The IPv4 address of interface `name`, or "" when it has none.
std::string interface_ipv4(const std::string& name) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return "";
  std::string found;
  for (ifaddrs* it = list; it; it = it->ifa_next) {
    if (!it->ifa_addr || it->ifa_addr->sa_family != AF_INET || name != it->ifa_name) continue;
    char buf[INET_ADDRSTRLEN];
    const auto* sin = reinterpret_cast<const sockaddr_in*>(it->ifa_addr);
    if (inet_ntop(AF_INET, &sin->sin_addr, buf, sizeof buf)) found = buf;
    break;
  }
  freeifaddrs(list);
  return found;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    item.erase(std::remove_if(item.begin(), item.end(), [](unsigned char c) { return std::isspace(c); }), item.end());
    if (!item.empty()) out.push_back(item);
  }
  return out;
}
}  // namespace

void NetworkProfile::validate_and_resolve() {
  if (kind == Kind::local) return;
  if (interface.empty())
    throw std::invalid_argument("network profile 'hosts' needs an interface (--interface or LPZ_NETWORK_INTERFACE)");
  if (if_nametoindex(interface.c_str()) == 0)
    throw std::invalid_argument("network profile 'hosts': no network interface named '" + interface + "' on this host");
  if (interface_address.empty()) interface_address = interface_ipv4(interface);
  if (interface_address.empty())
    throw std::invalid_argument("network profile 'hosts': interface '" + interface + "' has no IPv4 address");
  if (peers.empty())
    throw std::invalid_argument(
        "network profile 'hosts' needs the addresses of its peers (--peers or LPZ_NETWORK_PEERS): "
        "discovery is unicast only, nothing is multicast");
  for (const auto& p : peers)
    if (!is_ipv4(p)) throw std::invalid_argument("network profile 'hosts': peer '" + p + "' is not an IPv4 address");
}

std::string NetworkProfile::describe() const {
  if (kind == Kind::local) return "network local (loopback only)";
  std::string s = "network hosts on " + interface + " (" + interface_address + "), peers";
  for (const auto& p : peers) s += " " + p;
  return s;
}

void apply_network_environment(NetworkProfile& profile) {
  if (const char* env = std::getenv("LPZ_NETWORK"); env && *env) profile.kind = parse_network_kind(env);
  if (const char* env = std::getenv("LPZ_NETWORK_INTERFACE"); env && *env) profile.interface = env;
  if (const char* env = std::getenv("LPZ_NETWORK_PEERS"); env && *env) profile.peers = split_list(env);
}

}  // namespace lpz::dds
