// The DialogueChannel between web_teacher and `ilbert serve`: an answer is
// taken once (a second one for the same question is refused), a stale id
// changes nothing, and closing the channel ends a waiting question.
#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "ilbert/dialogue.hpp"
#include "ilbert/error.hpp"

using namespace ilbert;

namespace {

/// The question the teacher thread raises. 60 s only bound a question never
/// raised: a loaded machine may keep that thread from a core for a while.
PendingQuestion wait_pending(DialogueChannel& c) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    if (auto p = c.pending()) return *p;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  FAIL("no question was raised");
  return {};
}

}  // namespace

TEST_CASE("dialogue channel: the first answer is taken, a second is refused", "[dialogue]") {
  DialogueChannel c;
  int raised = 0, cleared = 0;
  c.set_observer([&](const PendingQuestion&, bool open) { open ? ++raised : ++cleared; });
  Question q;
  q.kind = Question::Kind::ChooseAction;
  q.options = {"a", "b"};
  DialogueReply got;
  std::thread teacher([&] { got = c.ask(q); });
  const PendingQuestion p = wait_pending(c);
  CHECK(p.question.options == q.options);
  CHECK_FALSE(c.answer(p.id + 1, {}));  // not the waiting question
  DialogueReply first;
  first.action = "b";
  DialogueReply second;
  second.action = "a";
  bool r1 = false, r2 = false;
  std::thread x([&] { r1 = c.answer(p.id, first); });
  std::thread y([&] { r2 = c.answer(p.id, second); });
  x.join();
  y.join();
  teacher.join();
  CHECK(r1 != r2);  // exactly one was applied
  CHECK(got.action == (r1 ? "b" : "a"));
  CHECK_FALSE(c.pending());
  CHECK_FALSE(c.answer(p.id, first));
  CHECK(raised == 1);
  CHECK(cleared == 1);
}

TEST_CASE("dialogue channel: closing ends a waiting question and refuses new ones", "[dialogue]") {
  DialogueChannel c;
  bool threw = false;
  std::thread teacher([&] {
    try {
      c.ask(Question{});
    } catch (const TaskError&) {
      threw = true;
    }
  });
  const PendingQuestion p = wait_pending(c);
  c.close();
  teacher.join();
  CHECK(threw);
  CHECK_FALSE(c.pending());
  CHECK_FALSE(c.answer(p.id, {}));
  CHECK_THROWS_AS(c.ask(Question{}), TaskError);
  c.open();
  std::thread again([&] { c.ask(Question{}); });
  const PendingQuestion p2 = wait_pending(c);
  CHECK(p2.id > p.id);
  CHECK(c.answer(p2.id, {}));
  again.join();
}
