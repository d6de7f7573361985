// homeward-log info FILE.ulg
// homeward-log plot FILE.ulg [--out DIR] [--force]
//
// Reads a flight log that homeward-control or homeward-perception wrote (ULog) and prints what
// it holds (topics, records, dropouts, the logged lines: every state transition with its cause)
// or draws the figures the bench's report draws from what a flight log carries: the return's
// cross-track error, the localization inliers, the latency distributions, and the states over
// time (the map and the orientation error need the bench's ground truth, which a flight has
// not).

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "homeward/common/output_paths.hpp"
#include "homeward/flightlog/ulog_reader.hpp"
#include "homeward/hil/report_plots.hpp"

using namespace homeward;

namespace {

std::vector<double> seconds_since(const std::vector<double>& t_us, double start_us) {
  std::vector<double> s;
  s.reserve(t_us.size());
  for (double t : t_us) {
    s.push_back((t - start_us) / 1e6);
  }
  return s;
}

// The points of (x, y) where keep is true.
hil::Series where(const std::vector<double>& x, const std::vector<double>& y,
                  const std::vector<bool>& keep, const std::string& label) {
  hil::Series s;
  s.label = label;
  // Columns of different lengths (a malformed log) are read as far as all of them go.
  for (std::size_t i = 0; i < std::min({x.size(), y.size(), keep.size()}); ++i) {
    if (keep[i]) {
      s.x.push_back(x[i]);
      s.y.push_back(y[i]);
    }
  }
  return s;
}

// The cumulative distribution of v, in the latency plot's form (x: value, y: fraction).
hil::Series cdf(std::vector<double> v, const std::string& label, unsigned char b, unsigned char g,
                unsigned char r) {
  std::sort(v.begin(), v.end());
  hil::Series s;
  s.label = label;
  s.b = b;
  s.g = g;
  s.r = r;
  for (std::size_t i = 0; i < v.size(); ++i) {
    s.x.push_back(v[i]);
    s.y.push_back(static_cast<double>(i + 1) / static_cast<double>(v.size()));
  }
  return s;
}

// A field the plots need that the log's format lacks (another writer, a malformed file): said
// once, and its plot left empty rather than guessed.
void say_missing(const flightlog::UlogTopic& topic, const std::string& name,
                 std::initializer_list<const char*> fields) {
  for (const char* f : fields) {
    if (std::find(topic.fields.begin(), topic.fields.end(), f) == topic.fields.end()) {
      std::fprintf(stderr, "homeward-log: %s has no field %s; what needs it is left empty\n",
                   name.c_str(), f);
    }
  }
}

int plot_control(const flightlog::UlogLog& log, const std::string& dir) {
  const auto& cycle = log.topics.at("control_cycle");
  say_missing(cycle, "control_cycle", {"timestamp", "state", "cross_track_m", "wakeup_us"});
  const auto t = seconds_since(cycle.column("timestamp"), static_cast<double>(log.start_us));
  const auto state = cycle.column("state");
  std::vector<bool> returning(state.size());
  for (std::size_t i = 0; i < state.size(); ++i) {
    returning[i] = state[i] == 2 || state[i] == 4;  // RETURN, HOME_HOVER (ipc::ControlState)
  }
  hil::write_line_plot(
      dir + "/cross_track.png", "Cross-track error on the return (control's own estimate)",
      "time (s)", "metres", {where(t, cycle.column("cross_track_m"), returning, "cross-track")});
  hil::Series st{t, state, 200, 60, 0, "0 IDLE 1 LEARN 2 RETURN 3 HOLD 4 HOME_HOVER 5 MANUAL"};
  hil::write_line_plot(dir + "/states.png", "Control state", "time (s)", "state", {st});
  std::vector<double> wake_ms;
  for (double us : cycle.column("wakeup_us")) {
    wake_ms.push_back(us / 1e3);
  }
  std::vector<hil::Series> latency{cdf(wake_ms, "loop wake-up", 200, 60, 0)};
  if (log.topics.count("localization_snapshot") != 0) {
    const auto& snap = log.topics.at("localization_snapshot");
    latency.push_back(cdf(snap.column("capture_to_control_ms"), "capture to control", 0, 140, 0));
    const auto ts = seconds_since(snap.column("timestamp"), static_cast<double>(log.start_us));
    const auto phase = snap.column("phase");
    std::vector<bool> on_return(phase.size());
    for (std::size_t i = 0; i < phase.size(); ++i) {
      on_return[i] = phase[i] == 2;
    }
    hil::Series in = where(ts, snap.column("inliers"), on_return, "inliers");
    in.points = true;
    hil::write_line_plot(dir + "/inliers.png", "Localization inliers on the return", "time (s)",
                         "inliers", {in});
  }
  hil::write_line_plot(dir + "/latency.png", "Latency distributions (cumulative)", "milliseconds",
                       "fraction", latency);
  return 0;
}

int plot_perception(const flightlog::UlogLog& log, const std::string& dir) {
  const auto& frame = log.topics.at("perception_frame");
  const auto t = seconds_since(frame.column("timestamp"), static_cast<double>(log.start_us));
  const auto tried = frame.column("localization_try");
  std::vector<bool> keep(tried.size());
  for (std::size_t i = 0; i < tried.size(); ++i) {
    keep[i] = tried[i] != 0;
  }
  hil::Series in = where(t, frame.column("localization_inliers"), keep, "inliers");
  in.points = true;
  hil::write_line_plot(dir + "/inliers.png", "Localization inliers per keyframe", "time (s)",
                       "inliers", {in});
  hil::write_line_plot(dir + "/latency.png", "Latency distributions (cumulative)", "milliseconds",
                       "fraction",
                       {cdf(frame.column("frame_ms"), "frame", 200, 60, 0),
                        cdf(frame.column("image_to_publish_ms"), "image to snapshot", 0, 140, 0),
                        cdf(frame.column("extraction_ms"), "extraction", 160, 0, 160),
                        cdf(frame.column("matching_ms"), "matching", 0, 100, 200)});
  return 0;
}

// The figures plot writes, by the log's kind: checked before any is drawn, since a mission
// report's figures of the same names were drawn from ground truth a flight log cannot redraw.
const std::vector<std::string> kControlPlots = {"cross_track.png", "states.png", "inliers.png",
                                                "latency.png"};
const std::vector<std::string> kPerceptionPlots = {"inliers.png", "latency.png"};

void check_plots_are_new(const std::string& dir, const std::vector<std::string>& names,
                         bool force) {
  check_output_directory(dir, "--out", true);  // a directory, writable, its disk not full
  if (force) {
    return;
  }
  std::vector<std::string> there;
  for (const auto& name : names) {
    std::error_code ec;
    if (std::filesystem::exists(std::filesystem::path(dir) / name, ec)) {
      there.push_back(name);
    }
  }
  if (!there.empty()) {
    std::string list;
    for (const auto& name : there) {
      list += (list.empty() ? "" : ", ") + name;
    }
    throw std::runtime_error("--out " + dir + " already holds " + list +
                             " (a mission report's?); give --force to replace them, or another "
                             "directory");
  }
}

void print_info(const flightlog::UlogLog& log) {
  for (const auto& [key, value] : log.info) {
    std::printf("%s: %s\n", key.c_str(), value.c_str());
  }
  for (const auto& [name, topic] : log.topics) {
    std::printf("topic %-24s %8zu records, %zu fields\n", name.c_str(), topic.rows.size(),
                topic.fields.size());
  }
  std::printf("dropouts: %llu%s\n", static_cast<unsigned long long>(log.dropouts),
              log.truncated ? " (the file ends mid-message: cut short in flight)" : "");
  for (const auto& line : log.texts) {
    std::printf("[%9.3f s] %s\n",
                (static_cast<double>(line.timestamp_us) - static_cast<double>(log.start_us)) / 1e6,
                line.message.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"homeward-log: what a homeward flight log (ULog) holds, and its plots"};
  app.require_subcommand(1);
  std::string file;
  std::string out = ".";
  auto* info = app.add_subcommand("info", "topics, records, dropouts and the logged lines");
  info->add_option("file", file, "the .ulg file")->required();
  auto* plot = app.add_subcommand("plot", "the report's figures from a flight log");
  plot->add_option("file", file, "the .ulg file")->required();
  plot->add_option("--out", out, "where the PNG files go");
  bool force = false;
  plot->add_flag("--force", force, "replace figures of the same names in --out");
  CLI11_PARSE(app, argc, argv);
  try {
    const flightlog::UlogLog log = flightlog::read_ulog(file);
    if (*info) {
      print_info(log);
      return 0;
    }
    if (log.topics.count("control_cycle") != 0) {
      check_plots_are_new(out, kControlPlots, force);
      std::filesystem::create_directories(out);
      plot_control(log, out);
    } else if (log.topics.count("perception_frame") != 0) {
      check_plots_are_new(out, kPerceptionPlots, force);
      std::filesystem::create_directories(out);
      plot_perception(log, out);
    } else {
      std::fprintf(stderr, "homeward-log: %s has neither control's nor perception's topics\n",
                   file.c_str());
      return 1;
    }
    std::printf("homeward-log: plots of %s in %s\n", file.c_str(), out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "homeward-log: %s\n", e.what());
    return 1;
  }
}
