// SPDX-License-Identifier: MIT
#include "worker.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <sstream>
#include <optional>
#include <stdexcept>
#include <utility>

#include "lpz/process.hpp"

namespace lpz::server {

namespace {

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

void write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the sweep is gone: nobody to answer
    done += static_cast<std::size_t>(n);
  }
}

void flush_output() {
  if (auto logger = spdlog::default_logger()) logger->flush();
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
}

// Lines from a file descriptor, waiting in slices so that a stop request is noticed while idle.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}

  std::optional<std::string> next(const std::atomic<bool>& stop) {
    for (;;) {
      const auto newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        return line;
      }
      if (end_) {
        if (buffer_.empty()) return std::nullopt;
        return std::exchange(buffer_, {});
      }
      if (stop) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char chunk[4096];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) end_ = true;
      else buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

 private:
  int fd_;
  std::string buffer_;
  bool end_ = false;
};

// For its lifetime, the run's output (stdout, stderr, the log) goes to its log file, as a
// process's started with its output there would.
class RunOutput {
 public:
  explicit RunOutput(const std::string& path) {
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot open the run's log " + path + ": " + std::strerror(errno));
    flush_output();
    saved_out_ = ::dup(1);
    saved_err_ = ::dup(2);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
  }
  ~RunOutput() {
    flush_output();
    ::dup2(saved_out_, 1);
    ::dup2(saved_err_, 2);
    ::close(saved_out_);
    ::close(saved_err_);
  }
  RunOutput(const RunOutput&) = delete;
  RunOutput& operator=(const RunOutput&) = delete;

 private:
  int saved_out_ = -1, saved_err_ = -1;
};

// For its lifetime, the process runs in `dir` (relative paths of the run's file mean what they
// would for a process started there).
class RunFolder {
 public:
  explicit RunFolder(const std::string& dir) {
    char buf[4096];
    if (!::getcwd(buf, sizeof buf)) throw std::runtime_error(std::string("getcwd: ") + std::strerror(errno));
    home_ = buf;
    if (!dir.empty() && ::chdir(dir.c_str()) != 0)
      throw std::runtime_error("cannot enter the run's folder " + dir + ": " + std::strerror(errno));
  }
  ~RunFolder() {
    if (::chdir(home_.c_str()) != 0) std::cerr << "sim_server --worker: cannot return to " << home_ << "\n";
  }
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

 private:
  std::string home_;
};

}  // namespace

RunRequest parse_run_request(const std::string& line) {
  YAML::Node doc;
  try {
    doc = YAML::Load(line);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("request '" + line + "' is not a JSON object: " + e.what());
  }
  if (!doc.IsMap()) throw std::invalid_argument("request '" + line + "' is not a JSON object");
  RunRequest request;
  for (const auto& entry : doc) {
    const auto key = entry.first.as<std::string>();
    if (!entry.second.IsScalar())
      throw std::invalid_argument("request '" + line + "': '" + key + "' must be a string");
    const auto value = entry.second.as<std::string>();
    if (key == "config") request.config = value;
    else if (key == "dir") request.dir = value;
    else if (key == "log") request.log = value;
    else if (key == "id") request.id = value;
    else throw std::invalid_argument("request '" + line + "': unknown key '" + key + "' (allowed: config, dir, log, id)");
  }
  if (request.config.empty()) throw std::invalid_argument("request '" + line + "': 'config' (the run's file) is missing");
  return request;
}

std::string run_answer(const std::string& id, int code, double seconds, bool stopped, const std::string& error) {
  std::ostringstream out;
  out << "{\"id\": " << json_string(id) << ", \"code\": " << code << ", \"seconds\": " << seconds;
  if (stopped) out << ", \"stopped\": true";
  if (!error.empty()) out << ", \"error\": " << json_string(error);
  out << "}";
  return out.str();
}

int run_worker(const ServeOptions& options, int in_fd, int out_fd) {
  if (!options.common.config_path.empty())
    throw std::invalid_argument("--worker takes each run's --config from its input, not from the command line");
  if (!options.db_path.empty()) throw std::invalid_argument("--worker: each run's database is its file's (no --db)");
  install_stop_handlers();
  Participants participants;
  LineReader reader(in_fd);
  while (auto line = reader.next(stop_flag())) {
    if (line->find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto start = std::chrono::steady_clock::now();
    RunRequest request;
    int code = exit_code::bad_input;
    std::string error;
    try {
      request = parse_run_request(*line);
      RunFolder folder(request.dir);
      std::optional<RunOutput> output;
      if (!request.log.empty()) output.emplace(request.log);
      ServeOptions run = options;
      run.common.config_path = request.config;
      code = run_main("sim_server", [&] { return serve(run, participants); });
    } catch (const std::exception& e) {  // the request itself: its run did not start
      error = e.what();
      std::cerr << "sim_server --worker: " << error << "\n";
    }
    // After a failure the next run starts from a fresh participant: whatever broke stays behind.
    if (code != exit_code::done) participants.release();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    write_all(out_fd, run_answer(request.id, code, seconds, stop_requested(), error) + "\n");
    if (stop_requested()) break;
  }
  return exit_code::done;
}

}  // namespace lpz::server
