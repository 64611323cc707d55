<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <RequestFeatures/>
      <grasp_trash _skipIf="holding"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="grasp_trash"/>
  </TreeNodesModel>
</root>
