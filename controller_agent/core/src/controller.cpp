// SPDX-License-Identifier: MIT
#include "lpz/ctrl/controller.hpp"

#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace lpz::ctrl {

namespace {
constexpr const char* kMagic = "lpzdds-controller-state";
constexpr int kFormatVersion = 1;

std::string format_range(const ParamDecl& d) {
  std::ostringstream s;
  s << std::setprecision(17) << "[" << d.min_value << ", " << d.max_value << "]";
  return s.str();
}

// Reads whitespace-separated tokens and reports what was expected when the file ends early.
class TokenReader {
 public:
  explicit TokenReader(std::istream& in) : in_(in) {}
  std::string word(const char* what) {
    std::string w;
    if (!(in_ >> w)) fail(std::string("unexpected end of file, expected ") + what);
    return w;
  }
  void expect(const std::string& expected) {
    const std::string w = word(expected.c_str());
    if (w != expected) fail("expected '" + expected + "', found '" + w + "'");
  }
  double number(const char* what) {
    const std::string w = word(what);
    char* end = nullptr;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0') fail(std::string("expected a number for ") + what + ", found '" + w + "'");
    return v;
  }
  long long integer(const char* what) {
    const std::string w = word(what);
    char* end = nullptr;
    const long long v = std::strtoll(w.c_str(), &end, 10);
    if (end == w.c_str() || *end != '\0') fail(std::string("expected an integer for ") + what + ", found '" + w + "'");
    return v;
  }
  [[noreturn]] void fail(const std::string& msg) const {
    throw std::runtime_error("controller state file: " + msg);
  }

 private:
  std::istream& in_;
};

const char* kind_word(int k) {
  static const char* words[] = {"matrix", "vector", "scalar", "counter", "generator", "child"};
  return words[k];
}
}  // namespace

struct Controller::Snapshot {
  std::vector<Eigen::MatrixXd> matrices;
  std::vector<double> scalars;
  std::vector<std::int64_t> counters;
  std::vector<std::uint64_t> generators;
};

struct Controller::Parsed {
  std::vector<std::pair<std::string, double>> params;
  Snapshot state;
  std::vector<std::unique_ptr<Parsed>> children;  // in registration order
};

Controller::Controller() = default;
Controller::~Controller() = default;

void Controller::declare(ParamDecl d, double* value) {
  *value = d.default_value;
  decls_.push_back(std::move(d));
  values_.push_back(value);
}

void Controller::state_matrix(const std::string& name, Eigen::MatrixXd* m, bool logged) {
  entries_.push_back({Entry::Kind::matrix, name, m, logged});
}
void Controller::state_vector(const std::string& name, Eigen::VectorXd* v, bool logged) {
  entries_.push_back({Entry::Kind::vector, name, v, logged});
}
void Controller::state_scalar(const std::string& name, double* value, bool logged) {
  entries_.push_back({Entry::Kind::scalar, name, value, logged});
}
void Controller::state_counter(const std::string& name, std::int64_t* value) {
  entries_.push_back({Entry::Kind::counter, name, value, false});
}
void Controller::state_generator(const std::string& name, Drand48* rng) {
  entries_.push_back({Entry::Kind::generator, name, rng, false});
}
void Controller::state_child(const std::string& name, Controller* child) {
  entries_.push_back({Entry::Kind::child, name, child, false});
}

void Controller::include_state(const std::string& prefix, Controller& part) {
  for (const Entry& e : part.entries_) entries_.push_back({e.kind, prefix + e.name, e.ptr, e.logged});
}

void Controller::check_dimensions(int n_sensors, int n_motors) const {
  if (n_sensors < 1 || n_motors < 1)
    throw std::invalid_argument(std::string(kind()) + ": needs at least one sensor and one motor, got " +
                                std::to_string(n_sensors) + " sensors and " + std::to_string(n_motors) +
                                " motors");
}

void Controller::init(int n_sensors, int n_motors, Drand48& rng) {
  check_dimensions(n_sensors, n_motors);
  n_ = n_sensors;
  m_ = n_motors;
  on_init(rng);
  take_snapshot();
  initialised_ = true;
}

void Controller::take_snapshot() {
  auto snap = std::make_unique<Snapshot>();
  for (const Entry& e : entries_) {
    switch (e.kind) {
      case Entry::Kind::matrix: snap->matrices.push_back(*static_cast<Eigen::MatrixXd*>(e.ptr)); break;
      case Entry::Kind::vector: snap->matrices.push_back(*static_cast<Eigen::VectorXd*>(e.ptr)); break;
      case Entry::Kind::scalar: snap->scalars.push_back(*static_cast<double*>(e.ptr)); break;
      case Entry::Kind::counter: snap->counters.push_back(*static_cast<std::int64_t*>(e.ptr)); break;
      case Entry::Kind::generator: snap->generators.push_back(static_cast<Drand48*>(e.ptr)->state()); break;
      case Entry::Kind::child: break;  // a child keeps its own snapshot
    }
  }
  snapshot_ = std::move(snap);
}

void Controller::keep_as_initial() {
  if (!initialised_) throw std::logic_error(std::string(kind()) + ": keep_as_initial() before init()");
  take_snapshot();
  for (const Entry& e : entries_)
    if (e.kind == Entry::Kind::child) static_cast<Controller*>(e.ptr)->keep_as_initial();
}

void Controller::reset() {
  if (!snapshot_) return;
  std::size_t mi = 0, si = 0, ci = 0, gi = 0;
  for (const Entry& e : entries_) {
    switch (e.kind) {
      case Entry::Kind::matrix: *static_cast<Eigen::MatrixXd*>(e.ptr) = snapshot_->matrices[mi++]; break;
      case Entry::Kind::vector: *static_cast<Eigen::VectorXd*>(e.ptr) = snapshot_->matrices[mi++]; break;
      case Entry::Kind::scalar: *static_cast<double*>(e.ptr) = snapshot_->scalars[si++]; break;
      case Entry::Kind::counter: *static_cast<std::int64_t*>(e.ptr) = snapshot_->counters[ci++]; break;
      case Entry::Kind::generator: static_cast<Drand48*>(e.ptr)->set_state(snapshot_->generators[gi++]); break;
      case Entry::Kind::child: static_cast<Controller*>(e.ptr)->reset(); break;
    }
  }
}

bool Controller::state_finite() const {
  for (const Entry& e : entries_) {
    switch (e.kind) {
      case Entry::Kind::matrix:
        if (!static_cast<const Eigen::MatrixXd*>(e.ptr)->allFinite()) return false;
        break;
      case Entry::Kind::vector:
        if (!static_cast<const Eigen::VectorXd*>(e.ptr)->allFinite()) return false;
        break;
      case Entry::Kind::scalar:
        if (!std::isfinite(*static_cast<const double*>(e.ptr))) return false;
        break;
      case Entry::Kind::child:
        if (!static_cast<const Controller*>(e.ptr)->state_finite()) return false;
        break;
      default: break;
    }
  }
  return true;
}

void Controller::step(const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  if (!initialised_) throw std::logic_error(std::string(kind()) + ": step() before init()");
  if (x.size() != n_)
    throw std::invalid_argument(std::string(kind()) + ": step() got " + std::to_string(x.size()) +
                                " sensor values, the controller was initialised with " + std::to_string(n_));
  if (y.size() != m_) y.resize(m_);
  on_step(x, y);
}

void Controller::act(const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  if (!initialised_) throw std::logic_error(std::string(kind()) + ": act() before init()");
  if (x.size() != n_)
    throw std::invalid_argument(std::string(kind()) + ": act() got " + std::to_string(x.size()) +
                                " sensor values, the controller was initialised with " + std::to_string(n_));
  if (y.size() != m_) y.resize(m_);
  on_act(x, y);
}

std::string Controller::known_parameters() const {
  std::string s;
  for (const auto& d : decls_) s += (s.empty() ? "" : ", ") + d.name;
  return s.empty() ? "(none)" : s;
}

const ParamDecl& Controller::decl(const std::string& name) const {
  for (const auto& d : decls_)
    if (d.name == name) return d;
  throw std::invalid_argument(std::string(kind()) + ": unknown parameter '" + name +
                              "'; known parameters: " + known_parameters());
}

bool Controller::has_parameter(const std::string& name) const {
  for (const auto& d : decls_)
    if (d.name == name) return true;
  return false;
}

double Controller::get(const std::string& name) const {
  const ParamDecl& d = decl(name);
  return *values_[static_cast<std::size_t>(&d - decls_.data())];
}

void Controller::set(const std::string& name, double value) {
  const ParamDecl& d = decl(name);
  if (!(value >= d.min_value && value <= d.max_value)) {
    std::ostringstream s;
    s << std::setprecision(17) << kind() << ": parameter '" << name << "' = " << value
      << " is out of range; allowed " << format_range(d);
    throw std::out_of_range(s.str());
  }
  if (d.integer && value != std::floor(value))
    throw std::invalid_argument(std::string(kind()) + ": parameter '" + name + "' takes whole numbers only");
  *values_[static_cast<std::size_t>(&d - decls_.data())] = value;
  on_parameter_set(name);
}

std::vector<std::string> Controller::internal_names() const {
  std::vector<std::string> names;
  for (const Entry& e : entries_) {
    if (!e.logged) continue;
    if (e.kind == Entry::Kind::matrix) {
      const auto& m = *static_cast<const Eigen::MatrixXd*>(e.ptr);
      for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j)
          names.push_back(e.name + "[" + std::to_string(i) + "," + std::to_string(j) + "]");
    } else if (e.kind == Entry::Kind::vector) {
      const auto& v = *static_cast<const Eigen::VectorXd*>(e.ptr);
      for (Eigen::Index i = 0; i < v.size(); ++i) names.push_back(e.name + "[" + std::to_string(i) + "]");
    } else if (e.kind == Entry::Kind::scalar) {
      names.push_back(e.name);
    }
  }
  return names;
}

Eigen::Index Controller::internal_count() const {
  Eigen::Index count = 0;
  for (const Entry& e : entries_) {
    if (!e.logged) continue;
    if (e.kind == Entry::Kind::matrix) count += static_cast<const Eigen::MatrixXd*>(e.ptr)->size();
    else if (e.kind == Entry::Kind::vector) count += static_cast<const Eigen::VectorXd*>(e.ptr)->size();
    else if (e.kind == Entry::Kind::scalar) count += 1;
  }
  return count;
}

void Controller::internals(Eigen::VectorXd& out) const {
  const Eigen::Index count = internal_count();
  if (out.size() != count) out.resize(count);
  write_internals(out.data());
}

void Controller::write_internals(double* out) const {
  std::size_t k = 0;
  for (const Entry& e : entries_) {
    if (!e.logged) continue;
    if (e.kind == Entry::Kind::matrix) {
      const auto& m = *static_cast<const Eigen::MatrixXd*>(e.ptr);
      for (Eigen::Index i = 0; i < m.rows(); ++i)
        for (Eigen::Index j = 0; j < m.cols(); ++j) out[k++] = m(i, j);
    } else if (e.kind == Entry::Kind::vector) {
      const auto& v = *static_cast<const Eigen::VectorXd*>(e.ptr);
      for (Eigen::Index i = 0; i < v.size(); ++i) out[k++] = v(i);
    } else if (e.kind == Entry::Kind::scalar) {
      out[k++] = *static_cast<const double*>(e.ptr);
    }
  }
}

void Controller::store(std::ostream& out) const {
  if (!initialised_) throw std::logic_error(std::string(kind()) + ": store() before init()");
  out << std::setprecision(17);
  out << kMagic << " " << kFormatVersion << "\n";
  out << "kind " << kind() << "\n";
  out << "sensors " << n_ << "\nmotors " << m_ << "\n";
  out << "parameters " << decls_.size() << "\n";
  for (std::size_t i = 0; i < decls_.size(); ++i) out << decls_[i].name << " " << *values_[i] << "\n";
  out << "state " << entries_.size() << "\n";
  for (const Entry& e : entries_) {
    out << kind_word(static_cast<int>(e.kind)) << " " << e.name;
    switch (e.kind) {
      case Entry::Kind::matrix: {
        const auto& m = *static_cast<const Eigen::MatrixXd*>(e.ptr);
        out << " " << m.rows() << " " << m.cols() << "\n";
        for (Eigen::Index i = 0; i < m.rows(); ++i) {
          for (Eigen::Index j = 0; j < m.cols(); ++j) out << (j ? " " : "") << m(i, j);
          out << "\n";
        }
        break;
      }
      case Entry::Kind::vector: {
        const auto& v = *static_cast<const Eigen::VectorXd*>(e.ptr);
        out << " " << v.size() << "\n";
        for (Eigen::Index i = 0; i < v.size(); ++i) out << (i ? " " : "") << v(i);
        out << "\n";
        break;
      }
      case Entry::Kind::scalar: out << " " << *static_cast<const double*>(e.ptr) << "\n"; break;
      case Entry::Kind::counter: out << " " << *static_cast<const std::int64_t*>(e.ptr) << "\n"; break;
      case Entry::Kind::generator: out << " " << static_cast<const Drand48*>(e.ptr)->state() << "\n"; break;
      case Entry::Kind::child:
        out << "\n";
        static_cast<const Controller*>(e.ptr)->store(out);
        out << std::setprecision(17);
        break;
    }
  }
  out << "end\n";
}

void Controller::restore(std::istream& in) {
  if (!initialised_) throw std::logic_error(std::string(kind()) + ": restore() before init()");
  // Read everything first, so a bad file leaves the controller (and its children) untouched.
  Parsed parsed;
  read_state(in, parsed);
  apply_state(parsed);
}

void Controller::read_state(std::istream& in, Parsed& p) const {
  TokenReader r(in);
  r.expect(kMagic);
  if (r.integer("the format version") != kFormatVersion) r.fail("unsupported format version");
  r.expect("kind");
  const std::string k = r.word("the controller kind");
  if (k != kind()) r.fail("the file holds a '" + k + "' controller, this agent runs '" + kind() + "'");
  r.expect("sensors");
  const long long ns = r.integer("the sensor count");
  r.expect("motors");
  const long long nm = r.integer("the motor count");
  if (ns != n_ || nm != m_)
    r.fail("the file is for " + std::to_string(ns) + " sensors x " + std::to_string(nm) +
           " motors, the controller has " + std::to_string(n_) + " x " + std::to_string(m_));
  r.expect("parameters");
  const long long np = r.integer("the parameter count");
  for (long long i = 0; i < np; ++i) {
    std::string name = r.word("a parameter name");
    const double value = r.number(name.c_str());
    if (!has_parameter(name)) r.fail("unknown parameter '" + name + "'; known parameters: " + known_parameters());
    p.params.emplace_back(std::move(name), value);
  }
  r.expect("state");
  const long long ne = r.integer("the number of state entries");
  if (ne != static_cast<long long>(entries_.size()))
    r.fail("expected " + std::to_string(entries_.size()) + " state entries, found " + std::to_string(ne));
  Snapshot& s = p.state;
  for (const Entry& e : entries_) {
    const std::string word = kind_word(static_cast<int>(e.kind));
    const std::string kw = r.word("a state entry");
    const std::string name = r.word("a state entry name");
    if (kw != word || name != e.name) r.fail("expected '" + word + " " + e.name + "', found '" + kw + " " + name + "'");
    switch (e.kind) {
      case Entry::Kind::matrix:
      case Entry::Kind::vector: {
        Eigen::Index rows = 0, cols = 1;
        Eigen::Index want_rows = 0, want_cols = 1;
        if (e.kind == Entry::Kind::matrix) {
          const auto& m = *static_cast<const Eigen::MatrixXd*>(e.ptr);
          want_rows = m.rows();
          want_cols = m.cols();
          rows = r.integer("rows");
          cols = r.integer("columns");
        } else {
          want_rows = static_cast<const Eigen::VectorXd*>(e.ptr)->size();
          rows = r.integer("the length");
        }
        if (rows != want_rows || cols != want_cols)
          r.fail(name + " is " + std::to_string(rows) + "x" + std::to_string(cols) + " in the file, expected " +
                 std::to_string(want_rows) + "x" + std::to_string(want_cols));
        Eigen::MatrixXd m(rows, cols);
        for (Eigen::Index i = 0; i < rows; ++i)
          for (Eigen::Index j = 0; j < cols; ++j) m(i, j) = r.number(name.c_str());
        s.matrices.push_back(std::move(m));
        break;
      }
      case Entry::Kind::scalar: s.scalars.push_back(r.number(name.c_str())); break;
      case Entry::Kind::counter: s.counters.push_back(r.integer(name.c_str())); break;
      case Entry::Kind::generator:
        s.generators.push_back(static_cast<std::uint64_t>(r.integer(name.c_str())));
        break;
      case Entry::Kind::child: {
        auto child = std::make_unique<Parsed>();
        try {
          static_cast<const Controller*>(e.ptr)->read_state(in, *child);
        } catch (const std::runtime_error& err) {
          r.fail("in " + name + ": " + err.what());
        }
        p.children.push_back(std::move(child));
        break;
      }
    }
  }
  r.expect("end");
  // Every parameter checked before anything is applied, so that a bad value changes nothing.
  for (const auto& [name, value] : p.params) {
    const ParamDecl& d = decl(name);
    if (!(value >= d.min_value && value <= d.max_value)) {
      std::ostringstream msg;
      msg << std::setprecision(17) << "parameter '" << name << "' = " << value << " is out of range; allowed "
          << format_range(d);
      r.fail(msg.str());
    }
    if (d.integer && value != std::floor(value)) r.fail("parameter '" + name + "' takes whole numbers only");
    try {
      check_restored_parameter(name, value);
    } catch (const std::exception& e) {
      r.fail(e.what());
    }
  }
}

void Controller::apply_state(Parsed& p) {
  for (const auto& [name, value] : p.params) set(name, value);  // checked by read_state
  std::size_t mi = 0, si = 0, ci = 0, gi = 0, ki = 0;
  const Snapshot& s = p.state;
  for (const Entry& e : entries_) {
    switch (e.kind) {
      case Entry::Kind::matrix: *static_cast<Eigen::MatrixXd*>(e.ptr) = s.matrices[mi++]; break;
      case Entry::Kind::vector: *static_cast<Eigen::VectorXd*>(e.ptr) = s.matrices[mi++]; break;
      case Entry::Kind::scalar: *static_cast<double*>(e.ptr) = s.scalars[si++]; break;
      case Entry::Kind::counter: *static_cast<std::int64_t*>(e.ptr) = s.counters[ci++]; break;
      case Entry::Kind::generator: static_cast<Drand48*>(e.ptr)->set_state(s.generators[gi++]); break;
      case Entry::Kind::child: static_cast<Controller*>(e.ptr)->apply_state(*p.children[ki++]); break;
    }
  }
}

void Controller::set_motor_teaching(const Eigen::VectorXd&) {
  throw std::logic_error(std::string(kind()) + ": this controller does not support teaching");
}
void Controller::set_sensor_teaching(const Eigen::VectorXd&) {
  throw std::logic_error(std::string(kind()) + ": this controller does not support teaching");
}
void Controller::set_reward(double) {
  throw std::logic_error(std::string(kind()) + ": this controller does not support reward-modulated learning");
}

}  // namespace lpz::ctrl
