#include "src/plan/target_images.h"

#include "src/common/error.h"
#include "src/common/random.h"

namespace aos::plan {

int pick_target_image(const std::vector<TargetImage>& images, sim::Category category, std::uint64_t key,
                      int avoid_room) {
  std::vector<int> candidates, elsewhere;
  for (int i = 0; i < static_cast<int>(images.size()); ++i) {
    if (images[static_cast<size_t>(i)].category != category) continue;
    candidates.push_back(i);
    if (images[static_cast<size_t>(i)].room != avoid_room) elsewhere.push_back(i);
  }
  if (candidates.empty()) {
    throw InputError("target images: none of category " + std::string(sim::category_name(category)));
  }
  const std::vector<int>& from = elsewhere.empty() ? candidates : elsewhere;
  return from[static_cast<size_t>(mix_seed(key, 0x7D41) % from.size())];
}

}  // namespace aos::plan
