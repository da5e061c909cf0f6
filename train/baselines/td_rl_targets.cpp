#include "train/baselines/td_rl_targets.h"

#include <algorithm>
#include <set>
#include <string>

#include "src/common/error.h"
#include "src/plan/image_observation.h"
#include "src/plan/planner_encoder.h"
#include "src/sim/env.h"

namespace aos::train {

void attach_target_images(plan::PlannerModel& model, const std::vector<benchmark::Sample>& train,
                          std::shared_ptr<const detect::DetectorModel> detector, int per_category) {
  const plan::NetworkShape& shape = model.shape;
  const int channels = shape.image_channels;
  AOS_DEMAND(shape.target_images && shape.targets == 6 * per_category &&
             shape.features == plan::encoder_feature_count(channels > 0 ? model.encoder_version
                                                                         : plan::kTargetFreeEncoderVersion));
  const plan::PlannerNetwork<float> layout(shape, 1, 1);
  AOS_DEMAND(static_cast<int>(model.parameters.size()) == layout.parameter_count());
  model.target_images.clear();
  sim::Env env;
  detect::ObjectDetector analysis(std::move(detector));
  plan::EncodedObservation features;
  for (const sim::Category category : sim::target_categories()) {
    std::set<int> rooms;
    for (const benchmark::Sample& s : train) {
      if (static_cast<int>(rooms.size()) == per_category) break;
      if (s.target != category || rooms.count(s.room) > 0) continue;
      rooms.insert(s.room);
      sim::Observation o = env.reset(s.scene_spec(), s.start);
      for (const sim::Action a : s.oracle_actions) o = env.step(a).observation;
      const int column = static_cast<int>(model.target_images.size());
      float* entry = model.parameters.data() + layout.word_embedding.offset + static_cast<std::ptrdiff_t>(column) * shape.features;
      if (channels > 0) {  // the image itself, for the siamese CNN
        plan::encode_image(o, channels, entry);
      } else {
        analysis.analyse(o);
        plan::AgentMemory memory;
        memory.begin(o.pose);
        plan::encode_observation(o, analysis, std::nullopt, category, memory, plan::kTargetFreeEncoderVersion, features);
        std::copy_n(features.data(), shape.features, entry);
      }
      model.target_images.push_back({category, s.room, s.id});
    }
    if (static_cast<int>(rooms.size()) < per_category) {
      throw InputError("target images: the train split has " + std::to_string(rooms.size()) + " rooms with a " +
                       std::string(sim::category_name(category)) + ", network.target_images_per_category is " +
                       std::to_string(per_category));
    }
  }
}

}  // namespace aos::train
