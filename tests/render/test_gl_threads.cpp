// The OpenGL back-end used from several threads, as the web viewer's workers use it: a
// renderer made in one thread, drawn with in others, destroyed in yet another (issue 15:
// SIGSEGV in OSMesaMakeCurrent when a context stayed current in a thread after its call).
#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "render/gl_renderer.h"
#include "sim/scene.h"
#include "tests/sim/fixtures.h"

namespace unscene {
namespace {

CameraSettings camera(int size) {
  CameraSettings c;
  c.width = c.height = size;
  return c;
}

const Pose kPose{Vec3(2.0, 0, 2.0), -M_PI / 2};

TEST(GlThreads, ARendererDestroyedElsewhereLeavesNoThreadHoldingItsContext) {
  const Scene scene = build_scene(testing::two_room_plan());
  auto first = std::make_unique<GlRenderer>(scene, camera(48));
  GlRenderer second(scene, camera(48));
  Frame reference;
  second.render(kPose, reference);

  // A worker draws with `first`, the main thread destroys it, the worker draws with `second`:
  // before, the worker still held `first` current and its next make-current crashed.
  std::promise<void> drew, destroyed;
  std::future<void> destroyed_future = destroyed.get_future();
  Frame frame;
  std::thread worker([&] {
    first->render(kPose, frame);
    drew.set_value();
    destroyed_future.wait();
    second.render(kPose, frame);
  });
  drew.get_future().wait();
  first.reset();
  destroyed.set_value();
  worker.join();
  EXPECT_EQ(frame.rgb, reference.rgb);
}

TEST(GlThreads, RenderersMigrateBetweenThreadsAndRunInParallel) {
  const Scene scene = build_scene(testing::two_room_plan());
  constexpr int kRenderers = 4, kThreads = 4, kRounds = 6;
  std::vector<std::unique_ptr<GlRenderer>> renderers;
  std::vector<std::mutex> locks(kRenderers);
  for (int i = 0; i < kRenderers; ++i)
    renderers.push_back(std::make_unique<GlRenderer>(scene, camera(32 + 8 * i)));
  std::vector<Frame> expected(kRenderers);
  for (int i = 0; i < kRenderers; ++i) renderers[i]->render(kPose, expected[i]);

  // Each thread draws with every renderer in turn (one call at a time per renderer), and
  // every few rounds a thread replaces one renderer, destroying the old one.
  std::atomic<int> mismatches{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      Frame frame;
      for (int round = 0; round < kRounds; ++round)
        for (int k = 0; k < kRenderers; ++k) {
          const int i = (k + t) % kRenderers;
          std::lock_guard<std::mutex> lock(locks[i]);
          if (round % 2 == 1 && k == t)
            renderers[i] = std::make_unique<GlRenderer>(scene, camera(32 + 8 * i));
          renderers[i]->render(kPose, frame);
          mismatches += frame.rgb != expected[i].rgb;
        }
    });
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
}  // namespace unscene
