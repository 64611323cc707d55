// BehaviorTree value type: construction helpers, validation, structure queries.
#include "ilbert/behavior_tree.hpp"

#include <string>

#include "ilbert/error.hpp"

namespace ilbert {

const char* node_kind_name(NodeKind kind) {
  switch (kind) {
    case NodeKind::Sequence:
      return "Sequence";
    case NodeKind::Fallback:
      return "Fallback";
    case NodeKind::ReactiveSequence:
      return "ReactiveSequence";
    case NodeKind::ReactiveFallback:
      return "ReactiveFallback";
    case NodeKind::Inverter:
      return "Inverter";
    case NodeKind::RangeCondition:
      return "RangeCondition";
    case NodeKind::Action:
      return "Action";
    case NodeKind::RequestFeatures:
      return "RequestFeatures";
    case NodeKind::ForceSuccess:
      return "ForceSuccess";
    case NodeKind::ForceFailure:
      return "ForceFailure";
    case NodeKind::RetryUntilSuccessful:
      return "RetryUntilSuccessful";
    case NodeKind::Repeat:
      return "Repeat";
    case NodeKind::Timeout:
      return "Timeout";
    case NodeKind::SequenceWithMemory:
      return "SequenceWithMemory";
  }
  return "?";
}

bool is_control(NodeKind kind) {
  return kind == NodeKind::Sequence || kind == NodeKind::Fallback ||
         kind == NodeKind::ReactiveSequence || kind == NodeKind::ReactiveFallback ||
         kind == NodeKind::SequenceWithMemory;
}

bool is_decorator(NodeKind kind) {
  return kind == NodeKind::Inverter || kind == NodeKind::ForceSuccess ||
         kind == NodeKind::ForceFailure || kind == NodeKind::RetryUntilSuccessful ||
         kind == NodeKind::Repeat || kind == NodeKind::Timeout;
}

const char* decorator_port(NodeKind kind) {
  switch (kind) {
    case NodeKind::RetryUntilSuccessful:
      return "num_attempts";
    case NodeKind::Repeat:
      return "num_cycles";
    case NodeKind::Timeout:
      return "msec";
    default:
      return nullptr;
  }
}

static bool is_sequence(NodeKind k) {
  return k == NodeKind::Sequence || k == NodeKind::ReactiveSequence ||
         k == NodeKind::SequenceWithMemory;
}
// A decorator a hand edit may put around an action or a subtree that keeps
// what the planner's shape means (not the Inverter: it turns a condition
// into its negation, whose range the engine must not adapt).
static bool is_transparent(NodeKind k) { return is_decorator(k) && k != NodeKind::Inverter; }
// `id` with such decorators, and sequences of one child, looked through.
static NodeId through_decorators(const BehaviorTree& t, NodeId id) {
  for (int depth = 0; depth < 64; ++depth) {
    const BtNode& n = t.node(id);
    if (!is_transparent(n.kind) && !(is_sequence(n.kind) && n.children.size() == 1)) break;
    id = n.children.front();
  }
  return id;
}
static bool is_fallback(NodeKind k) {
  return k == NodeKind::Fallback || k == NodeKind::ReactiveFallback;
}

NodeId BehaviorTree::add(BtNode n) {
  nodes.push_back(std::move(n));
  return size() - 1;
}

NodeId BehaviorTree::add_control(NodeKind kind, std::vector<NodeId> children, std::string name) {
  BtNode n;
  n.kind = kind;
  n.children = std::move(children);
  n.name = std::move(name);
  return add(std::move(n));
}

NodeId BehaviorTree::add_condition(const Condition& condition, std::string feature_name,
                                   std::string name) {
  BtNode n;
  n.kind = NodeKind::RangeCondition;
  n.condition = condition;
  n.feature = std::move(feature_name);
  n.name = std::move(name);
  return add(std::move(n));
}

NodeId BehaviorTree::add_action(int action, std::string action_name, std::string name) {
  BtNode n;
  n.kind = NodeKind::Action;
  n.action = action;
  n.action_name = std::move(action_name);
  n.name = std::move(name);
  return add(std::move(n));
}

std::vector<NodeId> BehaviorTree::preorder() const {
  std::vector<NodeId> order;
  if (root < 0 || root >= size()) return order;
  std::vector<NodeId> stack{root};
  std::vector<char> seen(nodes.size(), 0);
  while (!stack.empty()) {
    NodeId id = stack.back();
    stack.pop_back();
    if (id < 0 || id >= size() || seen[static_cast<std::size_t>(id)]) continue;
    seen[static_cast<std::size_t>(id)] = 1;
    order.push_back(id);
    const auto& ch = node(id).children;
    for (auto it = ch.rbegin(); it != ch.rend(); ++it) stack.push_back(*it);
  }
  return order;
}

std::vector<NodeId> BehaviorTree::parents() const {
  std::vector<NodeId> parent(nodes.size(), -1);
  for (NodeId id : preorder())
    for (NodeId c : node(id).children)
      if (c >= 0 && c < size()) parent[static_cast<std::size_t>(c)] = id;
  return parent;
}

BehaviorTree BehaviorTree::compacted() const {
  BehaviorTree out;
  out.id = id;
  std::vector<NodeId> order = preorder();
  std::vector<NodeId> renumber(nodes.size(), -1);
  for (std::size_t i = 0; i < order.size(); ++i)
    renumber[static_cast<std::size_t>(order[i])] = static_cast<NodeId>(i);
  for (NodeId old : order) {
    BtNode n = node(old);
    for (NodeId& c : n.children) c = renumber[static_cast<std::size_t>(c)];
    out.nodes.push_back(std::move(n));
  }
  out.root = order.empty() ? -1 : 0;
  return out;
}

void BehaviorTree::validate() const {
  if (root < 0 || root >= size())
    throw LogicError("behavior tree '" + id + "' has no root (root " + std::to_string(root) +
                     " of " + std::to_string(size()) + " nodes)");
  std::vector<char> seen(nodes.size(), 0);
  std::vector<NodeId> stack{root};
  while (!stack.empty()) {
    NodeId id = stack.back();
    stack.pop_back();
    if (seen[static_cast<std::size_t>(id)])
      throw LogicError("behavior tree node " + std::to_string(id) +
                       " is reached twice (a cycle or a shared child)");
    seen[static_cast<std::size_t>(id)] = 1;
    const BtNode& n = node(id);
    const std::string what = std::string(node_kind_name(n.kind)) + " node " + std::to_string(id);
    if (is_control(n.kind) && n.children.empty()) throw LogicError(what + " has no children");
    if (is_decorator(n.kind) && n.children.size() != 1)
      throw LogicError(what + " must have exactly one child");
    if (!is_control(n.kind) && !is_decorator(n.kind) && !n.children.empty())
      throw LogicError(what + " is a leaf but has children");
    if ((n.kind == NodeKind::RetryUntilSuccessful || n.kind == NodeKind::Repeat) && n.param < -1)
      throw LogicError(what + ": " + decorator_port(n.kind) + " " + std::to_string(n.param) +
                       " is below -1 (forever)");
    if (n.kind == NodeKind::Timeout && n.param < 0)
      throw LogicError(what + ": msec " + std::to_string(n.param) + " is negative");
    for (NodeId c : n.children) {
      if (c < 0 || c >= size())
        throw LogicError(what + " has child " + std::to_string(c) + " out of range");
      stack.push_back(c);
    }
  }
}

static bool same_subtree(const BehaviorTree& a, NodeId x, const BehaviorTree& b, NodeId y,
                         bool ranges) {
  const BtNode& n = a.node(x);
  const BtNode& m = b.node(y);
  const bool condition =
      ranges ? n.condition == m.condition : n.condition.feature == m.condition.feature;
  if (n.kind != m.kind || n.name != m.name || !condition || n.feature != m.feature ||
      n.action != m.action || n.action_name != m.action_name || n.param != m.param ||
      n.children.size() != m.children.size())
    return false;
  for (std::size_t i = 0; i < n.children.size(); ++i)
    if (!same_subtree(a, n.children[i], b, m.children[i], ranges)) return false;
  return true;
}

bool BehaviorTree::same_shape(const BehaviorTree& other) const {
  if (root < 0 || other.root < 0) return root < 0 && other.root < 0;
  return same_subtree(*this, root, other, other.root, true);
}

bool BehaviorTree::same_structure(const BehaviorTree& other) const {
  if (root < 0 || other.root < 0) return root < 0 && other.root < 0;
  return same_subtree(*this, root, other, other.root, false);
}

// The Action leaf of the guard reached from `fallback`'s last child through
// last children of sequences (the planner's shape), or -1.
static NodeId subtree_action_leaf(const BehaviorTree& t, NodeId fallback) {
  const BtNode& n = t.node(fallback);
  if (!is_fallback(n.kind) || n.children.size() < 2) return -1;
  NodeId cur = through_decorators(t, n.children.back());
  for (int depth = 0; depth < 8; ++depth) {
    const BtNode& c = t.node(cur);
    if (!is_sequence(c.kind) || c.children.empty()) return -1;
    NodeId last = through_decorators(t, c.children.back());
    if (t.node(last).kind == NodeKind::Action) return last;
    cur = last;
  }
  return -1;
}

int subtree_action(const BehaviorTree& tree, NodeId fallback) {
  NodeId leaf = subtree_action_leaf(tree, fallback);
  return leaf < 0 ? -1 : tree.node(leaf).action;
}

std::vector<ConditionContext> classify_conditions(const BehaviorTree& tree) {
  std::vector<ConditionContext> ctx(tree.nodes.size());
  if (tree.root < 0) return ctx;
  // Depth-first, carrying the innermost enclosing action subtree, whether
  // we are inside its post-condition (first) child and whether below an
  // Inverter (a hand edit: the condition's range is not the model's there).
  struct Frame {
    NodeId id;
    NodeId subtree;
    int action;
    bool in_post;
    bool negated;
  };
  std::vector<Frame> stack{{tree.root, -1, -1, false, false}};
  std::vector<char> seen(tree.nodes.size(), 0);
  while (!stack.empty()) {
    Frame f = stack.back();
    stack.pop_back();
    if (seen[static_cast<std::size_t>(f.id)]) continue;
    seen[static_cast<std::size_t>(f.id)] = 1;
    const BtNode& n = tree.node(f.id);
    ConditionContext& c = ctx[static_cast<std::size_t>(f.id)];
    c.subtree = f.subtree;
    if (n.kind == NodeKind::RangeCondition && c.role != ConditionRole::Pre) {
      if (f.negated) {
        c.role = ConditionRole::Other;
      } else if (f.in_post) {
        c.role = ConditionRole::Post;
        c.action = f.action;
      } else {
        c.role = f.subtree < 0 ? ConditionRole::Goal : ConditionRole::Other;
      }
    }
    NodeId leaf = is_fallback(n.kind) ? subtree_action_leaf(tree, f.id) : -1;
    const NodeId guarded = is_sequence(n.kind) && !n.children.empty()
                               ? through_decorators(tree, n.children.back())
                               : -1;
    const bool guard = guarded >= 0 && tree.node(guarded).kind == NodeKind::Action;
    const bool negated = f.negated || n.kind == NodeKind::Inverter;
    for (std::size_t i = n.children.size(); i-- > 0;) {
      NodeId child = n.children[i];
      if (leaf >= 0)
        stack.push_back({child, f.id, tree.node(leaf).action, i == 0, negated});
      else
        stack.push_back({child, f.subtree, f.action, f.in_post, negated});
      if (guard && tree.node(child).kind == NodeKind::RangeCondition) {
        ConditionContext& cc = ctx[static_cast<std::size_t>(child)];
        cc.role = ConditionRole::Pre;
        cc.action = tree.node(guarded).action;
      }
    }
  }
  return ctx;
}

std::string describe_decorator_failure(const BehaviorTree& tree, NodeId decorator) {
  const BtNode& d = tree.node(decorator);
  std::string around;
  std::vector<NodeId> todo{decorator};
  while (!todo.empty() && around.empty()) {  // the first action below it, in tick order
    const BtNode& n = tree.node(todo.back());
    todo.pop_back();
    if (n.kind == NodeKind::Action) around = n.action_name;
    for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) todo.push_back(*c);
  }
  if (around.empty()) around = d.name.empty() ? "its child" : d.name;
  std::string out = "the " + std::string(node_kind_name(d.kind));
  if (d.kind == NodeKind::Timeout)
    out += " (" + std::to_string(d.param) + " ms) around " + around + " ran out";
  else
    out += " (" + std::to_string(d.param) + " attempts) around " + around + " ran out of attempts";
  return out;
}

}  // namespace ilbert
