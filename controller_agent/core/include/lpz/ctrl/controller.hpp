// SPDX-License-Identifier: MIT
// The controller interface the agent drives, and the bookkeeping every controller shares:
// declared parameters (name, default, range, help), named internals in a fixed order, and
// the full state for store/restore/reset. See docs/controllers.md.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "lpz/ctrl/drand48.hpp"

namespace lpz::ctrl {

struct ParamDecl {
  std::string name;
  double default_value = 0;
  double min_value = 0;
  double max_value = 0;
  std::string help;
  bool integer = false;  // only whole numbers (flags 0/1, counts, choices)
};

class Controller {
 public:
  virtual ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  virtual const char* kind() const = 0;

  // Sizes the state and initialises it; draws from `rng` as the reference does (most kinds
  // draw nothing). Throws std::invalid_argument for unusable dimensions.
  void init(int n_sensors, int n_motors, Drand48& rng);
  bool initialised() const { return initialised_; }
  int sensor_count() const { return n_; }
  int motor_count() const { return m_; }

  // One control step, learning included: y = motors for sensors x. x must have n_sensors
  // entries (else std::invalid_argument); y is resized to n_motors if needed (no allocation
  // when it already has the size).
  void step(const Eigen::VectorXd& x, Eigen::VectorXd& y);
  // The same step in two halves, for a shell that wants its motors out before the learning:
  // act() computes y (same checks as step()), finish_step() then does the rest. act() followed
  // by finish_step() is bit-identical to step(). Kinds that learn after acting, as the reference's
  // Sox and Sos do, split there; the others do everything in act().
  void act(const Eigen::VectorXd& x, Eigen::VectorXd& y);
  void finish_step() { on_finish_step(); }

  const std::vector<ParamDecl>& parameters() const { return decls_; }
  bool has_parameter(const std::string& name) const;
  double get(const std::string& name) const;
  // std::invalid_argument (unknown name, lists the known ones; non-integer for an integer
  // parameter), std::out_of_range (names the parameter and the allowed range).
  void set(const std::string& name, double value);

  // Internals: names like "A[0,1]" (row-major) and "h[0]", in the documented order.
  std::vector<std::string> internal_names() const;
  Eigen::Index internal_count() const;
  void internals(Eigen::VectorXd& out) const;  // no allocation if out has the size
  void write_internals(double* out) const;      // writes internal_count() values

  // Text state file: kind, dimensions, parameters by name, then every state matrix with name
  // and dimensions, 17 significant digits. restore checks kind, dimensions and names and throws
  // std::runtime_error saying what does not match. The controller must be initialised.
  void store(std::ostream& out) const;
  void restore(std::istream& in);

  // Back to the state right after init (parameters keep their current values).
  void reset();
  // Makes the current state the one reset() returns to (a controller restored from a stored
  // state and used as a part of another, e.g. a primitive, resets to what was stored).
  void keep_as_initial();
  // False if any state element is NaN or infinite.
  bool state_finite() const;

  // Guided self-organisation (Sox): a motor teaching signal y_G (m values, clipped to +-0.95)
  // or a desired sensor vector x_G (n values) turned into y_G by the inverse model; used once
  // at the next learning step. Other kinds throw std::logic_error.
  virtual bool supports_teaching() const { return false; }
  virtual void set_motor_teaching(const Eigen::VectorXd& y_teaching);
  virtual void set_sensor_teaching(const Eigen::VectorXd& x_teaching);

  // Shaping by a reward r (Sox, InvertMotorNStep): the next controller update (C, h; not the
  // model, not teaching) is scaled by 1 - 0.99 tanh(r): a high reward keeps the behaviour, no or
  // negative reward lets it change faster. Used once. Other kinds throw std::logic_error.
  virtual bool supports_reward() const { return false; }
  virtual void set_reward(double r);

 protected:
  Controller();

  // Declare a parameter backed by a member; the member is set to the default.
  void declare(ParamDecl decl, double* value);
  // Register a state matrix. `logged`: part of the internals (in registration order);
  // `vector`: named "v[i]" instead of "M[i,j]". Every registered matrix is stored/restored.
  void state_matrix(const std::string& name, Eigen::MatrixXd* m, bool logged);
  void state_vector(const std::string& name, Eigen::VectorXd* v, bool logged);
  // Scalars: logged internals and/or stored state.
  void state_scalar(const std::string& name, double* value, bool logged);
  void state_counter(const std::string& name, std::int64_t* value);
  // Separate generators the controller owns (stored with the state).
  void state_generator(const std::string& name, Drand48* rng);
  // A part this one is made of (built with it): all of `part`'s state entries become this one's
  // too, named prefix + name (e.g. "sox.A"), so they are stored, restored, reset and logged with it.
  void include_state(const std::string& prefix, Controller& part);
  // A controller of any kind this one owns and drives (e.g. a primitive), with parameters of its
  // own and not logged: its whole state file is stored inside this one's, restored with it (all
  // or nothing), reset with it and checked by state_finite().
  void state_child(const std::string& name, Controller* child);

  // Allocate and initialise the state (n_, m_ are set). Preallocate all workspaces here.
  virtual void on_init(Drand48& rng) = 0;
  virtual void on_step(const Eigen::VectorXd& x, Eigen::VectorXd& y) = 0;
  // The halves of on_step (see act()); by default all of it happens in on_act.
  virtual void on_act(const Eigen::VectorXd& x, Eigen::VectorXd& y) { on_step(x, y); }
  virtual void on_finish_step() {}
  // Called after a parameter changed through set() or restore().
  virtual void on_parameter_set(const std::string& /*name*/) {}
  // Smallest dimensions the kind supports (Sox etc. need n, m >= 1).
  virtual void check_dimensions(int n_sensors, int n_motors) const;
  // restore() asks before it applies anything: throw if this (in-range) value cannot be used with
  // the current state (e.g. an expert index beyond the experts the controller has).
  virtual void check_restored_parameter(const std::string& /*name*/, double /*value*/) const {}

  // Parameter values by name as doubles, rounded for integer parameters.
  int as_int(double value) const { return static_cast<int>(value); }

  int n_ = 0;
  int m_ = 0;

 private:
  struct Entry {
    enum class Kind { matrix, vector, scalar, counter, generator, child } kind;
    std::string name;
    void* ptr;
    bool logged;
  };
  struct Snapshot;
  struct Parsed;  // a state file read but not applied yet
  void take_snapshot();
  void read_state(std::istream& in, Parsed& out) const;  // throws, changes nothing
  void apply_state(Parsed& parsed);
  const ParamDecl& decl(const std::string& name) const;
  std::string known_parameters() const;

  std::vector<ParamDecl> decls_;
  std::vector<double*> values_;
  std::vector<Entry> entries_;
  std::unique_ptr<Snapshot> snapshot_;
  bool initialised_ = false;
};

// Factory for the kinds: sox, sos, invertmotornstep, dep, sine, constant, babbling, experts.
// Unknown kind -> std::invalid_argument listing the known kinds.
std::unique_ptr<Controller> make_controller(const std::string& kind);
std::vector<std::string> controller_kinds();

}  // namespace lpz::ctrl
