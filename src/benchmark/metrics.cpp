#include <algorithm>
#include <cmath>

#include "src/benchmark/episode.h"
#include "src/common/error.h"
#include "src/common/random.h"

namespace aos::benchmark {

EpisodeOutcome evaluate(const EpisodeRecord& record, int budget) {
  AOS_DEMAND(budget >= 1);
  EpisodeOutcome out;
  if (record.steps.empty()) {
    out.length = budget;
    out.actions = budget;
    return out;
  }
  // The evaluated step: the stop if it came within the budget, else the budget's last step.
  int last = std::min<int>(budget, static_cast<int>(record.steps.size()));
  const bool stopped = record.stop_step && *record.stop_step <= budget;
  if (stopped) last = *record.stop_step;
  const StepRecord& step = record.steps[last - 1];
  out.success = step.prediction.has_value() && step.iou > kSuccessIou;
  out.iou = out.success ? step.iou : 0.0;
  out.actions = stopped ? last - 1 : budget;
  out.length = out.success ? (stopped ? last : budget) : budget;
  if (out.success) {
    const int l = std::max(record.oracle_length, 0);
    const int denominator = std::max(l, out.actions);
    out.spl = denominator == 0 ? 1.0 : static_cast<double>(l) / denominator;
  }
  return out;
}

bool stop_error(const EpisodeRecord& record, int budget) {
  AOS_DEMAND(budget >= 1);
  if (record.stop_step && *record.stop_step <= budget) {
    const StepRecord& step = record.steps[*record.stop_step - 1];
    return !(step.prediction.has_value() && step.iou > kSuccessIou);
  }
  const int last = std::min<int>(budget, static_cast<int>(record.steps.size()));
  for (int t = 0; t < last; ++t) {
    if (record.steps[t].prediction.has_value() && record.steps[t].iou > kSuccessIou) return true;
  }
  return false;
}

namespace {

MetricValue with_bootstrap(const std::vector<double>& values, double scale, Random& rng, int resamples) {
  MetricValue m;
  const size_t n = values.size();
  if (n == 0) return m;
  double sum = 0;
  for (const double v : values) sum += v;
  m.value = scale * sum / n;
  if (resamples <= 0) {  // no interval asked for: it collapses onto the value
    m.ci_low = m.ci_high = m.value;
    return m;
  }
  std::vector<double> means(resamples);
  for (int b = 0; b < resamples; ++b) {
    double s = 0;
    for (size_t i = 0; i < n; ++i) s += values[static_cast<size_t>(rng.index(static_cast<int>(n)))];
    means[b] = scale * s / n;
  }
  std::sort(means.begin(), means.end());
  const auto at = [&](double q) {
    const double pos = q * (resamples - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos));
    const size_t hi = std::min(lo + 1, means.size() - 1);
    return means[lo] + (pos - lo) * (means[hi] - means[lo]);
  };
  m.ci_low = at(0.025);
  m.ci_high = at(0.975);
  return m;
}

}  // namespace

Metrics compute_metrics(const std::vector<EpisodeRecord>& records, int budget, const std::string& subset,
                        const MetricsOptions& options) {
  std::vector<double> success, iou, length, spl, stop_errors;
  const bool everything = subset.empty() || subset == "all";
  for (const EpisodeRecord& r : records) {
    if (!everything && r.difficulty != subset && r.target != subset) continue;
    const EpisodeOutcome o = evaluate(r, budget);
    success.push_back(o.success ? 1.0 : 0.0);
    iou.push_back(o.iou);
    length.push_back(o.length);
    spl.push_back(o.spl);
    stop_errors.push_back(stop_error(r, budget) ? 1.0 : 0.0);
  }
  Metrics m;
  m.episodes = static_cast<int>(success.size());
  // One generator per metric so that each interval is reproducible on its own.
  Random r1(options.bootstrap_seed), r2(options.bootstrap_seed), r3(options.bootstrap_seed),
      r4(options.bootstrap_seed), r5(options.bootstrap_seed);
  m.recall = with_bootstrap(success, 100.0, r1, options.bootstrap_resamples);
  m.miou = with_bootstrap(iou, 100.0, r2, options.bootstrap_resamples);
  m.mel = with_bootstrap(length, 1.0, r3, options.bootstrap_resamples);
  m.spl = with_bootstrap(spl, 100.0, r4, options.bootstrap_resamples);
  m.stop_error_rate = with_bootstrap(stop_errors, 100.0, r5, options.bootstrap_resamples);
  return m;
}

}  // namespace aos::benchmark
