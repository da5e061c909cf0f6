// Steps allocate nothing: a counting global operator new around 2,000 steps (own binary,
// since replacing operator new affects the whole program).
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "src/common/random.h"
#include "src/sim/env.h"

namespace {
std::atomic<long> g_allocations{0};
}

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace aos::sim {
namespace {

TEST(Allocation, StepsAllocateNothing) {
  for (const int size : {300, 128}) {
    EnvOptions options;
    options.camera.width = options.camera.height = size;
    Env env(options);
    env.reset(SceneSpec{9, 1, Category::kWateringCan});
    Random rng(5);
    env.step(Action::kRotateLeft);  // warm-up
    const long before = g_allocations.load();
    for (int i = 0; i < 2000; ++i) env.step(static_cast<Action>(rng.index(kActionCount)));
    EXPECT_EQ(g_allocations.load() - before, 0) << size << " px";
  }
}

}  // namespace
}  // namespace aos::sim
