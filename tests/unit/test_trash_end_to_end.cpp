// The trash pipeline end to end without help (issue 4): careful
// demonstrations, no deviation, a start state drawn like the
// demonstrations' -> the learned tree puts the trash into the can (FCL
// containment), and the Figure 10 disturbance is recovered reactively.
#include <catch2/catch.hpp>

#include "ilbert/session.hpp"
#include "support/test_util.hpp"
#include "support/trash_session.hpp"

using namespace ilbert;

using Trash = test::TrashSession;

TEST_CASE("the learned tree disposes of the trash without help for at least 19 of 20 seeds",
          "[end_to_end]") {
  Trash t;
  int done = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    test::TempDir dir("e2e");
    LearnedModel m = t.learn(dir.path(), seed);
    ExecuteOptions eo;
    eo.seed = seed;
    ExecutionReport r = t.session.execute(m, eo);
    INFO("seed " << seed << ": " << r.failure);
    CHECK(r.actions_started.size() >= 4);
    done += r.success;
  }
  CHECK(done >= 19);
}

TEST_CASE("the trash taken out of the gripper halts Move-to-Trashcan and Move-to-Trash runs again",
          "[end_to_end]") {
  Trash t;
  int recovered = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    test::TempDir dir("reactive");
    LearnedModel m = t.learn(dir.path(), seed);
    ExecuteOptions eo;
    eo.scenario = "reactivity_drop";
    eo.seed = seed;
    ExecutionReport r = t.session.execute(m, eo);
    INFO("seed " << seed << ": " << r.failure);
    // move_to_trashcan was halted, then move_to_trash started again.
    auto carry = std::find(r.actions_started.begin(), r.actions_started.end(), "move_to_trashcan");
    REQUIRE(carry != r.actions_started.end());
    CHECK(std::find(r.halted.begin(), r.halted.end(), "move_to_trashcan") != r.halted.end());
    const bool again =
        std::find(carry, r.actions_started.end(), "move_to_trash") != r.actions_started.end();
    recovered += r.success && again;
  }
  // Seed 5 drops the trash where the hand is farther from the lid than in any
  // demonstration: Move-to-Trash's pre-condition fails and only the teacher
  // helps (docs/refinement.md); the others recover by themselves.
  CHECK(recovered >= 4);
}
