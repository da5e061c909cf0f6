#include "train/track_training.h"

#include <cstdio>
#include <memory>
#include <sstream>
#include <type_traits>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include "geometry/box_iou.h"
#include "src/benchmark/benchmark_config.h"
#include "src/common/error.h"
#include "src/common/text_file.h"
#include "src/detect/tracked_stop.h"
#include "src/sim/env.h"
#include "train/config_reader.h"
#include "train/fit_common.h"
#include "train/parallel.h"

namespace aos::train {

std::string TrackFitConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  s << "format_version=" << format_version << "\ntrack";
  detect::visit_track_options(track, [&](const char* key, const auto& v) { s << " " << key << "=" << v; });
  s << "\ncontroller hidden=" << controller.hidden << " l2=" << controller.l2 << " delta=" << controller.delta
    << " max_iterations=" << controller.max_iterations << " seed=" << controller.seed << "\n";
  s << "searches=" << searches_hash << "\n";
  if (!val_searches.empty()) {  // written only when set
    s << "val_searches=" << val_searches_hash << " thresholds";
    for (double t : thresholds) s << " " << t;
    s << "\n";
  }
  return s.str();
}

TrackFitConfig parse_track_fit_config(const std::string& text, const std::string& source,
                                      const std::filesystem::path& base_dir) {
  const YAML::Node root = ConfigReader::parse(text, source);
  ConfigReader r(source);
  TrackFitConfig c;
  // A logged searches file: its path (relative to the config's folder) and its bytes' hash.
  auto log_path = [&](std::filesystem::path& path, std::string& hash) {
    return [&](const YAML::Node& n, const std::string& k) {
      const std::filesystem::path given = r.get<std::string>(n, k);
      if (given.empty()) r.fail(k, "an episode log's path, got ''");
      path = given.is_absolute() ? given : base_dir / given;
      std::string bytes;
      try {
        bytes = read_text_file(path);
      } catch (const std::exception& e) {
        r.fail(k, e.what());
      }
      hash = benchmark::hash_hex(bytes);
    };
  };
  r.map(root, "",
        {{"format_version", [&](const YAML::Node& n, const std::string& k) {
            c.format_version = r.integer(n, k, 1, 1000);
            if (c.format_version != 1) r.fail(k, "expected 1, got " + std::to_string(c.format_version));
          }},
         {"searches", log_path(c.searches, c.searches_hash)},
         {"val_searches", log_path(c.val_searches, c.val_searches_hash)},
         {"thresholds", [&](const YAML::Node& n, const std::string& k) {
            if (!n.IsSequence() || n.size() == 0) r.fail(k, "expected a list of thresholds in (0, 1)");
            c.thresholds.clear();
            for (size_t i = 0; i < n.size(); ++i) {
              const std::string key = k + "[" + std::to_string(i) + "]";
              const double t = r.get<double>(n[i], key);
              if (!(t > 0.0 && t < 1.0)) r.fail(key, "must be in (0, 1), got " + format_short(t));
              c.thresholds.push_back(t);
            }
          }},
         {"track", [&](const YAML::Node& n, const std::string& k) {
            std::map<std::string, ConfigReader::Handler> on;
            detect::visit_track_options(c.track, [&](const char* key, auto& v) {
              using T = std::decay_t<decltype(v)>;
              on[key] = [&r, &v](const YAML::Node& value, const std::string& kk) {
                if constexpr (std::is_same_v<T, bool>) {
                  v = r.get<bool>(value, kk);
                } else if constexpr (std::is_integral_v<T>) {
                  v = r.integer(value, kk, 0, 1 << 20);
                } else {
                  v = static_cast<T>(r.number(value, kk, -1e9, 1e9));
                }
              };
            });
            r.map(n, k, on);
          }},
         {"controller", [&](const YAML::Node& n, const std::string& k) {
            r.map(n, k, {{"hidden", r.into(c.controller.hidden, 1, 4096)},
                         {"l2", r.into(c.controller.l2, 0.0, 1e3)},
                         {"delta", r.into(c.controller.delta, 1e-6, 1e6)},
                         {"max_iterations", r.into(c.controller.max_iterations, 1, 1000000)},
                         {"seed", [&](const YAML::Node& v, const std::string& kk) {
                            c.controller.seed = r.get<std::uint64_t>(v, kk);
                          }}});
          }}});
  if (c.searches.empty()) r.fail("searches", "missing (the planner's logged searches of the train split)");
  c.track.validate(source);
  return c;
}

TrackFitConfig load_track_fit_config(const std::filesystem::path& path) {
  return parse_track_fit_config(read_text_file(path), path.string(), path.parent_path());
}

namespace {

// One worker's environment, detector and tracker, reused search after search. Without a
// track model the tracker's controller is zero (the rows are what it will be fitted on).
struct Replayer {
  Replayer(std::shared_ptr<const detect::DetectorModel> detector, std::shared_ptr<const detect::TrackModel> track)
      : detector(std::make_shared<detect::ObjectDetector>(std::move(detector))), target(this->detector, std::move(track)) {}
  static std::shared_ptr<const detect::TrackModel> untrained(const detect::TrackOptions& options) {
    auto m = std::make_shared<detect::TrackModel>();
    m->options = options;
    m->controller_mean = Eigen::VectorXf::Zero(detect::kTrackFeatureCount);
    m->controller_scale = Eigen::VectorXf::Ones(detect::kTrackFeatureCount);
    m->controller = Mlp::zeros(detect::kTrackFeatureCount, 0, 1);
    return m;
  }
  sim::Env env;
  std::shared_ptr<detect::ObjectDetector> detector;
  detect::TrackedTarget target;
};

// Replays a search from its sample's start: each frame analysed and tracked, then
// on_step(t, truth) (t 1-based; the truth for labels only).
template <typename OnStep>
void replay(Replayer& rp, const benchmark::Sample& s, const std::vector<sim::Action>& actions, OnStep on_step) {
  sim::Observation o = rp.env.reset(s.scene_spec(), s.start);
  const geometry::OrientedBox truth = sim::EnvGroundTruth::target(rp.env).box;
  rp.target.begin(s.target);
  for (size_t t = 0; t <= actions.size(); ++t) {
    rp.detector->analyse(o);
    rp.target.update(o, static_cast<int>(t) + 1);
    on_step(static_cast<int>(t) + 1, truth);
    if (t < actions.size()) o = rp.env.step(actions[t]).observation;
  }
}

std::vector<TrackRow> replay_rows(Replayer& rp, const benchmark::Sample& s, const std::vector<sim::Action>& actions) {
  std::vector<TrackRow> rows;
  replay(rp, s, actions, [&](int step, const geometry::OrientedBox& truth) {
    const detect::TargetTracker& tracker = rp.target.tracker();
    for (int i = 0; i < tracker.track_count(); ++i) {
      const detect::Track& track = tracker.track(i);
      TrackRow row;
      row.features = tracker.features(i, s.target);
      row.iou = geometry::box_iou_fast(track.box, truth).iou;
      row.frame_iou = track.seen_now ? geometry::box_iou_fast(track.views.back().box, truth).iou : 0.0;
      row.step = step;
      rows.push_back(row);
    }
  });
  return rows;
}

ReplayedSearch replay_best(Replayer& rp, const benchmark::Sample& s, const std::vector<sim::Action>& actions) {
  ReplayedSearch out;
  replay(rp, s, actions, [&](int, const geometry::OrientedBox& truth) {
    const auto& best = rp.target.best();
    out.has_box.push_back(best.has_value());
    out.confidence.push_back(best ? best->confidence : 0.0f);
    out.iou.push_back(best ? geometry::box_iou_exact(best->box, truth).iou : 0.0);  // as the runner scores
  });
  return out;
}

}  // namespace

std::vector<ThresholdOutcome> sweep_thresholds(const std::vector<ReplayedSearch>& searches,
                                               const std::vector<double>& thresholds) {
  std::vector<ThresholdOutcome> out;
  for (const double th : thresholds) {
    ThresholdOutcome o;
    o.threshold = th;
    for (const ReplayedSearch& s : searches) {
      const int steps = std::min<int>(30, static_cast<int>(s.iou.size()));
      int stop = -1;
      for (int t = 0; t < steps && stop < 0; ++t) {
        if (s.has_box[static_cast<size_t>(t)] && s.confidence[static_cast<size_t>(t)] > th) stop = t;
      }
      const int judged = stop >= 0 ? stop : steps - 1;
      const double iou = s.iou[static_cast<size_t>(judged)];
      o.r30 += iou > 0.25;
      o.miou30 += iou;
      o.mel30 += judged + 1;
      o.wrong_object_stops += stop >= 0 && iou == 0.0;
      const int judged10 = stop >= 0 && stop < 10 ? stop : std::min(steps, 10) - 1;
      o.r10 += s.iou[static_cast<size_t>(judged10)] > 0.25;
    }
    const double n = std::max<size_t>(1, searches.size());
    o.r30 *= 100.0 / n, o.r10 *= 100.0 / n, o.miou30 *= 100.0 / n, o.mel30 /= n;
    out.push_back(o);
  }
  return out;
}

detect::TrackModel fit_track_model(const detect::DetectorModel& detector, const std::string& detector_hash,
                                   const std::vector<benchmark::Sample>& train, const std::vector<benchmark::Sample>& val,
                                   const TrackFitConfig& config, const TrackFitOptions& options) {
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  for (const benchmark::Sample& s : train) {
    if (s.split != "train") throw InputError("fit_track_model: sample " + s.id + " is not from the train split");
  }
  const std::string source = config.searches.string();
  const std::string bytes = read_text_file(config.searches);
  if (benchmark::hash_hex(bytes) != config.searches_hash) throw InputError(source + ": changed since the config was read (searches)");
  int used = 0;
  const auto searches = read_logged_searches(bytes, source, train, "searches", &used);
  log("searches: " + std::to_string(used) + " of " + source);

  const int threads = std::max(1, options.threads);
  auto shared = std::make_shared<const detect::DetectorModel>(detector);
  std::vector<std::unique_ptr<Replayer>> replayers;
  for (int w = 0; w < threads; ++w) replayers.push_back(std::make_unique<Replayer>(shared, Replayer::untrained(config.track)));
  std::vector<std::vector<TrackRow>> per_sample(train.size());
  parallel_for(
      static_cast<int>(train.size()), threads,
      [&](int i, int w) {
        const auto& actions = searches[static_cast<size_t>(i)];
        if (actions) per_sample[static_cast<size_t>(i)] = replay_rows(*replayers[static_cast<size_t>(w)], train[i], *actions);
      },
      [&](int done, int total) {
        if (options.progress) options.progress("replay searches", done, total);
      });

  size_t m = 0, positives = 0;
  for (const auto& rows : per_sample) {
    m += rows.size();
    for (const TrackRow& r : rows) positives += r.iou > 0.25;
  }
  if (positives == 0 || positives == m) throw std::runtime_error("track controller: need both positive and negative rows");
  Eigen::MatrixXd X(static_cast<Eigen::Index>(m), detect::kTrackFeatureCount);
  Eigen::VectorXd Y(static_cast<Eigen::Index>(m)), W(static_cast<Eigen::Index>(m));
  size_t r = 0;
  for (const auto& rows : per_sample) {
    for (const TrackRow& row : rows) {
      X.row(static_cast<Eigen::Index>(r)) = row.features.cast<double>().transpose();
      Y(static_cast<Eigen::Index>(r)) = row.iou;
      W(static_cast<Eigen::Index>(r)) = row.iou > 0.25 ? 0.5 * m / positives : 0.5 * m / (m - positives);
      ++r;
    }
  }
  char buf[160];
  std::snprintf(buf, sizeof buf, "rows %zu (IoU > 0.25: %zu, %.1f%%)", m, positives, 100.0 * positives / m);
  log(buf);

  detect::TrackModel model;
  model.config_hash = benchmark::hash_hex(config.canonical());
  model.detector_hash = detector_hash;
  model.world = detector.world;
  model.options = config.track;
  standardisation(X, model.controller_mean, model.controller_scale);
  for (Eigen::Index f = 0; f < X.cols(); ++f) X.col(f) = (X.col(f).array() - model.controller_mean(f)) / model.controller_scale(f);
  const solvers::FitSummary summary = solvers::fit_huber_mlp(X, Y, W, config.controller, &model.controller);
  log(summary_line("track controller (smooth-L1 on IoU, L-BFGS)", summary));
  if (!summary.usable) throw std::runtime_error("track controller fit failed: " + summary.message);
  nlohmann::ordered_json meta;
  if (!config.val_searches.empty()) {
    // The stop threshold, chosen on val: the planner's val searches replayed with the fitted
    // controller, each threshold's stop simulated on them (the actions do not depend on it).
    const std::string vsource = config.val_searches.string();
    const std::string vbytes = read_text_file(config.val_searches);
    if (benchmark::hash_hex(vbytes) != config.val_searches_hash) {
      throw InputError(vsource + ": changed since the config was read (val_searches)");
    }
    int val_used = 0;
    const auto val_actions = read_logged_searches(vbytes, vsource, val, "val_searches", &val_used, "val");
    auto fitted = std::make_shared<const detect::TrackModel>(model);
    std::vector<std::unique_ptr<Replayer>> val_replayers;
    for (int w = 0; w < threads; ++w) val_replayers.push_back(std::make_unique<Replayer>(shared, fitted));
    std::vector<ReplayedSearch> replayed(val.size());
    parallel_for(
        static_cast<int>(val.size()), threads,
        [&](int i, int w) {
          const auto& actions = val_actions[static_cast<size_t>(i)];
          if (actions) replayed[static_cast<size_t>(i)] = replay_best(*val_replayers[static_cast<size_t>(w)], val[i], *actions);
        },
        [&](int done, int total) {
          if (options.progress) options.progress("replay val searches", done, total);
        });
    std::vector<ReplayedSearch> searched;
    for (size_t i = 0; i < val.size(); ++i) {
      if (val_actions[i]) searched.push_back(std::move(replayed[i]));
    }
    const std::vector<ThresholdOutcome> sweep = sweep_thresholds(searched, config.thresholds);
    const ThresholdOutcome* best = &sweep.front();
    for (const ThresholdOutcome& o : sweep) {
      if (o.r30 > best->r30) best = &o;  // the smallest threshold on ties
    }
    model.stop_threshold = best->threshold;
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    log("val searches: " + std::to_string(val_used) + " of " + vsource + "; the stop threshold by R@30:");
    for (const ThresholdOutcome& o : sweep) {
      std::snprintf(buf, sizeof buf, "  threshold %.3g: R@10 %.2f, R@30 %.2f, MIoU@30 %.2f, MEL@30 %.2f, IoU-0 stops %d%s",
                    o.threshold, o.r10, o.r30, o.miou30, o.mel30, o.wrong_object_stops, &o == best ? "  <- chosen" : "");
      log(buf);
      rows.push_back({{"threshold", o.threshold}, {"R10", o.r10}, {"R30", o.r30}, {"MIoU30", o.miou30},
                      {"MEL30", o.mel30}, {"wrong_object_stops", o.wrong_object_stops}});
    }
    meta["val_searches"] = val_used;
    meta["val_threshold_sweep"] = rows;
  }
  meta["train_searches"] = used;
  meta["rows"] = m;
  meta["positives"] = positives;
  meta["controller_fit"] = summary_json(summary);
  model.metadata_json = meta.dump();
  return model;
}

}  // namespace aos::train
