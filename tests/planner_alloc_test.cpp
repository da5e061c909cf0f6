// The planner network's forward and backward passes allocate nothing after construction:
// no operator new (counted) and no Eigen heap allocation (Eigen's run-time check, which
// throws here, see eigen_no_malloc.h). At the default sizes (512-d visual and word
// features, 256-d LSTM), so that Eigen's matrix-product workspaces are covered too.
#include <gtest/gtest.h>

#include "tests/counting_new.h"
#include "src/plan/planner_network.h"

namespace aos::plan {
namespace {

void expect_no_allocation(const NetworkShape& shape) {
  const int batch = 8, steps = 6;
  PlannerNetwork<float> net(shape, batch, steps);
  std::vector<float> p(static_cast<size_t>(net.parameter_count())), g(p.size());
  net.initialise(p.data(), 3);
  Eigen::MatrixXf x = Eigen::MatrixXf::Random(shape.features, batch);
  Eigen::MatrixXf h = Eigen::MatrixXf::Random(shape.hidden, batch), c = Eigen::MatrixXf::Random(shape.hidden, batch);
  std::vector<Eigen::MatrixXf> dlogits(steps, Eigen::MatrixXf::Random(shape.actions, batch));
  std::vector<Eigen::MatrixXf> dvalues(steps, Eigen::MatrixXf::Random(1, batch));
  std::vector<int> target(batch, 2), time(batch, 1);
  std::vector<std::uint8_t> reset(batch, 0);
  reset[3] = 1;
  auto pass = [&] {
    net.begin_segment(h, c);
    for (int s = 0; s < steps; ++s) net.forward_step(p.data(), s, x, target.data(), time.data(), reset.data());
    net.backward(p.data(), g.data(), steps, dlogits, dvalues);
  };
  pass();  // warm-up
  const long before = testing_support::g_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  EXPECT_NO_THROW(pass());
  EXPECT_NO_THROW(pass());
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(testing_support::g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(g[0]));
}

TEST(PlannerAllocations, ForwardAndBackwardAllocateNothing) {
  NetworkShape shape;
  shape.features = 72;
  expect_no_allocation(shape);
}

// The CNN encoder's convolutions (im2col, GEMMs, col2im) at A2C's chunk of 8 columns.
TEST(PlannerAllocations, TheCnnEncoderAllocatesNothing) {
  NetworkShape shape;
  shape.image_channels = 4, shape.features = 4 * 64 * 64;
  expect_no_allocation(shape);
}

}  // namespace
}  // namespace aos::plan
