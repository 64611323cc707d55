#include "refinement/tree_queries.hpp"

namespace ilbert::refine {

namespace {

/// Starts nothing for real: records which action the tree would run.
class DryRunner final : public ActionRunner {
 public:
  Status start(int action) override {
    if (first < 0) first = action;
    return Status::Running;
  }
  Status update(int) override { return Status::Running; }
  void halt(int) override {}
  int first = -1;
};

}  // namespace

std::pair<int, NodeId> dry_target(const BehaviorTree& tree, const std::vector<double>& values) {
  TreeExecutor dry(tree, values.size());
  DryRunner r;
  dry.tick(values.data(), r);
  const TickReport& t = dry.last_tick();
  if (r.first >= 0) return {r.first, t.running_node};
  if (t.failed_condition >= 0 && t.failed_context.role == ConditionRole::Pre)
    return {t.failed_context.action, t.failed_condition};
  return {-1, -1};
}

bool checks_hold(const BehaviorTree& tree, NodeId node, const std::vector<double>& values) {
  const BtNode& n = tree.node(node);
  if (n.kind == NodeKind::RangeCondition)
    return n.condition.range.contains(values[n.condition.feature]);
  for (NodeId c : n.children)
    if (!checks_hold(tree, c, values)) return false;
  return true;
}

void failing_features(const BehaviorTree& tree, NodeId node, const std::vector<double>& values,
                      std::set<int>& out) {
  const BtNode& n = tree.node(node);
  if (n.kind == NodeKind::RangeCondition &&
      !n.condition.range.contains(values[n.condition.feature]))
    out.insert(n.condition.feature);
  for (NodeId c : n.children) failing_features(tree, c, values, out);
}

bool result_holds(const BehaviorTree& tree, int action, const std::vector<double>& values) {
  for (NodeId id : tree.preorder()) {
    const BtNode& n = tree.node(id);
    if ((n.kind == NodeKind::ReactiveFallback || n.kind == NodeKind::Fallback) &&
        !n.children.empty() && subtree_action(tree, id) == action &&
        checks_hold(tree, n.children.front(), values))
      return true;
  }
  return false;
}

bool runs_action(const BehaviorTree& tree, NodeId node, int action) {
  if (node < 0) return false;
  const BtNode& n = tree.node(node);
  if (n.kind == NodeKind::Action && n.action == action) return true;
  for (NodeId c : n.children)
    if (runs_action(tree, c, action)) return true;
  return false;
}

bool moves_with_robot(const Pipeline& pipeline, const TaskModel& model, int action, int f) {
  if (find_condition(model.actions[action].post, f)) return true;
  const int spec = pipeline.feature_index(model.features[f]);
  if (spec < 0) return false;
  for (int e : pipeline.features[spec].operands)
    if (e >= 0 && pipeline.entities[e].hand) return true;
  return false;
}

}  // namespace ilbert::refine
