run: validate pipeline.yaml
exit: 2
file: world.yaml:22:18
message: "entity 'trash': orientation is a zero quaternion"
