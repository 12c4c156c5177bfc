// SPDX-License-Identifier: MIT
#include "lpz/dds/network.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>
#include <sys/stat.h>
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

bool is_file(const std::string& path) {
  struct stat st{};
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}
bool is_dir(const std::string& path) {
  struct stat st{};
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
}  // namespace

// The layout scripts/lpz_pki.sh writes; keep the two in step (docs/security.md).
SecurityProfile SecurityProfile::resolved(const std::string& participant_name, Vendor vendor) const {
  SecurityProfile r = *this;
  if (!enabled) return r;
  if (!dir.empty()) {
    if (!is_dir(dir))
      throw std::invalid_argument("security: PKI folder '" + dir +
                                  "' does not exist (make one with scripts/lpz_pki.sh init)");
    if (r.identity.empty()) r.identity = participant_name;
    const std::string id_dir = dir + "/identities/" + r.identity;
    if (!is_dir(id_dir))
      throw std::invalid_argument("security: no identity '" + r.identity + "' in " + dir +
                                  " (make it with scripts/lpz_pki.sh identity " + dir + " " + r.identity +
                                  ", or choose one with --identity / LPZ_IDENTITY)");
    auto fill = [](std::string& field, const std::string& path) {
      if (field.empty()) field = path;
    };
    fill(r.ca, dir + "/ca.cert.pem");
    fill(r.permissions_ca, dir + "/ca.cert.pem");
    fill(r.governance, dir + "/governance.p7s");
    // One certificate per vendor, same key: their subjects are chosen so that
    // a Cyclone participant always starts the handshake with a Fast DDS one.
    fill(r.identity_cert, id_dir + "/cert." + to_string(vendor) + ".pem");
    fill(r.identity_key, id_dir + "/key.pem");
    fill(r.permissions, id_dir + "/permissions.p7s");
  }
  const std::pair<const char*, const std::string*> files[] = {
      {"ca", &r.ca},
      {"identity_cert", &r.identity_cert},
      {"identity_key", &r.identity_key},
      {"permissions_ca", &r.permissions_ca},
      {"governance", &r.governance},
      {"permissions", &r.permissions}};
  for (const auto& [key, path] : files) {
    if (path->empty())
      throw std::invalid_argument(std::string("security: '") + key + "' is not set (give every file, or pki_dir)");
    if (path->front() != '/')
      throw std::invalid_argument(std::string("security: '") + key + "' must be an absolute path: '" + *path + "'");
    if (!is_file(*path)) throw std::invalid_argument(std::string("security: ") + key + " file '" + *path + "' does not exist");
  }
  return r;
}

void SecurityProfile::require_identity(const std::string& process) const {
  if (!enabled || !identity.empty() || !identity_cert.empty()) return;
  throw std::invalid_argument("DDS Security is on (PKI " + dir + ") but " + process +
                              " has no identity: give it one with --identity NAME or LPZ_IDENTITY (make one with "
                              "scripts/lpz_pki.sh identity " + dir + " NAME --role tool)");
}

std::string SecurityProfile::describe() const {
  if (!enabled) return "unsecured";
  std::string s = "secured";
  if (!identity.empty()) s += " as '" + identity + "'";
  if (!dir.empty()) s += " (PKI " + dir + ")";
  return s;
}

std::string SecurityProfile::refusal_hint(const std::string& topic, bool publish) const {
  if (!enabled) return "";
  const std::string who = identity.empty() ? "this identity" : "identity '" + identity + "'";
  std::string s = " (DDS Security: " + who + " may not be permitted to " + (publish ? "publish" : "read") + " '" +
                  topic + "'";
  if (!dir.empty() && !identity.empty())
    s += "; permissions made before this topic existed need renewing: scripts/lpz_pki.sh permissions " + dir + " " +
         identity;
  else
    s += "; check the permissions document it was given";
  return s + ")";
}

void apply_security_environment(SecurityProfile& security) {
  if (const char* env = std::getenv("LPZ_SECURITY_DIR"); env && *env) security.use_dir(env);
  if (const char* env = std::getenv("LPZ_IDENTITY"); env && *env) security.identity = env;
}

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
  const std::string sec = security.enabled ? ", " + security.describe() : "";
  if (kind == Kind::local) return "network local (loopback only)" + sec;
  std::string s = "network hosts on " + interface + " (" + interface_address + "), peers";
  for (const auto& p : peers) s += " " + p;
  return s + sec;
}

void apply_network_environment(NetworkProfile& profile) {
  if (const char* env = std::getenv("LPZ_NETWORK"); env && *env) profile.kind = parse_network_kind(env);
  if (const char* env = std::getenv("LPZ_NETWORK_INTERFACE"); env && *env) profile.interface = env;
  if (const char* env = std::getenv("LPZ_NETWORK_PEERS"); env && *env) profile.peers = split_list(env);
}

}  // namespace lpz::dds
