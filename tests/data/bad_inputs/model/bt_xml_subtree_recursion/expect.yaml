run: execute {pipelines}/trash_disposal.yaml --no-teacher --model model
exit: 2
needs: [model]
file: bt.xml
message: '<SubTree ID="Grasp"> includes itself: MainTree (line 3) -> Grasp (line 6) -> Grasp'
