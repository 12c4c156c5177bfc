// SPDX-License-Identifier: MIT
#include "lpz/config.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace lpz::config {

namespace {
std::string join_path(const std::string& base, const std::string& key) {
  return base.empty() ? key : base + "." + key;
}
const char* kind_name(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Scalar: return "a value";
    case YAML::NodeType::Null: return "empty";
    default: return "undefined";
  }
}
}  // namespace

Node::Node(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

Node Node::parse(const std::string& text, const std::string& name) {
  try {
    YAML::Node root = YAML::Load(text);
    if (!root.IsMap()) throw ConfigError(name + ": the top level must be a mapping of keys");
    return Node(root, name, "");
  } catch (const YAML::Exception& e) {
    std::ostringstream msg;
    msg << name << ":" << (e.mark.line + 1) << ":" << (e.mark.column + 1)
        << ": YAML syntax error: " << e.msg;
    throw ConfigError(msg.str());
  }
}

Node Node::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the configuration file");
  std::stringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

std::string Node::where() const {
  std::ostringstream s;
  s << file_;
  if (node_.IsDefined() && node_.Mark().line >= 0) s << ":" << (node_.Mark().line + 1);
  if (!path_.empty()) s << ": " << path_;
  return s.str();
}

void Node::fail(const std::string& message) const { throw ConfigError(where() + ": " + message); }

bool Node::has(const std::string& key) const { return node_.IsMap() && node_[key].IsDefined(); }

std::optional<Node> Node::find(const std::string& key) const {
  if (!node_.IsMap()) fail("expected a mapping of keys, found " + std::string(kind_name(node_)));
  YAML::Node child = node_[key];
  if (!child.IsDefined() || child.IsNull()) return std::nullopt;
  return Node(child, file_, join_path(path_, key));
}

Node Node::operator[](const std::string& key) const {
  auto child = find(key);
  if (!child) {
    std::ostringstream s;
    s << file_;
    if (node_.Mark().line >= 0) s << ":" << (node_.Mark().line + 1);
    s << ": missing key '" << join_path(path_, key) << "'";
    throw ConfigError(s.str());
  }
  return *child;
}

std::vector<Node> Node::items() const {
  if (!node_.IsSequence()) fail("expected a list, found " + std::string(kind_name(node_)));
  std::vector<Node> out;
  for (std::size_t i = 0; i < node_.size(); ++i)
    out.emplace_back(node_[i], file_, path_ + "[" + std::to_string(i) + "]");
  return out;
}

// A mapping's key as text; a list or mapping used as a key ("[a, b]: 1") is an error naming it.
std::string Node::key_text(const YAML::Node& key) const {
  if (!key.IsScalar())
    Node(key, file_, path_).fail("a key must be a plain name, found " + std::string(kind_name(key)));
  return key.Scalar();
}

std::vector<std::string> Node::keys() const {
  if (!node_.IsMap()) fail("expected a mapping of keys, found " + std::string(kind_name(node_)));
  std::vector<std::string> out;
  for (const auto& kv : node_) out.push_back(key_text(kv.first));
  return out;
}

void Node::expect_only(const std::vector<std::string>& allowed) const {
  if (node_.IsNull()) return;
  if (!node_.IsMap()) fail("expected a mapping of keys, found " + std::string(kind_name(node_)));
  for (const auto& kv : node_) {
    const auto key = key_text(kv.first);
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == key;
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      Node(kv.first, file_, join_path(path_, key)).fail("unknown key (allowed here: " + list + ")");
    }
  }
}

namespace {
template <class T>
T convert(const Node& n, const char* expected) {
  if (!n.yaml().IsScalar()) n.fail(std::string("expected ") + expected + ", found " + kind_name(n.yaml()));
  try {
    return n.yaml().as<T>();
  } catch (const YAML::Exception&) {
    n.fail(std::string("expected ") + expected + ", found '" + n.yaml().Scalar() + "'");
  }
}
}  // namespace

template <> std::string Node::as<std::string>() const { return convert<std::string>(*this, "a string"); }
template <> double Node::as<double>() const { return convert<double>(*this, "a number"); }
template <> int Node::as<int>() const { return convert<int>(*this, "an integer"); }
template <> long long Node::as<long long>() const { return convert<long long>(*this, "an integer"); }
template <> unsigned long long Node::as<unsigned long long>() const {
  const auto v = convert<long long>(*this, "a non-negative integer");
  if (v < 0) fail("expected a non-negative integer, found " + std::to_string(v));
  return static_cast<unsigned long long>(v);
}
template <> bool Node::as<bool>() const { return convert<bool>(*this, "true or false"); }
template <> std::vector<double> Node::as<std::vector<double>>() const {
  std::vector<double> out;
  for (const auto& item : items()) out.push_back(item.as<double>());
  return out;
}
template <> std::vector<std::string> Node::as<std::vector<std::string>>() const {
  std::vector<std::string> out;
  for (const auto& item : items()) out.push_back(item.as<std::string>());
  return out;
}

std::string resolve_file(const Node& node) {
  namespace fs = std::filesystem;
  const std::string name = node.as<std::string>();
  const fs::path p(name);
  if (p.is_absolute()) {
    if (!fs::exists(p)) node.fail("file not found: " + name);
    return name;
  }
  const fs::path beside = fs::path(node.file()).parent_path() / p;
  if (fs::exists(beside)) return beside.string();
  if (fs::exists(p)) return name;
  node.fail("file not found: tried " + beside.string() + " (beside the config file) and " +
            (fs::current_path() / p).string());
}

}  // namespace lpz::config
