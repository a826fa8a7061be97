// The tracker's steady state allocates nothing: this binary's operator new counts its calls.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "mvpd/tracking/tracker.hpp"
#include "mvpd_test/count_allocations.hpp"
#include "scene.hpp"

using namespace mvpd::tracking;
using namespace mvpd::tracking::testing;

// Ten people, a changing subset detected (so the published count and the track count vary),
// duplicates, tracks created and deleted: after a warm-up that meets the largest scene, update()
// makes no allocation at all, with the appearance cue on and off. Catches a per-frame vector, a
// shrinking output buffer that frees its persons' joints, or deleted tracks whose buffers are
// freed and reallocated.
TEST(TrackerAllocation, SteadyStateAllocatesNothing) {
  for (bool appearance : {false, true}) {
    std::mt19937 rng(21);
    TrackerOptions o;
    o.bones = panoptic15_bones();
    o.appearance.enabled = appearance;
    o.coast_s = 0.2;
    o.delete_s = 0.4;
    auto created = Tracker::create(o);
    ASSERT_TRUE(created.ok());
    Tracker t = std::move(created).value();
    std::vector<Walker> people;
    for (int p = 0; p < 10; ++p)
      people.push_back({-3000.0 + 600 * p, -2000.0 + 400 * (p % 3), 300.0 * (p % 4), 800, 0.3 * p});
    // The detections of all frames, made before counting.
    std::vector<std::vector<Detection>> frames;
    for (int f = 0; f < 400; ++f) {
      std::vector<Detection> d;
      for (int p = 0; p < 10; ++p) {
        if ((f / 30 + p) % 5 == 0) continue;  // a person unseen for 1.2 s: coasts, is deleted
        // Each person one colour (3 values per bone); the duplicate wears its person's.
        d.push_back(noisy(walker_pose(people[p], f * 0.04), 15, rng));
        d.back().appearance.assign(3 * 14, 0.1f * static_cast<float>(p));
        if (p == 3) {
          d.push_back(noisy(walker_pose(people[p], f * 0.04), 15, rng, 0.5f));
          d.back().appearance.assign(3 * 14, 0.1f * static_cast<float>(p));
        }
      }
      frames.push_back(std::move(d));
    }
    std::size_t f = 0;
    for (; f < 200; ++f) t.update(frames[f], kT0 + ns(f * 0.04));  // every pattern met once
    const long before = mvpd_test::allocation_count();
    std::size_t published = 0;
    for (; f < frames.size(); ++f) published += t.update(frames[f], kT0 + ns(f * 0.04)).size();
    const long during = mvpd_test::allocation_count() - before;
    EXPECT_EQ(during, 0) << (appearance ? "with appearance" : "without appearance");
    EXPECT_GT(published, 1000u);  // the loop did track people
    EXPECT_GT(t.stats().tracks_deleted, 5u);
  }
}
