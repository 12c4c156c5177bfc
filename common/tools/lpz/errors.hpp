// Failures of a command, with the exit code the tool returns for them
// (the project's codes: 1 refused, 2 bad input, 3 no peer answered).
#pragma once

#include <stdexcept>
#include <string>

namespace lpz::cli {

enum ExitCode : int { kOk = 0, kRefused = 1, kBadInput = 2, kNoPeer = 3 };

class CommandError : public std::runtime_error {
 public:
  CommandError(int code, const std::string& message) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

}  // namespace lpz::cli
