// The Behavior Tree value type (paper §3.2.2, Figure 6A) and its reactive
// runtime.
//
// A BehaviorTree is a flat vector of nodes; children are NodeIds into it. The
// planner builds trees of this shape for every action a:
//
//   ReactiveFallback                      "the subtree of a"
//     <post-conditions of a>              (one RangeCondition, or a Sequence of them)
//     Sequence                            achievers, run one after the other
//       <subtree of another action>...    (only when some pre-condition needs one)
//       ReactiveSequence                  "the guard of a"
//         RangeCondition...               every pre-condition of a, on guard_range
//                                         (action_model.hpp)
//         Action a
//
// Every pre-condition stays in the guard, so it is re-checked on every tick
// while a runs and a is halted the tick it stops holding (paper §4.3.5). Only
// the last child of a ReactiveSequence and of a ReactiveFallback can be
// RUNNING, which is what BehaviorTree.CPP 4 requires (its issues #573, #586,
// #755).
//
// Semantics of every node type follow BehaviorTree.CPP 4.10 exactly (Sequence
// and Fallback resume at their running child; the reactive variants re-tick
// from the first child and halt the others when one is RUNNING; Inverter
// swaps Success and Failure; the decorators a hand-edited tree may hold are
// described at NodeKind), so a tree exported with to_btcpp_xml behaves the
// same there. Export/import: ilbert/bt_export.hpp.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ilbert/range.hpp"
#include "ilbert/status.hpp"

namespace ilbert {

/// Index of a node in BehaviorTree::nodes. -1 = none.
using NodeId = int;

enum class NodeKind : std::uint8_t {
  Sequence,          // BT.CPP "Sequence": resumes at the running child
  Fallback,          // BT.CPP "Fallback": resumes at the running child
  ReactiveSequence,  // re-ticks all children every tick
  ReactiveFallback,  // re-ticks all children every tick
  Inverter,          // one child; Success <-> Failure
  RangeCondition,    // Success iff lo <= features[feature] <= hi (NaN fails)
  Action,            // stateful: start, then update while RUNNING, halt
  RequestFeatures,   // Figure 6A's first root step; Success (features are read per tick)
  // BT.CPP's built-in decorators and SequenceWithMemory, for trees edited by
  // hand (issue 19); the planner never builds them. One child each.
  ForceSuccess,          // Running passes; Success or Failure -> Success
  ForceFailure,          // Running passes; Success or Failure -> Failure
  RetryUntilSuccessful,  // param = num_attempts (-1: forever); a failure ticks the child again
  Repeat,                // param = num_cycles (-1: forever); a success ticks the child again
  Timeout,               // param = msec; the running child is halted once msec have passed
  SequenceWithMemory,    // a Sequence that resumes at its failed child (never restarts on failure)
};

/// "Sequence", "Fallback", ... as in BehaviorTree.CPP's XML.
const char* node_kind_name(NodeKind kind);
/// Sequence, Fallback, their reactive variants and SequenceWithMemory: one or more children.
bool is_control(NodeKind kind);
/// Inverter and the other decorators: exactly one child.
bool is_decorator(NodeKind kind);
/// The decorator's port (BT.CPP's name: num_attempts, num_cycles, msec) or nullptr.
const char* decorator_port(NodeKind kind);

struct BtNode {
  NodeKind kind = NodeKind::Sequence;
  std::string name;  // instance name (XML `name`); may be empty
  std::vector<NodeId> children;
  // RangeCondition: the condition; `feature` is its feature name.
  Condition condition;
  std::string feature;
  // Action: index into the task's action list, and its name.
  int action = -1;
  std::string action_name;
  /// What the node is for, in words (BT.CPP's `_description`, shown by Groot2).
  std::string description;
  /// RetryUntilSuccessful: num_attempts, Repeat: num_cycles (-1 = forever),
  /// Timeout: msec. Unused (0) otherwise.
  long param = 0;
  /// Where an imported node came from when it is not the main tree: the
  /// <SubTree> it was inlined from ("SubTree ID at bt.xml:LINE"), for messages.
  std::string origin;
  /// Where an imported node's element is in its file (line 0: not read from
  /// one), for messages about it after the import (bind_names). Not part of
  /// the node's identity: the same tree read from two files is equal.
  struct ReadAt {
    int line = 0, column = 0;
    bool operator==(const ReadAt&) const { return true; }
  } read_at;
  /// Non-empty: this node is the root of a <SubTree ID="subtree"> of the file
  /// it was read from (the user's split, Groot2's "create subtree"). The
  /// import inlines it; to_btcpp_xml writes it back as that SubTree, so an
  /// edit of a node inside (refinement) stays inside.
  std::string subtree;

  bool operator==(const BtNode&) const = default;
};

/// A tree. `root` indexes `nodes`. Nodes not reachable from the root are
/// allowed (editing leaves them behind); compacted() drops them.
struct BehaviorTree {
  std::string id = "MainTree";  // XML BehaviorTree ID
  std::vector<BtNode> nodes;
  NodeId root = -1;

  int size() const { return static_cast<int>(nodes.size()); }
  const BtNode& node(NodeId id) const { return nodes.at(static_cast<std::size_t>(id)); }
  BtNode& node(NodeId id) { return nodes.at(static_cast<std::size_t>(id)); }

  /// Appends a node and returns its id.
  NodeId add(BtNode node);
  NodeId add_control(NodeKind kind, std::vector<NodeId> children, std::string name = {});
  NodeId add_condition(const Condition& condition, std::string feature_name, std::string name = {});
  NodeId add_action(int action, std::string action_name, std::string name = {});

  /// parent[id] for every node reachable from the root (-1 for the root and
  /// for unreachable nodes).
  std::vector<NodeId> parents() const;
  /// Nodes reachable from the root, in depth-first pre-order.
  std::vector<NodeId> preorder() const;
  /// The same tree with only the reachable nodes, renumbered in pre-order.
  BehaviorTree compacted() const;
  /// Throws LogicError if ids are out of range, a node is reached twice (a
  /// cycle or a shared child), a leaf has children, a decorator does not have
  /// exactly one child, a control node has none, or a decorator's param is
  /// out of its range (num_attempts/num_cycles >= -1, msec >= 0).
  void validate() const;

  /// Structural equality of the reachable trees (ids may differ).
  bool same_shape(const BehaviorTree& other) const;
  /// same_shape, but a RangeCondition compares by its feature only: the same
  /// tree learned from other values (segment boundaries a few frames apart
  /// move every range).
  bool same_structure(const BehaviorTree& other) const;
  bool operator==(const BehaviorTree&) const = default;
};

/// What a RangeCondition means in the planner's tree shape (see the top).
enum class ConditionRole : std::uint8_t {
  Goal,   // not inside any action subtree: part of G
  Pre,    // a child of the guard of `action`
  Post,   // in the post-condition child of the subtree of `action`
  Other,  // anywhere else (hand-written trees)
};

struct ConditionContext {
  ConditionRole role = ConditionRole::Other;
  int action = -1;      // the action the role refers to (-1 for Goal/Other)
  NodeId subtree = -1;  // the enclosing action subtree (its Fallback), or -1
};

/// Role of every node (meaningful for RangeConditions), indexed by NodeId.
std::vector<ConditionContext> classify_conditions(const BehaviorTree& tree);

/// The action a (Reactive)Fallback node is the subtree of, or -1: its last
/// child leads, through last children of sequences, to the guard of an action.
int subtree_action(const BehaviorTree& tree, NodeId fallback);

// ---------------------------------------------------------------------------
// Runtime

/// Runs the task's actions (a backend, a simulator, a test double). Indices
/// are the tree's Action::action values.
class ActionRunner {
 public:
  virtual ~ActionRunner() = default;
  /// The action is ticked for the first time (or again after it finished or
  /// was halted). Running while busy, else Success or Failure.
  virtual Status start(int action) = 0;
  /// The action is ticked again while it is Running.
  virtual Status update(int action) = 0;
  /// A Running action is stopped (a pre-condition failed, a post-condition
  /// started to hold, or the executor is halted). Never called otherwise.
  virtual void halt(int action) = 0;
};

/// What happened during the last tick, for the refinement engine.
struct TickReport {
  Status status = Status::Idle;  // of the root
  long tick = 0;                 // 1 for the first tick
  /// The last RangeCondition that returned Failure during the tick: when the
  /// root fails, the one that made it fail. Its context says whether it is a
  /// pre-condition (of which action), a post-condition or part of the goal.
  NodeId failed_condition = -1;
  ConditionContext failed_context;
  /// The action Running after the tick (-1 if none) and its node.
  int running_action = -1;
  NodeId running_node = -1;
  /// The last action that returned Success during the tick (-1 if none).
  int succeeded_action = -1;
  NodeId succeeded_node = -1;
  /// Actions halted during the tick (node ids), in order.
  std::vector<NodeId> halted;
  /// Nodes ticked during the tick (a node ticked twice counts twice): what a
  /// tick costs, a few percent of a learned tree's nodes (docs/performance.md).
  long visited = 0;
  /// Decorators that failed by their own doing during the tick: a Timeout
  /// that ran out (its child halted), a RetryUntilSuccessful out of
  /// attempts. What a user added to bt.xml, named in the dialogue and the
  /// run's summary (describe_decorator_failure).
  std::vector<NodeId> failed_decorators;
};

/// "the Timeout (450 ms) around move_to_trashcan ran out" or "the
/// RetryUntilSuccessful (3 attempts) around grasp_trash ran out of
/// attempts"; the action is the first below the node.
std::string describe_decorator_failure(const BehaviorTree& tree, NodeId decorator);

/// Ticks a BehaviorTree against a flat feature vector (indexed by
/// Condition::feature). The tree is copied and compiled into a compact form;
/// the hot path touches no strings and allocates nothing.
class TreeExecutor {
 public:
  /// Throws LogicError if the tree is invalid (BehaviorTree::validate), has a
  /// RangeCondition whose feature is outside [0, feature_count) or an Action
  /// with a negative index. `tick_hz` is the rate the tree is ticked at: a
  /// Timeout counts time in ticks, msec having passed at the k-th tick after
  /// the one that started it when k * 1000 / tick_hz >= msec (BT.CPP's timer
  /// fires between ticks; the runtime halts the child at the next tick, as
  /// BT.CPP returns FAILURE then).
  TreeExecutor(const BehaviorTree& tree, int feature_count, double tick_hz = 30.0);

  /// One tick from the root. `features` holds feature_count values. When the
  /// root returns Success or Failure the whole tree is reset to Idle, so the
  /// next tick starts afresh (BT.CPP's tickOnce). Throws LogicError, like
  /// BT.CPP with its exception enabled, when a second child of a reactive
  /// node returns Running while another one is running (strict mode, default).
  Status tick(const double* features, ActionRunner& runner);

  /// Halts the running action, if any, and resets every node to Idle.
  void halt(ActionRunner& runner);

  const TickReport& last_tick() const { return report_; }
  /// Status of node `id` after the last tick (Idle once reset).
  Status status(NodeId id) const;
  const BehaviorTree& tree() const { return tree_; }
  const std::vector<ConditionContext>& contexts() const { return contexts_; }
  void set_strict(bool strict) { strict_ = strict; }
  double tick_hz() const { return tick_hz_; }

 private:
  struct Compiled {
    NodeKind kind;
    std::int32_t first_child;  // into child_ids_
    std::int32_t child_count;
    std::int32_t feature;
    std::int32_t action;
    double lo, hi;
    long param;  // decorators: num_attempts, num_cycles; Timeout: its length in ticks
  };
  Status tick_node(std::int32_t n);
  void halt_node(std::int32_t n);
  void halt_children_except(std::int32_t n, std::int32_t keep);

  BehaviorTree tree_;
  std::vector<ConditionContext> contexts_;
  std::vector<Compiled> nodes_;  // by NodeId (unreachable ones never ticked)
  std::vector<std::int32_t> child_ids_;
  std::vector<Status> status_;
  // Sequence/Fallback: current child; reactive: running child; Retry/Repeat:
  // attempts/cycles so far; Timeout: the tick it started at (-1: not started).
  std::vector<long> cursor_;
  const double* features_ = nullptr;
  ActionRunner* runner_ = nullptr;
  TickReport report_;
  bool strict_ = true;
  double tick_hz_;
};

/// How run_tree ticks.
struct RunOptions {
  double tick_hz = 30.0;  // ticks per (simulated) second; paper §4.3.2 uses 0.1 Hz on the robot
  long max_ticks = 6000;
  bool stop_on_failure = false;  // else a failed root is simply ticked again
};

struct RunResult {
  Status status = Status::Idle;  // Success, Failure (stop_on_failure) or Running (out of ticks)
  long ticks = 0;
};

/// Ticks until the root succeeds (or fails, with stop_on_failure) or
/// max_ticks: per tick observe(features) fills the feature vector, the tree
/// is ticked (the executor must have been made with options.tick_hz, else
/// LogicError: a Timeout counts ticks at that rate), then step(1 / tick_hz) advances the world.
/// `on_tick` (may be empty) sees every report.
RunResult run_tree(TreeExecutor& executor, ActionRunner& runner, int feature_count,
                   const std::function<void(double* features)>& observe,
                   const std::function<void(double dt)>& step, const RunOptions& options,
                   const std::function<void(const TickReport&)>& on_tick = {});

}  // namespace ilbert
