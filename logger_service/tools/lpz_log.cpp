// lpz_log: inspect and export logger databases without DDS.
//   lpz_log info   --db run.sqlite
//   lpz_log check  --db run.sqlite [--run N]
//   lpz_log export --db run.sqlite [--run N] --format csv|guilogger --out DIR
// Exit status: 0 fine, 1 check found losses or damage, 2 bad input.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "lpz/log/export.hpp"
#include "lpz/log/reader.hpp"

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

void print_info(const Reader& reader) {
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
    if (!run.summary_json.empty()) std::cout << "  summary " << run.summary_json << "\n";
    std::cout << "  events " << reader.events(run.id).size() << ", parameter changes "
              << reader.parameter_changes(run.id).size() << "\n";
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
                "missing by step scan %llu, restarts %llu, malformed %llu\n",
                s.ok() ? "OK" : "LOSS", s.source.label().c_str(), static_cast<long long>(s.rows),
                static_cast<unsigned long long>(c.received),
                static_cast<unsigned long long>(c.expected()),
                static_cast<unsigned long long>(s.missing),
                static_cast<unsigned long long>(s.restarts),
                static_cast<unsigned long long>(c.malformed));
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Inspect and export lpzdds logger databases"};
  app.require_subcommand(1);
  std::string db;
  int64_t run = 0;
  std::string format = "csv";
  std::string out_dir;

  auto* info = app.add_subcommand("info", "runs, sources, counts and metadata");
  info->add_option("--db", db, "logger database")->required()->check(CLI::ExistingFile);

  auto* check = app.add_subcommand("check", "integrity, stored rows vs expected, gaps");
  check->add_option("--db", db, "logger database")->required()->check(CLI::ExistingFile);
  check->add_option("--run", run, "run id (default: the newest)");

  auto* exporter = app.add_subcommand("export", "write CSV or guilogger/gnuplot files");
  exporter->add_option("--db", db, "logger database")->required()->check(CLI::ExistingFile);
  exporter->add_option("--run", run, "run id (default: the newest)");
  exporter->add_option("--format", format, "csv | guilogger")
      ->check(CLI::IsMember({"csv", "guilogger"}));
  exporter->add_option("--out", out_dir, "output directory (created)")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  try {
    const auto reader = Reader::open(db);
    if (*info) {
      print_info(reader);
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
