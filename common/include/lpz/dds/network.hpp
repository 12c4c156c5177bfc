// SPDX-License-Identifier: MIT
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

// DDS Security (authentication, access control, encryption), off by default.
// Either name every file, or give `dir` (a PKI made by scripts/lpz_pki.sh) and
// an identity: then the files follow that folder's layout (docs/security.md).
// Paths are absolute once an experiment is loaded (relative ones are taken
// from the experiment file's folder).
struct SecurityProfile {
  bool enabled = false;
  std::string dir;             // PKI folder (lpz_pki.sh layout); fills the files left empty
  std::string identity;        // identity name in `dir`; empty: the participant's name (the node id)
  std::string ca;              // identity CA certificate (PEM)
  std::string identity_cert;   // this process's certificate, signed by `ca`
  std::string identity_key;    // its private key
  std::string permissions_ca;  // CA that signed governance and permissions
  std::string governance;      // signed governance document (S/MIME)
  std::string permissions;     // signed permissions document of this identity

  // The files for a participant called `participant_name` of `vendor`: `dir`
  // + identity filled in (with the certificate made for that vendor, see
  // docs/security.md "mixed vendors"), every file checked to exist.
  // Throws std::invalid_argument.
  SecurityProfile resolved(const std::string& participant_name, Vendor vendor) const;
  // Security on with the PKI folder `pki_dir`; drops files named one by one.
  void use_dir(const std::string& pki_dir) {
    *this = SecurityProfile{true, pki_dir, identity, {}, {}, {}, {}, {}, {}};
  }
  // A process without an id of its own (the viewer is "viewer_<pid>") has no identity to default to:
  // with security on from a PKI folder it must be given one (--identity, LPZ_IDENTITY or the file's
  // dds.security.identity). Throws std::invalid_argument naming `process` and how to make one.
  void require_identity(const std::string& process) const;
  std::string describe() const;
  // Appended to "cannot create a writer/reader on TOPIC" when security is on
  // (empty when off): access control is the likely cause, and what to do.
  std::string refusal_hint(const std::string& topic, bool publish) const;
};

struct NetworkProfile {
  enum class Kind {
    local,  // loopback only, unicast discovery on 127.0.0.1: nothing leaves the machine
    hosts   // several hosts: one named interface, unicast discovery to `peers`
  };
  Kind kind = Kind::local;
  std::string interface;           // hosts: network interface name, e.g. "eth1"
  std::string interface_address;   // hosts: that interface's IPv4 address (filled in if empty)
  std::vector<std::string> peers;  // hosts: IPv4 addresses of the other hosts (and this one)
  SecurityProfile security;        // off unless an experiment asks for it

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

// Environment for security: LPZ_SECURITY_DIR (turns security on with that PKI
// folder), LPZ_IDENTITY (the identity name in it).
void apply_security_environment(SecurityProfile& security);

}  // namespace lpz::dds
