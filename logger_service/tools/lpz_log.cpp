// SPDX-License-Identifier: MIT
// lpz_log: inspect and export logger databases without DDS.
//   lpz_log info   --db run.sqlite [--config]
//   lpz_log check  --db run.sqlite [--run N]
//   lpz_log export --db run.sqlite [--run N] --format csv|guilogger --out DIR
//   lpz_log demo   --db demo.sqlite [--steps N] [--drop K]
//       a synthetic run to try the tools; --drop K loses every K-th sensor frame
//   lpz_log render run.sqlite --out x.mp4 [--robot ID] [--camera orbit|follow|tv]
//                  [--size 1280x720] [--fps 25] [--from S --to S]
//       the recording as a video with the viewer page's look (docs/viewer.md)
// Exit status: 0 fine, 1 check found losses or damage (render: a part failed), 2 bad input.
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "lpz/version.hpp"
#include "lpz/log/export.hpp"
#include "lpz/log/reader.hpp"
#include "lpz/log/store.hpp"
#include "video.hpp"

namespace {

using lpz::log::Reader;

// The newest run unless one was asked for.
int64_t pick_run(const Reader& reader, int64_t requested) {
  if (requested > 0) return reader.run(requested).id;
  const auto runs = reader.runs();
  if (runs.empty()) throw std::runtime_error(reader.path() + ": the database holds no runs");
  return runs.back().id;
}

std::string or_dash(const std::string& text) { return text.empty() ? "-" : text; }

void print_info(const Reader& reader, bool with_config) {
  const auto runs = reader.runs();
  std::cout << "database " << reader.path() << ": " << runs.size() << " run(s)\n";
  for (const auto& run : runs) {
    const auto& m = run.meta;
    std::cout << "\nrun " << run.id << " \"" << m.name << "\"\n"
              << "  started " << or_dash(m.started_at) << ", ended "
              << (run.ended_at.empty() ? "- (running or crashed)" : run.ended_at) << "\n"
              << "  seed " << or_dash(m.seed) << ", vendor " << or_dash(m.vendor) << ", version "
              << or_dash(m.version) << " (" << or_dash(m.git_revision) << "), host "
              << or_dash(m.host) << "\n"
              << "  config " << or_dash(m.config_path) << " (" << m.config_yaml.size()
              << " bytes stored)\n";
    if (with_config) std::cout << "  --- configuration as given ---\n" << m.config_yaml << "\n  ---\n";
    if (!run.summary_json.empty()) std::cout << "  summary " << run.summary_json << "\n";
    std::cout << "  events " << reader.events(run.id).size() << ", parameter changes "
              << reader.parameter_changes(run.id).size() << "\n";
    // The scene a view draws (recordings with one).
    for (const auto& g : reader.world_geometries(run.id)) {
      std::cout << "  scene world " << g.sim_id << "/" << g.world << ": " << g.shapes.size() << " shapes, "
                << g.body_count << " movable";
      if (g.terrain_columns > 0) std::cout << ", terrain " << g.terrain_columns << " x " << g.terrain_rows;
      std::cout << "\n";
    }
    for (const auto& g : reader.robot_geometries(run.id))
      std::cout << "  scene robot " << g.robot_id << " in " << g.world << ": " << g.body_count << " bodies, "
                << g.shapes.size() << " shapes, " << g.rays.size() << " IR rays\n";
    for (const auto& s : reader.sources(run.id)) {
      const auto& c = s.recorded;
      std::printf("  %-22s table \"%s\", %zu channels, every %u step(s)%s\n", s.label().c_str(),
                  s.table.c_str(), s.channels.size(), s.step_interval,
                  s.robot.empty() ? "" : (", robot " + s.robot).c_str());
      std::printf("  %-22s received %llu of %llu expected (gaps %llu, duplicates %llu, restarts "
                  "%llu, malformed %llu), steps %llu..%llu\n",
                  "", static_cast<unsigned long long>(c.received),
                  static_cast<unsigned long long>(c.expected()),
                  static_cast<unsigned long long>(c.gaps),
                  static_cast<unsigned long long>(c.duplicates),
                  static_cast<unsigned long long>(c.restarts),
                  static_cast<unsigned long long>(c.malformed),
                  static_cast<unsigned long long>(c.first_step),
                  static_cast<unsigned long long>(c.last_step));
    }
  }
}

int print_check(const Reader& reader, int64_t run) {
  const auto report = lpz::log::check(reader, run);
  std::cout << "integrity: " << report.integrity << "\n";
  for (const auto& s : report.sources) {
    const auto& c = s.source.recorded;
    std::printf("%-5s %-22s rows %lld, logger counted %llu received of %llu expected, "
                "missing by step scan %llu, restarts %llu, malformed %llu",
                s.ok() ? "OK" : "LOSS", s.source.label().c_str(), static_cast<long long>(s.rows),
                static_cast<unsigned long long>(c.received),
                static_cast<unsigned long long>(c.expected()),
                static_cast<unsigned long long>(s.missing),
                static_cast<unsigned long long>(s.restarts),
                static_cast<unsigned long long>(c.malformed));
    if (s.outside > 0)
      std::printf(" (%llu of them before the first or after the last stored step)",
                  static_cast<unsigned long long>(s.outside));
    if (s.while_free > 0)
      std::printf(", skipped while the robot ran free %llu", static_cast<unsigned long long>(s.while_free));
    if (s.with_dead_driver > 0)
      std::printf(", died with the agent that drove it %llu", static_cast<unsigned long long>(s.with_dead_driver));
    if (s.not_held > 0)
      std::printf(", not kept for this logger by its server %llu", static_cast<unsigned long long>(s.not_held));
    std::printf("\n");
    std::size_t shown = 0;
    for (const auto& gap : s.gaps) {
      if (++shown > 10) {
        std::printf("        ... %zu more gaps\n", s.gaps.size() - 10);
        break;
      }
      std::printf("        gap after step %llu: %llu missing, next step %llu (t=%.3f s)\n",
                  static_cast<unsigned long long>(gap.after_step),
                  static_cast<unsigned long long>(gap.missing),
                  static_cast<unsigned long long>(gap.next_step), gap.sim_time);
    }
  }
  std::cout << (report.ok() ? "check passed\n" : "CHECK FAILED: samples missing or damaged\n");
  return report.ok() ? 0 : 1;
}

// A small deterministic run shaped like the default experiment: robot sc0
// (4 sensors, 2 motors), agent ag0 driving it with a 2x4 matrix C and a
// bias vector h, one parameter change, one event.
void write_demo(const std::string& path, uint64_t steps, uint64_t drop_every) {
  auto store = lpz::log::Store::open(path);
  lpz::log::RunMetadata meta;
  meta.name = "demo";
  meta.config_yaml = "# synthetic data written by lpz_log demo\n";
  meta.seed = "1";
  meta.version = "demo";
  meta.started_at = "2026-01-01T00:00:00Z";
  const auto run = store.begin_run(meta);
  const auto sensors = store.add_source(run, "sensors", "sc0", {"x[0]", "x[1]", "x[2]", "x[3]"});
  const auto motors = store.add_source(run, "motors", "sc0", {"y[0]", "y[1]"});
  std::vector<std::string> internals;
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 4; ++j) internals.push_back("C[" + std::to_string(i) + "," + std::to_string(j) + "]");
  }
  internals.push_back("h[0]");
  internals.push_back("h[1]");
  const auto agent = store.add_source(run, "internals", "ag0", internals, {1, "sc0"});
  store.add_parameters(run, "ag0", 0, {{"epsC", 0.1, 0, 1, "learning rate of the controller"}});
  for (uint64_t step = 0; step < steps; ++step) {
    const double t = 0.01 * static_cast<double>(step);
    std::vector<double> x(4), y(2), c;
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(t * (1.0 + static_cast<double>(i)));
    for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::tanh(x[i] + x[i + 2]);
    for (std::size_t k = 0; k < 8; ++k) c.push_back(std::cos(0.3 * t + static_cast<double>(k)) * (1 - std::exp(-t)));
    c.push_back(0.1 * std::sin(t));
    c.push_back(-0.1 * std::sin(t));
    if (drop_every == 0 || step % drop_every != drop_every - 1) store.append(sensors, step, t, x);
    store.append(motors, step, t, y);
    store.append(agent, step, t, c);
    if (step == steps / 2) {
      store.add_parameter_change(run, "ag0", step, t, "epsC", 0.1, 0.2, "demo");
      store.add_event(run, "sim", step, t, "note", "half way");
    }
  }
  store.end_run(run, "2026-01-01T00:00:10Z", "{\"demo\":true}");
}

// The viewer executable: --viewer, else next to lpz_log (installed), else the build tree's.
std::string find_viewer(const std::string& requested) {
  namespace fs = std::filesystem;
  if (!requested.empty()) return requested;
  std::error_code ec;
  const auto beside = fs::read_symlink("/proc/self/exe", ec).parent_path() / "viewer";
  if (!ec && ::access(beside.c_str(), X_OK) == 0) return beside.string();
  return LPZ_VIEWER_EXECUTABLE;
}

int render(lpz::viewer::RenderOptions options, const std::string& size, double from, double to,
           const std::string& viewer) {
  try {
    std::tie(options.width, options.height) = lpz::viewer::parse_size(size);
    if (!std::isnan(from)) options.from = from;
    if (!std::isnan(to)) options.to = to;
    options.viewer = find_viewer(viewer);
    options.progress = [](const std::string& line) { std::cerr << "lpz_log render: " << line << "\n"; };
    const auto report = lpz::viewer::render_video(options);
    std::printf("%s: %ld frames (%.2f s of video at %g frames/s, %dx%d) rendered in %.1f s: %.1f frames/s "
                "(drawing %.1f s, capturing %.1f s, encoding %.1f s)\n",
                options.out.c_str(), report.frames, report.video_seconds, options.fps, options.width,
                options.height, report.wall_seconds, report.frames_per_second(), report.draw_seconds,
                report.capture_seconds, report.encode_seconds);
    return 0;
  } catch (const std::invalid_argument& e) {
    std::cerr << "lpz_log render: " << e.what() << "\n";
    return 2;
  } catch (const std::runtime_error& e) {  // a part failed: the viewer, Chromium, ffmpeg
    std::cerr << "lpz_log render: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Inspect and export lpzdds logger databases"};
  app.set_version_flag("--version", lpz::version_line());
  app.require_subcommand(1);
  std::string db;
  int64_t run = 0;
  std::string format = "csv";
  std::string out_dir;

  auto* info = app.add_subcommand("info", "runs, sources, counts and metadata");
  info->add_option("--db", db, "logger database")->required()->check(CLI::ExistingFile);
  bool with_config = false;
  info->add_flag("--config", with_config, "also print each run's stored configuration");

  auto* check = app.add_subcommand("check", "integrity, stored rows vs expected, gaps");
  check->add_option("--db", db, "logger database")->required()->check(CLI::ExistingFile);
  check->add_option("--run", run, "run id (default: the newest)");

  auto* exporter = app.add_subcommand("export", "write CSV or guilogger/gnuplot files");
  exporter->add_option("--db", db, "logger database")->required()->check(CLI::ExistingFile);
  exporter->add_option("--run", run, "run id (default: the newest)");
  exporter->add_option("--format", format, "csv | guilogger")
      ->check(CLI::IsMember({"csv", "guilogger"}));
  exporter->add_option("--out", out_dir, "output directory (created)")->required();

  uint64_t steps = 500;
  auto* demo = app.add_subcommand("demo", "write a small synthetic run (to try the tools)");
  demo->add_option("--db", db, "database to write (appends a run)")->required();
  demo->add_option("--steps", steps, "steps to record");
  uint64_t drop_every = 0;
  demo->add_option("--drop", drop_every, "lose every K-th sensor frame (to see check fail)");

  lpz::viewer::RenderOptions render_options;
  std::string size = "1280x720", viewer;
  double from = NAN, to = NAN;
  auto* renderer = app.add_subcommand("render", "a recording as an MP4 video, with the viewer page's look");
  renderer->add_option("database", db, "logger database")->check(CLI::ExistingFile);
  renderer->add_option("--db", db, "logger database (instead of the first argument)")->check(CLI::ExistingFile);
  renderer->add_option("--out", render_options.out, "MP4 file to write")->required();
  renderer->add_option("--run", render_options.run, "run id (default: the newest)");
  renderer->add_option("--robot", render_options.robot, "robot the camera follows (default: the first with poses)");
  renderer->add_option("--camera", render_options.camera, "orbit | follow | tv (default follow)")
      ->check(CLI::IsMember({"orbit", "follow", "tv"}));
  renderer->add_option("--size", size, "WIDTHxHEIGHT, even numbers (default 1280x720)");
  renderer->add_option("--fps", render_options.fps, "video frames per second of recorded time (default 25)");
  renderer->add_option("--from", from, "start, seconds of simulated time (default: the recording's start)");
  renderer->add_option("--to", to, "end, seconds of simulated time (default: the recording's end)");
  renderer->add_option("--viewer", viewer, "the viewer executable (default: next to lpz_log, or the build's)");
  renderer->add_option("--web", render_options.web_dir, "the page's folder (default: the viewer's own)");
  renderer->add_option("--images", render_options.image_format,
                       "frames from the browser as png (lossless, default) or jpeg (quality 95, faster)")
      ->check(CLI::IsMember({"png", "jpeg"}));
  renderer->add_option("--chromium", render_options.chromium, "headless browser (default /usr/bin/chromium)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    if (*demo) {
      write_demo(db, steps, drop_every);
      std::cout << db << "\n";
      return 0;
    }
    if (*renderer) {
      if (db.empty()) throw std::invalid_argument("render: name the recording (lpz_log render run.sqlite --out x.mp4)");
      render_options.database = db;
      return render(render_options, size, from, to, viewer);
    }
    const auto reader = Reader::open(db);
    if (*info) {
      print_info(reader, with_config);
      return 0;
    }
    if (*check) return print_check(reader, pick_run(reader, run));
    const auto id = pick_run(reader, run);
    const auto files = format == "csv" ? lpz::log::export_csv(reader, id, out_dir)
                                       : lpz::log::export_guilogger(reader, id, out_dir);
    for (const auto& file : files) std::cout << file << "\n";
    if (files.empty()) std::cerr << "lpz_log: run " << id << " has no sources to export\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "lpz_log: " << e.what() << "\n";
    return 2;
  }
}
