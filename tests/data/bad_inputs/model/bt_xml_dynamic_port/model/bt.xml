<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence>
      <RequestFeatures/>
      <RangeCondition feature="dis_hand_trash" lo="0" hi="{limit}"/>
    </Sequence>
  </BehaviorTree>
</root>
