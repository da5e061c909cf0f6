#include "train/planner_config.h"

#include <algorithm>
#include <sstream>

#include "src/common/text_file.h"
#include "train/config_reader.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_encoder.h"
#include "src/sim/scene.h"

namespace aos::train {

plan::NetworkShape PlannerConfig::shape() const {
  plan::NetworkShape s = network;
  s.features = plan::encoder_feature_count(encoder);
  s.image_channels = plan::image_encoder_channels(encoder);
  s.actions = stop_action ? 9 : 8;
  s.max_steps = reward.max_steps;
  if (target_images_per_category > 0) {
    s.target_images = true;
    s.targets = 6 * target_images_per_category;
    s.word = s.visual;
  }
  return s;
}

std::string PlannerConfig::canonical() const {
  std::ostringstream s;
  s.precision(17);
  const plan::NetworkShape n = shape();
  s << "format_version=" << format_version << "\nseed=" << seed << "\nencoder=" << encoder << "\n";
  s << "network features=" << n.features << " visual=" << n.visual << " word=" << n.word << " targets=" << n.targets
    << " hidden=" << n.hidden << " time=" << n.time << " max_steps=" << n.max_steps << " actions=" << n.actions;
  if (n.target_images) s << " target_images_per_category=" << target_images_per_category;  // TD-RL only
  if (n.image_channels > 0) s << " image_channels=" << n.image_channels;                  // the CNN's only
  s << "\n";
  s << "reward success_iou=" << reward.success_iou << " cost_weight=" << reward.cost_weight
    << " step_cost=" << reward.step_cost << " timeout=" << reward.timeout << " wrong_stop=" << reward.wrong_stop;
  // Written only when not the default, so that the hashes of the models trained before the
  // key existed still describe them.
  if (reward.end_on == EpisodeEnd::kController) s << " end_on=controller";
  if (reward.timeout_at > 0) s << " timeout_at=" << reward.timeout_at;
  if (reward.goal == RewardGoal::kNavigation) {
    s << " goal=navigation nav_distance=" << reward.nav_distance << " nav_visible=" << reward.nav_visible
      << " nav_reward=" << reward.nav_reward;
  }
  if (reward.goal == RewardGoal::kViewRegion) {
    s << " goal=view_region view_min_range=" << reward.view_min_range << " view_max_range=" << reward.view_max_range
      << " view_visible=" << reward.view_visible << " nav_reward=" << reward.nav_reward;
  }
  s << "\n";
  auto opt = [&](const OptimizerOptions& o) {
    s << " optimizer " << o.method << " " << o.learning_rate << " " << o.beta1 << " " << o.beta2 << " " << o.epsilon
      << " " << o.max_gradient_norm;
  };
  const A2cConfig& a = a2c;
  s << "a2c envs=" << a.envs << " chunks=" << a.chunks << " rollout=" << a.rollout << " gamma=" << a.gamma
    << " entropy=" << a.entropy << " value=" << a.value << " gae=" << a.gae << " gae_lambda=" << a.gae_lambda
    << " env_steps=" << a.env_steps << " checkpoint_every=" << a.checkpoint_every
    << " value_warmup_updates=" << a.value_warmup_updates
    << " val_episodes=" << a.val_episodes;
  // Written only when a weight is not 1 (the hashes of the models trained before the key).
  if (std::any_of(a.category_weights.begin(), a.category_weights.end(), [&](double w) { return w != 1.0; })) {
    s << " category_weights=";
    for (size_t i = 0; i < a.category_weights.size(); ++i) s << (i ? "," : "") << a.category_weights[i];
  }
  opt(a.optimizer);
  const PretrainConfig& p = pretrain;
  s << "\npretrain bc_epochs=" << p.bc_epochs << " dagger_rounds=" << p.dagger_rounds
    << " dagger_episodes=" << p.dagger_episodes << " dagger_epochs=" << p.dagger_epochs
    << " rollout_max_steps=" << p.rollout_max_steps << " batch=" << p.batch;
  opt(p.optimizer);
  s << "\n";
  return s.str();
}

PlannerConfig parse_planner_config(const std::string& text, const std::string& source) {
  const YAML::Node root = ConfigReader::parse(text, source);
  PlannerConfig c;
  const ConfigReader r(source);
  if (root.IsNull()) return c;
  auto integer = [&](int& out, int lo, int hi) { return r.into(out, lo, hi); };
  auto real = [&](double& out, double lo, double hi) { return r.into(out, lo, hi); };
  auto boolean = [&](bool& out) { return r.into(out); };
  auto optimizer = [&](OptimizerOptions& o) { return r.optimizer(o); };
  r.map(root, "", {
      {"format_version", [&](const YAML::Node& n, const std::string& k) {
         c.format_version = r.integer(n, k, 1, 1000);
         if (c.format_version != 1) r.fail(k, "this build reads version 1, got " + std::to_string(c.format_version));
       }},
      {"seed", [&](const YAML::Node& n, const std::string& k) { c.seed = r.get<std::uint64_t>(n, k); }},
      {"stop_action", boolean(c.stop_action)},
      {"encoder", integer(c.encoder, 1, plan::kLatestEncoderVersion)},
      {"network", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"visual", integer(c.network.visual, 1, 4096)},
                      {"word", integer(c.network.word, 1, 4096)},
                      {"hidden", integer(c.network.hidden, 1, 4096)},
                      {"time", integer(c.network.time, 1, 4096)},
                      {"target_images_per_category", integer(c.target_images_per_category, 0, 100)}});
       }},
      {"reward", [&](const YAML::Node& n, const std::string& k) {
         r.map(n, k, {{"success_iou", real(c.reward.success_iou, 0.0, 1.0)},
                      {"cost_weight", real(c.reward.cost_weight, 0.0, 10.0)},
                      {"step_cost", real(c.reward.step_cost, -100.0, 100.0)},
                      {"timeout", real(c.reward.timeout, -100.0, 100.0)},
                      {"wrong_stop", real(c.reward.wrong_stop, -100.0, 100.0)},
                      {"end_on", [&](const YAML::Node& v, const std::string& kk) {
                         const std::string e = r.get<std::string>(v, kk);
                         if (e == "truth") {
                           c.reward.end_on = EpisodeEnd::kTruth;
                         } else if (e == "controller") {
                           c.reward.end_on = EpisodeEnd::kController;
                         } else {
                           r.fail(kk, "expected truth or controller, got '" + e + "'");
                         }
                       }},
                      {"goal", [&](const YAML::Node& v, const std::string& kk) {
                         const std::string g = r.get<std::string>(v, kk);
                         if (g == "search") {
                           c.reward.goal = RewardGoal::kSearch;
                         } else if (g == "navigation") {
                           c.reward.goal = RewardGoal::kNavigation;
                         } else if (g == "view_region") {
                           c.reward.goal = RewardGoal::kViewRegion;
                         } else {
                           r.fail(kk, "expected search, navigation or view_region, got '" + g + "'");
                         }
                       }},
                      {"view_visible", real(c.reward.view_visible, 0.0, 1.0)},
                      {"view_min_range", real(c.reward.view_min_range, 0.0, 100.0)},
                      {"view_max_range", real(c.reward.view_max_range, 0.0, 100.0)},
                      {"nav_distance", real(c.reward.nav_distance, 0.0, 100.0)},
                      {"nav_visible", real(c.reward.nav_visible, 0.0, 1.0)},
                      {"nav_reward", real(c.reward.nav_reward, -100.0, 100.0)},
                      {"max_steps", integer(c.reward.max_steps, 2, 10000)},
                      {"timeout_at", integer(c.reward.timeout_at, 0, 10000)}});
       }},
      {"a2c", [&](const YAML::Node& n, const std::string& k) {
         A2cConfig& a = c.a2c;
         r.map(n, k, {{"envs", integer(a.envs, 1, 4096)},
                      {"chunks", integer(a.chunks, 1, 4096)},
                      {"rollout", integer(a.rollout, 1, 10000)},
                      {"gamma", real(a.gamma, 0.0, 1.0)},
                      {"entropy", real(a.entropy, 0.0, 100.0)},
                      {"value", real(a.value, 0.0, 100.0)},
                      {"gae", boolean(a.gae)},
                      {"gae_lambda", real(a.gae_lambda, 0.0, 1.0)},
                      {"env_steps", [&](const YAML::Node& v, const std::string& kk) {
                         const long long s = r.get<long long>(v, kk);
                         if (s < 0 || s > 100'000'000'000LL) r.fail(kk, "must be in 0..1e11, got " + std::to_string(s));
                         a.env_steps = s;
                       }},
                      {"optimizer", optimizer(a.optimizer)},
                      {"checkpoint_every", integer(a.checkpoint_every, 1, 100000000)},
                      {"value_warmup_updates", integer(a.value_warmup_updates, 0, 100000000)},
                      {"val_episodes", integer(a.val_episodes, 0, 100000)},
                      {"category_weights", [&](const YAML::Node& v, const std::string& kk) {
                         // A mapping from target category name to weight (missing ones 1).
                         std::map<std::string, ConfigReader::Handler> by_name;
                         const auto& categories = sim::target_categories();
                         for (size_t i = 0; i < categories.size(); ++i) {
                           by_name[std::string(sim::category_name(categories[i]))] = real(a.category_weights[i], 1e-3, 1e3);
                         }
                         r.map(v, kk, by_name);
                       }}});
       }},
      {"pretrain", [&](const YAML::Node& n, const std::string& k) {
         PretrainConfig& p = c.pretrain;
         r.map(n, k, {{"bc_epochs", integer(p.bc_epochs, 0, 100000)},
                      {"dagger_rounds", integer(p.dagger_rounds, 0, 1000)},
                      {"dagger_episodes", integer(p.dagger_episodes, 1, 10000000)},
                      {"dagger_epochs", integer(p.dagger_epochs, 0, 100000)},
                      {"rollout_max_steps", integer(p.rollout_max_steps, 1, 10000)},
                      {"batch", integer(p.batch, 1, 4096)},
                      {"optimizer", optimizer(p.optimizer)}});
       }},
  });
  if (c.stop_action && c.reward.end_on == EpisodeEnd::kController) {
    r.fail("reward.end_on", "'controller' cannot be used with stop_action: true (the planner's Stop ends the episode)");
  }
  if (c.reward.goal != RewardGoal::kSearch && c.reward.end_on == EpisodeEnd::kController) {
    r.fail("reward.end_on", "'controller' cannot be used with goal: navigation or view_region (reaching the target ends "
                            "the episode)");
  }
  if (c.reward.timeout_at > c.reward.max_steps) {
    r.fail("reward.timeout_at", "must be at most reward.max_steps (" + std::to_string(c.reward.max_steps) + "), got " +
                                    std::to_string(c.reward.timeout_at));
  }
  if (c.target_images_per_category > 0 && c.encoder != plan::kTargetFreeEncoderVersion &&
      !plan::is_image_encoder(c.encoder)) {
    r.fail("encoder", "must be " + std::to_string(plan::kTargetFreeEncoderVersion) +
                          " (the target-free features) or an image encoder (5, 6) with network.target_images_per_category, got " +
                          std::to_string(c.encoder));
  }
  if (c.a2c.chunks > c.a2c.envs) r.fail("a2c.chunks", "must be <= a2c.envs (" + std::to_string(c.a2c.envs) + ")");
  if (c.a2c.envs % c.a2c.chunks != 0) {
    r.fail("a2c.chunks", "must divide a2c.envs (" + std::to_string(c.a2c.envs) + "), got " + std::to_string(c.a2c.chunks));
  }
  return c;
}

PlannerConfig load_planner_config(const std::filesystem::path& path) {
  return parse_planner_config(read_text_file(path), path.string());
}

}  // namespace aos::train
