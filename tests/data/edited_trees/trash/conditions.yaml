ilbert_model: 1
task: trash_disposal
revision: 0
features: [dis_xy_trashcan_lid, dis_xy_trash_trashcan, dis_z_trash_trashcan, dis_hand_trash, dis_fingers, dis_hand_lid]
actions:
  - name: move_to_trash
    pre:
      dis_xy_trashcan_lid: [0.9424268688708572, 0.9574268688708572]
      dis_xy_trash_trashcan: [0.349070298982214, 0.6493938283385013]
      dis_z_trash_trashcan: [-0.09740980000999999, -0.08240980001]
      dis_hand_trash: [0.1100944436544037, 0.4266373895579922]
      dis_fingers: [0.13694544003162457, 0.14213891495140085]
      dis_hand_lid: [0.33435423674062525, 0.616031117553127]
    post:
      dis_hand_trash: [0.09509444365440368, 0.11009444365440368]
  - name: grasp_trash
    pre:
      dis_xy_trashcan_lid: [0.9424145322967367, 0.9574268688708572]
      dis_xy_trash_trashcan: [0.349070298982214, 0.6493938283385013]
      dis_z_trash_trashcan: [-0.09742522446666665, -0.08240980001]
      dis_hand_trash: [0.09509444365440368, 0.11683125642809417]
      dis_fingers: [0.055775159344762563, 0.14213891495140085]
      dis_hand_lid: [0.3323560771026218, 0.6178439152942424]
    post:
      dis_fingers: [0.05077515934476256, 0.05577515934476256]
  - name: move_to_trashcan
    pre:
      dis_xy_trashcan_lid: [0.9424145322967367, 0.9576890123673208]
      dis_xy_trash_trashcan: [0.005237347684204291, 0.6493938283385013]
      dis_z_trash_trashcan: [-0.09742522446666665, 0.3302954149999999]
      dis_hand_trash: [0.09509444365440368, 0.11683125642809417]
      dis_fingers: [0.05077515934476256, 0.05771821662932862]
      dis_hand_lid: [0.3323560771026218, 1.1028051894748583]
    post:
      dis_xy_trash_trashcan: [0, 0.00523734768420429]
      dis_z_trash_trashcan: [0.330295415, 0.345295415]
      dis_hand_lid: [1.1028051894748585, 1.1178051894748584]
  - name: release_trash
    pre:
      dis_xy_trashcan_lid: [0.9424145322967367, 0.9576890123673208]
      dis_xy_trash_trashcan: [0, 0.015]
      dis_z_trash_trashcan: [-0.04321889779999999, 0.345295415]
      dis_hand_trash: [0.09509444365440368, 0.4844832507536704]
      dis_fingers: [0.05077515934476256, 0.1374105035646188]
      dis_hand_lid: [1.0986848877244582, 1.1178051894748584]
    post:
      dis_z_trash_trashcan: [-0.058218897799999995, -0.043218897799999996]
      dis_hand_trash: [0.48448325075367044, 0.49948325075367045]
      dis_fingers: [0.13741050356461884, 0.14241050356461885]
starts:
  - dis_xy_trashcan_lid: [0.9424268688708572, 0.9574268688708572]
    dis_xy_trash_trashcan: [0.349070298982214, 0.6493938283385013]
    dis_z_trash_trashcan: [-0.09740980000999999, -0.08240980001]
    dis_hand_trash: [0.1100944436544037, 0.4266373895579922]
    dis_fingers: [0.13694544003162457, 0.14213891495140085]
    dis_hand_lid: [0.33435423674062525, 0.616031117553127]
  - dis_xy_trashcan_lid: [0.9424268688708572, 0.9574268688708572]
    dis_xy_trash_trashcan: [0.349070298982214, 0.6493938283385013]
    dis_z_trash_trashcan: [-0.09740980000999999, -0.08240980001]
    dis_hand_trash: [0.1100944436544037, 0.4266373895579922]
    dis_fingers: [0.13694544003162457, 0.14213891495140085]
    dis_hand_lid: [0.33435423674062525, 0.616031117553127]
  - dis_xy_trashcan_lid: [0.9424268688708572, 0.9574268688708572]
    dis_xy_trash_trashcan: [0.349070298982214, 0.6493938283385013]
    dis_z_trash_trashcan: [-0.09740980000999999, -0.08240980001]
    dis_hand_trash: [0.1100944436544037, 0.4266373895579922]
    dis_fingers: [0.13694544003162457, 0.14213891495140085]
    dis_hand_lid: [0.33435423674062525, 0.616031117553127]
goal:
  dis_z_trash_trashcan: [-0.058218897799999995, -0.043218897799999996]
  dis_hand_trash: [0.48448325075367044, 0.49948325075367045]
  dis_fingers: [0.13741050356461884, 0.14241050356461885]
sequences:
  - [move_to_trash, grasp_trash, move_to_trashcan, release_trash]
  - [move_to_trash, grasp_trash, move_to_trashcan, release_trash]
  - [move_to_trash, grasp_trash, move_to_trashcan, release_trash]
