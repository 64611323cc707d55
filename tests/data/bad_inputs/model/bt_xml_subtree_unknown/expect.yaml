run: execute {pipelines}/trash_disposal.yaml --no-teacher --model model
exit: 2
needs: [model]
file: bt.xml
message: '<SubTree ID="Release"> names no <BehaviorTree> of this file (MainTree)'
