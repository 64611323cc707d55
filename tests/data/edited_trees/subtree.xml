<?xml version="1.0" encoding="UTF-8"?>
<!-- The trash model's tree (trash/conditions.yaml) split by hand into subtrees, declared in
     another order than they are used: literal remapping (z_lo, z_hi, fingers_hi), {=}
     through two levels (xy_hi) and _autoremap. -->
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MoveToTrash">
    <ReactiveFallback name="move_to_trash">
      <RangeCondition feature="dis_hand_trash" lo="0.09509444365440368" hi="0.11009444365440368"/>
      <ReactiveSequence name="move_to_trash_pre">
        <RangeCondition feature="dis_xy_trashcan_lid" lo="0.9424268688708572" hi="0.9574268688708572"/>
        <RangeCondition feature="dis_xy_trash_trashcan" lo="0.349070298982214" hi="{xy_hi}"/>
        <RangeCondition feature="dis_z_trash_trashcan" lo="-0.09740980000999999" hi="-0.08240980001"/>
        <RangeCondition feature="dis_hand_trash" lo="0.08558499928896332" hi="0.4266373895579922"/>
        <RangeCondition feature="dis_fingers" lo="0.13694544003162457" hi="0.14213891495140085"/>
        <RangeCondition feature="dis_hand_lid" lo="0.33435423674062525" hi="0.616031117553127"/>
        <move_to_trash/>
      </ReactiveSequence>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="ReleaseTrash">
    <ReactiveFallback name="release_trash">
      <Sequence name="release_trash_done">
        <RangeCondition feature="dis_z_trash_trashcan" lo="{z_lo}" hi="{z_hi}"/>
        <RangeCondition feature="dis_hand_trash" lo="0.48448325075367044" hi="0.49948325075367045"/>
        <RangeCondition feature="dis_fingers" lo="0.13741050356461884" hi="0.14241050356461885"/>
      </Sequence>
      <Sequence>
        <SubTree ID="MoveToTrashcan" xy_hi="{=}"/>
        <ReactiveSequence name="release_trash_pre">
          <RangeCondition feature="dis_xy_trashcan_lid" lo="0.9424145322967367" hi="0.9576890123673208"/>
          <RangeCondition feature="dis_xy_trash_trashcan" lo="0" hi="0.015"/>
          <RangeCondition feature="dis_z_trash_trashcan" lo="-0.06404078758" hi="0.345295415"/>
          <RangeCondition feature="dis_hand_trash" lo="0.09509444365440368" hi="0.5144832507536705"/>
          <RangeCondition feature="dis_fingers" lo="0.05077515934476256" hi="0.14741050356461885"/>
          <RangeCondition feature="dis_hand_lid" lo="1.0986848877244582" hi="1.1178051894748584"/>
          <release_trash/>
        </ReactiveSequence>
      </Sequence>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="MainTree">
    <ReactiveSequence name="every_tick">
      <RequestFeatures/>
      <Sequence name="root">
        <SubTree ID="ReleaseTrash" z_lo="-0.058218897799999995" z_hi="-0.043218897799999996" xy_hi="0.6493938283385013"/>
        <SubTree ID="Goal" fingers_hi="0.14241050356461885"/>
      </Sequence>
    </ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="Goal">
    <ReactiveSequence name="goal">
      <RangeCondition feature="dis_z_trash_trashcan" lo="-0.058218897799999995" hi="-0.043218897799999996"/>
      <RangeCondition feature="dis_hand_trash" lo="0.48448325075367044" hi="0.49948325075367045"/>
      <RangeCondition feature="dis_fingers" lo="0.13741050356461884" hi="{fingers_hi}"/>
    </ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="MoveToTrashcan">
    <ReactiveFallback name="move_to_trashcan">
      <Sequence name="move_to_trashcan_done">
        <RangeCondition feature="dis_xy_trash_trashcan" lo="0" hi="0.00523734768420429"/>
        <RangeCondition feature="dis_z_trash_trashcan" lo="0.330295415" hi="0.345295415"/>
        <RangeCondition feature="dis_hand_lid" lo="1.1028051894748585" hi="1.1178051894748584"/>
      </Sequence>
      <Sequence>
        <SubTree ID="MoveToTrash" _autoremap="true"/>
        <ReactiveFallback name="grasp_trash">
          <RangeCondition feature="dis_fingers" lo="0.05077515934476256" hi="0.05577515934476256"/>
          <ReactiveSequence name="grasp_trash_pre">
            <RangeCondition feature="dis_xy_trashcan_lid" lo="0.9424145322967367" hi="0.9574268688708572"/>
            <RangeCondition feature="dis_xy_trash_trashcan" lo="0.349070298982214" hi="{xy_hi}"/>
            <RangeCondition feature="dis_z_trash_trashcan" lo="-0.09742522446666665" hi="-0.08240980001"/>
            <RangeCondition feature="dis_hand_trash" lo="0.09509444365440368" hi="0.11683125642809417"/>
            <RangeCondition feature="dis_fingers" lo="0.04577515934476256" hi="0.14213891495140085"/>
            <RangeCondition feature="dis_hand_lid" lo="0.3323560771026218" hi="0.6178439152942424"/>
            <grasp_trash/>
          </ReactiveSequence>
        </ReactiveFallback>
        <ReactiveSequence name="move_to_trashcan_pre">
          <RangeCondition feature="dis_xy_trashcan_lid" lo="0.9424145322967367" hi="0.9576890123673208"/>
          <RangeCondition feature="dis_xy_trash_trashcan" lo="0" hi="{xy_hi}"/>
          <RangeCondition feature="dis_z_trash_trashcan" lo="-0.09742522446666665" hi="0.360295415"/>
          <RangeCondition feature="dis_hand_trash" lo="0.09509444365440368" hi="0.11683125642809417"/>
          <RangeCondition feature="dis_fingers" lo="0.05077515934476256" hi="0.05771821662932862"/>
          <RangeCondition feature="dis_hand_lid" lo="0.3323560771026218" hi="1.1328051894748583"/>
          <move_to_trashcan/>
        </ReactiveSequence>
      </Sequence>
    </ReactiveFallback>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="grasp_trash"/>
    <Action ID="move_to_trash"/>
    <Action ID="move_to_trashcan"/>
    <Action ID="release_trash"/>
    <Condition ID="RangeCondition">
      <input_port name="feature" type="std::string">condition feature name</input_port>
      <input_port name="hi" type="double">upper bound (inclusive)</input_port>
      <input_port name="lo" type="double">lower bound (inclusive)</input_port>
    </Condition>
    <Action ID="RequestFeatures"/>
  </TreeNodesModel>
</root>
