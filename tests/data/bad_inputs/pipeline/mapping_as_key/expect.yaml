run: validate pipeline.yaml
exit: 2
file: pipeline.yaml
message: a mapping key must be a plain name
