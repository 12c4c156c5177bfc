// SPDX-License-Identifier: MIT
// Reading YAML configuration with errors a user can act on: every error names
// the file, the line and the full key path ("configs/a.yaml:12: sim.step_size: ...").
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace lpz::config {

// Thrown for any problem in a configuration file; what() is the full message.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A YAML node that remembers its file and key path.
class Node {
 public:
  // Loads `path`; throws ConfigError naming the file (and line for syntax errors).
  static Node load_file(const std::string& path);
  static Node parse(const std::string& text, const std::string& name);

  Node(YAML::Node node, std::string file, std::string path);

  bool has(const std::string& key) const;
  // Child by key; throws ConfigError "missing key" when absent.
  Node operator[](const std::string& key) const;
  // Child by key, or nullopt when absent.
  std::optional<Node> find(const std::string& key) const;
  // Elements of a sequence (throws unless this is a sequence).
  std::vector<Node> items() const;
  // Keys of a mapping, in file order (throws unless this is a mapping).
  std::vector<std::string> keys() const;

  bool is_map() const { return node_.IsMap(); }
  bool is_sequence() const { return node_.IsSequence(); }
  bool is_scalar() const { return node_.IsScalar(); }

  // Converts the value; throws ConfigError naming the expected type.
  template <class T> T as() const;
  template <class T> T get(const std::string& key) const { return (*this)[key].template as<T>(); }
  template <class T> T get(const std::string& key, const T& fallback) const {
    auto child = find(key);
    return child ? child->template as<T>() : fallback;
  }
  // Rejects keys not in `allowed` (catches typos such as "stpes").
  void expect_only(const std::vector<std::string>& allowed) const;

  // "file:line: path: message" for this node.
  [[noreturn]] void fail(const std::string& message) const;
  std::string where() const;
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  const YAML::Node& yaml() const { return node_; }

 private:
  std::string key_text(const YAML::Node& key) const;
  YAML::Node node_;
  std::string file_;
  std::string path_;
};

template <> std::string Node::as<std::string>() const;
template <> double Node::as<double>() const;
template <> int Node::as<int>() const;
template <> long long Node::as<long long>() const;
template <> unsigned long long Node::as<unsigned long long>() const;
template <> bool Node::as<bool>() const;
template <> std::vector<double> Node::as<std::vector<double>>() const;
template <> std::vector<std::string> Node::as<std::vector<std::string>>() const;

// The file a string node names: as given if absolute, else beside the config file, else
// relative to the working directory; a missing file fails naming the node and both paths tried.
std::string resolve_file(const Node& node);

}  // namespace lpz::config
