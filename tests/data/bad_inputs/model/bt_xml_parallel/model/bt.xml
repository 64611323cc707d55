<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <RequestFeatures/>
      <Parallel success_count="1" failure_count="1">
        <grasp_trash/>
        <release_trash/>
      </Parallel>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="grasp_trash"/>
    <Action ID="release_trash"/>
  </TreeNodesModel>
</root>
