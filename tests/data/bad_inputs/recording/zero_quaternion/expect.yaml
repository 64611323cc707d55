run: extract {pipelines}/trash_disposal.yaml --recording rec --out {tmp}/out
exit: 2
file: poses.csv:9
message: the quaternion qx qy qz qw is all zero
