// Writing and reading BehaviorTrees: BehaviorTree.CPP format 4 XML (Groot2
// opens it), Graphviz DOT and a self-laid-out SVG.
//
// The XML follows the brief's "BehaviorTree.CPP 4 XML" rules: <root
// BTCPP_format="4" main_tree_to_execute=ID>, one <BehaviorTree ID> (and one
// per SubTree an imported tree had, BtNode::subtree), custom
// leaves in the compact form (<RangeCondition feature=".." lo=".." hi=".."/>,
// <move_to_trash/>), a <TreeNodesModel> declaring RangeCondition (ports
// feature, lo, hi), RequestFeatures and every action, one element per line.
// A root Sequence(RequestFeatures, rest...) is written as
// ReactiveSequence(RequestFeatures, Sequence(rest...)): BT.CPP reads the
// features only when RequestFeatures is ticked, and this ticks it on every
// root tick, as ilbert's runtime reads them, while the inner Sequence
// resumes at its running child as the root did. Import undoes the wrapping.
// Numbers are written in the shortest form that reads back to the same
// double, so export -> import -> export is byte-identical.
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "ilbert/behavior_tree.hpp"

namespace ilbert {

/// The tree as BT.CPP 4 XML. A node with `subtree` set (below the root) is
/// written as <SubTree ID=subtree/> and its subtree as <BehaviorTree
/// ID=subtree> after the main tree; instances of one ID whose subtrees
/// differ get IDs of their own (ID_2, ...). Feature names come from
/// feature_names[feature] (or the node's `feature` when the index is out of
/// range), action names
/// from action_names[action] (or the node's `action_name`). The
/// TreeNodesModel declares every name of action_names in order (so import
/// restores the indices), then any other action used. Throws LogicError if
/// a name is not a plain identifier (BT.CPP's rule for node IDs).
///
/// `guards` (the pipeline's execution.safety) are written at the root, ticked
/// before the tree on every tick: RangeConditions named safety_NAME in the
/// root ReactiveSequence, after RequestFeatures and before the tree, so a
/// failing guard halts whatever runs below it in BT.CPP too.
struct RootGuard {
  std::string name;
  std::string feature;
  Range range;
  std::string description;
};
/// The input port of an action node following a learned motion: its value
/// is the motion's name in motions.yaml (the action's, or its skill's).
inline constexpr const char* kMotionPort = "motion";

/// `motions`: per action name, the reference of the learned motion it
/// follows (an action absent moves by its primitive); those nodes carry it
/// as their `motion` port, declared in TreeNodesModel.
std::string to_btcpp_xml(const BehaviorTree& tree, const std::vector<std::string>& feature_names,
                         const std::vector<std::string>& action_names,
                         const std::vector<RootGuard>& guards = {},
                         const std::map<std::string, std::string>& motions = {});

/// Reads XML written by to_btcpp_xml (and hand-written files of the same
/// subset: the node types of NodeKind, compact or <Action ID=".."/> /
/// <Condition ID="RangeCondition"/> forms, comments), and what BT.CPP 4's
/// Tree::WriteTreeToXML writes of such a tree, plain or with metadata: the
/// metadata attributes (_uid, _fullpath) are ignored, _description becomes
/// BtNode::description, an instance name equal to its type is no name, and
/// BT.CPP's built-in node models in TreeNodesModel are not actions. A
/// pre/post-condition script (_skipIf, _while, ...) is an InputError naming
/// it. A <SubTree> is inlined, its root marked with its ID (BtNode::subtree),
/// every node with its element's line and column (BtNode::read_at). Action
/// and feature indices are left -1: bind_names sets them by name,
/// so nothing depends on the order of TreeNodesModel. A root
/// ReactiveSequence(RequestFeatures, Sequence(rest...)) becomes the planner's
/// Sequence(RequestFeatures, rest...) (files written before the wrapping
/// have that form already), the root guards dropped (the runtime checks the
/// pipeline's own), unless `as_written`, which keeps the structure
/// BT.CPP instantiates. Throws InputError at file:line:column for malformed
/// XML, an unknown node type, an unknown or missing attribute, a bad number,
/// or a missing main tree.
BehaviorTree from_btcpp_xml(std::string_view text, const std::string& file,
                            bool as_written = false);

/// Sets every RangeCondition's feature index and every Action's index from
/// its name; a skill's binding matches by role name in any order
/// (place(bin=b,object=o) is the pipeline's place(object=o,bin=b), and takes
/// that name). Throws InputError (at the node's file:line:column, naming the
/// unknown name) if a name is not in the lists.
void bind_names(BehaviorTree& tree, const std::vector<std::string>& feature_names,
                const std::vector<std::string>& action_names, const std::string& file);

/// Graphviz DOT: control nodes as their BT symbols (->, ?, R->, R?, !),
/// conditions as ellipses "feature in [lo, hi]", actions as boxes.
std::string to_dot(const BehaviorTree& tree, const std::vector<std::string>& feature_names,
                   const std::vector<std::string>& action_names);

/// A standalone SVG drawing, laid out as a tidy tree (children left to right
/// in subtree-width slots, parents centred above them).
std::string to_svg(const BehaviorTree& tree, const std::vector<std::string>& feature_names,
                   const std::vector<std::string>& action_names);

/// Shortest decimal text that reads back to exactly `v` ("inf", "-inf", "nan").
std::string format_double(double v);

}  // namespace ilbert
