#include "src/benchmark/sample.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "src/benchmark/jsonl.h"
#include "src/benchmark/oracle.h"
#include "src/benchmark/viewpoints.h"
#include "src/common/error.h"
#include "src/common/item_journal.h"
#include "src/common/stop_signal.h"
#include "src/common/text_file.h"
#include "src/common/random.h"
#include "src/sim/env.h"
#include "src/sim/target_view.h"

namespace aos::benchmark {

namespace {

using Json = nlohmann::ordered_json;
constexpr double kPi = 3.14159265358979323846;

Json pose_json(const sim::AgentPose& p) {
  return Json{{"x", p.x}, {"z", p.z}, {"yaw_deg", p.yaw_deg}, {"horizon_deg", p.horizon_deg}};
}

sim::AgentPose pose_from(const Json& j, const std::string& where) {
  sim::AgentPose p;
  p.x = j.at("x").get<double>();
  p.z = j.at("z").get<double>();
  p.yaw_deg = j.at("yaw_deg").get<double>();
  p.horizon_deg = internal::integer_at<int>(j, "horizon_deg", where + ": start");
  return p;
}

std::uint64_t split_salt(const std::string& name) {
  std::uint64_t h = 0;
  for (const char c : name) h = h * 131 + static_cast<unsigned char>(c);
  return h;
}

std::string difficulty_of(const Sample& s, const BenchmarkConfig& config, const Eigen::Vector3d& target) {
  const double yaw = s.start.yaw_deg * kPi / 180.0;
  const Eigen::Vector2d forward(std::sin(yaw), std::cos(yaw));
  const Eigen::Vector2d to_target = Eigen::Vector2d(target.x() - s.start.x, target.z() - s.start.z).normalized();
  const double angle = std::acos(std::clamp(forward.dot(to_target), -1.0, 1.0)) * 180.0 / kPi;
  const bool near_view = s.start_visible_fraction > 0.0 || angle <= config.difficulty.easy_near_view_deg;
  if (near_view && s.oracle_length <= config.difficulty.easy_max_oracle_length) return "easy";
  if (s.oracle_length <= config.difficulty.moderate_max_oracle_length) return "moderate";
  return "hard";
}

}  // namespace

std::string sample_json_line(const Sample& s) {
  Json j;
  j["id"] = s.id;
  j["split"] = s.split;
  j["room"] = s.room;
  j["target"] = std::string(sim::category_name(s.target));
  j["seed"] = s.seed;
  j["start"] = pose_json(s.start);
  j["difficulty"] = s.difficulty;
  j["oracle_length"] = s.oracle_length;
  Json actions = Json::array();
  for (const sim::Action a : s.oracle_actions) actions.push_back(std::string(sim::action_name(a)));
  j["oracle_actions"] = actions;
  j["target_box"] = internal::yaw_box_json(s.target_box, s.target_yaw);
  j["viewpoint"] = Json{{"x", s.viewpoint.x},
                        {"z", s.viewpoint.z},
                        {"yaw_deg", s.viewpoint.yaw_deg},
                        {"pitch_deg", s.viewpoint.pitch_deg},
                        {"visible_fraction", s.viewpoint.visible_fraction},
                        {"source", s.viewpoint.source}};
  j["start_visible_fraction"] = s.start_visible_fraction;
  return j.dump();
}

std::vector<Sample> parse_samples(const std::string& text, const std::string& source) {
  std::vector<Sample> samples;
  internal::for_each_json_line(text, source, [&](const Json& j, const std::string& where) {
    Sample s;
    s.id = j.at("id").get<std::string>();
    s.split = j.at("split").get<std::string>();
    s.room = internal::integer_at<int>(j, "room", where);
    const auto target = sim::target_category(j.at("target").get<std::string>());
    if (!target) throw InputError(where + ": unknown target '" + j.at("target").get<std::string>() + "'");
    s.target = *target;
    s.seed = internal::integer_at<std::uint64_t>(j, "seed", where);
    s.start = pose_from(j.at("start"), where);
    s.difficulty = j.at("difficulty").get<std::string>();
    s.oracle_length = internal::integer_at<int>(j, "oracle_length", where);
    for (const auto& a : j.at("oracle_actions")) {
      const auto action = sim::action_from_name(a.get<std::string>());
      if (!action) throw InputError(where + ": unknown action '" + a.get<std::string>() + "'");
      s.oracle_actions.push_back(*action);
    }
    s.target_box = internal::yaw_box_from_json(j.at("target_box"), where + ": target_box");
    s.target_yaw = j.at("target_box").at("yaw").get<double>();
    const auto& vp = j.at("viewpoint");
    s.viewpoint.x = vp.at("x").get<double>();
    s.viewpoint.z = vp.at("z").get<double>();
    s.viewpoint.yaw_deg = vp.at("yaw_deg").get<double>();
    s.viewpoint.pitch_deg = vp.at("pitch_deg").get<double>();
    s.viewpoint.visible_fraction = vp.at("visible_fraction").get<double>();
    s.viewpoint.source = vp.at("source").get<std::string>();
    s.start_visible_fraction = j.at("start_visible_fraction").get<double>();
    if (static_cast<int>(s.oracle_actions.size()) != s.oracle_length) {
      throw InputError(where + ": oracle_length " + std::to_string(s.oracle_length) + " but " +
                       std::to_string(s.oracle_actions.size()) + " oracle_actions");
    }
    samples.push_back(std::move(s));
  });
  return samples;
}

std::vector<Sample> read_samples(const std::filesystem::path& path) {
  std::vector<Sample> samples = parse_samples(read_text_file(path), path.string());
  const std::filesystem::path manifest = path.parent_path() / "manifest.json";
  if (std::filesystem::exists(manifest)) {
    const sim::WorldOptions world = parse_manifest(read_text_file(manifest), manifest.string()).world;
    for (Sample& s : samples) s.world = world;
  }
  return samples;
}

sim::TargetViewOptions target_view_options(const BenchmarkConfig& config) {
  sim::TargetViewOptions view_options;
  view_options.samples = config.visibility_samples;
  view_options.min_distance_m = std::max(0.5, config.oracle.min_range_m);
  view_options.max_distance_m = config.oracle.max_range_m;
  view_options.ring_step_m = 0.5;
  view_options.angles = 16;
  return view_options;
}

std::vector<Eigen::Vector2d> goal_viewpoints(const BenchmarkConfig& config, const sim::Scene& scene,
                                             const geometry::FreeSpace& free_space, const sim::TargetViews& views,
                                             Sample::Viewpoint* best_out) {
  const OracleOptions& oracle = config.oracle;
  // Viewpoints: the optimiser's, started from the best candidates of the ring search and
  // checked with exact geometry; the ring candidates themselves only if none passes.
  std::vector<Eigen::Vector2d> viewpoints;
  Sample::Viewpoint best;
  best.visible_fraction = -1.0;
  const std::vector<sim::TargetViews::Best> ring = views.good_views(free_space, oracle.min_visible_fraction);
  if (ring.empty()) return viewpoints;
  const ViewpointSearch search = search_viewpoints(scene, free_space, views, oracle.min_visible_fraction,
                                                   oracle.min_range_m, oracle.max_range_m, config.optimizer, ring);
  for (const CheckedViewpoint& c : search.accepted) {
    viewpoints.emplace_back(c.solution.x, c.solution.z);
    if (c.visible_fraction > best.visible_fraction) {
      best = {c.solution.x, c.solution.z, c.solution.yaw_rad * 180.0 / kPi, c.solution.pitch_rad * 180.0 / kPi,
              c.visible_fraction, "ipopt"};
    }
  }
  // The ring candidates join the goal set: with the optimiser's few viewpoints alone the
  // A* goal region is so small that the search costs ~0.5 s a sample.
  const bool have_optimum = !viewpoints.empty();
  for (const auto& g : ring) {
    viewpoints.emplace_back(g.pose.x, g.pose.z);
    if (!have_optimum && g.fraction > best.visible_fraction) {
      best = {g.pose.x, g.pose.z, g.pose.yaw_deg, static_cast<double>(g.pose.horizon_deg), g.fraction, "ring"};
    }
  }
  if (best_out != nullptr) *best_out = best;
  return viewpoints;
}

Sample make_sample(const BenchmarkConfig& config, const SplitConfig& split, int index) {
  const int rooms = split.last_room - split.first_room + 1;
  Sample s;
  char id[32];
  std::snprintf(id, sizeof id, "%s-%05d", split.name.c_str(), index);
  s.id = id;
  s.split = split.name;
  s.world = config.world;
  s.room = split.first_room + index % rooms;
  s.target = sim::target_categories()[(index / rooms) % 6];
  OracleOptions oracle = config.oracle;
  oracle.max_length = split.max_oracle_length;
  const sim::TargetViewOptions view_options = target_view_options(config);
  const std::uint64_t base = mix_seed(mix_seed(config.seed, split_salt(split.name)), static_cast<std::uint64_t>(index));
  for (int scene_attempt = 0; scene_attempt < config.max_scene_attempts; ++scene_attempt) {
    s.seed = mix_seed(base, static_cast<std::uint64_t>(scene_attempt)) >> 16;  // JSON-safe (< 2^48)
    const sim::Scene scene = sim::generate_scene(s.scene_spec());
    const geometry::FreeSpace free_space(scene.room);
    const sim::TargetViews views(scene, geometry::PinholeCamera{}, view_options);
    Sample::Viewpoint best;
    const std::vector<Eigen::Vector2d> viewpoints = goal_viewpoints(config, scene, free_space, views, &best);
    if (viewpoints.empty()) continue;

    const sim::SceneObject& target = scene.object(scene.target_instance);
    for (int start_attempt = 0; start_attempt < config.max_start_attempts; ++start_attempt) {
      const sim::AgentPose start =
          sim::default_start_pose(scene, free_space, mix_seed(s.seed, static_cast<std::uint64_t>(start_attempt)));
      const OracleResult r = find_shortest_view(start, free_space, views, target.box.center, viewpoints, oracle);
      if (r.status != OracleStatus::kFound) continue;
      s.start = start;
      s.oracle_actions = r.actions;
      s.oracle_length = static_cast<int>(r.actions.size());
      s.target_box = target.box;
      s.target_yaw = target.yaw_rad;
      best.yaw_deg = std::fmod(std::fmod(best.yaw_deg, 360.0) + 360.0, 360.0);
      s.viewpoint = best;
      s.start_visible_fraction = views.visible_fraction(start);
      s.difficulty = difficulty_of(s, config, target.box.center);
      return s;
    }
  }
  throw std::runtime_error("sample " + s.id + ": no solvable start within the configured attempts");
}

std::vector<Sample> generate_samples(const BenchmarkConfig& config, const GenerationOptions& options) {
  struct Job {
    const SplitConfig* split;
    int index;
  };
  if (options.shards < 1 || options.shard < 0 || options.shard >= options.shards) {
    throw InputError("generate_samples: shard " + std::to_string(options.shard) + " of " +
                     std::to_string(options.shards) + " is not a valid share");
  }
  if (options.journal != nullptr && options.shards > 1) {
    throw InputError("generate_samples: a journal belongs to a run of one process");
  }
  std::vector<Job> jobs;
  std::vector<int> positions;
  int position = 0;
  for (const SplitConfig& sp : config.splits) {
    const int n = options.limit_per_split >= 0 ? std::min(options.limit_per_split, sp.samples) : sp.samples;
    for (int i = 0; i < n; ++i, ++position) {
      if (position % options.shards == options.shard) jobs.push_back({&sp, i}), positions.push_back(position);
    }
  }
  std::vector<Sample> samples(jobs.size());
  std::atomic<int> next{0}, done{0};
  std::atomic<bool> stopped{false};
  std::exception_ptr error;  // the first, rethrown as it was (an InputError stays one)
  std::mutex error_mutex;
  ItemJournal* journal = options.journal;
  // Workers take the next job; the calling thread works too and reports progress.
  auto worker = [&](bool report) {
    auto last = std::chrono::steady_clock::now();
    for (int j; !(stopped = stopped || stop_requested()) && (j = next++) < static_cast<int>(jobs.size());) {
      try {
        const auto key = static_cast<std::uint32_t>(positions[static_cast<size_t>(j)]);
        if (const std::string* line = journal ? journal->find(0, key) : nullptr) {
          std::vector<Sample> one = parse_samples(*line + "\n", journal->path().string() + " (sample " + std::to_string(key) + ")");
          if (one.size() != 1) throw InputError(journal->path().string() + ": sample " + std::to_string(key) + " is not one line");
          samples[j] = std::move(one.front());
        } else {
          samples[j] = make_sample(config, *jobs[j].split, jobs[j].index);
          if (journal) journal->add(0, key, sample_json_line(samples[j]));
        }
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
      ++done;
      if (report && options.progress && std::chrono::steady_clock::now() - last > std::chrono::milliseconds(500)) {
        options.progress(done.load(), static_cast<int>(jobs.size()));
        last = std::chrono::steady_clock::now();
      }
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < std::max(1, options.threads); ++t) threads.emplace_back(worker, false);
  worker(true);
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  if (stopped && done < static_cast<int>(jobs.size())) {
    throw StopRequested("stopped by a signal with " + std::to_string(done.load()) + " of " + std::to_string(jobs.size()) +
                        " samples made; the checkpoint " + (journal ? journal->path().string() : std::string("(none)")) +
                        " holds them: continue with --resume");
  }
  if (options.progress) options.progress(done.load(), static_cast<int>(jobs.size()));
  return samples;
}

std::string benchmark_journal_key(const BenchmarkConfig& config, const GenerationOptions& options) {
  return "benchmark samples: config " + hash_hex(config.canonical()) + ", limit " + std::to_string(options.limit_per_split);
}

int generated_sample_count(const BenchmarkConfig& config, const GenerationOptions& options) {
  int count = 0;
  for (const SplitConfig& sp : config.splits) {
    count += options.limit_per_split >= 0 ? std::min(options.limit_per_split, sp.samples) : sp.samples;
  }
  return count;
}

std::string manifest_json(const BenchmarkConfig& config, const std::vector<Sample>& samples) {
  Json j;
  j["format_version"] = config.format_version;
  j["config_hash"] = hash_hex(config.canonical());
  j["samples"] = samples.size();
  if (config.world.world != 1) {  // world 1's manifest has no world key (its bytes are pinned)
    j["world"] = config.world.world;
    sim::WorldOptions world = config.world;
    Json options = Json::object();
    for (const sim::WorldField& f : sim::world2_fields(world)) {
      Json& at = *f.section ? options[f.section][f.key] : options[f.key];
      if (f.real != nullptr) at = *f.real;
      else at = *f.integer;
    }
    j["world2"] = options;
  }
  Json splits = Json::object();
  for (const SplitConfig& sp : config.splits) {
    std::map<std::string, int> by_category, by_difficulty, by_source;
    int count = 0;
    for (const Sample& s : samples) {
      if (s.split != sp.name) continue;
      ++count;
      ++by_category[std::string(sim::category_name(s.target))];
      ++by_difficulty[s.difficulty];
      ++by_source[s.viewpoint.source];
    }
    Json e;
    e["rooms"] = {sp.first_room, sp.last_room};
    e["samples"] = count;
    e["categories"] = by_category;
    e["difficulty"] = by_difficulty;
    e["viewpoint_source"] = by_source;
    splits[sp.name] = e;
  }
  j["splits"] = splits;
  return j.dump(1) + "\n";
}

Manifest parse_manifest(const std::string& text, const std::string& source) {
  const Json j = Json::parse(text, nullptr, false);
  if (j.is_discarded()) throw InputError(source + ": not valid JSON");
  if (!j.is_object()) throw InputError(source + ": not a JSON object");
  Manifest m;
  auto field = [&](const char* key) -> const Json& {
    if (!j.contains(key)) throw InputError(source + ": field '" + key + "': missing");
    return j[key];
  };
  const Json& version = field("format_version");
  if (!version.is_number_integer()) throw InputError(source + ": field 'format_version': not an integer");
  if (version.get<std::int64_t>() != 1) {
    throw InputError(source + ": field 'format_version': " + version.dump() + " (this build reads version 1)");
  }
  m.format_version = 1;
  const Json& hash = field("config_hash");
  if (!hash.is_string()) throw InputError(source + ": field 'config_hash': not a string");
  m.config_hash = hash.get<std::string>();
  const Json& count = field("samples");
  if (!count.is_number_unsigned()) throw InputError(source + ": field 'samples': not a count");
  m.samples = count.get<std::int64_t>();
  if (j.contains("world")) {
    const Json& world = j["world"];
    if (!world.is_number_integer() || (world.get<int>() != 1 && world.get<int>() != 2)) {
      throw InputError(source + ": field 'world': " + world.dump() + " (this build knows worlds 1 and 2)");
    }
    m.world.world = world.get<int>();
  }
  if (m.world.world == 2) {
    const Json& options = field("world2");
    for (const sim::WorldField& f : sim::world2_fields(m.world)) {
      const std::string name = std::string("world2.") + (*f.section ? std::string(f.section) + "." : "") + f.key;
      const Json* at = &options;
      if (*f.section) at = at->contains(f.section) ? &(*at)[f.section] : nullptr;
      if (at == nullptr || !at->is_object() || !at->contains(f.key) || !(*at)[f.key].is_number()) {
        throw InputError(source + ": field '" + name + "': missing or not a number");
      }
      if (f.real != nullptr) *f.real = (*at)[f.key].get<double>();
      else *f.integer = (*at)[f.key].get<int>();
    }
  }
  return m;
}

void check_made_with(const std::filesystem::path& dir, const BenchmarkConfig& config, const std::string& config_path) {
  const std::filesystem::path manifest = dir / "manifest.json";
  const std::string hash = hash_hex(config.canonical());
  const std::string stored = parse_manifest(read_text_file(manifest), manifest.string()).config_hash;
  if (stored != hash) {
    throw InputError(manifest.string() + ": field 'config_hash': " + stored + ", but " + config_path + " hashes to " +
                     hash + " (the expert must use the benchmark's own config)");
  }
}

}  // namespace aos::benchmark
